#pragma once
// Device side of the ODrive, MIT and CiA 402 actuators of one CAN transport: decodes the host's
// frames, drives an in-process servo model and produces the frames the firmware would answer with.
// Pure (no socket), so the same model serves a real or virtual CAN interface.

#include <optional>
#include <string>
#include <vector>

#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/sim/cia402_drive.hpp"
#include "mocap/rig/sim/servo_model.hpp"

namespace mocap::rig::tools {

class CanDeviceSim {
 public:
  // The actuators of `config` on `transport_name`; throws std::invalid_argument for protocols
  // other than odrive/mit/cia402.
  CanDeviceSim(const RigConfig& config, const std::string& transport_name);

  // One frame from the host -> the device replies (MIT answers every command; ODrive answers
  // encoder-estimate requests; CiA 402 drives answer SYNC with their TPDO).
  std::vector<codec::CanFrame> receive(const codec::CanFrame& frame);
  // Moves time on; returns periodic frames (ODrive heartbeats every `heartbeat_period_s`).
  std::vector<codec::CanFrame> advance(double dt);

  std::size_t device_count() const { return devices_.size(); }
  // Human-readable events since the last call ("left_hip: estop", ...).
  std::vector<std::string> take_events();

  static constexpr double heartbeat_period_s = 0.1;

 private:
  struct Device {
    const ActuatorConfig* config;
    sim::ServoModel servo;
    codec::odrive::AxisState axis_state = codec::odrive::AxisState::idle;
    std::uint32_t axis_error = 0;
    std::optional<sim::Cia402Drive> cia402;
  };

  void event(const Device& device, const std::string& text);

  const RigConfig& config_;
  std::vector<Device> devices_;
  std::vector<std::string> events_;
  double since_heartbeat_s_ = 0.0;
};

}  // namespace mocap::rig::tools
