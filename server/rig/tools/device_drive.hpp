#pragma once
// mocap-rig-drive for USB rigs (hid and usb transports): the same sine through the safety
// envelope as on CAN, plus what a pluggable device needs: when the device is lost the envelope
// is disarmed, and once the backend has re-opened it the envelope is armed again from the
// positions the device reports, so soft start runs again from where the servos are.

#include <string>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::tools {

struct DeviceDriveOptions {
  std::string rig_file, log_file, hid_path;
  double duration_s = 2.0;
  double rate_hz = 0.0;  // 0: the rig file's update rate
  double amplitude = 0.6;
  double frequency_hz = 1.0;
  double estop_at_s = -1.0;
  double stop_poses_at_s = -1.0;
  double settle_s = 0.5;
};

// True when every transport the rig's actuators use is hid, or every one is usb.
bool is_device_rig(const RigConfig& config);

// Returns the exit status (0: ran to the end).
int run_device_drive(const DeviceDriveOptions& options);

}  // namespace mocap::rig::tools
