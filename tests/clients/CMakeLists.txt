# Protocol clients: the C++ library against an in-process scripted server and against the real
# mocapd, `mocapctl` against `mocap sample`, and the Python client's unittest suite.
find_package(nlohmann_json REQUIRED)
# OpenSSL: test_client_tls.cpp's in-process TLS server.
find_package(OpenSSL 3 REQUIRED)
mocap_add_gtest(mocap_client_tests ${CMAKE_CURRENT_SOURCE_DIR} mocap::client
                nlohmann_json::nlohmann_json OpenSSL::SSL)
target_compile_definitions(mocap_client_tests PRIVATE
                           MOCAP_MOCAPCTL_PATH="$<TARGET_FILE:mocapctl>"
                           MOCAP_SIM_RIG_PATH="${PROJECT_SOURCE_DIR}/tests/fixtures/sim_rig.toml")
add_dependencies(mocap_client_tests mocapctl)
if(TARGET mocapd)
  target_compile_definitions(mocap_client_tests PRIVATE MOCAP_MOCAPD_PATH="$<TARGET_FILE:mocapd>")
  add_dependencies(mocap_client_tests mocapd)
endif()
if(TARGET mocap)
  target_compile_definitions(mocap_client_tests PRIVATE MOCAP_MOCAP_PATH="$<TARGET_FILE:mocap>")
  add_dependencies(mocap_client_tests mocap)
endif()

find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME python_client
         COMMAND Python3::Interpreter -m unittest discover -s
                 ${PROJECT_SOURCE_DIR}/clients/python/tests -t ${PROJECT_SOURCE_DIR}/clients/python
                 -v)
set(_python_client_env "MOCAP_PROTOCOL_VECTORS_DIR=${PROJECT_SOURCE_DIR}/protocol/vectors"
                       "MOCAP_SIM_RIG=${PROJECT_SOURCE_DIR}/tests/fixtures/sim_rig.toml")
if(TARGET mocapd)
  list(APPEND _python_client_env "MOCAPD=$<TARGET_FILE:mocapd>")
endif()
set_tests_properties(python_client PROPERTIES TIMEOUT 300 ENVIRONMENT "${_python_client_env}")

# mocapctl query/stream --format json|csv read back with Python's json and csv modules and
# compared with the Python client's own answers.
if(TARGET mocapd AND TARGET mocap)
  add_test(NAME mocapctl_formats
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_mocapctl_formats.py
                   --mocapd $<TARGET_FILE:mocapd> --mocapctl $<TARGET_FILE:mocapctl>
                   --mocap $<TARGET_FILE:mocap> --python-client ${PROJECT_SOURCE_DIR}/clients/python)
  set_tests_properties(mocapctl_formats PROPERTIES TIMEOUT 300)
endif()

# mocapctl export of a live mocapd's clips against mocap export of their files: the same files.
if(TARGET mocapd AND TARGET mocap)
  add_test(NAME mocapctl_export
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_mocapctl_export.py
                   --mocapd $<TARGET_FILE:mocapd> --mocapctl $<TARGET_FILE:mocapctl>
                   --mocap $<TARGET_FILE:mocap> --python-client ${PROJECT_SOURCE_DIR}/clients/python)
  set_tests_properties(mocapctl_export PROPERTIES TIMEOUT 300)
endif()

# mocapctl bench against mocapd and, with --redis, against a real redis-server (the lean
# baseline of docs/PERFORMANCE.md), with each server's CPU per request; bad RESP replies refused.
if(TARGET mocapd)
  add_test(NAME mocapctl_bench
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_mocapctl_bench.py
                   --mocapd $<TARGET_FILE:mocapd> --mocapctl $<TARGET_FILE:mocapctl>)
  set_tests_properties(mocapctl_bench PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77)
endif()
