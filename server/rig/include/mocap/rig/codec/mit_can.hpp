#pragma once
// MIT mini-cheetah / CubeMars AK "MIT mode" CAN packing: 8-byte big-endian command with
// position 16 bit, velocity 12, kp 12, kd 12, torque 12; 6-byte reply with id, position 16,
// velocity 12, current/torque 12. Ranges come from the motor model (rig file).

#include <cstdint>
#include <optional>

#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::codec::mit {

// value in [min, max] -> unsigned `bits`-bit integer (values outside are clamped first);
// truncates like the reference firmware, so dequantize(quantize(x)) <= x.
std::uint32_t quantize(double value, double min, double max, int bits);
double dequantize(std::uint32_t raw, double min, double max, int bits);

struct Command {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double kp = 0.0;
  double kd = 0.0;
  double torque_ff = 0.0;
};

struct Reply {
  int motor_id = 0;
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double torque = 0.0;  // current or torque, per firmware
};

CanFrame encode_command(int motor_id, const Command& command, const MitModel& model);
CanFrame enter_motor_mode(int motor_id);  // FF FF FF FF FF FF FF FC
CanFrame exit_motor_mode(int motor_id);   // FF FF FF FF FF FF FF FD
CanFrame zero_position(int motor_id);     // FF FF FF FF FF FF FF FE

enum class Special { none, enter, exit, zero };
// Which special command an 8-byte frame is (none for ordinary commands).
Special special_of(const CanFrame& frame);

std::optional<Command> decode_command(const CanFrame& frame, const MitModel& model);
CanFrame encode_reply(std::uint32_t reply_can_id, const Reply& reply, const MitModel& model);
std::optional<Reply> decode_reply(const CanFrame& frame, const MitModel& model);

}  // namespace mocap::rig::codec::mit
