// mocap-vm-candump-check: checks a `candump -L` log of a mocap-rig-drive run (or of mocapd's
// rig command log, `[rig] command_log`) against the host's own tick log and the rig file.
// For mocapd logs it first replays the logged channel values through ChannelMapping and a
// fresh SafetyEnvelope and requires every logged command to equal the replay's. Asserts, per
// actuator: the arm sequence precedes motion; every setpoint frame on the bus is byte-for-byte a
// commanded envelope setpoint (in order, none invented) and decodes inside the limits; the commands
// follow the sine; an e-stop reaches the bus (ODrive Estop / MIT exit) with no motion after it; a
// watchdog trip brings the axis to rest (hold) or home, then disables it. Exit 0 when everything
// holds.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "envelope_replay.hpp"
#include "mocap/rig/can_protocol_driver.hpp"
#include "mocap/rig/codec/cia402.hpp"
#include "mocap/rig/codec/mit_can.hpp"
#include "mocap/rig/codec/odrive_can.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace {

using namespace mocap::rig;
namespace odrive = codec::odrive;
namespace mit = codec::mit;
namespace cia402 = codec::cia402;
using mocap::vm::fmt;

struct LoggedTick {
  double t = 0.0;
  std::string command;
  std::vector<ActuatorSetpoint> setpoints;
  double dt = 0.0;  // mocapd logs only
};

struct DriveLog {
  std::vector<LoggedTick> ticks;
  std::vector<std::pair<double, double>> sine;  // center, amplitude per actuator
  double frequency_hz = 0.0;
  std::optional<double> estop_at, poses_stopped_at, sine_start;
  std::vector<std::string> states;
  bool daemon = false;  // a mocapd command log (replayed by envelope_replay.hpp)
};

DriveLog read_drive_log(const std::string& path) {
  DriveLog log;
  const auto on_line = [&](const std::string& kind, std::istringstream& words) {
    if (kind == "channels") {
      log.daemon = true;
    } else if (kind == "envelope-estop") {
      double t = 0;
      words >> t;
      if (!log.estop_at) log.estop_at = t;
    } else if (kind == "tick") {
      LoggedTick tick;
      words >> tick.t >> tick.command;
      if (log.daemon) words >> tick.dt;
      ActuatorSetpoint setpoint;
      while (words >> setpoint.position >> setpoint.velocity) tick.setpoints.push_back(setpoint);
      log.ticks.push_back(tick);
    } else if (kind == "sine") {
      std::size_t index = 0;
      double center = 0, amplitude = 0;
      words >> index >> center >> amplitude >> log.frequency_hz;
      log.sine.emplace_back(center, amplitude);
    } else if (kind == "estop-requested") {
      double t = 0;
      words >> t;
      log.estop_at = t;
    } else if (kind == "poses-stopped") {
      double t = 0;
      words >> t;
      log.poses_stopped_at = t;
    } else if (kind == "state") {
      double t = 0;
      std::string state;
      words >> t >> state;
      log.states.push_back(state);
    } else if (kind == "sine-start") {
      double t = 0;
      words >> t;
      log.sine_start = t;
    }
  };
  mocap::vm::for_each_log_line(path, "drive log", on_line);
  return log;
}

// One line of `candump -L`: "(seconds) iface ID#DATA" or "ID#R" for remote frames.
std::optional<codec::CanFrame> parse_candump_line(const std::string& line) {
  const auto hash = line.find('#');
  const auto space = line.rfind(' ', hash);
  if (hash == std::string::npos || space == std::string::npos) return std::nullopt;
  const std::string id_text = line.substr(space + 1, hash - space - 1);
  if (id_text.size() != 3) return std::nullopt;  // extended or error frames: not ours
  codec::CanFrame frame;
  frame.id = static_cast<std::uint32_t>(std::stoul(id_text, nullptr, 16));
  std::string data = line.substr(hash + 1);
  while (!data.empty() && std::isspace(static_cast<unsigned char>(data.back()))) data.pop_back();
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    frame.remote = true;
    frame.length = data.size() > 1 ? static_cast<std::uint8_t>(std::stoi(data.substr(1))) : 0;
    return frame;
  }
  if (data.size() % 2 != 0 || data.size() > 16) return std::nullopt;
  frame.length = static_cast<std::uint8_t>(data.size() / 2);
  for (std::size_t i = 0; i < frame.length; ++i)
    frame.data[i] = static_cast<std::uint8_t>(std::stoul(data.substr(2 * i, 2), nullptr, 16));
  return frame;
}

enum class BusEvent { arm, motion, disable, estop, request, device_reply, device_heartbeat };
struct ActuatorEvent {
  BusEvent kind;
  codec::CanFrame frame;
  double position = 0.0;  // motion: decoded position (actuator units)
  bool device_enabled = false;
  std::uint32_t device_error = 0;
};

// What a bus frame means for one actuator (nullopt: not about it).
std::optional<ActuatorEvent> classify(const RigConfig& config, const ActuatorConfig& actuator,
                                      const codec::CanFrame& frame) {
  ActuatorEvent event{BusEvent::request, frame};
  if (actuator.protocol == Protocol::cia402) {
    const Cia402Settings& settings = config.transport_of(actuator).cia402;
    if (auto tpdo = cia402::decode_tpdo(settings, frame)) {
      if (tpdo->node_id != actuator.address) return std::nullopt;
      event.kind = BusEvent::device_reply;
      event.position = tpdo->position_actual;
      return event;
    }
    auto rpdo = cia402::decode_rpdo(settings, frame);
    if (!rpdo || rpdo->node_id != actuator.address) return std::nullopt;
    switch (rpdo->controlword) {
      case cia402::controlword::enable_operation:
        event.kind = BusEvent::motion;
        event.position = rpdo->target_position;
        return event;
      case cia402::controlword::quick_stop:
        event.kind = BusEvent::estop;
        return event;
      case cia402::controlword::shutdown:
        event.kind = BusEvent::disable;
        return event;
      default:
        event.kind = BusEvent::arm;  // switch on, disable voltage, fault reset
        return event;
    }
  }
  if (actuator.protocol == Protocol::odrive) {
    if (odrive::node_of(frame.id) != actuator.address) return std::nullopt;
    switch (odrive::command_of(frame.id)) {
      case odrive::Command::set_input_pos: {
        auto input = odrive::decode_set_input_pos(frame);
        if (!input) return std::nullopt;
        event.kind = BusEvent::motion;
        event.position = odrive_turns_to_position(actuator, input->position_turns);
        return event;
      }
      case odrive::Command::estop:
        event.kind = BusEvent::estop;
        return event;
      case odrive::Command::set_axis_state: {
        auto state = odrive::decode_set_axis_state(frame);
        if (!state) return std::nullopt;
        event.kind = *state == odrive::AxisState::idle ? BusEvent::disable : BusEvent::arm;
        return event;
      }
      case odrive::Command::clear_errors:
      case odrive::Command::set_controller_mode:
        event.kind = BusEvent::arm;
        return event;
      case odrive::Command::get_encoder_estimates:
        event.kind = frame.remote ? BusEvent::request : BusEvent::device_reply;
        return event;
      case odrive::Command::heartbeat: {
        auto beat = odrive::decode_heartbeat(frame);
        if (!beat) return std::nullopt;
        event.kind = BusEvent::device_heartbeat;
        event.device_enabled = beat->axis_state == odrive::AxisState::closed_loop_control;
        event.device_error = beat->axis_error;
        return event;
      }
    }
    return std::nullopt;
  }
  if (frame.id == can_driver::kMitReplyId && frame.length == 6) {
    auto reply = mit::decode_reply(frame, config.mit_model_of(actuator));
    if (!reply || reply->motor_id != actuator.address) return std::nullopt;
    event.kind = BusEvent::device_reply;
    return event;
  }
  if (frame.id != static_cast<std::uint32_t>(actuator.address) || frame.length != 8)
    return std::nullopt;
  switch (mit::special_of(frame)) {
    case mit::Special::enter:
      event.kind = BusEvent::arm;
      return event;
    case mit::Special::exit:
      // The same frame disarms and e-stops an MIT motor; the caller tells them apart.
      event.kind = BusEvent::disable;
      return event;
    case mit::Special::zero:
      return std::nullopt;
    case mit::Special::none: {
      auto command = mit::decode_command(frame, config.mit_model_of(actuator));
      if (!command) return std::nullopt;
      event.kind = BusEvent::motion;
      event.position = mit_radians_to_position(actuator, command->position_rad);
      return event;
    }
  }
  return std::nullopt;
}

struct Checker {
  std::vector<std::string> failures;
  void expect(bool ok, const std::string& what) {
    if (!ok) failures.push_back(what);
  }
};

// The bus frames that concern one actuator, in bus order.
std::vector<ActuatorEvent> actuator_events(const RigConfig& config, const ActuatorConfig& actuator,
                                           const std::vector<codec::CanFrame>& bus) {
  std::vector<ActuatorEvent> events;
  for (const codec::CanFrame& frame : bus)
    if (auto event = classify(config, actuator, frame)) events.push_back(*event);
  return events;
}

// The setpoint frames the logged motion ticks command for one actuator, in order.
std::vector<codec::CanFrame> commanded_setpoint_frames(const RigConfig& config, std::size_t index,
                                                       const DriveLog& log) {
  const ActuatorConfig& actuator = config.actuators[index];
  std::vector<codec::CanFrame> commanded;
  for (const LoggedTick& tick : log.ticks)
    if (tick.command == "motion" && index < tick.setpoints.size())
      commanded.push_back(
          actuator.protocol == Protocol::cia402
              ? encode_cia402_setpoint(actuator, config.transport_of(actuator).cia402,
                                       cia402::controlword::enable_operation, tick.setpoints[index])
              : can_driver::setpoint_frame(config, actuator, tick.setpoints[index]));
  return commanded;
}

// Where an actuator's setpoint frames sit on the bus and how they compare to the commands.
struct BusMotion {
  std::size_t first_motion = 0;  // event index of the first setpoint frame (events.size(): none)
  std::size_t last_motion = 0;
  std::size_t motion_count = 0;
  std::size_t matched = 0;  // setpoint frames that are (in order) commanded ones
  double min_seen = INFINITY;
  double max_seen = -INFINITY;
};

// Finds the setpoint frames among an actuator's bus events and matches them to the commanded
// ones: setpoints may be superseded (never sent) but never invented or reordered.
//
// CiA 402: while arming, the master sends controlword 0x0F holding the drive's reported
// position (home before any report) until the drive reports operation enabled and the first
// envelope setpoint goes out. Positions are whole counts, so the first setpoints (soft start
// from the reported position, or an armed rig waiting for play) can be byte-identical to those
// holds. The arm phase ends at the first 0x0F frame that is not a hold; of the hold-identical
// frames before it, the longest tail that is (in order) a commanded prefix counts as setpoints
// (holds come first), the rest as arm frames. After it every 0x0F frame must be commanded.
class SetpointMatcher {
 public:
  SetpointMatcher(const RigConfig& config, const ActuatorConfig& actuator,
                  const std::vector<codec::CanFrame>& commanded, std::vector<ActuatorEvent>& events,
                  const std::string& who, Checker& check)
      : config_(config),
        actuator_(actuator),
        commanded_(commanded),
        events_(events),
        who_(who),
        check_(check),
        arming_(actuator.protocol == Protocol::cia402) {
    motion_.first_motion = events.size();
  }

  // Marks each setpoint frame as motion (and arming holds as arm) in the events.
  BusMotion run() {
    if (arming_) hold_ = hold_frame(actuator_.home_position);
    for (std::size_t e = 0; e < events_.size(); ++e) {
      if (arming_ && events_[e].kind == BusEvent::device_reply) {
        // The master may build a frame before it has read the newest report: the hold is the
        // latest or the one before.
        previous_hold_ = hold_;
        hold_ = hold_frame(events_[e].position);
        continue;
      }
      if (events_[e].kind != BusEvent::motion) continue;
      if (arming_) {
        if (events_[e].frame == *hold_ || (previous_hold_ && events_[e].frame == *previous_hold_)) {
          events_[e].kind = BusEvent::arm;
          arm_phase_.push_back(e);
          continue;
        }
        end_arm_phase();
      }
      take(e);
    }
    if (arming_) end_arm_phase();
    return motion_;
  }

 private:
  codec::CanFrame hold_frame(double position) const {
    return encode_cia402_setpoint(actuator_, config_.transport_of(actuator_).cia402,
                                  cia402::controlword::enable_operation, {position, 0.0});
  }

  // Counts events_[e] as a setpoint frame and checks it against the limits and the commands.
  void take(std::size_t e) {
    const auto found = std::find(commanded_.begin() + static_cast<std::ptrdiff_t>(cursor_),
                                 commanded_.end(), events_[e].frame);
    events_[e].kind = BusEvent::motion;
    motion_.first_motion = std::min(motion_.first_motion, e);
    motion_.last_motion = std::max(motion_.last_motion, e);
    ++motion_.motion_count;
    const double position = events_[e].position;
    motion_.min_seen = std::min(motion_.min_seen, position);
    motion_.max_seen = std::max(motion_.max_seen, position);
    if (!(position >= actuator_.min_position && position <= actuator_.max_position) &&
        !limits_reported_) {
      check_.expect(false, who_ + "bus position " + fmt(position) + " outside [" +
                               fmt(actuator_.min_position) + ", " + fmt(actuator_.max_position) +
                               "]");
      limits_reported_ = true;
    }
    if (found != commanded_.end()) {
      ++motion_.matched;
      cursor_ = static_cast<std::size_t>(found - commanded_.begin()) + 1;
    } else if (!unmatched_reported_) {
      check_.expect(false, who_ + "a setpoint frame on the bus (position " + fmt(position) +
                               ", after " + std::to_string(motion_.matched) +
                               " matched) is not (in order) a commanded one");
      unmatched_reported_ = true;
    }
  }

  // Whether the arm-phase frames from `from` on are (in order) commanded setpoints.
  bool tail_is_commanded(std::size_t from) const {
    std::size_t next = 0;
    for (std::size_t i = from; i < arm_phase_.size(); ++i) {
      const auto found = std::find(commanded_.begin() + static_cast<std::ptrdiff_t>(next),
                                   commanded_.end(), events_[arm_phase_[i]].frame);
      if (found == commanded_.end()) return false;
      next = static_cast<std::size_t>(found - commanded_.begin()) + 1;
    }
    return true;
  }

  void end_arm_phase() {
    arming_ = false;
    std::size_t from = 0;
    while (from < arm_phase_.size() && !tail_is_commanded(from)) ++from;
    for (std::size_t i = from; i < arm_phase_.size(); ++i) take(arm_phase_[i]);
  }

  const RigConfig& config_;
  const ActuatorConfig& actuator_;
  const std::vector<codec::CanFrame>& commanded_;
  std::vector<ActuatorEvent>& events_;
  const std::string& who_;
  Checker& check_;
  bool arming_;
  std::vector<std::size_t> arm_phase_;  // hold-identical frames seen while arming
  std::optional<codec::CanFrame> hold_, previous_hold_;
  std::size_t cursor_ = 0;  // commanded setpoints before it are matched or superseded
  bool unmatched_reported_ = false, limits_reported_ = false;
  BusMotion motion_;
};

void check_armed_and_answered(const std::vector<ActuatorEvent>& events, const BusMotion& motion,
                              const std::string& who, Checker& check) {
  bool armed_first = false;
  for (std::size_t e = 0; e < motion.first_motion; ++e)
    armed_first |= events[e].kind == BusEvent::arm;
  check.expect(armed_first, who + "no arm frame before the first setpoint");

  bool device_answered = false;
  for (const ActuatorEvent& event : events) device_answered |= event.kind == BusEvent::device_reply;
  check.expect(device_answered, who + "the simulated device never answered");
}

// mocapd logs: the replay (replay_command_log) proved the commands are the envelope's answer to
// the logged motion; here the bus must carry that motion: it spans at least half of what was
// commanded while tracking.
void check_daemon_motion_span(const DriveLog& log, std::size_t index, const BusMotion& motion,
                              const std::string& who, Checker& check) {
  double low = INFINITY, high = -INFINITY;
  for (const LoggedTick& tick : log.ticks)
    if (tick.command == "motion") {
      low = std::min(low, tick.setpoints[index].position);
      high = std::max(high, tick.setpoints[index].position);
    }
  check.expect(high > low, who + "the commands never moved");
  check.expect(motion.max_seen - motion.min_seen >= 0.5 * (high - low),
               who + "bus positions span only " + fmt(motion.max_seen - motion.min_seen) +
                   " of commanded " + fmt(high - low));
}

// mocap-rig-drive logs: the commands follow the sine once it runs (past the initial
// acceleration).
void check_sine_tracking(const ActuatorConfig& actuator, const DriveLog& log, std::size_t index,
                         const BusMotion& motion, const std::string& who, Checker& check) {
  const auto [center, amplitude] = log.sine.at(index);
  if (!log.sine_start) {
    check.expect(false, who + "the envelope never reached tracking (no sine-start)");
    return;
  }
  const double period = log.ticks.size() > 1 ? log.ticks[1].t - log.ticks[0].t : 0.0;
  const double peak_velocity = 2.0 * std::numbers::pi * log.frequency_hz * amplitude;
  // The limiter always keeps the ability to stop at the current target, so it trails a
  // moving target by up to v²/2a; plus a few periods of travel and the deadband.
  const double tolerance = peak_velocity * peak_velocity / (2.0 * actuator.max_acceleration) +
                           3.0 * actuator.max_velocity * period + actuator.deadband +
                           0.01 * amplitude + 1e-6;
  const double settle = *log.sine_start + 2.0 * peak_velocity / actuator.max_acceleration + 0.05;
  const double stop_t =
      std::min(log.estop_at.value_or(INFINITY), log.poses_stopped_at.value_or(INFINITY));
  double worst = 0.0, worst_t = 0.0, worst_expected = 0.0, worst_commanded = 0.0;
  std::size_t compared = 0;
  for (const LoggedTick& tick : log.ticks) {
    if (tick.command != "motion" || tick.t < settle || tick.t >= stop_t) continue;
    const double expected =
        center + amplitude * std::sin(2.0 * std::numbers::pi * log.frequency_hz *
                                      (tick.t - *log.sine_start));
    const double error = std::abs(tick.setpoints[index].position - expected);
    if (error > worst) {
      worst = error;
      worst_t = tick.t;
      worst_expected = expected;
      worst_commanded = tick.setpoints[index].position;
    }
    ++compared;
  }
  check.expect(compared > 10,
               who + "too few tracking ticks to compare (" + std::to_string(compared) + ")");
  check.expect(worst <= tolerance, who + "commands leave the sine by " + fmt(worst) +
                                       " (tolerance " + fmt(tolerance) + ") at t=" + fmt(worst_t) +
                                       ": commanded " + fmt(worst_commanded) + ", sine " +
                                       fmt(worst_expected));
  check.expect(motion.max_seen - motion.min_seen >= 0.5 * amplitude,
               who + "bus positions span only " + fmt(motion.max_seen - motion.min_seen) +
                   " for amplitude " + fmt(amplitude));
}

// An e-stop reaches the bus (ODrive Estop / MIT exit) with no motion after it.
void check_estop_on_bus(const ActuatorConfig& actuator, const std::vector<ActuatorEvent>& events,
                        const BusMotion& motion, const std::string& who, Checker& check) {
  const bool mit_motor = actuator.protocol == Protocol::mit;
  auto is_stop = [&](BusEvent kind) {
    return mit_motor ? kind == BusEvent::disable : kind == BusEvent::estop;
  };
  std::size_t stop = events.size();
  for (std::size_t e = 0; e < events.size(); ++e)
    if (is_stop(events[e].kind) && e > motion.first_motion) {
      stop = e;
      break;
    }
  check.expect(stop < events.size(), who + "no e-stop frame reached the bus");
  check.expect(stop == events.size() || motion.last_motion < stop,
               who + "setpoint frames after the e-stop");
  if (actuator.protocol == Protocol::odrive && stop < events.size()) {
    bool idle_after = false;
    for (std::size_t e = stop; e < events.size(); ++e)
      if (events[e].kind == BusEvent::device_heartbeat) {
        idle_after = !events[e].device_enabled && events[e].device_error != 0;
        break;
      }
    check.expect(idle_after, who + "no heartbeat reporting the device stopped after e-stop");
  }
}

// A watchdog trip brings the axis to rest (hold) or home, then disables it.
void check_watchdog_stop(const RigConfig& config, const ActuatorConfig& actuator,
                         const DriveLog& log, const std::vector<ActuatorEvent>& events,
                         const BusMotion& motion, const std::string& who, Checker& check) {
  // (watchdog_stopping may last no tick at all: without new poses the axes already came to
  // rest at the last target before the timeout.)
  bool disabled = false;
  for (const std::string& state : log.states) disabled |= state == "watchdog_disabled";
  check.expect(disabled, who + "the envelope never reached watchdog_disabled");
  std::size_t disable = events.size();
  for (std::size_t e = motion.first_motion; e < events.size(); ++e)
    if (events[e].kind == BusEvent::disable) {
      disable = e;
      break;
    }
  check.expect(disable < events.size(), who + "no disable frame after the watchdog trip");
  check.expect(disable == events.size() || motion.last_motion < disable,
               who + "setpoint frames after the watchdog disable");
  // At rest before disabling: the last two commands agree.
  std::vector<double> tail;
  for (std::size_t e = 0; e < events.size() && e < disable; ++e)
    if (events[e].kind == BusEvent::motion) tail.push_back(events[e].position);
  if (tail.size() < 2) return;
  const double step = std::abs(tail[tail.size() - 1] - tail[tail.size() - 2]);
  check.expect(step <= 1e-3 * (actuator.max_position - actuator.min_position),
               who + "still moving (" + fmt(step) + " per tick) when disabled");
  if (config.watchdog_action == WatchdogAction::home)
    check.expect(
        std::abs(tail.back() - actuator.home_position) <=
            actuator.deadband + 1e-3 * (actuator.max_position - actuator.min_position),
        who + "stopped at " + fmt(tail.back()) + ", not home " + fmt(actuator.home_position));
}

void check_actuator(const RigConfig& config, std::size_t index, const DriveLog& log,
                    const std::vector<codec::CanFrame>& bus, Checker& check) {
  const ActuatorConfig& actuator = config.actuators[index];
  const std::string who = "actuator '" + actuator.name + "': ";
  std::vector<ActuatorEvent> events = actuator_events(config, actuator, bus);
  const std::vector<codec::CanFrame> commanded = commanded_setpoint_frames(config, index, log);
  const BusMotion motion = SetpointMatcher(config, actuator, commanded, events, who, check).run();
  check.expect(motion.motion_count > 0, who + "no setpoint frame on the bus");
  check.expect(motion.matched * 10 >= commanded.size() * 9,
               who + "only " + std::to_string(motion.matched) + " of " +
                   std::to_string(commanded.size()) + " commanded setpoints reached the bus");
  if (motion.motion_count == 0) return;

  check_armed_and_answered(events, motion, who, check);
  if (log.daemon)
    check_daemon_motion_span(log, index, motion, who, check);
  else
    check_sine_tracking(actuator, log, index, motion, who, check);
  if (log.estop_at) check_estop_on_bus(actuator, events, motion, who, check);
  if (log.poses_stopped_at) check_watchdog_stop(config, actuator, log, events, motion, who, check);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Checks a candump -L log of a mocap-rig-drive run"};
  std::string rig_file, candump_file, drive_log_file, name = "run";
  app.add_option("--rig", rig_file, "Rig file")->required()->check(CLI::ExistingFile);
  app.add_option("--candump", candump_file, "candump -L log")->required()->check(CLI::ExistingFile);
  app.add_option("--drive-log", drive_log_file, "mocap-rig-drive --log output")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--name", name, "Name printed with the verdict");
  CLI11_PARSE(app, argc, argv);
  try {
    const RigConfig config = load_rig_file(rig_file);
    const DriveLog log = read_drive_log(drive_log_file);
    std::vector<codec::CanFrame> bus;
    std::ifstream in(candump_file);
    std::string line;
    while (std::getline(in, line))
      if (auto frame = parse_candump_line(line)) bus.push_back(*frame);
    Checker check;
    check.expect(!bus.empty(), "the candump log is empty");
    check.expect(log.daemon || log.sine.size() == config.actuators.size(),
                 "drive log does not match the rig");
    if (log.daemon && check.failures.empty())
      check.failures =
          mocap::vm::replay_command_log(config, mocap::vm::read_command_log(drive_log_file));
    if (check.failures.empty())
      for (std::size_t i = 0; i < config.actuators.size(); ++i)
        check_actuator(config, i, log, bus, check);
    for (const std::string& failure : check.failures)
      std::printf("candump-check: %s: FAIL: %s\n", name.c_str(), failure.c_str());
    if (!check.failures.empty()) return 1;
    std::printf("candump-check: %s: PASS (%zu frames, %zu ticks)\n", name.c_str(), bus.size(),
                log.ticks.size());
    return 0;
  } catch (const std::exception& error) {
    std::printf("candump-check: %s: FAIL: %s\n", name.c_str(), error.what());
    return 1;
  }
}
