# Test programs and test-only libraries, one folder per library they exercise.
add_subdirectory(protocol)
if(MOCAP_RIG_SOCKETCAN)
  add_subdirectory(rig)
endif()
