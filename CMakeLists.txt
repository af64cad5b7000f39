# faep: fast autonomous exploration planner (FAEP on FUEL), C++17, no ROS, no CUDA.
cmake_minimum_required(VERSION 3.22)
project(faep VERSION 0.1.0 LANGUAGES CXX)

include(CTest)  # defines BUILD_TESTING
# Every test's TIMEOUT is its seconds times FAEP_TEST_TIMEOUT_SCALE: a sanitizer build runs several
# times slower on the same host (`make test-asan` configures 4).
set(FAEP_TEST_TIMEOUT_SCALE 1 CACHE STRING "Multiplier of the tests' TIMEOUT properties")
function(faep_test_timeout out_var seconds)
  math(EXPR scaled "${seconds} * ${FAEP_TEST_TIMEOUT_SCALE}")
  set(${out_var} ${scaled} PARENT_SCOPE)
endfunction()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FAEP_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(FAEP_FUZZ "Build the libFuzzer targets (clang; make fuzz)" OFF)
option(FAEP_ROS "Build the ROS 1 bridge (clients/ros) when roscpp is installed" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
# libnlopt-cxx-dev installs its config next to the C one; ask for it by folder name.
find_package(NLopt REQUIRED CONFIG NAMES NLopt PATH_SUFFIXES nlopt_cxx)
if(NOT TARGET NLopt::nlopt_cxx)
  add_library(NLopt::nlopt_cxx ALIAS NLopt::nlopt)
endif()
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(assimp REQUIRED)
find_package(Threads REQUIRED)

# Warnings for our own targets only (no global flags).
add_library(faep_warnings INTERFACE)
target_compile_options(faep_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

add_subdirectory(core)
add_subdirectory(service)
add_subdirectory(sim)
add_subdirectory(proto-json)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(viewer)
add_subdirectory(cli)

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(FAEP_FUZZ)
  add_subdirectory(fuzz)
endif()

if(FAEP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
