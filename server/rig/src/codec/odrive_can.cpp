#include "mocap/rig/codec/odrive_can.hpp"

#include <algorithm>
#include <cmath>

#include "byte_io.hpp"

namespace mocap::rig::codec::odrive {

namespace {

CanFrame frame(int node_id, Command command, std::uint8_t length) {
  CanFrame out;
  out.id = arbitration_id(node_id, command);
  out.length = length;
  return out;
}

std::int16_t scaled_i16(double value) {
  if (!std::isfinite(value)) return 0;
  double scaled = std::round(value / 0.001);
  return static_cast<std::int16_t>(std::clamp(scaled, -32768.0, 32767.0));
}

bool matches(const CanFrame& in, Command command, std::uint8_t min_length) {
  return !in.remote && command_of(in.id) == command && in.length >= min_length && in.id <= 0x7FF;
}

}  // namespace

CanFrame set_input_pos(int node_id, float position_turns, double velocity_ff_turns_s,
                       double torque_ff_nm) {
  CanFrame out = frame(node_id, Command::set_input_pos, 8);
  detail::put_f32_le(&out.data[0], position_turns);
  detail::put_u16_le(&out.data[4], static_cast<std::uint16_t>(scaled_i16(velocity_ff_turns_s)));
  detail::put_u16_le(&out.data[6], static_cast<std::uint16_t>(scaled_i16(torque_ff_nm)));
  return out;
}

CanFrame set_axis_state(int node_id, AxisState state) {
  CanFrame out = frame(node_id, Command::set_axis_state, 4);
  detail::put_u32_le(&out.data[0], static_cast<std::uint32_t>(state));
  return out;
}

CanFrame set_controller_mode(int node_id, ControlMode control, InputMode input) {
  CanFrame out = frame(node_id, Command::set_controller_mode, 8);
  detail::put_u32_le(&out.data[0], static_cast<std::uint32_t>(control));
  detail::put_u32_le(&out.data[4], static_cast<std::uint32_t>(input));
  return out;
}

CanFrame estop(int node_id) { return frame(node_id, Command::estop, 0); }

CanFrame clear_errors(int node_id) {
  // Firmware 0.6 takes an optional "identify" byte; 0 only clears.
  return frame(node_id, Command::clear_errors, 1);
}

CanFrame request_encoder_estimates(int node_id) {
  CanFrame out = frame(node_id, Command::get_encoder_estimates, 8);
  out.remote = true;
  return out;
}

CanFrame heartbeat(int node_id, std::uint32_t axis_error, AxisState state,
                   std::uint8_t procedure_result, bool trajectory_done) {
  CanFrame out = frame(node_id, Command::heartbeat, 8);
  detail::put_u32_le(&out.data[0], axis_error);
  out.data[4] = static_cast<std::uint8_t>(state);
  out.data[5] = procedure_result;
  out.data[6] = trajectory_done ? 1 : 0;
  return out;
}

CanFrame encoder_estimates(int node_id, float position_turns, float velocity_turns_s) {
  CanFrame out = frame(node_id, Command::get_encoder_estimates, 8);
  detail::put_f32_le(&out.data[0], position_turns);
  detail::put_f32_le(&out.data[4], velocity_turns_s);
  return out;
}

std::optional<InputPos> decode_set_input_pos(const CanFrame& in) {
  if (!matches(in, Command::set_input_pos, 8)) return std::nullopt;
  InputPos out;
  out.node_id = node_of(in.id);
  out.position_turns = detail::get_f32_le(&in.data[0]);
  out.velocity_ff_turns_s = static_cast<std::int16_t>(detail::get_u16_le(&in.data[4])) * 0.001;
  out.torque_ff_nm = static_cast<std::int16_t>(detail::get_u16_le(&in.data[6])) * 0.001;
  return out;
}

std::optional<AxisState> decode_set_axis_state(const CanFrame& in) {
  if (!matches(in, Command::set_axis_state, 4)) return std::nullopt;
  return static_cast<AxisState>(detail::get_u32_le(&in.data[0]));
}

std::optional<Heartbeat> decode_heartbeat(const CanFrame& in) {
  // Firmware before 0.6 sends only error + state (5 bytes); accept that too.
  if (!matches(in, Command::heartbeat, 5)) return std::nullopt;
  Heartbeat out;
  out.node_id = node_of(in.id);
  out.axis_error = detail::get_u32_le(&in.data[0]);
  out.axis_state = static_cast<AxisState>(in.data[4]);
  out.procedure_result = in.length > 5 ? in.data[5] : 0;
  out.trajectory_done = in.length > 6 && in.data[6] != 0;
  return out;
}

std::optional<EncoderEstimates> decode_encoder_estimates(const CanFrame& in) {
  if (!matches(in, Command::get_encoder_estimates, 8)) return std::nullopt;
  EncoderEstimates out;
  out.node_id = node_of(in.id);
  out.position_turns = detail::get_f32_le(&in.data[0]);
  out.velocity_turns_s = detail::get_f32_le(&in.data[4]);
  return out;
}

}  // namespace mocap::rig::codec::odrive
