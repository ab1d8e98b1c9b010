#include "mocap/rig/codec/mit_can.hpp"

#include <algorithm>
#include <cmath>

namespace mocap::rig::codec::mit {

namespace {

CanFrame special(int motor_id, std::uint8_t last) {
  CanFrame out;
  out.id = static_cast<std::uint32_t>(motor_id);
  out.length = 8;
  out.data.fill(0xFF);
  out.data[7] = last;
  return out;
}

std::uint8_t byte(std::uint32_t value) { return static_cast<std::uint8_t>(value & 0xFF); }

}  // namespace

std::uint32_t quantize(double value, double min, double max, int bits) {
  const double steps = static_cast<double>((1u << bits) - 1u);
  if (!std::isfinite(value)) value = std::isnan(value) ? min : (value > 0 ? max : min);
  double clamped = std::clamp(value, min, max);
  double raw = std::floor((clamped - min) * steps / (max - min));
  return static_cast<std::uint32_t>(std::clamp(raw, 0.0, steps));
}

double dequantize(std::uint32_t raw, double min, double max, int bits) {
  const double steps = static_cast<double>((1u << bits) - 1u);
  return min + static_cast<double>(raw) * (max - min) / steps;
}

CanFrame encode_command(int motor_id, const Command& command, const MitModel& model) {
  const std::uint32_t p =
      quantize(command.position_rad, model.position_min, model.position_max, 16);
  const std::uint32_t v =
      quantize(command.velocity_rad_s, model.velocity_min, model.velocity_max, 12);
  const std::uint32_t kp = quantize(command.kp, model.kp_min, model.kp_max, 12);
  const std::uint32_t kd = quantize(command.kd, model.kd_min, model.kd_max, 12);
  const std::uint32_t t = quantize(command.torque_ff, model.torque_min, model.torque_max, 12);
  CanFrame out;
  out.id = static_cast<std::uint32_t>(motor_id);
  out.length = 8;
  out.data[0] = byte(p >> 8);
  out.data[1] = byte(p);
  out.data[2] = byte(v >> 4);
  out.data[3] = byte(((v & 0xF) << 4) | (kp >> 8));
  out.data[4] = byte(kp);
  out.data[5] = byte(kd >> 4);
  out.data[6] = byte(((kd & 0xF) << 4) | (t >> 8));
  out.data[7] = byte(t);
  return out;
}

CanFrame enter_motor_mode(int motor_id) { return special(motor_id, 0xFC); }
CanFrame exit_motor_mode(int motor_id) { return special(motor_id, 0xFD); }
CanFrame zero_position(int motor_id) { return special(motor_id, 0xFE); }

Special special_of(const CanFrame& frame) {
  if (frame.length != 8) return Special::none;
  for (int i = 0; i < 7; ++i)
    if (frame.data[static_cast<std::size_t>(i)] != 0xFF) return Special::none;
  switch (frame.data[7]) {
    case 0xFC:
      return Special::enter;
    case 0xFD:
      return Special::exit;
    case 0xFE:
      return Special::zero;
    default:
      return Special::none;
  }
}

std::optional<Command> decode_command(const CanFrame& frame, const MitModel& model) {
  if (frame.remote || frame.length != 8 || special_of(frame) != Special::none) return std::nullopt;
  const auto& d = frame.data;
  const std::uint32_t p = (std::uint32_t{d[0]} << 8) | d[1];
  const std::uint32_t v = (std::uint32_t{d[2]} << 4) | (d[3] >> 4);
  const std::uint32_t kp = ((std::uint32_t{d[3]} & 0xF) << 8) | d[4];
  const std::uint32_t kd = (std::uint32_t{d[5]} << 4) | (d[6] >> 4);
  const std::uint32_t t = ((std::uint32_t{d[6]} & 0xF) << 8) | d[7];
  Command out;
  out.position_rad = dequantize(p, model.position_min, model.position_max, 16);
  out.velocity_rad_s = dequantize(v, model.velocity_min, model.velocity_max, 12);
  out.kp = dequantize(kp, model.kp_min, model.kp_max, 12);
  out.kd = dequantize(kd, model.kd_min, model.kd_max, 12);
  out.torque_ff = dequantize(t, model.torque_min, model.torque_max, 12);
  return out;
}

CanFrame encode_reply(std::uint32_t reply_can_id, const Reply& reply, const MitModel& model) {
  const std::uint32_t p = quantize(reply.position_rad, model.position_min, model.position_max, 16);
  const std::uint32_t v =
      quantize(reply.velocity_rad_s, model.velocity_min, model.velocity_max, 12);
  const std::uint32_t t = quantize(reply.torque, model.torque_min, model.torque_max, 12);
  CanFrame out;
  out.id = reply_can_id;
  out.length = 6;
  out.data[0] = byte(static_cast<std::uint32_t>(reply.motor_id));
  out.data[1] = byte(p >> 8);
  out.data[2] = byte(p);
  out.data[3] = byte(v >> 4);
  out.data[4] = byte(((v & 0xF) << 4) | (t >> 8));
  out.data[5] = byte(t);
  return out;
}

std::optional<Reply> decode_reply(const CanFrame& frame, const MitModel& model) {
  if (frame.remote || frame.length < 6) return std::nullopt;
  const auto& d = frame.data;
  Reply out;
  out.motor_id = d[0];
  out.position_rad =
      dequantize((std::uint32_t{d[1]} << 8) | d[2], model.position_min, model.position_max, 16);
  out.velocity_rad_s = dequantize((std::uint32_t{d[3]} << 4) | (d[4] >> 4), model.velocity_min,
                                  model.velocity_max, 12);
  out.torque =
      dequantize(((std::uint32_t{d[4]} & 0xF) << 8) | d[5], model.torque_min, model.torque_max, 12);
  return out;
}

}  // namespace mocap::rig::codec::mit
