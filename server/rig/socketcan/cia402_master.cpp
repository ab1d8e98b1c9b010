#include "mocap/rig/socketcan/cia402_master.hpp"

#include "mocap/rig/setpoint_encoding.hpp"

namespace mocap::rig::socketcan {

namespace cia402 = codec::cia402;

Cia402Master::Cia402Master(const RigConfig& config, const TransportConfig& transport,
                           std::span<const std::size_t> members)
    : transport_(&transport) {
  for (std::size_t index : members)
    if (config.actuators[index].protocol == Protocol::cia402)
      nodes_.push_back({index, &config.actuators[index], {}, 0, std::nullopt});
}

std::vector<codec::CanFrame> Cia402Master::start_frames() const {
  std::vector<codec::CanFrame> frames;
  for (const Node& node : nodes_)
    frames.push_back(cia402::nmt(cia402::NmtCommand::start, node.config->address));
  return frames;
}

void Cia402Master::set_goal(Goal goal) {
  for (Node& node : nodes_) node.power.set_goal(goal);
}

std::vector<codec::CanFrame> Cia402Master::cycle(std::span<const ActuatorSetpoint> setpoints) {
  std::vector<codec::CanFrame> frames;
  const Cia402Settings& settings = transport_->cia402;
  for (Node& node : nodes_) {
    const bool enabled =
        cia402::drive_state(node.statusword) == cia402::DriveState::operation_enabled;
    const bool drive =
        enabled && node.power.goal() == Goal::operation_enabled && node.actuator < setpoints.size();
    const std::uint16_t controlword = node.power.next_controlword(node.statusword);
    if (drive) {
      frames.push_back(
          encode_cia402_setpoint(*node.config, settings, controlword, setpoints[node.actuator]));
    } else {
      // Hold: the actual position clamped into the limits (a drive that overshot must not be
      // told to stay outside them); home until the drive has reported.
      const double hold =
          node.actual ? static_cast<double>(*node.actual) : node.config->home_position;
      frames.push_back(cia402::encode_rpdo(
          settings, {node.config->address, controlword, counts_position(*node.config, hold)}));
    }
  }
  if (!nodes_.empty()) frames.push_back(cia402::sync(settings));
  return frames;
}

std::optional<std::size_t> Cia402Master::receive(const codec::CanFrame& frame,
                                                 std::vector<ActuatorFeedback>& feedback) {
  const auto tpdo = cia402::decode_tpdo(transport_->cia402, frame);
  if (!tpdo) return std::nullopt;
  for (Node& node : nodes_) {
    if (node.config->address != tpdo->node_id) continue;
    node.statusword = tpdo->statusword;
    node.actual = tpdo->position_actual;
    ActuatorFeedback& item = feedback.at(node.actuator);
    const cia402::DriveState state = cia402::drive_state(tpdo->statusword);
    item.position = static_cast<double>(tpdo->position_actual);
    item.enabled = state == cia402::DriveState::operation_enabled;
    item.device_error = state == cia402::DriveState::fault ? 1u : 0u;
    return node.actuator;
  }
  return std::nullopt;
}

}  // namespace mocap::rig::socketcan
