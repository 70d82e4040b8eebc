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
