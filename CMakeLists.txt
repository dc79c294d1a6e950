cmake_minimum_required(VERSION 3.25)
project(maam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MAAM_BUILD_TESTS "Build the test suite" ON)
option(MAAM_BUILD_BENCH "Build the benchmarks" ON)
option(MAAM_WERROR "Treat warnings in the project's own code as errors" ON)
option(MAAM_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(MAAM_FUZZ "Build the libFuzzer targets (clang)" OFF)

# Project-wide warning set, applied per target so third-party headers stay quiet.
add_library(maam_warnings INTERFACE)
target_compile_options(maam_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion $<$<BOOL:${MAAM_WERROR}>:-Werror>)
# A sanitized build runs several times slower: the tests' time limits are scaled by this.
set(MAAM_TEST_TIMEOUT_SCALE 1)
if(MAAM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  set(MAAM_TEST_TIMEOUT_SCALE 4)
endif()
if(MAAM_FUZZ)
  # Coverage feedback from all of the project's code, not only the fuzz targets' own files (the
  # targets link libFuzzer's main with -fsanitize=fuzzer, see fuzz/).
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(fcl REQUIRED)
find_package(Qhull REQUIRED)
# The slicer plugin (proto/, plugin/) needs gRPC; the planner library does not.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# Where the installed maam-plan looks for machine_profiles/ when no checkout is around.
set(MAAM_DATA_DIR "${CMAKE_INSTALL_PREFIX}/share/maam" CACHE PATH "Installed data folder")

add_subdirectory(planner)
add_subdirectory(proto)
add_subdirectory(plugin)

if(MAAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/plugin)
  add_subdirectory(tests/real_engine)
endif()
add_subdirectory(installer/cura)
if(MAAM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MAAM_FUZZ)
  add_subdirectory(fuzz)
endif()

install(DIRECTORY machine_profiles/ DESTINATION share/maam/machine_profiles)
