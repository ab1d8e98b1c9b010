# Contract tests of the `mocap` tool: Python 3 stdlib unittest scripts that run the binary.
# The shared-data group exits 77 (reported as skipped) when ../shared/data is absent.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

foreach(_group IN ITEMS synthetic shared_data)
  add_test(NAME mocap_cli_${_group}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_mocap_cli.py
                   --mocap $<TARGET_FILE:mocap> --data ${MOCAP_SHARED_DATA_DIR} --group ${_group})
  set_tests_properties(mocap_cli_${_group} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()

# fit, loop, sample --mode fit|loop and plot.
foreach(_group IN ITEMS synthetic shared_data)
  add_test(NAME mocap_fit_cli_${_group}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_mocap_fit_cli.py
                   --mocap $<TARGET_FILE:mocap> --data ${MOCAP_SHARED_DATA_DIR} --group ${_group})
  set_tests_properties(mocap_fit_cli_${_group} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

# fit --multilevel, sample --levels|--level-weights and plot --multilevel.
foreach(_group IN ITEMS synthetic shared_data)
  add_test(NAME mocap_multilevel_cli_${_group}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_mocap_multilevel_cli.py
                   --mocap $<TARGET_FILE:mocap> --data ${MOCAP_SHARED_DATA_DIR} --group ${_group})
  set_tests_properties(mocap_multilevel_cli_${_group} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

# retarget and sample --retarget.
foreach(_group IN ITEMS synthetic shared_data)
  add_test(NAME mocap_retarget_cli_${_group}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_retarget_cli.py
                   --mocap $<TARGET_FILE:mocap> --data ${MOCAP_SHARED_DATA_DIR} --group ${_group})
  set_tests_properties(mocap_retarget_cli_${_group} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()
