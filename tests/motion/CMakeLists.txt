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
# BVH writer: world joint positions of written files by the format's rules and through parse_bvh.
mocap_add_gtest(mocap_motion_bvh_write_tests ${CMAKE_CURRENT_SOURCE_DIR}/bvh_write mocap::motion)

# src/lanes.hpp: no function that takes or returns its 32-byte lanes may be a real call
# (x86-64-v3 clones and baseline code pass them differently). Fails if the library defines one
# out of line. 16-byte SSE vectors (the fitted-world path) are passed alike everywhere.
find_program(MOCAP_NM nm)
if(MOCAP_NM)
  add_test(NAME motion.lanes_never_cross_a_call
           COMMAND sh -c "! '${MOCAP_NM}' -C '$<TARGET_FILE:mocap_motion_runtime>' '$<TARGET_FILE:mocap_motion>' | grep -E '(double|long) __vector\\(4\\)'")
endif()

# BVH reader: the gtests, and the world positions of every joint and End Site at every frame
# checked to 1e-9 against bvh_reference_fk.py, an FK written without the library (its own
# parser and rotation matrices). The shared-data group exits 77 (skipped) without the CMU file.
mocap_add_gtest(mocap_motion_bvh_tests ${CMAKE_CURRENT_SOURCE_DIR}/bvh mocap::motion)
mocap_add_executable(mocap-test-bvh-world ${CMAKE_CURRENT_SOURCE_DIR}/bvh/bvh_world_dump.cpp)
target_link_libraries(mocap-test-bvh-world PRIVATE mocap::motion mocap::jsontext)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(_group IN ITEMS synthetic shared_data)
  add_test(NAME motion.bvh_reference_fk_${_group}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/bvh/bvh_reference_fk.py
                   --dump $<TARGET_FILE:mocap-test-bvh-world> --data ${MOCAP_SHARED_DATA_DIR}
                   --group ${_group})
  set_tests_properties(motion.bvh_reference_fk_${_group} PROPERTIES TIMEOUT 300
                                                                     SKIP_RETURN_CODE 77)
endforeach()
