# Google Benchmark executables, built with -DSTEREOBS_BUILD_BENCHMARKS=ON (./dev bench).
foreach(name volume_bench render_bench)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE stereobs stereobs_warnings benchmark::benchmark)
endforeach()
