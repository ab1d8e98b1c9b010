#pragma once
// Envelope setpoints (actuator units) -> protocol messages, and device feedback -> actuator
// units. Quantisation always rounds *inwards*, so a decoded wire position never lies outside
// the actuator's [min_position, max_position], in wire units or converted back.

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/codec/maestro_usb.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/safety_envelope.hpp"

namespace mocap::rig {

// ODrive: position in turns as float32 (the nearest float inside the limits).
float odrive_position_turns(const ActuatorConfig& actuator, double position);
codec::CanFrame encode_odrive_setpoint(const ActuatorConfig& actuator,
                                       const ActuatorSetpoint& setpoint);

// MIT: 16-bit position code inside the limits; velocity feed-forward, kp/kd from the rig file.
std::uint32_t mit_position_code(const ActuatorConfig& actuator, const MitModel& model,
                                double position);
codec::CanFrame encode_mit_setpoint(const ActuatorConfig& actuator, const MitModel& model,
                                    const ActuatorSetpoint& setpoint);

// Integer positions (counts for cia402/hid, quarter-microseconds for maestro).
std::int32_t counts_position(const ActuatorConfig& actuator, double position);
std::uint16_t maestro_quarter_us(const ActuatorConfig& actuator, double position);

codec::CanFrame encode_cia402_setpoint(const ActuatorConfig& actuator,
                                       const Cia402Settings& settings, std::uint16_t controlword,
                                       const ActuatorSetpoint& setpoint);
codec::maestro::ControlTransfer encode_maestro_setpoint(const ActuatorConfig& actuator,
                                                        const ActuatorSetpoint& setpoint);

// Wire position -> actuator units.
double odrive_turns_to_position(const ActuatorConfig& actuator, double turns);
double mit_radians_to_position(const ActuatorConfig& actuator, double radians);

}  // namespace mocap::rig
