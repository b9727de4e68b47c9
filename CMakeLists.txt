cmake_minimum_required(VERSION 3.25)
project(pneuforce VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(PNEUFORCE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PNEUFORCE_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(PNEUFORCE_BUILD_FUZZ "Build libFuzzer targets (needs clang)" OFF)

# Every dependency is a Debian package found by CMake; nothing is downloaded.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_package(SQLite3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(COMEDI REQUIRED IMPORTED_TARGET comedilib)
# MATLAB .mat files (v5, and v7.3 through HDF5) for log import and export.
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

include(cmake/PneuforceWarnings.cmake)

execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE PNEUFORCE_GIT_COMMIT
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT PNEUFORCE_GIT_COMMIT)
  set(PNEUFORCE_GIT_COMMIT "unknown")
endif()

# Libraries in include order (docs/architecture.md): each links only what it includes;
# workflow/ holds the chain's contracts between the stages and app/.
add_subdirectory(core)
add_subdirectory(plant)
add_subdirectory(controller)
add_subdirectory(sim)
add_subdirectory(db)
add_subdirectory(identify)
add_subdirectory(tune)
add_subdirectory(rig)
add_subdirectory(reports)
add_subdirectory(workflow)
add_subdirectory(app)

if(PNEUFORCE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(PNEUFORCE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(PNEUFORCE_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
