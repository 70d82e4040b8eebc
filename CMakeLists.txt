cmake_minimum_required(VERSION 3.22)
project(cred VERSION 0.1.0 LANGUAGES CXX)

# CRED: Counterfactual Reasoning and Environment Design for active preference
# learning, as a pipeline of LCM services. See README.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(CRED_BUILD_TESTS "Build the test suite" ON)
option(CRED_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(CRED_BUILD_FUZZERS "Build the libFuzzer harnesses of tests/fuzz (clang; docs/testing.md)" OFF)

# A fuzz build is a build directory of its own: everything is compiled with
# libFuzzer's coverage instrumentation and ASan + UBSan (a UBSan report aborts,
# so libFuzzer sees it as a crash); tests and benchmarks are left out.
if(CRED_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "cred: CRED_BUILD_FUZZERS needs clang and its libFuzzer, not "
                        "${CMAKE_CXX_COMPILER_ID}; configure a fresh build directory with "
                        "-DCMAKE_CXX_COMPILER=clang++-14 (Debian: clang-14 libclang-rt-14-dev)")
  endif()
  set(CRED_BUILD_TESTS OFF CACHE BOOL "Build the test suite" FORCE)
  set(CRED_BUILD_BENCHMARKS OFF CACHE BOOL "Build the benchmarks" FORCE)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CredDependencies)
include(CredHelpers)

add_compile_options(-Wall -Wextra -Wpedantic)

enable_testing()
add_subdirectory(lcmtypes)
add_subdirectory(common)
add_subdirectory(domains)
add_subdirectory(services)
add_subdirectory(tools)
if(CRED_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CRED_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
