#include "mocap/rig/sim/cia402_drive.hpp"

#include <cmath>

namespace mocap::rig::sim {

namespace cia402 = codec::cia402;
using cia402::DriveState;

bool Cia402Drive::receive(const codec::CanFrame& frame) {
  if (frame.id == 0x000 && frame.length == 2 && !frame.remote &&
      (frame.data[1] == 0 || frame.data[1] == node_)) {
    operational_ = static_cast<cia402::NmtCommand>(frame.data[0]) == cia402::NmtCommand::start;
    return false;
  }
  if (frame.id == settings_->sync_cob_id && frame.length == 0 && !frame.remote) return true;
  if (auto rpdo = cia402::decode_rpdo(*settings_, frame);
      rpdo && rpdo->node_id == node_ && operational_)
    pending_ = rpdo;
  return false;
}

std::optional<codec::CanFrame> Cia402Drive::on_sync(ServoModel& servo) {
  if (!operational_) return std::nullopt;
  if (pending_) {
    const std::uint16_t cw = pending_->controlword;
    const bool rising_fault_reset = (cw & 0x80) && !(last_controlword_ & 0x80);
    last_controlword_ = cw;
    const bool disable_voltage = (cw & 0x02) == 0;
    const bool quick_stop = (cw & 0x07) == 0x02;
    if (state_ == DriveState::fault) {
      if (rising_fault_reset) state_ = DriveState::switch_on_disabled;
    } else if (disable_voltage) {
      state_ = DriveState::switch_on_disabled;
    } else if (quick_stop) {
      state_ = state_ == DriveState::operation_enabled ? DriveState::quick_stop_active
                                                       : DriveState::switch_on_disabled;
    } else if ((cw & 0x0F) == 0x06) {
      if (state_ != DriveState::quick_stop_active) state_ = DriveState::ready_to_switch_on;
    } else if ((cw & 0x0F) == 0x07) {
      if (state_ == DriveState::ready_to_switch_on || state_ == DriveState::operation_enabled)
        state_ = DriveState::switched_on;
    } else if ((cw & 0x0F) == 0x0F) {
      if (state_ == DriveState::ready_to_switch_on || state_ == DriveState::switched_on ||
          state_ == DriveState::operation_enabled) {
        // Enabling holds where the motor is until the first target arrives.
        if (state_ != DriveState::operation_enabled) servo.set_target(servo.motor_position());
        state_ = DriveState::operation_enabled;
      }
    }
    const bool driving = state_ == DriveState::operation_enabled;
    if (driving) servo.set_target(pending_->target_position);
    if (state_ == DriveState::quick_stop_active) servo.set_target(servo.motor_position());
    servo.set_enabled(driving || state_ == DriveState::quick_stop_active);
  }
  return cia402::encode_tpdo(*settings_,
                             {node_, cia402::statusword_for(state_),
                              static_cast<std::int32_t>(std::lround(servo.output_position()))});
}

}  // namespace mocap::rig::sim
