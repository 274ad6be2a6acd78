# Unit tests sit beside the code they test (foo.cpp, foo_test.cpp); one executable per area.
set(STEREOBS_SRC ${PROJECT_SOURCE_DIR}/src/stereobs)

function(stereobs_test_executable name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE stereobs stereobs_warnings GTest::gtest_main)
  target_include_directories(${name} SYSTEM PRIVATE ${RANDOM123_INCLUDE_DIR})
  target_compile_definitions(${name} PRIVATE
    STEREOBS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    STEREOBS_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

if(STEREOBS_SANITIZE)
  # The sanitizer build (./dev sanitize) runs the tests that read hostile input: the files that
  # hold them make one executable, and no other test is compiled with the sanitizers.
  set(sanitized core/config_test.cpp io/bad_volume_test.cpp io/io_test.cpp io/output_test.cpp
                readers/readers_test.cpp study/config_fuzz_test.cpp study/run_test.cpp)
  list(TRANSFORM sanitized PREPEND ${STEREOBS_SRC}/)
  stereobs_test_executable(sanitize_tests ${sanitized})
  # The tests' own code (they spend their time in the library, which keeps the build type's
  # -O1) at -O0: half its compile time under the sanitizers.
  target_compile_options(sanitize_tests PRIVATE -O0)
else()
  foreach(area core object render display observer stats io study readers)
    file(GLOB area_tests CONFIGURE_DEPENDS ${STEREOBS_SRC}/${area}/*_test.cpp)
    stereobs_test_executable(${area}_tests ${area_tests})
    # The tests' own code at -O1 in an optimized build: they spend their time in the library,
    # which keeps the build type's -O3, and -O1 compiles them in about a quarter less time.
    target_compile_options(${area}_tests PRIVATE $<$<CONFIG:Release,RelWithDebInfo,MinSizeRel>:-O1>)
  endforeach()
endif()

# A batched build binds each unqualified name as the files alone do (tests/batch_names.py).
add_test(NAME batch_names_bind_as_files_alone
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/batch_names.py ${PROJECT_SOURCE_DIR})
add_test(NAME batch_names_finds_a_file_local_name_another_file_calls
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/batch_names.py --self-test)

add_subdirectory(cli)
