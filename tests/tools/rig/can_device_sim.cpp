#include "can_device_sim.hpp"

#include <stdexcept>
#include <utility>

#include "mocap/rig/can_protocol_driver.hpp"
#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/setpoint_encoding.hpp"
#include "mocap/rig/units.hpp"

namespace mocap::rig::tools {

namespace odrive = codec::odrive;
namespace mit = codec::mit;

// Axis error bit the ODrive firmware (0.5) latches on an Estop message.
constexpr std::uint32_t kOdriveEstopRequested = 0x4000;

CanDeviceSim::CanDeviceSim(const RigConfig& config, const std::string& transport_name)
    : config_(config) {
  for (const ActuatorConfig& actuator : config.actuators) {
    if (actuator.transport != transport_name) continue;
    if (!can_driver::speaks(actuator.protocol) && actuator.protocol != Protocol::cia402)
      throw std::invalid_argument("rig-sim: actuator '" + actuator.name + "' uses protocol '" +
                                  to_string(actuator.protocol) + "'; only odrive, mit and cia402");
    devices_.push_back({&actuator,
                        sim::ServoModel(sim::servo_params_for(actuator), actuator.home_position),
                        codec::odrive::AxisState::idle, 0, std::nullopt});
    if (actuator.protocol == Protocol::cia402)
      devices_.back().cia402.emplace(actuator, config.transports.at(transport_name).cia402);
  }
  if (devices_.empty())
    throw std::invalid_argument("rig-sim: no actuator on transport '" + transport_name + "'");
}

void CanDeviceSim::event(const Device& device, const std::string& text) {
  events_.push_back(device.config->name + ": " + text);
}

std::vector<std::string> CanDeviceSim::take_events() { return std::exchange(events_, {}); }

std::vector<codec::CanFrame> CanDeviceSim::receive(const codec::CanFrame& frame) {
  std::vector<codec::CanFrame> replies;
  for (Device& device : devices_) {
    const ActuatorConfig& actuator = *device.config;
    sim::ServoModel& servo = device.servo;
    if (device.cia402) {
      const codec::cia402::DriveState before = device.cia402->state();
      if (device.cia402->receive(frame))
        if (auto tpdo = device.cia402->on_sync(servo)) replies.push_back(*tpdo);
      if (device.cia402->state() != before)
        event(device, codec::cia402::to_string(device.cia402->state()));
      continue;
    }
    if (actuator.protocol == Protocol::odrive) {
      if (odrive::node_of(frame.id) != actuator.address) continue;
      const odrive::Command command = odrive::command_of(frame.id);
      if (command == odrive::Command::get_encoder_estimates && frame.remote) {
        replies.push_back(odrive::encoder_estimates(
            actuator.address, static_cast<float>(to_turns(servo.output_position(), actuator.units)),
            static_cast<float>(to_turns(servo.velocity(), actuator.units))));
      } else if (auto state = odrive::decode_set_axis_state(frame)) {
        const bool closed_loop = *state == odrive::AxisState::closed_loop_control;
        // Closed loop is refused while an error is latched, as on the firmware.
        device.axis_state =
            closed_loop && device.axis_error != 0 ? odrive::AxisState::idle : *state;
        servo.set_target(servo.motor_position());
        servo.set_enabled(device.axis_state == odrive::AxisState::closed_loop_control);
        event(device, servo.enabled() ? "closed loop" : "idle");
      } else if (auto input = odrive::decode_set_input_pos(frame)) {
        if (device.axis_state == odrive::AxisState::closed_loop_control)
          servo.set_target(odrive_turns_to_position(actuator, input->position_turns));
      } else if (command == odrive::Command::estop) {
        device.axis_state = odrive::AxisState::idle;
        device.axis_error |= kOdriveEstopRequested;
        servo.set_enabled(false);
        event(device, "estop");
      } else if (command == odrive::Command::clear_errors) {
        device.axis_error = 0;
      }
    } else {
      if (frame.remote || frame.id != static_cast<std::uint32_t>(actuator.address)) continue;
      const MitModel& model = config_.mit_model_of(actuator);
      switch (mit::special_of(frame)) {
        case mit::Special::enter:
          servo.set_target(servo.motor_position());
          servo.set_enabled(true);
          event(device, "motor mode");
          break;
        case mit::Special::exit:
          servo.set_enabled(false);
          event(device, "exit motor mode");
          break;
        case mit::Special::zero:
          break;  // the model has no encoder offset to move
        case mit::Special::none:
          if (auto command = mit::decode_command(frame, model); command && servo.enabled())
            servo.set_target(mit_radians_to_position(actuator, command->position_rad));
          break;
      }
      const mit::Reply reply{actuator.address, to_radians(servo.output_position(), actuator.units),
                             to_radians(servo.velocity(), actuator.units), 0.0};
      replies.push_back(mit::encode_reply(can_driver::kMitReplyId, reply, model));
    }
  }
  return replies;
}

std::vector<codec::CanFrame> CanDeviceSim::advance(double dt) {
  for (Device& device : devices_) device.servo.step(dt);
  std::vector<codec::CanFrame> frames;
  since_heartbeat_s_ += dt;
  if (since_heartbeat_s_ < heartbeat_period_s) return frames;
  since_heartbeat_s_ = 0.0;
  for (const Device& device : devices_)
    if (device.config->protocol == Protocol::odrive)
      frames.push_back(
          odrive::heartbeat(device.config->address, device.axis_error, device.axis_state));
  return frames;
}

}  // namespace mocap::rig::tools
