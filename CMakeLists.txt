cmake_minimum_required(VERSION 3.25)
project(argonaut VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Ears and a tonal voice for mobile robots")

option(ARGONAUT_BUILD_TESTS "Build the GoogleTest suites" ${PROJECT_IS_TOP_LEVEL})
option(ARGONAUT_BUILD_TOOLS "Build the argonaut command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(ARGONAUT_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(ARGONAUT_BUILD_PYTHON "Build the Python module (tools/python, pybind11 + numpy)" ${PROJECT_IS_TOP_LEVEL})
option(ARGONAUT_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
option(ARGONAUT_WERROR "Treat warnings as errors" ON)
option(ARGONAUT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ArgonautTarget)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(PkgConfig REQUIRED)

# Modules, in dependency order (DESIGN.md section 2). Each one is one CMake target.
foreach(module audio phonemes direction sensornet motion)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(ARGONAUT_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(ARGONAUT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Installation and package config: find_package(argonaut) gives argonaut::<module>.
install(EXPORT argonautTargets NAMESPACE argonaut:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/argonaut)
configure_package_config_file(cmake/argonautConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/argonautConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/argonaut)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/argonautConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/argonautConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/argonautConfigVersion.cmake
              cmake/FindFEC.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/argonaut)

if(ARGONAUT_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# Benchmarks: tests/bench/bench_<name>.cpp, Google Benchmark or a figure-printing tool each.
if(ARGONAUT_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
