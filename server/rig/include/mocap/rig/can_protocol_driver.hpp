#pragma once
// Host side of the CAN device protocols (ODrive CAN Simple, MIT mode): which frames arm,
// disarm, e-stop, command and poll one actuator, and how its replies decode into feedback.
// Shared by every backend that puts frames on a CAN bus (sim, socketcan), so the sequences
// a real drive sees are the ones the sim tests exercise. CiA 402 needs a cyclic power state
// machine over SYNC and stays with the backends that run it.

#include <optional>
#include <vector>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/safety_envelope.hpp"

namespace mocap::rig::can_driver {

// MIT motors answer every command with a reply to the host id.
constexpr std::uint32_t kMitReplyId = 0x000;

// True for the protocols this layer speaks (odrive, mit).
bool speaks(Protocol protocol);

// Clear errors, position/passthrough mode, closed loop (ODrive); enter motor mode (MIT).
std::vector<codec::CanFrame> arm_frames(const ActuatorConfig& actuator);
// Idle (ODrive); exit motor mode (MIT).
std::vector<codec::CanFrame> disarm_frames(const ActuatorConfig& actuator);
// The device's own stop: Estop 0x02 (ODrive); exit motor mode (MIT, which has no e-stop).
std::vector<codec::CanFrame> estop_frames(const ActuatorConfig& actuator);
// The one frame that carries a setpoint.
codec::CanFrame setpoint_frame(const RigConfig& config, const ActuatorConfig& actuator,
                               const ActuatorSetpoint& setpoint);
// Frames asking for a position report (ODrive encoder estimates RTR; MIT: none, it replies
// to every command).
std::vector<codec::CanFrame> feedback_request_frames(const ActuatorConfig& actuator);

// What one received frame says about one actuator; nullopt when the frame is not from it.
struct FeedbackUpdate {
  std::optional<double> position;  // actuator units
  std::optional<double> velocity;  // actuator units/s
  std::optional<bool> enabled;
  std::optional<std::uint32_t> device_error;
};
std::optional<FeedbackUpdate> decode_feedback(const RigConfig& config,
                                              const ActuatorConfig& actuator,
                                              const codec::CanFrame& frame);
// Merges an update into a feedback entry (fields the update lacks stay as they were).
void merge(ActuatorFeedback& feedback, const FeedbackUpdate& update);

}  // namespace mocap::rig::can_driver
