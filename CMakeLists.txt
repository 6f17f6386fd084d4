cmake_minimum_required(VERSION 3.25)
# C is needed for the C sources idlc generates (docs/topics.md).
project(iac VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(IAC_WERROR "Treat warnings as errors" ON)
set(IAC_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
option(IAC_BENCHMARKS "Build the Google Benchmark programs" ON)
# libFuzzer targets (clang only; docs/fuzzing.md): code built for coverage
# with -fsanitize=fuzzer-no-link, the tests/fuzz targets linked with libFuzzer.
option(IAC_FUZZ "Build the tests/fuzz targets as libFuzzer executables (clang)" OFF)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)

# Warnings apply to our own targets only (generated code is compiled apart).
add_library(iac_warnings INTERFACE)
target_compile_options(iac_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
  $<$<BOOL:${IAC_WERROR}>:-Werror>)
if(IAC_SANITIZE)
  add_compile_options(-fsanitize=${IAC_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  # GCC 12's -Wmaybe-uninitialized is unreliable with the sanitizers' own
  # instrumentation (false reports inside <regex> and <functional> at -O1).
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
  add_link_options(-fsanitize=${IAC_SANITIZE})
endif()
if(IAC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "IAC_FUZZ needs clang (deploy/fuzz uses clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(CMAKE_BUILD_TYPE MATCHES "Rel")
  add_compile_options(-O2)
  # x86-64 only: a robot's computer building the robot SDK may be an ARM board.
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
    add_compile_options(-march=x86-64-v2)
  endif()
endif()

include(CTest)
include(GoogleTest)

# iac_test(NAME SOURCES... LIBS...): one GoogleTest program under ctest.
function(iac_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} iac_warnings GTest::gtest GTest::gmock GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "IAC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

include_directories(${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})

add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tests)
