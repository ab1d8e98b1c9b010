# Writes OUTPUT, the C++ source of mocap::version::git_description(), run at every build by the
# mocap_git_description target (common/version/CMakeLists.txt):
#   cmake -DGIT=/usr/bin/git -DSOURCE_DIR=... -DDESCRIPTION=... -DOUTPUT=... -P git_description.cmake
# DESCRIPTION, when not empty, is used as it is. Otherwise `git describe --always --dirty` of
# SOURCE_DIR, or "unknown" when SOURCE_DIR is not the top of a git checkout (a source tarball)
# or git is missing. OUTPUT is rewritten only when its text changes, so an unchanged tree
# recompiles and relinks nothing.
foreach(_var IN ITEMS SOURCE_DIR OUTPUT)
  if(NOT DEFINED ${_var})
    message(FATAL_ERROR "git_description.cmake: -D${_var}=... is required")
  endif()
endforeach()

set(_description "${DESCRIPTION}")
if(_description STREQUAL "" AND GIT)
  set(_description unknown)
  execute_process(COMMAND "${GIT}" -C "${SOURCE_DIR}" rev-parse --show-toplevel
                  OUTPUT_VARIABLE _top RESULT_VARIABLE _rc ERROR_QUIET
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(_rc EQUAL 0)
    # Only the project's own checkout: a tarball unpacked inside another repository must not
    # report that repository's commit.
    file(REAL_PATH "${_top}" _top)
    file(REAL_PATH "${SOURCE_DIR}" _source)
    if(_top STREQUAL _source)
      execute_process(COMMAND "${GIT}" -C "${SOURCE_DIR}" describe --always --dirty
                      OUTPUT_VARIABLE _described RESULT_VARIABLE _rc ERROR_QUIET
                      OUTPUT_STRIP_TRAILING_WHITESPACE)
      if(_rc EQUAL 0 AND NOT _described STREQUAL "")
        set(_description "${_described}")
      endif()
    endif()
  endif()
elseif(_description STREQUAL "")
  set(_description unknown)
endif()

# One line, spelled as a C++ string literal.
string(REGEX REPLACE "[\r\n].*" "" _description "${_description}")
string(REPLACE "\\" "\\\\" _description "${_description}")
string(REPLACE "\"" "\\\"" _description "${_description}")
file(CONFIGURE OUTPUT "${OUTPUT}" @ONLY CONTENT [==[
// Generated at build time by common/version/git_description.cmake; do not edit.
#include "mocap/version/version.hpp"

namespace mocap::version {

std::string_view git_description() noexcept { return "@_description@"; }

}  // namespace mocap::version
]==])
