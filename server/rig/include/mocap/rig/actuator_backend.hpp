#pragma once
// The interface every rig backend (socketcan, hid, usb, sim) implements. Backends only move
// bytes: every setpoint they receive has already passed the SafetyEnvelope.

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/rig/safety_envelope.hpp"

namespace mocap::rig {

struct ActuatorFeedback {
  std::size_t actuator = 0;        // index into RigConfig::actuators
  std::optional<double> position;  // actuator units; nullopt when the device cannot report
  std::optional<double> velocity;  // actuator units/s
  bool enabled = false;            // the device reports it is driving the output
  std::uint32_t device_error = 0;  // device-specific error bits (0: none)
};

struct BackendFault {
  static constexpr std::size_t kWholeRig = std::numeric_limits<std::size_t>::max();
  std::size_t actuator = kWholeRig;
  std::string message;
};

class ActuatorBackend {
 public:
  virtual ~ActuatorBackend() = default;

  virtual void open() = 0;
  virtual void close() = 0;
  // Enables the drives (closed loop / motor mode / operation enabled).
  virtual void arm() = 0;
  virtual void disarm() = 0;
  // One setpoint per actuator, in RigConfig order.
  virtual void send_setpoints(std::span<const ActuatorSetpoint> setpoints) = 0;
  // The devices' own stop command.
  virtual void estop() = 0;
  virtual std::vector<ActuatorFeedback> read_feedback() = 0;
  // Faults observed since the last call (device errors, lost devices, decode failures).
  virtual std::vector<BackendFault> poll_faults() = 0;
};

// Carries out one envelope tick on a backend: motion -> send_setpoints, disable -> disarm,
// estop -> estop, none -> nothing.
void apply(const EnvelopeOutput& output, ActuatorBackend& backend);

// Device-reported positions ordered by actuator, for SafetyEnvelope::arm().
std::vector<std::optional<double>> reported_positions(std::span<const ActuatorFeedback> feedback,
                                                      std::size_t actuator_count);

}  // namespace mocap::rig
