# mocap::rig: rig files, safety envelope, wire codecs, sim backend.
mocap_add_gtest(mocap_rig_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::rig)
target_compile_definitions(mocap_rig_tests
                           PRIVATE MOCAP_RIG_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../config/rigs")
