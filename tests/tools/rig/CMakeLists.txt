# Rig test programs: a device simulator that answers on a CAN interface (or plays an HID board
# through uhid), and a driver that runs a synthetic trajectory through the safety envelope onto
# the bus or the USB device.
find_package(CLI11 REQUIRED)

mocap_add_executable(mocap-rig-sim rig_sim_main.cpp can_device_sim.cpp uhid_board_sim.cpp
                     rig_tool_common.cpp)
target_link_libraries(mocap-rig-sim PRIVATE mocap::rig CLI11::CLI11)

mocap_add_executable(mocap-rig-drive rig_drive_main.cpp device_drive.cpp sine_trajectory.cpp
                     rig_tool_common.cpp)
target_link_libraries(mocap-rig-drive PRIVATE mocap::rig CLI11::CLI11)
