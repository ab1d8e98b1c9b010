#include "mocap/rig/can_protocol_driver.hpp"

#include <stdexcept>

#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace mocap::rig::can_driver {

namespace odrive = codec::odrive;
namespace mit = codec::mit;

namespace {

[[noreturn]] void unsupported(const ActuatorConfig& actuator) {
  throw std::invalid_argument("CAN driver: actuator '" + actuator.name + "' uses protocol '" +
                              to_string(actuator.protocol) + "', which this layer does not speak");
}

}  // namespace

bool speaks(Protocol protocol) { return protocol == Protocol::odrive || protocol == Protocol::mit; }

std::vector<codec::CanFrame> arm_frames(const ActuatorConfig& actuator) {
  switch (actuator.protocol) {
    case Protocol::odrive:
      return {odrive::clear_errors(actuator.address),
              odrive::set_controller_mode(actuator.address, odrive::ControlMode::position,
                                          odrive::InputMode::passthrough),
              odrive::set_axis_state(actuator.address, odrive::AxisState::closed_loop_control)};
    case Protocol::mit:
      return {mit::enter_motor_mode(actuator.address)};
    default:
      unsupported(actuator);
  }
}

std::vector<codec::CanFrame> disarm_frames(const ActuatorConfig& actuator) {
  switch (actuator.protocol) {
    case Protocol::odrive:
      return {odrive::set_axis_state(actuator.address, odrive::AxisState::idle)};
    case Protocol::mit:
      return {mit::exit_motor_mode(actuator.address)};
    default:
      unsupported(actuator);
  }
}

std::vector<codec::CanFrame> estop_frames(const ActuatorConfig& actuator) {
  switch (actuator.protocol) {
    case Protocol::odrive:
      return {odrive::estop(actuator.address)};
    case Protocol::mit:
      return {mit::exit_motor_mode(actuator.address)};
    default:
      unsupported(actuator);
  }
}

codec::CanFrame setpoint_frame(const RigConfig& config, const ActuatorConfig& actuator,
                               const ActuatorSetpoint& setpoint) {
  switch (actuator.protocol) {
    case Protocol::odrive:
      return encode_odrive_setpoint(actuator, setpoint);
    case Protocol::mit:
      return encode_mit_setpoint(actuator, config.mit_model_of(actuator), setpoint);
    default:
      unsupported(actuator);
  }
}

std::vector<codec::CanFrame> feedback_request_frames(const ActuatorConfig& actuator) {
  switch (actuator.protocol) {
    case Protocol::odrive:
      return {odrive::request_encoder_estimates(actuator.address)};
    case Protocol::mit:
      return {};
    default:
      unsupported(actuator);
  }
}

std::optional<FeedbackUpdate> decode_feedback(const RigConfig& config,
                                              const ActuatorConfig& actuator,
                                              const codec::CanFrame& frame) {
  FeedbackUpdate update;
  switch (actuator.protocol) {
    case Protocol::odrive: {
      if (frame.remote || odrive::node_of(frame.id) != actuator.address) return std::nullopt;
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
    case Protocol::mit: {
      if (frame.remote || frame.id != kMitReplyId) return std::nullopt;
      auto reply = mit::decode_reply(frame, config.mit_model_of(actuator));
      if (!reply || reply->motor_id != actuator.address) return std::nullopt;
      update.position = mit_radians_to_position(actuator, reply->position_rad);
      update.velocity = mit_radians_to_position(actuator, reply->velocity_rad_s);
      return update;
    }
    default:
      unsupported(actuator);
  }
}

void merge(ActuatorFeedback& feedback, const FeedbackUpdate& update) {
  if (update.position) feedback.position = update.position;
  if (update.velocity) feedback.velocity = update.velocity;
  if (update.enabled) feedback.enabled = *update.enabled;
  if (update.device_error) feedback.device_error = *update.device_error;
}

}  // namespace mocap::rig::can_driver
