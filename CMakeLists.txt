cmake_minimum_required(VERSION 3.25)
project(toro_standup VERSION 0.1.0 LANGUAGES CXX)

# toro-standup: distributed whole-body control of a TORO-like humanoid.
# Every component is its own target; see README.md for the layout.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Every executable lands in <build>/bin so the deploy launcher finds all processes in one place.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(TORO_BUILD_TESTS "Build unit and integration tests" ON)
option(TORO_BUILD_BENCHMARKS "Build benchmark executables" ON)
option(TORO_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ToroCompile)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

if(TORO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(TORO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Where the installed-from-source-tree data lives (URDF, configs, QoS profiles).
set(TORO_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
# The project's robot (common/robot holds it and pins its facts), one path for every folder that reads it.
set(TORO_URDF_PATH ${TORO_SOURCE_DIR}/common/robot/toro.urdf CACHE FILEPATH "The project's robot URDF" FORCE)

# Each component folder is added when it exists, so components can land one at a time.
foreach(dir idl common services sim_bridge hw_bridge deploy test)
  if(dir IN_LIST TORO_SKIP_DIRS)
    message(STATUS "toro: skipping ${dir} (TORO_SKIP_DIRS)")
  elseif(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
