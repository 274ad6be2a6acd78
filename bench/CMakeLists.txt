# Google Benchmark executables, built with -DSTEREOBS_BUILD_BENCHMARKS=ON (./dev bench).
add_executable(volume_bench volume_bench.cpp)
target_link_libraries(volume_bench PRIVATE stereobs stereobs_warnings benchmark::benchmark)
target_include_directories(volume_bench SYSTEM PRIVATE ${RANDOM123_INCLUDE_DIR})
