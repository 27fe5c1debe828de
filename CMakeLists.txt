cmake_minimum_required(VERSION 3.25)
project(legik VERSION 0.1.0 LANGUAGES CXX)

option(LEGIK_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LEGIK_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
option(LEGIK_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(LEGIK_BUILD_FUZZERS "Build the libFuzzer targets (clang)" OFF)
option(LEGIK_WARNINGS_AS_ERRORS "Treat warnings in our own code as errors" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_program(LEGIK_CCACHE ccache)
if(LEGIK_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${LEGIK_CCACHE})
endif()

include(cmake/project_options.cmake)

# Every dependency comes from a Debian package (tools/setup.sh installs them).
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Boost 1.74 REQUIRED)

configure_file(cmake/version.hpp.in ${CMAKE_BINARY_DIR}/generated/legik/version.hpp @ONLY)
add_library(legik_version INTERFACE)
target_include_directories(legik_version INTERFACE ${CMAKE_BINARY_DIR}/generated)

add_subdirectory(protocol)
add_subdirectory(solver)
add_subdirectory(config)
add_subdirectory(server)
add_subdirectory(tools)

# The bundled sample trial (tools/demo.sh, `legik solve -t`): generated at build time by
# `legik synth`, never checked in.
set(LEGIK_SAMPLE_TRIAL ${CMAKE_BINARY_DIR}/sample/synthetic_walk.c3d)
add_custom_command(
  OUTPUT ${LEGIK_SAMPLE_TRIAL}
  COMMAND legik synth ${LEGIK_SAMPLE_TRIAL} --markerset plugin-gait --seconds 20 --rate 100
          --noise-mm 1 --seed 1
  DEPENDS legik
  COMMENT "Generating the sample trial sample/synthetic_walk.c3d"
  VERBATIM)
add_custom_target(legik_sample ALL DEPENDS ${LEGIK_SAMPLE_TRIAL})

if(LEGIK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(LEGIK_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()

if(LEGIK_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
