cmake_minimum_required(VERSION 3.25)
project(stereobs VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(STEREOBS_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(STEREOBS_TOP_LEVEL ON)
endif()
option(STEREOBS_WERROR "Treat warnings as errors" OFF)
option(STEREOBS_BUILD_TESTS "Build the tests" ${STEREOBS_TOP_LEVEL})
option(STEREOBS_BUILD_BENCHMARKS "Build the Google Benchmark executables" OFF)
option(STEREOBS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(STEREOBS_UNITY_BUILD
       "Compile each target's sources in batches: a clean build in under half the CPU time" OFF)
# 8 for the Release build; the sanitizer build (./dev sanitize) uses 16, where the shared
# headers are a larger share of each batch's time at -Og.
set(STEREOBS_UNITY_BATCH_SIZE 8 CACHE STRING "Files per batch in a unity build")
option(STEREOBS_VTK_BENCH "Build bench/vtk_compare against VTK (./dev vtk-bench)" OFF)
set(STEREOBS_MPI AUTO CACHE STRING
    "MPI runs: AUTO builds them when MPI (Open MPI) is found, ON requires it, OFF skips")
set_property(CACHE STEREOBS_MPI PROPERTY STRINGS AUTO ON OFF)
set(STEREOBS_PYTHON AUTO CACHE STRING
    "The Python module: AUTO builds it when Debian's pybind11 is found, ON requires it, OFF skips")
set_property(CACHE STEREOBS_PYTHON PROPERTY STRINGS AUTO ON OFF)

set(STEREOBS_HTTP AUTO CACHE STRING
    "The reader study's web server: AUTO builds it when cpp-httplib is found, ON requires it, OFF skips")
set_property(CACHE STEREOBS_HTTP PROPERTY STRINGS AUTO ON OFF)

# A batch parses the headers its files share (Eigen, nlohmann/json, GoogleTest, CLI11) once.
# Files that must stay alone say so with SKIP_UNITY_BUILD_INCLUSION (src/CMakeLists.txt).
if(STEREOBS_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE ${STEREOBS_UNITY_BATCH_SIZE})
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The library also links into the Python module, a shared object.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(TBB REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(hwy REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)
find_path(NIFTI_INCLUDE_DIR nifti1_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI_IO_LIBRARY niftiio REQUIRED)
find_library(NIFTI_ZNZ_LIBRARY znz REQUIRED)
# GDCM (libgdcm-dev) for DICOM series; its CMake package drags in VTK's, so the library itself.
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
find_library(GDCM_MSFF_LIBRARY gdcmMSFF REQUIRED)
find_library(GDCM_DSED_LIBRARY gdcmDSED REQUIRED)
find_library(GDCM_COMMON_LIBRARY gdcmCommon REQUIRED)

# Warnings for our own targets only.
add_library(stereobs_warnings INTERFACE)
target_compile_options(stereobs_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wconversion -Wno-sign-conversion)
if(STEREOBS_WERROR)
  target_compile_options(stereobs_warnings INTERFACE -Werror)
endif()

# Results must be the same bytes whatever the compiler is allowed to fuse:
# no contraction of a*b+c into an FMA, no fast-math.
add_compile_options(-ffp-contract=off -fno-fast-math)

if(STEREOBS_SANITIZE)
  # Any report ends the test that caused it: undefined behaviour is not allowed to go on.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# MPI (Debian's Open MPI, libopenmpi-dev) for `mpirun stereobs run`: only the command line links
# it; the library knows processes through study::Communicator alone.
if(NOT STEREOBS_MPI STREQUAL "OFF")
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    find_program(STEREOBS_MPIRUN NAMES mpirun mpiexec)
    set(STEREOBS_HAVE_MPI ON)
  elseif(STEREOBS_MPI STREQUAL "ON")
    message(FATAL_ERROR "STEREOBS_MPI=ON needs Open MPI (libopenmpi-dev)")
  else()
    message(STATUS "stereobs: MPI runs are skipped (no MPI found)")
  endif()
endif()

# cpp-httplib (Debian's libcpp-httplib-dev) for `stereobs reader-study serve`: only the command
# line links it, and the rest builds without it.
if(NOT STEREOBS_HTTP STREQUAL "OFF")
  find_package(PkgConfig)
  if(PkgConfig_FOUND)
    pkg_check_modules(HTTPLIB IMPORTED_TARGET cpp-httplib)
  endif()
  if(HTTPLIB_FOUND)
    set(STEREOBS_HAVE_HTTP ON)
  elseif(STEREOBS_HTTP STREQUAL "ON")
    message(FATAL_ERROR "STEREOBS_HTTP=ON needs cpp-httplib (libcpp-httplib-dev)")
  else()
    message(STATUS "stereobs: the reader study's web server is skipped (no cpp-httplib)")
  endif()
endif()

add_subdirectory(src)
add_subdirectory(apps)


if(STEREOBS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(STEREOBS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# Debian's /usr/bin/python3 (python3-pybind11, numpy), not whatever python3 comes first on PATH.
if(NOT STEREOBS_PYTHON STREQUAL "OFF")
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
  set(PYBIND11_FINDPYTHON ON)
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
    set(STEREOBS_HAVE_PYTHON ON)
  elseif(STEREOBS_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "STEREOBS_PYTHON=ON needs python3-dev and python3-pybind11")
  else()
    message(STATUS "stereobs: the Python module is skipped (no pybind11 for /usr/bin/python3)")
  endif()
endif()
