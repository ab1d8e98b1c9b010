# Daemon tests: config parsing in-process, and the real mocapd process over real sockets.
# mocap::rig for the command log's line format (mocap/rig/command_log.hpp).
mocap_add_gtest(mocap_server_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::daemon_core mocap::rig)
target_compile_definitions(mocap_server_tests PRIVATE MOCAPD_PATH="$<TARGET_FILE:mocapd>"
                           MOCAP_SIM_RIG_PATH="${PROJECT_SOURCE_DIR}/tests/fixtures/sim_rig.toml"
                           MOCAP_REFERENCE_CONFIG_PATH="${PROJECT_SOURCE_DIR}/config/mocapd.reference.toml")
add_dependencies(mocap_server_tests mocapd)
