// Device side of the sim backend: what ODrive, MIT and CiA 402 firmware would do with the
// frames the host sends, and the frames it would answer with.

#include <cmath>

#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/setpoint_encoding.hpp"
#include "mocap/rig/units.hpp"
#include "sim_bus.hpp"

namespace mocap::rig::sim {

namespace mit = codec::mit;

// ----- device side -----------------------------------------------------------------------

void SimBackend::device_receive_can(Bus& bus, const codec::CanFrame& frame) {
  for (Device* device : bus.devices) {
    const ActuatorConfig& actuator = *device->config;
    ServoModel& servo = device->servo;
    switch (actuator.protocol) {
      case Protocol::odrive: {
        if (odrive::node_of(frame.id) != actuator.address) break;
        const odrive::Command command = odrive::command_of(frame.id);
        if (command == odrive::Command::get_encoder_estimates && frame.remote) {
          bus.replies.push_back(odrive::encoder_estimates(
              actuator.address,
              static_cast<float>(to_turns(servo.output_position(), actuator.units)),
              static_cast<float>(to_turns(servo.velocity(), actuator.units))));
        } else if (auto state = odrive::decode_set_axis_state(frame)) {
          const bool closed_loop = *state == odrive::AxisState::closed_loop_control;
          // Entering closed loop is refused while an error is latched (as on the firmware).
          device->axis_state =
              closed_loop && device->axis_error != 0 ? odrive::AxisState::idle : *state;
          servo.set_target(servo.motor_position());
          servo.set_enabled(device->axis_state == odrive::AxisState::closed_loop_control);
        } else if (auto input = odrive::decode_set_input_pos(frame)) {
          if (device->axis_state == odrive::AxisState::closed_loop_control)
            servo.set_target(odrive_turns_to_position(actuator, input->position_turns));
        } else if (command == odrive::Command::estop) {
          device->axis_state = odrive::AxisState::idle;
          device->axis_error |= kOdriveEstopRequested;
          servo.set_enabled(false);
        } else if (command == odrive::Command::clear_errors) {
          device->axis_error = 0;
        }
        break;
      }
      case Protocol::mit: {
        if (frame.id != static_cast<std::uint32_t>(actuator.address)) break;
        const MitModel& model = config_.mit_model_of(actuator);
        switch (mit::special_of(frame)) {
          case mit::Special::enter:
            servo.set_target(servo.motor_position());
            servo.set_enabled(true);
            break;
          case mit::Special::exit:
            servo.set_enabled(false);
            break;
          case mit::Special::zero:
            break;  // the model has no encoder offset to move
          case mit::Special::none:
            if (auto command = mit::decode_command(frame, model); command && servo.enabled())
              servo.set_target(mit_radians_to_position(actuator, command->position_rad));
            break;
        }
        mit::Reply reply{actuator.address, to_radians(servo.output_position(), actuator.units),
                         to_radians(servo.velocity(), actuator.units), 0.0};
        bus.replies.push_back(mit::encode_reply(kMitReplyId, reply, model));
        break;
      }
      case Protocol::cia402:
        device->cia402->receive(frame);
        break;
      default:
        break;
    }
  }
  if (frame.id == bus.transport->cia402.sync_cob_id && frame.length == 0 && !frame.remote)
    device_sync(bus);
}

void SimBackend::device_sync(Bus& bus) {
  for (Device* device : bus.devices)
    if (device->cia402)
      if (auto tpdo = device->cia402->on_sync(device->servo)) bus.replies.push_back(*tpdo);
}

}  // namespace mocap::rig::sim
