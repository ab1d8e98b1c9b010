#include "mocap/rig/sim/sim_backend.hpp"

#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

#include "mocap/rig/can_protocol_driver.hpp"
#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/codec/hid_report.hpp"
#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/rig_validation.hpp"
#include "mocap/rig/setpoint_encoding.hpp"
#include "mocap/rig/units.hpp"
#include "sim_bus.hpp"

namespace mocap::rig::sim {

namespace odrive = codec::odrive;
namespace mit = codec::mit;
namespace cia402 = codec::cia402;
namespace maestro = codec::maestro;

SimBackend::SimBackend(RigConfig config, std::vector<double> initial_positions)
    : config_(std::move(config)) {
  validate_rig(config_);
  if (!initial_positions.empty() && initial_positions.size() != config_.actuators.size())
    throw std::invalid_argument("sim backend: need one initial position per actuator");
  std::map<std::string, Bus*> bus_by_name;
  for (const auto& [name, transport] : config_.transports) {
    buses_.push_back(std::make_unique<Bus>());
    buses_.back()->transport = &transport;
    if (transport.kind == TransportKind::hid)
      buses_.back()->hid_slots.assign(static_cast<std::size_t>(transport.hid_layout.slots), 0);
    bus_by_name[name] = buses_.back().get();
  }
  for (std::size_t i = 0; i < config_.actuators.size(); ++i) {
    const ActuatorConfig& actuator = config_.actuators[i];
    const double start = initial_positions.empty() ? actuator.home_position : initial_positions[i];
    devices_.push_back(
        std::make_unique<Device>(i, &actuator, ServoModel(servo_params_for(actuator), start)));
    Bus& bus = *bus_by_name.at(actuator.transport);
    bus.devices.push_back(devices_.back().get());
    if (actuator.protocol == Protocol::cia402)
      devices_.back()->cia402.emplace(actuator, bus.transport->cia402);
    if (actuator.protocol == Protocol::hid)
      bus.hid_slots[static_cast<std::size_t>(actuator.address)] = counts_position(actuator, start);
  }
}

SimBackend::~SimBackend() = default;

void SimBackend::require_open(const char* operation) const {
  if (!open_) throw std::logic_error(std::string("sim backend: ") + operation + " before open()");
}

void SimBackend::open() {
  open_ = true;
  // CANopen nodes must be operational before PDOs flow (also needed to read positions).
  for (auto& bus : buses_)
    for (Device* device : bus->devices)
      if (device->config->protocol == Protocol::cia402)
        host_send_can(bus->transport->name,
                      cia402::nmt(cia402::NmtCommand::start, device->config->address));
}

void SimBackend::close() {
  if (open_) disarm();
  open_ = false;
}

const ServoModel& SimBackend::servo(std::size_t actuator) const {
  return devices_.at(actuator)->servo;
}

bool SimBackend::device_enabled(std::size_t actuator) const {
  return devices_.at(actuator)->servo.enabled();
}

std::vector<WireRecord> SimBackend::take_wire_log() { return std::exchange(wire_log_, {}); }

WireRecord* SimBackend::wire_record(WireRecord::Kind kind, const std::string& transport) {
  if (!record_wire_) return nullptr;
  WireRecord& record = wire_log_.emplace_back();
  record.kind = kind;
  record.transport = transport;
  return &record;
}

void SimBackend::record_wire(bool on) {
  record_wire_ = on;
  if (!on) wire_log_.clear();
}

// ----- host side -------------------------------------------------------------------------

// While enabling/stopping a CiA 402 drive the host commands its actual position, clamped into
// the limits: a drive that overshot must not be told to stay outside them.
std::int32_t SimBackend::hold_target(const Device& device, Bus& bus) {
  return counts_position(*device.config, bus.actual_counts[device.actuator]);
}

void SimBackend::host_send_can(const std::string& transport, const codec::CanFrame& frame) {
  if (WireRecord* record = wire_record(WireRecord::Kind::can, transport)) record->can = frame;
  for (auto& bus : buses_)
    if (bus->transport->name == transport) device_receive_can(*bus, frame);
}

void SimBackend::host_send_hid(const std::string& transport,
                               const std::vector<std::uint8_t>& report) {
  if (WireRecord* record = wire_record(WireRecord::Kind::hid_report, transport))
    record->hid_report = report;
  for (auto& bus : buses_) {
    if (bus->transport->name != transport) continue;
    std::vector<std::int32_t> slots;
    try {
      slots = codec::hid::decode_report(bus->transport->hid_layout, report);
    } catch (const std::invalid_argument& error) {
      report_fault({BackendFault::kWholeRig, "sim HID board '" + transport + "': " + error.what()});
      return;
    }
    for (Device* device : bus->devices) {
      device->servo.set_enabled(true);
      device->servo.set_target(slots[static_cast<std::size_t>(device->config->address)]);
    }
  }
}

std::vector<std::uint8_t> SimBackend::host_control_transfer(
    const std::string& transport, const maestro::ControlTransfer& transfer) {
  if (WireRecord* record = wire_record(WireRecord::Kind::usb_control, transport))
    record->usb = transfer;
  for (auto& bus : buses_) {
    if (bus->transport->name != transport) continue;
    const auto request = static_cast<maestro::Request>(transfer.request);
    if (transfer.request_type == maestro::kVendorOut && request == maestro::Request::set_target) {
      for (Device* device : bus->devices) {
        if (device->config->address != transfer.index) continue;
        // Target 0 switches the channel's pulses off: the servo goes limp.
        device->servo.set_enabled(transfer.value != 0);
        if (transfer.value != 0) device->servo.set_target(transfer.value / 4.0);
      }
      return {};
    }
    if (transfer.request_type == maestro::kVendorIn) {
      const maestro::StateRead read = maestro::get_state(bus->transport->product_id);
      if (transfer != read.transfer) return {};
      std::vector<maestro::ServoStatus> servos(static_cast<std::size_t>(read.channels));
      for (Device* device : bus->devices) {
        maestro::ServoStatus& status = servos[static_cast<std::size_t>(device->config->address)];
        // Like the real board: a channel that is off reports position 0 (hobby servos give
        // no feedback; the Maestro reports the pulse width it is generating).
        status.position =
            device->servo.enabled()
                ? static_cast<std::uint16_t>(std::lround(device->servo.output_position() * 4.0))
                : 0;
        status.target = device->servo.enabled()
                            ? static_cast<std::uint16_t>(std::lround(device->servo.target() * 4.0))
                            : 0;
      }
      return maestro::encode_state(read, servos);
    }
    return {};
  }
  return {};
}

void SimBackend::cia402_cycle(Bus& bus, const std::vector<std::int32_t>& targets) {
  std::size_t i = 0;
  for (Device* device : bus.devices) {
    const std::size_t actuator = device->actuator;
    const std::uint16_t controlword =
        bus.power[actuator].next_controlword(bus.statusword[actuator]);
    host_send_can(bus.transport->name,
                  cia402::encode_rpdo(bus.transport->cia402,
                                      {device->config->address, controlword, targets[i++]}));
  }
  host_send_can(bus.transport->name, cia402::sync(bus.transport->cia402));
  std::vector<ActuatorFeedback> ignored;
  decode_bus_replies(bus, ignored);
}

// What arm, disarm and e-stop send, per protocol: one table row each, one dispatch.
struct SimBackend::PowerCommand {
  std::vector<codec::CanFrame> (*can_frames)(const ActuatorConfig&);  // ODrive, MIT
  cia402::PowerStateMachine::Goal cia402_goal;
  maestro::ControlTransfer (*maestro_transfer)(const ActuatorConfig&);
  bool enabled;  // HID output flowing (not frozen), sim servo enabled
  // CiA 402: walk the power states over up to 8 cycles until reached (arming), or run one
  // cycle (disabling, quick stop), holding the drives' actual positions.
  bool cia402_walk;
};

namespace {
maestro::ControlTransfer maestro_clear_errors(const ActuatorConfig&) {
  return maestro::clear_errors();
}
maestro::ControlTransfer maestro_pulses_off(const ActuatorConfig& actuator) {
  return maestro::set_target(actuator.address, 0);
}
}  // namespace

void SimBackend::power(const PowerCommand& command) {
  for (auto& bus : buses_) {
    const std::string& name = bus->transport->name;
    bool any_cia402 = false;
    for (Device* device : bus->devices) {
      const ActuatorConfig& actuator = *device->config;
      switch (actuator.protocol) {
        case Protocol::odrive:
        case Protocol::mit:
          for (const codec::CanFrame& frame : command.can_frames(actuator))
            host_send_can(name, frame);
          break;
        case Protocol::cia402:
          bus->power[device->actuator].set_goal(command.cia402_goal);
          any_cia402 = true;
          break;
        case Protocol::maestro:
          host_control_transfer(name, command.maestro_transfer(actuator));
          break;
        // HID boards have no stop command: stop sending, the board's own timeout takes over.
        case Protocol::hid:
          bus->output_frozen = !command.enabled;
          break;
        case Protocol::sim:
          device->servo.set_enabled(command.enabled);
          break;
      }
    }
    for (int cycle = 0; any_cia402 && cycle < (command.cia402_walk ? 8 : 1); ++cycle) {
      std::vector<std::int32_t> hold;
      bool all_reached = true;
      for (Device* device : bus->devices) {
        hold.push_back(hold_target(*device, *bus));
        all_reached &= bus->power[device->actuator].reached(bus->statusword[device->actuator]);
      }
      if (command.cia402_walk && all_reached) break;
      cia402_cycle(*bus, hold);
    }
  }
}

void SimBackend::arm() {
  require_open("arm");
  using Goal = cia402::PowerStateMachine::Goal;
  power({can_driver::arm_frames, Goal::operation_enabled, maestro_clear_errors, true, true});
}

void SimBackend::disarm() {
  require_open("disarm");
  using Goal = cia402::PowerStateMachine::Goal;
  power({can_driver::disarm_frames, Goal::disabled, maestro_pulses_off, false, false});
}

void SimBackend::estop() {
  require_open("estop");
  using Goal = cia402::PowerStateMachine::Goal;
  power({can_driver::estop_frames, Goal::quick_stop, maestro_pulses_off, false, false});
}

void SimBackend::send_setpoints(std::span<const ActuatorSetpoint> setpoints) {
  require_open("send_setpoints");
  if (setpoints.size() != devices_.size())
    throw std::invalid_argument("sim backend: need one setpoint per actuator");
  for (auto& bus : buses_) {
    const std::string& name = bus->transport->name;
    std::vector<std::int32_t> cia402_targets;
    bool hid_dirty = false;
    for (Device* device : bus->devices) {
      const ActuatorConfig& actuator = *device->config;
      const ActuatorSetpoint& setpoint = setpoints[device->actuator];
      switch (actuator.protocol) {
        case Protocol::odrive:
        case Protocol::mit:
          host_send_can(name, can_driver::setpoint_frame(config_, actuator, setpoint));
          break;
        case Protocol::cia402:
          cia402_targets.push_back(counts_position(actuator, setpoint.position));
          break;
        case Protocol::maestro:
          host_control_transfer(name, encode_maestro_setpoint(actuator, setpoint));
          break;
        case Protocol::hid:
          bus->hid_slots[static_cast<std::size_t>(actuator.address)] =
              counts_position(actuator, setpoint.position);
          hid_dirty = true;
          break;
        case Protocol::sim: {
          if (WireRecord* record = wire_record(WireRecord::Kind::direct, name)) {
            record->actuator = device->actuator;
            record->direct_position = setpoint.position;
          }
          device->servo.set_target(setpoint.position);
          break;
        }
      }
    }
    if (!cia402_targets.empty()) cia402_cycle(*bus, cia402_targets);
    if (hid_dirty && !bus->output_frozen)
      host_send_hid(name, codec::hid::encode_report(bus->transport->hid_layout, bus->hid_slots));
  }
}

void SimBackend::decode_bus_replies(Bus& bus, std::vector<ActuatorFeedback>& feedback) {
  auto entry = [&](std::size_t actuator) -> ActuatorFeedback& {
    for (ActuatorFeedback& item : feedback)
      if (item.actuator == actuator) return item;
    feedback.push_back({});
    feedback.back().actuator = actuator;
    return feedback.back();
  };
  for (const codec::CanFrame& frame : std::exchange(bus.replies, {})) {
    for (Device* device : bus.devices) {
      const ActuatorConfig& actuator = *device->config;
      switch (actuator.protocol) {
        case Protocol::odrive:
        case Protocol::mit: {
          auto update = can_driver::decode_feedback(config_, actuator, frame);
          if (!update) break;
          ActuatorFeedback& item = entry(device->actuator);
          can_driver::merge(item, *update);
          // MIT replies carry no enable state; the sim knows it.
          if (actuator.protocol == Protocol::mit) item.enabled = device->servo.enabled();
          break;
        }
        case Protocol::cia402: {
          auto tpdo = cia402::decode_tpdo(bus.transport->cia402, frame);
          if (!tpdo || tpdo->node_id != actuator.address) break;
          bus.statusword[device->actuator] = tpdo->statusword;
          bus.actual_counts[device->actuator] = tpdo->position_actual;
          ActuatorFeedback& item = entry(device->actuator);
          item.position = tpdo->position_actual;
          item.enabled =
              cia402::drive_state(tpdo->statusword) == cia402::DriveState::operation_enabled;
          if (cia402::drive_state(tpdo->statusword) == cia402::DriveState::fault)
            item.device_error = 1;
          break;
        }
        default:
          break;
      }
    }
  }
}

std::vector<ActuatorFeedback> SimBackend::read_feedback() {
  require_open("read_feedback");
  std::vector<ActuatorFeedback> feedback;
  for (auto& bus : buses_) {
    const std::string& name = bus->transport->name;
    bool any_cia402 = false;
    for (Device* device : bus->devices) {
      const ActuatorConfig& actuator = *device->config;
      if (can_driver::speaks(actuator.protocol))
        for (const codec::CanFrame& frame : can_driver::feedback_request_frames(actuator))
          host_send_can(name, frame);
      any_cia402 |= actuator.protocol == Protocol::cia402;
    }
    // A SYNC makes every drive send its TPDO (RPDOs stay as last sent).
    if (any_cia402) host_send_can(name, cia402::sync(bus->transport->cia402));
    decode_bus_replies(*bus, feedback);

    if (bus->transport->kind == TransportKind::usb) {
      const maestro::StateRead read = maestro::get_state(bus->transport->product_id);
      std::vector<std::uint8_t> reply = host_control_transfer(name, read.transfer);
      try {
        std::vector<maestro::ServoStatus> servos = maestro::decode_state(read, reply);
        for (Device* device : bus->devices) {
          ActuatorFeedback item;
          item.actuator = device->actuator;
          const std::uint16_t position =
              servos[static_cast<std::size_t>(device->config->address)].position;
          if (position != 0) item.position = position / 4.0;  // 0: channel off, position unknown
          item.enabled = servos[static_cast<std::size_t>(device->config->address)].target != 0;
          feedback.push_back(item);
        }
      } catch (const std::invalid_argument& error) {
        report_fault({BackendFault::kWholeRig, "Maestro '" + name + "': " + error.what()});
      }
    }
    for (Device* device : bus->devices) {
      const Protocol protocol = device->config->protocol;
      if (protocol == Protocol::sim) {
        feedback.push_back({device->actuator, device->servo.output_position(),
                            device->servo.velocity(), device->servo.enabled(), 0});
      } else if (protocol == Protocol::hid) {
        // HID servo boards report nothing back.
        feedback.push_back({device->actuator, std::nullopt, std::nullopt, !bus->output_frozen, 0});
      }
    }
  }
  report_device_errors(config_, feedback);
  return feedback;
}

void SimBackend::advance(double dt) {
  for (auto& device : devices_) device->servo.step(dt);
  // ODrives broadcast a heartbeat periodically; one per advance() stands in for that.
  for (auto& bus : buses_) {
    for (Device* device : bus->devices)
      if (device->config->protocol == Protocol::odrive)
        bus->replies.push_back(
            odrive::heartbeat(device->config->address, device->axis_error, device->axis_state));
    // Bound the queue if nobody reads feedback.
    if (bus->replies.size() > 4096)
      bus->replies.erase(bus->replies.begin(), bus->replies.begin() + 2048);
  }
}

}  // namespace mocap::rig::sim
