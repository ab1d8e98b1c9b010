# A ROS 2 subscriber on eProsima Fast DDS (Debian libfastrtps-dev), another DDS implementation
# than mocapd's, and the test that it receives mocapd's [[dds]] output as a ROS 2 node would.
# Without Fast DDS nothing here is built.
find_package(fastrtps QUIET)
find_package(fastcdr QUIET)
if(NOT TARGET fastrtps OR NOT TARGET fastcdr)
  message(STATUS "Fast DDS (libfastrtps-dev) not found: mocap-test-fastdds-sub and the ROS 2 "
                 "interop tests are not built")
  return()
endif()

# Not installed: a test program only.
mocap_add_executable(mocap-test-fastdds-sub fastdds_subscriber.cpp ros_message_types.cpp)
target_link_libraries(mocap-test-fastdds-sub PRIVATE fastrtps fastcdr mocap::jsontext)

# The interop test needs mocapd built with its DDS publisher (MOCAP_WITH_DDS). Two tests: on one
# host over loopback, and across two network namespaces joined by a veth pair (skipped, exit 77,
# where network namespaces cannot be made).
if(MOCAP_WITH_DDS AND TARGET mocapd AND TARGET mocap)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  foreach(_part IN ITEMS local netns)
    add_test(NAME ros2_interop_${_part}
             COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/test_ros2_interop.py
                     --part ${_part}
                     --mocapd $<TARGET_FILE:mocapd>
                     --mocap $<TARGET_FILE:mocap>
                     --subscriber $<TARGET_FILE:mocap-test-fastdds-sub>
                     --python-client ${PROJECT_SOURCE_DIR}/clients/python)
    set_tests_properties(ros2_interop_${_part} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                                                          LABELS dds RUN_SERIAL TRUE)
  endforeach()
endif()
