# ProbeTool native build: one shared library (libprobetool.so, the C ABI), its stage
# libraries, their GoogleTest suites (ctest) and the Google Benchmark programs.
cmake_minimum_required(VERSION 3.20)
project(ProbeTool VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
# A developer's machine with ccache reuses objects across checkouts; CI has none and builds as usual.
find_program(PROBETOOL_CCACHE ccache)
if(PROBETOOL_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${PROBETOOL_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${PROBETOOL_CCACHE})
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(PROBETOOL_TESTS "Build the GoogleTest suites" ON)
option(PROBETOOL_BENCHMARKS "Build the Google Benchmark programs" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ProbeToolDependencies)
include(ProbeToolSanitizers)

if(PROBETOOL_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

include(GNUInstallDirs)
add_subdirectory(native)
include(ProbeToolInstall)
include(ProbeToolStructLayouts)
