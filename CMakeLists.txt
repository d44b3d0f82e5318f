cmake_minimum_required(VERSION 3.25)
project(hmc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HMC_BUILD_TESTS "Build the gtest suites" ON)
option(HMC_BUILD_BENCH "Build the Google Benchmarks" ON)
option(HMC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(GNUInstallDirs)
include(cmake/HmcDependencies.cmake)
include(cmake/HmcTargets.cmake)

# Where the tools find config/ at run time when not told otherwise.
set(HMC_SOURCE_CONFIG_DIR "${CMAKE_SOURCE_DIR}/config")

if(HMC_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src/core)
add_subdirectory(src/model)
add_subdirectory(src/cues)
add_subdirectory(src/pf)
add_subdirectory(src/drivers)
add_subdirectory(src/sim)
add_subdirectory(src/pipeline)
add_subdirectory(tools)
if(HMC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(HMC_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Install rules and the .deb (cmake --build --preset release --target package).
include(cmake/HmcPackage.cmake)
