# The protocol conformance suite (clients/conformance): run against the real mocapd as the CTest
# test `conformance` (label `conformance`), and against scripted servers that break SPEC.md on
# purpose, to show each case can fail.
mocap_add_gtest(mocap_conformance_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::protocol mocap::xmltext)
target_compile_definitions(mocap_conformance_tests PRIVATE
                           MOCAP_CONFORMANCE_PATH="$<TARGET_FILE:mocap-conformance>")
add_dependencies(mocap_conformance_tests mocap-conformance)
# The suite's JUnit writer, tested on its own (test_junit_report.cpp).
target_sources(mocap_conformance_tests
               PRIVATE ${PROJECT_SOURCE_DIR}/clients/conformance/junit_report.cpp)
target_include_directories(mocap_conformance_tests
                           PRIVATE ${PROJECT_SOURCE_DIR}/clients/conformance)

if(TARGET mocapd)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME conformance
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/run_conformance.py
                   --mocapd $<TARGET_FILE:mocapd> --suite $<TARGET_FILE:mocap-conformance>
                   --shared-data ${MOCAP_SHARED_DATA_DIR})
  set_tests_properties(conformance PROPERTIES LABELS conformance TIMEOUT 300)
  # The same mocapd driving a simulated rig, so the RIG_PLAYBACK cases run instead of skipping.
  add_test(NAME conformance_rig
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/run_conformance.py
                   --mocapd $<TARGET_FILE:mocapd> --suite $<TARGET_FILE:mocap-conformance>
                   --shared-data ${MOCAP_SHARED_DATA_DIR}
                   --rig ${PROJECT_SOURCE_DIR}/tests/fixtures/sim_rig.toml)
  set_tests_properties(conformance_rig PROPERTIES LABELS conformance TIMEOUT 300)
  # SPEC 1.2's role table: mocapd with a token per role (and the simulated rig, so RIG_CONTROL
  # gets past "no rig" to the role check), every request from every role.
  add_test(NAME conformance_roles
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/run_conformance.py
                   --mocapd $<TARGET_FILE:mocapd> --suite $<TARGET_FILE:mocap-conformance>
                   --roles --rig ${PROJECT_SOURCE_DIR}/tests/fixtures/sim_rig.toml)
  set_tests_properties(conformance_roles PROPERTIES LABELS conformance TIMEOUT 300)
  # --junit FILE: the report read back with xml.etree against what the run printed.
  add_test(NAME conformance_junit
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_junit_report.py
                   --mocapd $<TARGET_FILE:mocapd> --suite $<TARGET_FILE:mocap-conformance>)
  set_tests_properties(conformance_junit PROPERTIES LABELS conformance TIMEOUT 600)
endif()
