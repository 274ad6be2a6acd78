# Unit tests sit beside the code they test (foo.cpp, foo_test.cpp); one executable per area.
set(STEREOBS_SRC ${PROJECT_SOURCE_DIR}/src/stereobs)
foreach(area core object render display observer stats io study readers)
  file(GLOB area_tests CONFIGURE_DEPENDS ${STEREOBS_SRC}/${area}/*_test.cpp)
  add_executable(${area}_tests ${area_tests})
  target_link_libraries(${area}_tests PRIVATE stereobs stereobs_warnings GTest::gtest_main)
  target_include_directories(${area}_tests SYSTEM PRIVATE ${RANDOM123_INCLUDE_DIR})
  target_compile_definitions(${area}_tests PRIVATE
    STEREOBS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
    STEREOBS_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${area}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

add_subdirectory(cli)
