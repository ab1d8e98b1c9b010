#pragma once
// SocketCAN error frames (linux/can/error.h) decoded into what the backend must do: a fatal
// report (bus-off, controller overflow or error-passive, TX timeout, controller restart)
// faults the bus and stops motion; the rest is logged.

#include <array>
#include <cstdint>
#include <string>

namespace mocap::rig::socketcan {

// The error classes the backend subscribes to with CAN_RAW_ERR_FILTER.
std::uint32_t subscribed_error_classes();

struct CanErrorReport {
  bool bus_off = false;
  bool restarted = false;
  bool tx_timeout = false;
  bool controller_problem = false;  // any CAN_ERR_CRTL bit
  bool fatal = false;               // the bus can no longer be trusted: fault and stop
  std::string description;          // e.g. "bus-off; controller: TX error-passive"
};

// `can_id` is the error frame's identifier (with CAN_ERR_FLAG), `data` its 8 payload bytes.
CanErrorReport decode_error_frame(std::uint32_t can_id, const std::array<std::uint8_t, 8>& data);

}  // namespace mocap::rig::socketcan
