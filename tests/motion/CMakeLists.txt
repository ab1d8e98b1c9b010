# One binary per area so each can be built and run on its own.
mocap_add_gtest(mocap_motion_parse_tests ${CMAKE_CURRENT_SOURCE_DIR}/parse mocap::motion)
find_package(nlohmann_json REQUIRED)  # fk tests read the reference/*.fk.json files
mocap_add_gtest(mocap_motion_fk_tests ${CMAKE_CURRENT_SOURCE_DIR}/fk mocap::motion nlohmann_json::nlohmann_json)
mocap_add_gtest(mocap_motion_spline_tests ${CMAKE_CURRENT_SOURCE_DIR}/spline mocap::motion)
mocap_add_gtest(mocap_motion_synth_tests ${CMAKE_CURRENT_SOURCE_DIR}/synth mocap::motion)
mocap_add_gtest(mocap_motion_fitclip_tests ${CMAKE_CURRENT_SOURCE_DIR}/fitclip mocap::motion)
mocap_add_gtest(mocap_motion_loop_tests ${CMAKE_CURRENT_SOURCE_DIR}/loop mocap::motion)
mocap_add_gtest(mocap_motion_multilevel_tests ${CMAKE_CURRENT_SOURCE_DIR}/multilevel mocap::motion)
mocap_add_gtest(mocap_motion_retarget_tests ${CMAKE_CURRENT_SOURCE_DIR}/retarget mocap::motion)
mocap_add_gtest(mocap_motion_clip_tests ${CMAKE_CURRENT_SOURCE_DIR}/clip mocap::motion)

# src/lanes.hpp: no function that takes or returns its 32-byte lanes may be a real call
# (x86-64-v3 clones and baseline code pass them differently). Fails if the library defines one
# out of line. 16-byte SSE vectors (the fitted-world path) are passed alike everywhere.
find_program(MOCAP_NM nm)
if(MOCAP_NM)
  add_test(NAME motion.lanes_never_cross_a_call
           COMMAND sh -c "! '${MOCAP_NM}' -C '$<TARGET_FILE:mocap_motion_runtime>' '$<TARGET_FILE:mocap_motion>' | grep -E '(double|long) __vector\\(4\\)'")
endif()
