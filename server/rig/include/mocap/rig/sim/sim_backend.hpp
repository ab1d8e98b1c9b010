#pragma once
// The `sim` backend: every actuator is an in-process ServoModel behind a simulated device that
// speaks the actuator's real protocol. The host side encodes exactly the frames, reports and
// control transfers a hardware backend would send; the device side decodes them, drives the
// servo and answers (ODrive heartbeats/encoder estimates, MIT replies, CiA 402 TPDOs, Maestro
// state reads), which the host side decodes into feedback.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/codec/can_frame.hpp"
#include "mocap/rig/codec/maestro_usb.hpp"
#include "mocap/rig/rig_config.hpp"
#include "mocap/rig/sim/servo_model.hpp"

namespace mocap::rig::sim {

// One message the host put on a (simulated) wire.
struct WireRecord {
  enum class Kind { can, hid_report, usb_control, direct };
  Kind kind = Kind::can;
  std::string transport;
  codec::CanFrame can;                   // Kind::can
  std::vector<std::uint8_t> hid_report;  // Kind::hid_report
  codec::maestro::ControlTransfer usb;   // Kind::usb_control
  std::size_t actuator = 0;              // Kind::direct (protocol sim)
  double direct_position = 0.0;          // Kind::direct
};

class SimBackend final : public ActuatorBackend {
 public:
  // `initial_positions` (actuator units) place the servos; empty: every servo at home.
  explicit SimBackend(RigConfig config, std::vector<double> initial_positions = {});
  ~SimBackend() override;

  void open() override;
  void close() override;
  void arm() override;
  void disarm() override;
  void send_setpoints(std::span<const ActuatorSetpoint> setpoints) override;
  void estop() override;
  std::vector<ActuatorFeedback> read_feedback() override;

  // Moves simulated time forward: servos move, devices emit their periodic messages.
  void advance(double dt);
  // advance(dt): there is nothing to wait for.
  void between_ticks(double dt, std::chrono::milliseconds /*wait*/) override { advance(dt); }

  const ServoModel& servo(std::size_t actuator) const;
  bool device_enabled(std::size_t actuator) const;
  // Everything sent since the last call, in order, while recording is on (record_wire).
  std::vector<WireRecord> take_wire_log();
  // Off by default: a log nobody takes would grow by every frame of every tick.
  void record_wire(bool on);

 private:
  struct Device;
  struct Bus;
  struct PowerCommand;

  void power(const PowerCommand& command);
  // A new record in the wire log to fill in, or nullptr while not recording.
  WireRecord* wire_record(WireRecord::Kind kind, const std::string& transport);
  void require_open(const char* operation) const;
  void host_send_can(const std::string& transport, const codec::CanFrame& frame);
  void host_send_hid(const std::string& transport, const std::vector<std::uint8_t>& report);
  std::vector<std::uint8_t> host_control_transfer(const std::string& transport,
                                                  const codec::maestro::ControlTransfer& transfer);
  void device_receive_can(Bus& bus, const codec::CanFrame& frame);
  void device_sync(Bus& bus);
  void decode_bus_replies(Bus& bus, std::vector<ActuatorFeedback>& feedback);
  void cia402_cycle(Bus& bus, const std::vector<std::int32_t>& targets);
  static std::int32_t hold_target(const Device& device, Bus& bus);

  RigConfig config_;
  std::vector<std::unique_ptr<Device>> devices_;
  std::vector<std::unique_ptr<Bus>> buses_;
  std::vector<WireRecord> wire_log_;
  bool record_wire_ = false;
  bool open_ = false;
};

}  // namespace mocap::rig::sim
