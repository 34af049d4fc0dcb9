cmake_minimum_required(VERSION 3.25)
project(tvp VERSION 0.1.0 DESCRIPTION "Vision positioning for tethered UAVs" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TVP_WARNINGS_AS_ERRORS "Treat compiler warnings as errors (CI)" OFF)
option(TVP_BUILD_BENCHMARKS "Build Google Benchmark programs" ON)
option(TVP_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
# The board's layout, and the .deb's: programs in /usr/bin, configuration in /etc/tvp.
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix (the .deb's: /usr)" FORCE)
endif()
include(GNUInstallDirs)
include(CTest)
include(TvpWarnings)
include(TvpDependencies)

# Pipeline stages, in data-flow order. Each folder is one library target
# (tvp::<stage>) with its public headers under include/tvp/<stage>/.
add_subdirectory(src)
add_subdirectory(tools)
add_subdirectory(config)

if(BUILD_TESTING)
  add_subdirectory(tests)
  add_subdirectory(bench)  # benchmarks and evaluation programs (share tests/common)
endif()

include(TvpPackaging)
