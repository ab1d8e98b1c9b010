# mocapd as a systemd service (docs/server.md "Running as a service"), label `service`:
# - mocap_service_tests: the real mocapd with NOTIFY_SOCKET (Type=notify messages) and
#   JOURNAL_STREAM (priority-prefixed log lines).
# - service_unit: config/systemd/mocapd.service filled in with the build tree's mocapd,
#   `systemd-analyze verify` and `security --offline`, and its agreement with the udev rules.
mocap_add_gtest(mocap_service_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::daemon_core mocap::motion)
target_compile_definitions(mocap_service_tests PRIVATE MOCAPD_PATH="$<TARGET_FILE:mocapd>"
                           MOCAP_SIM_RIG_PATH="${PROJECT_SOURCE_DIR}/tests/fixtures/sim_rig.toml"
                           MOCAP_SYSTEMD_ENABLED=$<BOOL:${MOCAP_SYSTEMD}>)
add_dependencies(mocap_service_tests mocapd)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(_man_page "")
if(MOCAP_MAN_PAGES)
  set(_man_page ${CMAKE_BINARY_DIR}/packaging/man/mocapd.1.gz)
endif()
add_test(NAME service_unit
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_unit.py
                 --unit ${PROJECT_SOURCE_DIR}/config/systemd/mocapd.service
                 --udev-rules ${PROJECT_SOURCE_DIR}/config/udev/99-mocapd.rules
                 --sysusers ${PROJECT_SOURCE_DIR}/config/systemd/mocapd.sysusers
                 --mocapd $<TARGET_FILE:mocapd> --doc-dir ${PROJECT_SOURCE_DIR}
                 "--man-page=${_man_page}")
set_tests_properties(service_unit PROPERTIES LABELS service TIMEOUT 120 SKIP_RETURN_CODE 77)
