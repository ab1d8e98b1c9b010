#pragma once
// The rig description loaded from a rig file: which actuators exist, where their setpoints come
// from (joint channels), how they are reached (transport + protocol) and their safety limits.
// Plain data; rig_file.hpp parses and validates it.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mocap::rig {

enum class Protocol { odrive, mit, cia402, hid, maestro, sim };
enum class Units { deg, rad, turns, us, counts };
enum class WatchdogAction { hold, home };
enum class TransportKind { socketcan, hid, usb, sim };
enum class ByteOrder { little, big };
enum class SampleType { int16, uint16 };

std::string to_string(Protocol protocol);
std::string to_string(Units units);
std::string to_string(WatchdogAction action);
std::string to_string(TransportKind kind);

// One entry of a CANopen PDO mapping (object dictionary index:subindex, length in bits).
struct PdoEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t bits = 0;  // 8, 16 or 32
};

// CiA 402 cyclic synchronous position settings of one CAN bus.
struct Cia402Settings {
  std::uint16_t sync_cob_id = 0x080;
  std::uint16_t rpdo_cob_id_base = 0x200;  // + node id
  std::uint16_t tpdo_cob_id_base = 0x180;  // + node id
  std::vector<PdoEntry> rpdo_mapping{{0x6040, 0, 16}, {0x607A, 0, 32}};
  std::vector<PdoEntry> tpdo_mapping{{0x6041, 0, 16}, {0x6064, 0, 32}};
};

// The layout of one HID output report: report id byte, then `slots` positions.
struct HidReportLayout {
  std::uint8_t report_id = 0;
  int slots = 0;
  SampleType sample_type = SampleType::int16;
  ByteOrder byte_order = ByteOrder::little;
};

struct TransportConfig {
  std::string name;
  TransportKind kind = TransportKind::sim;
  std::string interface;  // socketcan: e.g. "can0"
  int bitrate = 0;        // socketcan, informational (0: as configured by the OS)
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial;          // usb/hid: optional device serial number
  HidReportLayout hid_layout;  // hid only
  Cia402Settings cia402;       // socketcan only
};

// Ranges the MIT-mode packing maps its fixed-point fields onto (per motor model).
struct MitModel {
  std::string name;
  double position_min = -12.5, position_max = 12.5;  // rad
  double velocity_min = -65.0, velocity_max = 65.0;  // rad/s
  double kp_min = 0.0, kp_max = 500.0;
  double kd_min = 0.0, kd_max = 5.0;
  double torque_min = -18.0, torque_max = 18.0;  // N·m (or A, per firmware)
};

// In-process servo model parameters (sim backend).
struct SimServoParams {
  double time_constant_s = 0.02;
  double max_velocity = 0.0;      // actuator units/s; 0: 1.5 × the actuator's max_velocity
  double max_acceleration = 0.0;  // actuator units/s²; 0: 1.5 × the actuator's max_acceleration
  double backlash = 0.0;          // actuator units, full width of the dead zone
};

// A term of the linear combination that drives an actuator: weight × channel value.
struct SourceTerm {
  std::string channel;  // e.g. "lfemur.rx"
  double weight = 1.0;
};

struct ActuatorConfig {
  std::string name;
  std::vector<SourceTerm> source;
  std::string transport;
  int address = 0;  // CAN node id / HID report slot / Maestro channel
  Protocol protocol = Protocol::sim;
  double scale = 1.0;
  double offset = 0.0;
  bool invert = false;
  Units units = Units::deg;
  double min_position = 0.0;
  double max_position = 0.0;
  double max_velocity = 0.0;
  double max_acceleration = 0.0;
  double deadband = 0.0;
  double home_position = 0.0;
  // MIT only: motor model name (key of RigConfig::mit_models) and gains.
  std::string mit_model;
  double mit_kp = 0.0;
  double mit_kd = 0.0;
  SimServoParams sim;
};

struct RigConfig {
  std::string name;
  double update_rate_hz = 0.0;
  int watchdog_periods = 0;
  WatchdogAction watchdog_action = WatchdogAction::hold;
  // Soft start ramps at this fraction of max_velocity/max_acceleration until the first pose
  // is reached.
  double soft_start_speed_scale = 0.25;
  std::map<std::string, TransportConfig> transports;
  std::map<std::string, MitModel> mit_models;
  std::vector<ActuatorConfig> actuators;

  const TransportConfig& transport_of(const ActuatorConfig& actuator) const;
  const MitModel& mit_model_of(const ActuatorConfig& actuator) const;
  // Seconds without a new pose before the watchdog trips.
  double watchdog_timeout_s() const { return watchdog_periods / update_rate_hz; }
};

}  // namespace mocap::rig
