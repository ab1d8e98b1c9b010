cmake_minimum_required(VERSION 3.25)
project(mocapd VERSION 0.1.0 LANGUAGES CXX)

option(MOCAP_WERROR "Treat compiler warnings as errors" ON)
set(MOCAP_SANITIZE "" CACHE STRING "Sanitizers to enable, e.g. address,undefined (empty: none)")
option(MOCAP_BUILD_TESTS "Build the unit and integration tests" ON)
option(MOCAP_BUILD_BENCHMARKS "Build the Google Benchmark harnesses" ON)
option(MOCAP_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Every executable lands in <build>/bin so scripts and docs can name one path.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(MocapWarnings)
include(GNUInstallDirs)
include(MocapInstall)

# Real CMU data lives beside the repository; tests skip when it is absent.
set(MOCAP_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
    CACHE PATH "Directory holding the shared mocap/ and reference/ test data")

find_package(glm REQUIRED)

add_subdirectory(common/jsontext)
add_subdirectory(common/xmltext)
add_subdirectory(common/net)
add_subdirectory(common/version)
add_subdirectory(common/subcommand)
add_subdirectory(server/motion)
add_subdirectory(protocol)
add_subdirectory(server/rig)
add_subdirectory(server/mocap)
add_subdirectory(server/daemon)
add_subdirectory(clients)
# Last: installs, exports and packages the targets defined above (docs/packaging.md).
add_subdirectory(packaging)

if(MOCAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
elseif(MOCAP_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
