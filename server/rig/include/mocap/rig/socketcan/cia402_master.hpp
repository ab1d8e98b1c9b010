#pragma once
// Host side of the CiA 402 drives on one CAN bus, cyclic synchronous position mode: NMT start,
// one power state machine per node (controlword 0x06 -> 0x07 -> 0x0F, advanced by the
// statusword of each TPDO), and the cycle the backend sends every tick: one RPDO per node
// (controlword + target position 0x607A), then SYNC. Used by the socketcan backend.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/rig_config.hpp"

namespace mocap::rig::socketcan {

class Cia402Master {
 public:
  using Goal = codec::cia402::PowerStateMachine::Goal;

  // The CiA 402 actuators among `members` (RigConfig indices on this transport).
  Cia402Master(const RigConfig& config, const TransportConfig& transport,
               std::span<const std::size_t> members);

  bool empty() const { return nodes_.empty(); }
  // NMT start for every node (PDOs flow only in the operational state).
  std::vector<codec::CanFrame> start_frames() const;
  void set_goal(Goal goal);

  // One cycle. A node that reports operation enabled while the goal is operation enabled gets
  // its setpoint (`setpoints` indexed by RigConfig order); every other node, or every node when
  // `setpoints` is empty, gets its actual position clamped into its limits (hold).
  std::vector<codec::CanFrame> cycle(std::span<const ActuatorSetpoint> setpoints);

  // A TPDO from one of the nodes updates its statusword, position and `feedback` entry;
  // returns the RigConfig index it was about.
  std::optional<std::size_t> receive(const codec::CanFrame& frame,
                                     std::vector<ActuatorFeedback>& feedback);

 private:
  struct Node {
    std::size_t actuator;
    const ActuatorConfig* config;
    codec::cia402::PowerStateMachine power;
    std::uint16_t statusword = 0;
    std::optional<std::int32_t> actual;
  };
  const TransportConfig* transport_;
  std::vector<Node> nodes_;
};

}  // namespace mocap::rig::socketcan
