#include "mocap/rig/setpoint_encoding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/units.hpp"

namespace mocap::rig {

namespace {

double finite_or_home(const ActuatorConfig& actuator, double position) {
  return std::isfinite(position) ? position : actuator.home_position;
}

}  // namespace

float odrive_position_turns(const ActuatorConfig& actuator, double position) {
  position =
      std::clamp(finite_or_home(actuator, position), actuator.min_position, actuator.max_position);
  const double low = to_turns(actuator.min_position, actuator.units);
  const double high = to_turns(actuator.max_position, actuator.units);
  float turns = static_cast<float>(to_turns(position, actuator.units));
  constexpr float inf = std::numeric_limits<float>::infinity();
  // Step one float at a time towards the inside; float resolution is far finer than any
  // sensible limit span, so this ends after a step or two.
  for (int guard = 0; guard < 64; ++guard) {
    const double value = turns;
    if (value > high || from_turns(value, actuator.units) > actuator.max_position)
      turns = std::nextafter(turns, -inf);
    else if (value < low || from_turns(value, actuator.units) < actuator.min_position)
      turns = std::nextafter(turns, inf);
    else
      break;
  }
  return turns;
}

codec::CanFrame encode_odrive_setpoint(const ActuatorConfig& actuator,
                                       const ActuatorSetpoint& setpoint) {
  const double velocity_turns =
      std::isfinite(setpoint.velocity) ? to_turns(setpoint.velocity, actuator.units) : 0.0;
  return codec::odrive::set_input_pos(
      actuator.address, odrive_position_turns(actuator, setpoint.position), velocity_turns, 0.0);
}

std::uint32_t mit_position_code(const ActuatorConfig& actuator, const MitModel& model,
                                double position) {
  position =
      std::clamp(finite_or_home(actuator, position), actuator.min_position, actuator.max_position);
  std::uint32_t code = codec::mit::quantize(to_radians(position, actuator.units),
                                            model.position_min, model.position_max, 16);
  auto decoded = [&](std::uint32_t raw) {
    return from_radians(codec::mit::dequantize(raw, model.position_min, model.position_max, 16),
                        actuator.units);
  };
  while (code > 0 && decoded(code) > actuator.max_position) --code;
  while (code < 0xFFFF && decoded(code) < actuator.min_position) ++code;
  return code;
}

codec::CanFrame encode_mit_setpoint(const ActuatorConfig& actuator, const MitModel& model,
                                    const ActuatorSetpoint& setpoint) {
  codec::mit::Command command;
  // Hand the packer the exact value of the chosen code so its own truncation keeps it.
  const std::uint32_t code = mit_position_code(actuator, model, setpoint.position);
  command.position_rad = codec::mit::dequantize(code, model.position_min, model.position_max, 16);
  command.velocity_rad_s =
      std::isfinite(setpoint.velocity) ? to_radians(setpoint.velocity, actuator.units) : 0.0;
  command.kp = actuator.mit_kp;
  command.kd = actuator.mit_kd;
  command.torque_ff = 0.0;
  codec::CanFrame frame = codec::mit::encode_command(actuator.address, command, model);
  // Re-pack the position bits directly: floating-point division in quantize() could land a
  // code below the one chosen.
  frame.data[0] = static_cast<std::uint8_t>(code >> 8);
  frame.data[1] = static_cast<std::uint8_t>(code & 0xFF);
  return frame;
}

std::int32_t counts_position(const ActuatorConfig& actuator, double position) {
  position = finite_or_home(actuator, position);
  const double low = std::ceil(actuator.min_position);
  const double high = std::floor(actuator.max_position);
  return static_cast<std::int32_t>(std::clamp(std::round(position), low, high));
}

std::uint16_t maestro_quarter_us(const ActuatorConfig& actuator, double position) {
  position = finite_or_home(actuator, position);
  const double low = std::max(1.0, std::ceil(actuator.min_position * 4.0));
  const double high = std::min(65535.0, std::floor(actuator.max_position * 4.0));
  return static_cast<std::uint16_t>(std::clamp(std::round(position * 4.0), low, high));
}

codec::CanFrame encode_cia402_setpoint(const ActuatorConfig& actuator,
                                       const Cia402Settings& settings, std::uint16_t controlword,
                                       const ActuatorSetpoint& setpoint) {
  return codec::cia402::encode_rpdo(
      settings, {actuator.address, controlword, counts_position(actuator, setpoint.position)});
}

codec::maestro::ControlTransfer encode_maestro_setpoint(const ActuatorConfig& actuator,
                                                        const ActuatorSetpoint& setpoint) {
  return codec::maestro::set_target(actuator.address,
                                    maestro_quarter_us(actuator, setpoint.position));
}

double odrive_turns_to_position(const ActuatorConfig& actuator, double turns) {
  return from_turns(turns, actuator.units);
}

double mit_radians_to_position(const ActuatorConfig& actuator, double radians) {
  return from_radians(radians, actuator.units);
}

}  // namespace mocap::rig
