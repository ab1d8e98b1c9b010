#include "mocap/rig/actuator_backend.hpp"

#include <cstdio>
#include <utility>

namespace mocap::rig {

std::vector<BackendFault> ActuatorBackend::poll_faults() { return std::exchange(faults_, {}); }

void ActuatorBackend::report_fault(BackendFault fault) { faults_.push_back(std::move(fault)); }

void ActuatorBackend::report_device_errors(const RigConfig& config,
                                           std::span<const ActuatorFeedback> feedback) {
  for (const ActuatorFeedback& item : feedback) {
    if (item.device_error == 0) continue;
    char bits[16];
    std::snprintf(bits, sizeof bits, "%X", item.device_error);
    report_fault({item.actuator, "actuator '" + config.actuators[item.actuator].name +
                                     "' reports device error 0x" + bits});
  }
}

void apply(const EnvelopeOutput& output, ActuatorBackend& backend) {
  switch (output.command) {
    case CommandKind::motion:
      backend.send_setpoints(output.setpoints);
      break;
    case CommandKind::disable:
      backend.disarm();
      break;
    case CommandKind::estop:
      backend.estop();
      break;
    case CommandKind::none:
      break;
  }
}

std::vector<std::optional<double>> reported_positions(std::span<const ActuatorFeedback> feedback,
                                                      std::size_t actuator_count) {
  std::vector<std::optional<double>> positions(actuator_count);
  for (const ActuatorFeedback& item : feedback)
    if (item.actuator < actuator_count) positions[item.actuator] = item.position;
  return positions;
}

}  // namespace mocap::rig
