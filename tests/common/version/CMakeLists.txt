# mocap::version: its protocol version is the protocol library's (mocap_version_tests), and every
# program's --version prints the version CMake has (version_flags).
mocap_add_gtest(mocap_version_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::version mocap::protocol)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(_version_programs "")
foreach(_program IN ITEMS mocapd mocap mocapctl mocap-view mocap-conformance)
  if(TARGET ${_program})
    list(APPEND _version_programs --program ${_program}=$<TARGET_FILE:${_program}>)
  endif()
endforeach()
add_test(NAME version_flags
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_version_flags.py
                 --version ${PROJECT_VERSION} --protocol-version ${MOCAP_PROTOCOL_VERSION}
                 --source-dir ${PROJECT_SOURCE_DIR} --cmake ${CMAKE_COMMAND}
                 --generator ${PROJECT_SOURCE_DIR}/common/version/git_description.cmake
                 "--configured-description=${MOCAP_GIT_DESCRIPTION}" ${_version_programs})
set_tests_properties(version_flags PROPERTIES TIMEOUT 60)
