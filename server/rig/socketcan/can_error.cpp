#include "mocap/rig/socketcan/can_error.hpp"

#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdio>
#include <vector>

namespace mocap::rig::socketcan {

namespace {

void append(std::string& text, const std::string& part) {
  if (!text.empty()) text += "; ";
  text += part;
}

std::string controller_detail(std::uint8_t bits, bool& fatal) {
  struct Bit {
    std::uint8_t mask;
    const char* text;
    bool fatal;
  };
  // Overflows lose frames and error-passive means this node barely gets through: neither is
  // a bus to steer motors on. Warnings and the return to error-active are only reported.
  static const std::vector<Bit> kBits = {
      {CAN_ERR_CRTL_RX_OVERFLOW, "RX buffer overflow", true},
      {CAN_ERR_CRTL_TX_OVERFLOW, "TX buffer overflow", true},
      {CAN_ERR_CRTL_RX_WARNING, "RX error warning", false},
      {CAN_ERR_CRTL_TX_WARNING, "TX error warning", false},
      {CAN_ERR_CRTL_RX_PASSIVE, "RX error-passive", true},
      {CAN_ERR_CRTL_TX_PASSIVE, "TX error-passive", true},
      {CAN_ERR_CRTL_ACTIVE, "back to error-active", false},
  };
  std::string text;
  for (const Bit& bit : kBits) {
    if ((bits & bit.mask) == 0) continue;
    append(text, bit.text);
    fatal |= bit.fatal;
  }
  return text.empty() ? "unspecified" : text;
}

}  // namespace

std::uint32_t subscribed_error_classes() {
  return CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
}

CanErrorReport decode_error_frame(std::uint32_t can_id, const std::array<std::uint8_t, 8>& data) {
  CanErrorReport report;
  const std::uint32_t classes = can_id & CAN_ERR_MASK;
  if (classes & CAN_ERR_BUSOFF) {
    report.bus_off = true;
    report.fatal = true;
    append(report.description, "bus-off");
  }
  if (classes & CAN_ERR_TX_TIMEOUT) {
    report.tx_timeout = true;
    report.fatal = true;
    append(report.description, "TX timeout");
  }
  if (classes & CAN_ERR_CRTL) {
    report.controller_problem = true;
    append(report.description, "controller: " + controller_detail(data[1], report.fatal));
  }
  if (classes & CAN_ERR_RESTARTED) {
    // The controller was reset behind our back: frames may have been lost in between.
    report.restarted = true;
    report.fatal = true;
    append(report.description, "controller restarted");
  }
  if (report.description.empty())
    report.description = "error frame with class bits 0x" + [classes] {
      char text[16];
      std::snprintf(text, sizeof text, "%X", classes);
      return std::string(text);
    }();
  return report;
}

}  // namespace mocap::rig::socketcan
