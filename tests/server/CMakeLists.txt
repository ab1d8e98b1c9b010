# Daemon tests: config parsing in-process, and the real mocapd process over real sockets.
# mocap::rig for the command log's line format (mocap/rig/command_log.hpp).
mocap_add_gtest(mocap_server_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::daemon_core mocap::rig)
target_compile_definitions(mocap_server_tests PRIVATE MOCAPD_PATH="$<TARGET_FILE:mocapd>"
                           MOCAP_SIM_RIG_PATH="${PROJECT_SOURCE_DIR}/tests/fixtures/sim_rig.toml"
                           MOCAP_REFERENCE_CONFIG_PATH="${PROJECT_SOURCE_DIR}/config/mocapd.reference.toml")
add_dependencies(mocap_server_tests mocapd)
# test_dds_output.cpp reads the [[dds]] publisher back with Cyclone DDS's reader.
if(TARGET mocap_ros_msgs)
  target_link_libraries(mocap_server_tests PRIVATE mocap_ros_msgs)
  target_compile_definitions(mocap_server_tests PRIVATE MOCAP_HAVE_DDS=1)
endif()

# [[osc]] output received by python3-liblo, checked against the Python client's QUERY answers,
# and `mocapctl stream --osc` against the frames it prints.
# Debian's liblo module is built for the system Python, which need not be the Python CMake
# found first: use the first of the two that imports it (the test skips itself when neither).
if(MOCAP_WITH_OSC AND TARGET mocap AND TARGET mocapctl)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(_osc_python ${Python3_EXECUTABLE})
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import liblo" RESULT_VARIABLE _no_liblo
                  OUTPUT_QUIET ERROR_QUIET)
  if(_no_liblo AND EXISTS /usr/bin/python3)
    set(_osc_python /usr/bin/python3)
  endif()
  add_test(NAME mocapd_osc_output
           COMMAND ${_osc_python} ${CMAKE_CURRENT_SOURCE_DIR}/test_osc_output.py
                   --mocapd $<TARGET_FILE:mocapd> --mocap $<TARGET_FILE:mocap>
                   --mocapctl $<TARGET_FILE:mocapctl>
                   --python-client ${PROJECT_SOURCE_DIR}/clients/python)
  # Counts every bundle at 120 Hz for 5 s and wants none late: alone, not beside compiler-heavy
  # tests (install, package) that can starve its receiver on 2 cores.
  set_tests_properties(mocapd_osc_output PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()

# TLS (tls:// listeners, [server.tls], SIGHUP certificate reload, the insecure-remote rule) with a
# CA and certificates made in the test by the openssl command; one scenario per test.
if(TARGET mocapctl AND TARGET mocap-conformance)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  foreach(_scenario IN ITEMS clients reload startup conformance)
    add_test(NAME mocapd_tls_${_scenario}
             COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_tls.py
                     --scenario ${_scenario} --mocapd $<TARGET_FILE:mocapd>
                     --mocapctl $<TARGET_FILE:mocapctl> --suite $<TARGET_FILE:mocap-conformance>
                     --python-client ${PROJECT_SOURCE_DIR}/clients/python)
    set_tests_properties(mocapd_tls_${_scenario} PROPERTIES TIMEOUT 60)
  endforeach()
  set_tests_properties(mocapd_tls_conformance PROPERTIES LABELS conformance)
endif()
