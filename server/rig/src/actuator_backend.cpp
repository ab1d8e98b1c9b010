#include "mocap/rig/actuator_backend.hpp"

namespace mocap::rig {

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
