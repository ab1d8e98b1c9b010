#pragma once
// The rig backends built into this mocap::rig (CMake options MOCAP_RIG_SIM, MOCAP_RIG_SOCKETCAN,
// MOCAP_RIG_HID, MOCAP_RIG_USB) and the one place that builds a backend by its kind, so mocapd
// and the rig tools accept the same kinds. A backend's own header (sim/, socketcan/, hid/,
// usb/) is only needed for what that backend alone offers.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/rig_config.hpp"

namespace mocap::rig {

// Settings of one backend kind that a rig file does not carry.
struct BackendOptions {
  // hid: open this hidraw node (e.g. /dev/hidraw0) for every hid transport instead of looking
  // the board up by VID/PID/serial. Empty: look it up.
  std::string hid_path;
};

// The kinds built in, of "sim", "socketcan", "hid", "usb" (in that order).
std::vector<std::string_view> built_in_backends();

// A new backend of `kind` for `config`, not yet opened. Throws std::invalid_argument naming
// `kind` and the kinds built in when it is not one of them (and the CMake option that adds it,
// for a kind this build left out); the backend's constructor throws std::invalid_argument for
// a rig it cannot drive (an actuator of another protocol).
std::unique_ptr<ActuatorBackend> make_backend(std::string_view kind, const RigConfig& config,
                                              const BackendOptions& options = {});

}  // namespace mocap::rig
