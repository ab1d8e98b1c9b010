#pragma once
// Device side of one simulated CiA 402 drive in cyclic synchronous position mode: NMT state,
// the power state machine driven by the controlword of the latest RPDO (applied on SYNC), and
// the TPDO (statusword + position actual) it answers each SYNC with. Pure: the sim backend and
// mocap-rig-sim share it.

#include <cstdint>
#include <optional>

#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/sim/servo_model.hpp"

namespace mocap::rig::sim {

class Cia402Drive {
 public:
  Cia402Drive(const ActuatorConfig& actuator, const Cia402Settings& settings)
      : node_(actuator.address), settings_(&settings) {}

  // NMT and RPDO frames for this node; returns true when the frame was SYNC (the caller then
  // calls on_sync()).
  bool receive(const codec::CanFrame& frame);
  // Applies the pending RPDO to `servo` and returns the TPDO; nullopt unless operational.
  std::optional<codec::CanFrame> on_sync(ServoModel& servo);

  codec::cia402::DriveState state() const { return state_; }
  bool operational() const { return operational_; }

 private:
  int node_;
  const Cia402Settings* settings_;
  bool operational_ = false;
  codec::cia402::DriveState state_ = codec::cia402::DriveState::switch_on_disabled;
  std::optional<codec::cia402::Rpdo> pending_;
  std::uint16_t last_controlword_ = 0;
};

}  // namespace mocap::rig::sim
