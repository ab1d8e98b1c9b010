#include "mocap/rig/can_protocol_driver.hpp"

#include <stdexcept>

#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace mocap::rig::can_driver {

namespace odrive = codec::odrive;
namespace mit = codec::mit;

namespace {

// True for MIT, false for ODrive; any other protocol is refused, naming the actuator.
bool is_mit(const ActuatorConfig& actuator) {
  if (!speaks(actuator.protocol))
    throw std::invalid_argument("CAN driver: actuator '" + actuator.name + "' uses protocol '" +
                                to_string(actuator.protocol) +
                                "', which this layer does not speak");
  return actuator.protocol == Protocol::mit;
}

std::optional<FeedbackUpdate> decode_odrive_feedback(const ActuatorConfig& actuator,
                                                     const codec::CanFrame& frame) {
  if (frame.remote || odrive::node_of(frame.id) != actuator.address) return std::nullopt;
  FeedbackUpdate update;
  if (auto beat = odrive::decode_heartbeat(frame)) {
    update.enabled = beat->axis_state == odrive::AxisState::closed_loop_control;
    update.device_error = beat->axis_error;
    return update;
  }
  if (auto estimate = odrive::decode_encoder_estimates(frame)) {
    update.position = odrive_turns_to_position(actuator, estimate->position_turns);
    update.velocity = odrive_turns_to_position(actuator, estimate->velocity_turns_s);
    return update;
  }
  return std::nullopt;
}

std::optional<FeedbackUpdate> decode_mit_feedback(const RigConfig& config,
                                                  const ActuatorConfig& actuator,
                                                  const codec::CanFrame& frame) {
  if (frame.remote || frame.id != kMitReplyId) return std::nullopt;
  auto reply = mit::decode_reply(frame, config.mit_model_of(actuator));
  if (!reply || reply->motor_id != actuator.address) return std::nullopt;
  FeedbackUpdate update;
  update.position = mit_radians_to_position(actuator, reply->position_rad);
  update.velocity = mit_radians_to_position(actuator, reply->velocity_rad_s);
  return update;
}

}  // namespace

bool speaks(Protocol protocol) { return protocol == Protocol::odrive || protocol == Protocol::mit; }

std::vector<codec::CanFrame> arm_frames(const ActuatorConfig& actuator) {
  if (is_mit(actuator)) return {mit::enter_motor_mode(actuator.address)};
  return {odrive::clear_errors(actuator.address),
          odrive::set_controller_mode(actuator.address, odrive::ControlMode::position,
                                      odrive::InputMode::passthrough),
          odrive::set_axis_state(actuator.address, odrive::AxisState::closed_loop_control)};
}

std::vector<codec::CanFrame> disarm_frames(const ActuatorConfig& actuator) {
  if (is_mit(actuator)) return {mit::exit_motor_mode(actuator.address)};
  return {odrive::set_axis_state(actuator.address, odrive::AxisState::idle)};
}

std::vector<codec::CanFrame> estop_frames(const ActuatorConfig& actuator) {
  if (is_mit(actuator)) return {mit::exit_motor_mode(actuator.address)};
  return {odrive::estop(actuator.address)};
}

codec::CanFrame setpoint_frame(const RigConfig& config, const ActuatorConfig& actuator,
                               const ActuatorSetpoint& setpoint) {
  if (is_mit(actuator))
    return encode_mit_setpoint(actuator, config.mit_model_of(actuator), setpoint);
  return encode_odrive_setpoint(actuator, setpoint);
}

std::vector<codec::CanFrame> feedback_request_frames(const ActuatorConfig& actuator) {
  if (is_mit(actuator)) return {};
  return {odrive::request_encoder_estimates(actuator.address)};
}

std::optional<FeedbackUpdate> decode_feedback(const RigConfig& config,
                                              const ActuatorConfig& actuator,
                                              const codec::CanFrame& frame) {
  return is_mit(actuator) ? decode_mit_feedback(config, actuator, frame)
                          : decode_odrive_feedback(actuator, frame);
}

void merge(ActuatorFeedback& feedback, const FeedbackUpdate& update) {
  if (update.position) feedback.position = update.position;
  if (update.velocity) feedback.velocity = update.velocity;
  if (update.enabled) feedback.enabled = *update.enabled;
  if (update.device_error) feedback.device_error = *update.device_error;
}

}  // namespace mocap::rig::can_driver
