# A project outside the mocapd tree, configured by tests/packaging/test_install.py with only an
# installed prefix (CMAKE_PREFIX_PATH): what a user's project does.
cmake_minimum_required(VERSION 3.25)
project(mocapd_consumer LANGUAGES CXX)

set(REQUESTED_VERSION 0.1 CACHE STRING "Version asked of find_package(mocapd)")
find_package(mocapd ${REQUESTED_VERSION} CONFIG REQUIRED COMPONENTS client motion)

add_executable(print_pose print_pose.cpp)
target_link_libraries(print_pose PRIVATE mocap::client)

# The same program on the static archives: needs the libraries the static client links PRIVATE.
add_executable(print_pose_static print_pose.cpp)
target_link_libraries(print_pose_static PRIVATE mocap::client_static)

add_executable(count_bones count_bones.cpp)
target_link_libraries(count_bones PRIVATE mocap::motion)

# Every installed header compiles on its own (one translation unit each), with the installed
# include root the only mocap one on the path; as a plain -I, so warnings in the headers fail too.
get_target_property(_include_root mocap::client INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB_RECURSE _headers RELATIVE ${_include_root} CONFIGURE_DEPENDS ${_include_root}/mocap/*.hpp)
if(NOT _headers)
  message(FATAL_ERROR "no headers under ${_include_root}/mocap")
endif()
set(_header_sources "")
foreach(_header IN LISTS _headers)
  string(MAKE_C_IDENTIFIER "${_header}" _name)
  set(_source ${CMAKE_CURRENT_BINARY_DIR}/headers/${_name}.cpp)
  file(CONFIGURE OUTPUT ${_source} CONTENT "#include <${_header}>\n")
  list(APPEND _header_sources ${_source})
endforeach()
add_library(header_check OBJECT ${_header_sources})
target_link_libraries(header_check PRIVATE mocap::client mocap::motion)
set_target_properties(header_check PROPERTIES NO_SYSTEM_FROM_IMPORTED ON)
target_compile_options(header_check PRIVATE -Wall -Wextra -Wpedantic -Werror)
