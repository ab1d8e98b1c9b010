#pragma once
// Shared by the SocketCAN test programs: loading a rig file and pointing its CAN transports
// at another interface (e.g. vcan0), and a SIGINT/SIGTERM flag for clean shutdown.

#include <atomic>
#include <string>

#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::tools {

// Loads and validates the rig file; `interface` (if not empty) replaces the interface of
// every socketcan transport.
RigConfig load_rig_for_interface(const std::string& rig_file, const std::string& interface);

// Set once SIGINT or SIGTERM arrives (after install_stop_signals()).
extern std::atomic<bool> stop_requested;
void install_stop_signals();

}  // namespace mocap::rig::tools
