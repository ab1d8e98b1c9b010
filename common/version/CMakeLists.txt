# mocap::version: what every program's --version prints: the project version (project() VERSION
# in the top-level CMakeLists.txt, defined nowhere else), the protocol version and the git
# description of the build. Both generated files live in the build tree:
# - include/mocap/version/version.hpp at configure time, with the project version and the
#   protocol version read from protocol/include/mocap/protocol/wire.hpp (kProtocolVersion; a
#   test checks the two agree);
# - git_description.cpp at every build, because commits and edits change `git describe` without
#   CMake re-running. It is rewritten only when the description changes, so an unchanged tree
#   rebuilds nothing.

set(_wire_header ${PROJECT_SOURCE_DIR}/protocol/include/mocap/protocol/wire.hpp)
file(STRINGS ${_wire_header} _protocol_line REGEX "kProtocolVersion = [0-9]+;")
if(NOT _protocol_line MATCHES "kProtocolVersion = ([0-9]+)")
  message(FATAL_ERROR "common/version: no 'kProtocolVersion = N;' in ${_wire_header}")
endif()
set(MOCAP_PROTOCOL_VERSION ${CMAKE_MATCH_1} CACHE INTERNAL "protocol version of this build")
# A new protocol version in wire.hpp re-runs CMake, so the header follows it.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_wire_header})

set(_generated_include ${CMAKE_CURRENT_BINARY_DIR}/include)
configure_file(version.hpp.in ${_generated_include}/mocap/version/version.hpp @ONLY)

# A source tarball has no .git: the description is then "unknown", or what the packager sets.
set(MOCAP_GIT_DESCRIPTION "" CACHE STRING
    "Git description for --version (empty: git describe of the source tree, or unknown)")
find_package(Git QUIET)
set(_git_description_cpp ${CMAKE_CURRENT_BINARY_DIR}/git_description.cpp)
add_custom_target(mocap_git_description
                  BYPRODUCTS ${_git_description_cpp}
                  COMMAND ${CMAKE_COMMAND} "-DGIT=${GIT_EXECUTABLE}"
                          -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                          "-DDESCRIPTION=${MOCAP_GIT_DESCRIPTION}"
                          -DOUTPUT=${_git_description_cpp}
                          -P ${CMAKE_CURRENT_SOURCE_DIR}/git_description.cmake
                  COMMENT "git description of the build"
                  VERBATIM)

add_library(mocap_version STATIC src/version_text.cpp ${_git_description_cpp})
add_library(mocap::version ALIAS mocap_version)
add_dependencies(mocap_version mocap_git_description)
target_include_directories(mocap_version PUBLIC $<BUILD_INTERFACE:${_generated_include}>)
target_link_libraries(mocap_version PRIVATE $<BUILD_INTERFACE:mocap::build_flags>)
