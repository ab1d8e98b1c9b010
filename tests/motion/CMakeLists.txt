# One binary per area so each can be built and run on its own.
mocap_add_gtest(mocap_motion_parse_tests ${CMAKE_CURRENT_SOURCE_DIR}/parse mocap::motion)
mocap_add_gtest(mocap_motion_fk_tests ${CMAKE_CURRENT_SOURCE_DIR}/fk mocap::motion)
mocap_add_gtest(mocap_motion_spline_tests ${CMAKE_CURRENT_SOURCE_DIR}/spline mocap::motion)
