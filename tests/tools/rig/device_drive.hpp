#pragma once
// mocap-rig-drive for USB rigs (hid and usb transports): the same sine through the safety
// envelope as on CAN, plus what a pluggable device needs: when the device is lost the envelope
// is disarmed, and once the backend has re-opened it the envelope is armed again from the
// positions the device reports, so soft start runs again from where the servos are.

#include <string>

#include "drive_loop.hpp"
#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::tools {

// True when every transport the rig's actuators use is hid, or every one is usb.
bool is_device_rig(const RigConfig& config);

// Returns the exit status (0: ran to the end).
int run_device_drive(const DriveOptions& options);

}  // namespace mocap::rig::tools
