# Contract tests of the `mocap` tool: Python 3 stdlib unittest scripts that run the binary, with
# their shared helpers in cli_support.py. Each script is two tests, its synthetic group and its
# shared-data group; the latter exits 77 (reported as skipped) when ../shared/data is absent.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

function(mocap_cli_test name script timeout)
  foreach(_group IN ITEMS synthetic shared_data)
    add_test(NAME ${name}_${_group}
             COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/${script}
                     --mocap $<TARGET_FILE:mocap> --data ${MOCAP_SHARED_DATA_DIR} --group ${_group})
    set_tests_properties(${name}_${_group} PROPERTIES TIMEOUT ${timeout} SKIP_RETURN_CODE 77)
  endforeach()
endfunction()

mocap_cli_test(mocap_cli test_mocap_cli.py 300)
# fit, loop, sample --mode fit|loop and plot.
mocap_cli_test(mocap_fit_cli test_mocap_fit_cli.py 600)
# fit --multilevel, sample --levels|--level-weights and plot --multilevel.
mocap_cli_test(mocap_multilevel_cli test_mocap_multilevel_cli.py 600)
# retarget and sample --retarget.
mocap_cli_test(mocap_retarget_cli test_retarget_cli.py 600)
# The progress line of retarget, fit and loop on a terminal (a pseudo-terminal), and its absence
# when piped or with --quiet.
mocap_cli_test(mocap_progress_cli test_progress_cli.py 600)
# A BVH file in place of SKEL MOTION for every subcommand that reads a clip.
mocap_cli_test(mocap_bvh_cli test_bvh_cli.py 600)
# urdf: check_urdf accepts it, and its joint chain at JointState positions reproduces mocap fk.
mocap_cli_test(mocap_urdf_cli test_urdf_cli.py 300)
# export: BVH, ASF/AMC and CSV files that read back to the exported world joint positions.
mocap_cli_test(mocap_export_cli test_export_cli.py 600)
