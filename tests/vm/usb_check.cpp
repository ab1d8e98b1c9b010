// mocap-vm-usb-check: checks what a USB servo device saw during a mocap-rig-drive run against
// the drive's own tick log and the rig file, or during a mocapd run against mocapd's command
// log (--command-log: first replayed through a fresh envelope, see envelope_replay.hpp). The device
// log comes from mocap-rig-sim --uhid (HID board: "out T v0 v1 ..." per output report) or
// mocap-vm-maestro-gadget (Maestro: "target T CH Q" per SET_TARGET request). Asserts: every
// position the device received lies within the actuator's limits (or is the Maestro's 0 = pulses
// off); the device's positions are exactly the commanded envelope setpoints, in order, none
// invented, >= 90 % of them present; they follow the sine (mocapd: the replayed clip); arming
// started from the position the device reported; e-stop and watchdog stop the device (HID: reports
// stop and the board times out; Maestro: target 0 on every channel, nothing after); an unplug is
// seen, and motion resumes after the replug with a new soft start. Exit 0 when everything holds, 1
// with the first problems listed otherwise.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "envelope_replay.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/setpoint_encoding.hpp"
#ifdef MOCAP_RIG_HAS_USB
#include "mocap/rig/usb/maestro_backend.hpp"
#endif

namespace {

using namespace mocap::rig;

struct MotionTick {
  double t = 0.0;
  std::vector<double> positions;
  double dt = 0.0;  // mocapd logs: the tick's own period (a late wake-up makes it longer)
};

struct Armed {
  double t = 0.0;
  std::vector<std::optional<double>> start;  // nullopt: home
  std::size_t first_motion = 0;              // index into DriveLog::motion
};

struct DriveLog {
  std::vector<MotionTick> motion;
  std::vector<std::pair<double, double>> sine;  // center, amplitude per actuator
  std::vector<Armed> armed;
  std::optional<double> estop_at, poses_stopped_at, lost_at, reconnected_at;
  std::vector<std::pair<double, std::string>> states;
  double rate_hz = 0.0;
  std::size_t ticks_after_stop = 0;  // motion ticks after the e-stop request
};

DriveLog read_drive_log(const std::string& path) {
  DriveLog log;
  const auto on_line = [&](const std::string& kind, std::istringstream& words) {
    double t = 0.0;
    if (kind == "rig") {
      std::string name;
      std::size_t count = 0;
      words >> name >> count >> log.rate_hz;
    } else if (kind == "tick") {
      std::string command;
      words >> t >> command;
      if (command != "motion") return;
      MotionTick tick{t, {}};
      double position = 0, velocity = 0;
      while (words >> position >> velocity) tick.positions.push_back(position);
      if (log.estop_at) ++log.ticks_after_stop;
      log.motion.push_back(tick);
    } else if (kind == "sine") {
      std::size_t index = 0;
      double center = 0, amplitude = 0, frequency = 0;
      words >> index >> center >> amplitude >> frequency;
      log.sine.emplace_back(center, amplitude);
    } else if (kind == "armed") {
      Armed armed;
      words >> armed.t;
      std::string value;
      while (words >> value)
        armed.start.push_back(value == "home" ? std::nullopt : std::optional(std::stod(value)));
      armed.first_motion = log.motion.size();
      log.armed.push_back(armed);
    } else if (kind == "estop-requested" && words >> t) {
      log.estop_at = t;
    } else if (kind == "poses-stopped" && words >> t) {
      log.poses_stopped_at = t;
    } else if (kind == "lost" && words >> t) {
      if (!log.lost_at) log.lost_at = t;
    } else if (kind == "reconnected" && words >> t) {
      if (!log.reconnected_at) log.reconnected_at = t;
    } else if (kind == "state" && words >> t) {
      std::string state;
      words >> state;
      log.states.emplace_back(t, state);
    }
  };
  mocap::vm::for_each_log_line(path, "drive log", on_line);
  return log;
}

// mocapd's command log in the drive log's terms (its replay is checked on its own).
DriveLog drive_log_from(const mocap::vm::CommandLog& commands) {
  DriveLog log;
  log.rate_hz = commands.rate_hz;
  for (const mocap::vm::CommandEvent& event : commands.events) {
    if (event.kind == "tick" && event.command == "motion") {
      if (log.estop_at) ++log.ticks_after_stop;
      log.motion.push_back({event.t, event.values, event.dt});
    } else if (event.kind == "envelope-arm") {
      Armed armed{event.t, {}, log.motion.size()};
      for (double p : event.values)
        armed.start.push_back(std::isnan(p) ? std::nullopt : std::optional(p));
      log.armed.push_back(std::move(armed));
    } else if (event.kind == "envelope-estop") {
      if (!log.estop_at) log.estop_at = event.t;
    } else if (event.kind == "poses-stopped") {
      log.poses_stopped_at = event.t;
    } else if (event.kind == "lost") {
      if (!log.lost_at) log.lost_at = event.t;
    } else if (event.kind == "reconnected") {
      if (!log.reconnected_at) log.reconnected_at = event.t;
    } else if (event.kind == "state") {
      log.states.emplace_back(event.t, event.command);
    }
  }
  return log;
}

struct DeviceLog {
  // One entry per received command: HID = a whole report (all slots), Maestro = per channel.
  std::vector<std::vector<std::int32_t>> reports;
  std::map<int, std::vector<std::int32_t>> targets;  // Maestro channel -> targets in order
  std::vector<std::string> events;                   // every non-data line's first word
  std::size_t events_after_last_data = 0;
  std::vector<std::string> tail_events;  // events after the last data line
  std::map<int, std::uint16_t> speed, acceleration;
  std::size_t clear_errors = 0;
  std::size_t data_before_clear = 0;
};

DeviceLog read_device_log(const std::string& path, bool hid) {
  DeviceLog log;
  const auto on_line = [&](const std::string& kind, std::istringstream& words) {
    double t = 0;
    words >> t;
    if (hid && kind == "out") {
      std::vector<std::int32_t> values;
      std::int32_t value = 0;
      while (words >> value) values.push_back(value);
      log.reports.push_back(values);
      log.tail_events.clear();
    } else if (!hid && kind == "target") {
      int channel = 0;
      std::int32_t value = 0;
      words >> channel >> value;
      log.targets[channel].push_back(value);
      if (log.clear_errors == 0) ++log.data_before_clear;
      log.tail_events.clear();
    } else if (!hid && (kind == "speed" || kind == "acceleration")) {
      int channel = 0, value = 0;
      words >> channel >> value;
      (kind == "speed" ? log.speed : log.acceleration)[channel] = static_cast<std::uint16_t>(value);
    } else {
      if (kind == "clear-errors") ++log.clear_errors;
      log.events.push_back(kind);
      log.tail_events.push_back(kind);
    }
  };
  mocap::vm::for_each_log_line(path, "device log", on_line);
  return log;
}

class Checker {
 public:
  explicit Checker(std::string name) : name_(std::move(name)) {}
  void fail(const std::string& what) {
    if (++failures_ <= 12) std::printf("usb-check: %s: FAIL: %s\n", name_.c_str(), what.c_str());
  }
  void note(const std::string& what) {
    std::printf("usb-check: %s: %s\n", name_.c_str(), what.c_str());
  }
  int failures() const { return failures_; }

 private:
  std::string name_;
  int failures_ = 0;
};

// Greedy in-order match of the device's values against the commanded ones: returns the index
// of the commanded value each device value matched, or nullopt at the first one that matches
// nothing at or after the previous match.
std::vector<std::size_t> match_in_order(const std::vector<std::vector<std::int32_t>>& device,
                                        const std::vector<std::vector<std::int32_t>>& commanded,
                                        std::optional<std::size_t>& unmatched) {
  std::vector<std::size_t> matched;
  std::size_t next = 0;
  for (std::size_t i = 0; i < device.size(); ++i) {
    std::size_t k = next;
    while (k < commanded.size() && commanded[k] != device[i]) ++k;
    if (k == commanded.size()) {
      unmatched = i;
      return matched;
    }
    matched.push_back(k);
    next = k + 1;
  }
  return matched;
}

std::string join(const std::vector<std::int32_t>& values) {
  std::string text;
  for (std::int32_t value : values) text += (text.empty() ? "" : " ") + std::to_string(value);
  return text;
}

struct Expectations {
  bool estop = false, watchdog = false, reconnect = false;
  std::optional<double> start_offset;    // device servos started at home + this
  std::optional<double> start_position;  // ... or all at this position
};

// With a replug expected: the first motion tick of the last arming, which the device must reach.
std::optional<std::size_t> resumed_at(const DriveLog& drive, const Expectations& expect) {
  if (!expect.reconnect || drive.armed.size() < 2) return std::nullopt;
  return drive.armed.back().first_motion;
}

void check_common(Checker& check, const RigConfig& rig, const DriveLog& drive,
                  const Expectations& expect) {
  if (drive.motion.empty()) check.fail("the drive log has no motion ticks");
  if (drive.armed.empty()) check.fail("the drive never armed");
  // Soft start began where the device said its servos were.
  for (const Armed& armed : drive.armed) {
    for (std::size_t i = 0; i < rig.actuators.size() && i < armed.start.size(); ++i) {
      const ActuatorConfig& actuator = rig.actuators[i];
      const double start = armed.start[i].value_or(actuator.home_position);
      if (armed.first_motion < drive.motion.size()) {
        const double first = drive.motion[armed.first_motion].positions[i];
        const MotionTick& tick = drive.motion[armed.first_motion];
        const double step = actuator.max_velocity * std::max(tick.dt, 1.0 / drive.rate_hz);
        if (std::abs(first - start) > step + 1e-9)
          check.fail("actuator " + actuator.name + ": first setpoint after arming at " +
                     std::to_string(armed.t) + " s is " + std::to_string(first) +
                     ", more than one period's travel from the start " + std::to_string(start));
      }
    }
  }
  if ((expect.start_offset || expect.start_position) && !drive.armed.empty()) {
    const Armed& first = drive.armed.front();
    for (std::size_t i = 0; i < rig.actuators.size() && i < first.start.size(); ++i) {
      const ActuatorConfig& actuator = rig.actuators[i];
      const double device_start =
          std::clamp(expect.start_position.value_or(actuator.home_position +
                                                    expect.start_offset.value_or(0.0)),
                     actuator.min_position, actuator.max_position);
      if (!first.start[i] || std::abs(*first.start[i] - device_start) > 0.5)
        check.fail("actuator " + actuator.name + ": armed from " +
                   (first.start[i] ? std::to_string(*first.start[i]) : std::string("home")) +
                   ", the device reported " + std::to_string(device_start));
    }
    check.note("soft start began at the device-reported positions");
  }
  // The commands follow the sine: each actuator's commanded range covers most of it.
  for (std::size_t i = 0; i < rig.actuators.size() && i < drive.sine.size(); ++i) {
    double low = 1e300, high = -1e300;
    for (const MotionTick& tick : drive.motion) {
      low = std::min(low, tick.positions[i]);
      high = std::max(high, tick.positions[i]);
    }
    if (high - low < drive.sine[i].second)
      check.fail("actuator " + rig.actuators[i].name + ": commands span " +
                 std::to_string(high - low) + ", less than the sine amplitude " +
                 std::to_string(drive.sine[i].second));
  }
  if (expect.estop) {
    if (!drive.estop_at) check.fail("no e-stop in the drive log");
    if (drive.ticks_after_stop > 0)
      check.fail(std::to_string(drive.ticks_after_stop) + " motion ticks after the e-stop");
  }
  if (expect.watchdog) {
    const bool disabled =
        std::any_of(drive.states.begin(), drive.states.end(),
                    [](const auto& state) { return state.second == "watchdog_disabled"; });
    if (!drive.poses_stopped_at || !disabled)
      check.fail("the watchdog did not disable the rig after the poses stopped");
    if (!drive.motion.empty() && rig.watchdog_action == WatchdogAction::home)
      for (std::size_t i = 0; i < rig.actuators.size(); ++i)
        // The envelope stops within rounding of home.
        if (std::abs(drive.motion.back().positions[i] - rig.actuators[i].home_position) > 1e-3)
          check.fail("actuator " + rig.actuators[i].name + ": last command " +
                     std::to_string(drive.motion.back().positions[i]) + " is not home");
    if (drive.motion.size() >= 2 && rig.watchdog_action == WatchdogAction::hold)
      for (std::size_t i = 0; i < rig.actuators.size(); ++i)
        if (drive.motion.back().positions[i] != drive.motion[drive.motion.size() - 2].positions[i])
          check.fail("actuator " + rig.actuators[i].name + " was not at rest when disabled");
  }
  if (expect.reconnect) {
    if (!drive.lost_at || !drive.reconnected_at)
      check.fail("the drive did not see the device go and come back");
    else if (drive.armed.size() < 2)
      check.fail("no new soft start after the device came back");
    else {
      const double rearmed = drive.armed.back().t;
      const bool tracking_again = std::any_of(
          drive.states.begin(), drive.states.end(),
          [&](const auto& state) { return state.first >= rearmed && state.second == "tracking"; });
      if (!tracking_again) check.fail("tracking did not resume after the replug");
      check.note("device lost at " + std::to_string(*drive.lost_at) + " s, back at " +
                 std::to_string(*drive.reconnected_at) + " s, soft start again at " +
                 std::to_string(rearmed) + " s");
    }
  }
}

void check_matching(Checker& check, const std::string& what,
                    const std::vector<std::vector<std::int32_t>>& device,
                    const std::vector<std::vector<std::int32_t>>& commanded, bool stop_last,
                    std::optional<std::size_t> resumed_at) {
  std::optional<std::size_t> unmatched;
  const std::vector<std::size_t> matched = match_in_order(device, commanded, unmatched);
  if (unmatched)
    check.fail(what + ": device value #" + std::to_string(*unmatched) + " (" +
               join(device[*unmatched]) + ") is not a commanded setpoint in order");
  if (matched.size() * 10 < commanded.size() * 9)
    check.fail(what + ": the device received " + std::to_string(matched.size()) + " of " +
               std::to_string(commanded.size()) + " commanded setpoints (< 90 %)");
  if (stop_last && !matched.empty() && matched.back() + 1 != commanded.size())
    check.fail(what + ": the last setpoint the device received is #" +
               std::to_string(matched.back()) + " of " + std::to_string(commanded.size()));
  // After a replug the device must get motion again, not only the soft start's bookkeeping.
  if (resumed_at && (matched.empty() || matched.back() < *resumed_at))
    check.fail(what + ": no commanded setpoint reached the device after the replug");
  check.note(what + ": " + std::to_string(matched.size()) + " device values, all commanded, of " +
             std::to_string(commanded.size()) + " commanded");
}

void check_hid(Checker& check, const RigConfig& rig, const DriveLog& drive, const DeviceLog& dev,
               const Expectations& expect) {
  const TransportConfig& transport = rig.transport_of(rig.actuators.front());
  const auto slots = static_cast<std::size_t>(transport.hid_layout.slots);
  std::vector<int> actuator_of(slots, -1);
  for (std::size_t i = 0; i < rig.actuators.size(); ++i)
    actuator_of[static_cast<std::size_t>(rig.actuators[i].address)] = static_cast<int>(i);
  for (std::size_t r = 0; r < dev.reports.size(); ++r) {
    const auto& report = dev.reports[r];
    if (report.size() != slots) {
      check.fail("report #" + std::to_string(r) + " has " + std::to_string(report.size()) +
                 " slots");
      continue;
    }
    for (std::size_t slot = 0; slot < slots; ++slot) {
      if (actuator_of[slot] < 0) {
        if (report[slot] != 0) check.fail("unused slot " + std::to_string(slot) + " is not 0");
        continue;
      }
      const ActuatorConfig& actuator = rig.actuators[static_cast<std::size_t>(actuator_of[slot])];
      if (report[slot] < std::ceil(actuator.min_position) ||
          report[slot] > std::floor(actuator.max_position))
        check.fail("report #" + std::to_string(r) + ": " + actuator.name + " = " +
                   std::to_string(report[slot]) + " outside [" +
                   std::to_string(actuator.min_position) + ", " +
                   std::to_string(actuator.max_position) + "]");
    }
  }
  std::vector<std::vector<std::int32_t>> commanded;
  for (const MotionTick& tick : drive.motion) {
    std::vector<std::int32_t> report(slots, 0);
    for (std::size_t i = 0; i < rig.actuators.size(); ++i)
      report[static_cast<std::size_t>(rig.actuators[i].address)] =
          counts_position(rig.actuators[i], tick.positions[i]);
    commanded.push_back(report);
  }
  check_matching(check, "reports", dev.reports, commanded, expect.estop || expect.watchdog,
                 resumed_at(drive, expect));
  if (expect.estop || expect.watchdog) {
    // The board has no stop command: the reports stop and its own timeout lets go.
    if (std::find(dev.tail_events.begin(), dev.tail_events.end(), "timeout") ==
        dev.tail_events.end())
      check.fail("the board did not time out after the last report (reports did not stop)");
    else
      check.note("reports stopped; the board timed out and let go");
  }
  if (expect.reconnect) {
    const auto unplugged = std::find(dev.events.begin(), dev.events.end(), "unplugged");
    if (unplugged == dev.events.end() ||
        std::find(unplugged, dev.events.end(), "plugged") == dev.events.end())
      check.fail("the board was not unplugged and plugged in again");
  }
}

#ifdef MOCAP_RIG_HAS_USB
void check_maestro(Checker& check, const RigConfig& rig, const DriveLog& drive,
                   const DeviceLog& dev, const Expectations& expect) {
  if (dev.clear_errors == 0 || dev.data_before_clear > 0)
    check.fail("no clear-errors request before the first target");
  for (const ActuatorConfig& actuator : rig.actuators) {
    const int channel = actuator.address;
    const std::uint16_t speed = usb::maestro_speed_limit(actuator.max_velocity);
    const std::uint16_t acceleration = usb::maestro_acceleration_limit(actuator.max_acceleration);
    if (!dev.speed.count(channel) || dev.speed.at(channel) != speed ||
        !dev.acceleration.count(channel) || dev.acceleration.at(channel) != acceleration)
      check.fail(actuator.name + ": speed/acceleration limits not set to " + std::to_string(speed) +
                 "/" + std::to_string(acceleration));
    const auto found = dev.targets.find(channel);
    if (found == dev.targets.end()) {
      check.fail(actuator.name + ": no target reached channel " + std::to_string(channel));
      continue;
    }
    const std::int32_t low = static_cast<std::int32_t>(std::ceil(actuator.min_position * 4.0));
    const std::int32_t high = static_cast<std::int32_t>(std::floor(actuator.max_position * 4.0));
    std::vector<std::vector<std::int32_t>> device;
    for (std::int32_t target : found->second) {
      if (target != 0 && (target < low || target > high))
        check.fail(actuator.name + ": target " + std::to_string(target) + " outside [" +
                   std::to_string(low) + ", " + std::to_string(high) + "] quarter-us");
      if (target != 0) device.push_back({target});
    }
    std::vector<std::vector<std::int32_t>> commanded;
    const std::size_t index = static_cast<std::size_t>(&actuator - rig.actuators.data());
    for (const MotionTick& tick : drive.motion)
      commanded.push_back({maestro_quarter_us(actuator, tick.positions[index])});
    check_matching(check, actuator.name, device, commanded, expect.estop || expect.watchdog,
                   resumed_at(drive, expect));
    if ((expect.estop || expect.watchdog) && found->second.back() != 0)
      check.fail(actuator.name + ": the last target is " + std::to_string(found->second.back()) +
                 ", not 0 (pulses off)");
  }
  if (expect.estop || expect.watchdog) check.note("every channel ended with target 0 (pulses off)");
  if (expect.reconnect &&
      std::find(dev.events.begin(), dev.events.end(), "unbind") == dev.events.end())
    check.fail("the gadget never saw its function unbound");
}
#else
void check_maestro(Checker& check, const RigConfig&, const DriveLog&, const DeviceLog&,
                   const Expectations&) {
  check.fail("built without the usb backend (MOCAP_RIG_USB=OFF)");
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Checks a USB servo device's log against a mocap-rig-drive or mocapd run"};
  std::string rig_file, drive_file, command_file, device_file, name = "run", kind = "hid";
  Expectations expect;
  double start_offset = 0.0;
  app.add_option("--rig", rig_file, "Rig file (TOML)")->required()->check(CLI::ExistingFile);
  auto* drive_option = app.add_option("--drive-log", drive_file, "mocap-rig-drive --log output");
  auto* command_option =
      app.add_option("--command-log", command_file,
                     "mocapd's [rig] command_log instead of a drive log (replayed first)");
  drive_option->excludes(command_option);
  app.add_option("--device-log", device_file, "The device's log")->required();
  app.add_option("--kind", kind, "hid (uhid board) or maestro (gadget)")
      ->check(CLI::IsMember({"hid", "maestro"}));
  app.add_option("--name", name, "Name used in messages");
  app.add_flag("--expect-estop", expect.estop, "The run ended in an e-stop");
  app.add_flag("--expect-watchdog", expect.watchdog, "The run ended in a watchdog trip");
  app.add_flag("--expect-reconnect", expect.reconnect, "The device was unplugged and replugged");
  auto* offset = app.add_option("--start-offset", start_offset,
                                "The device's servos started this far from home");
  double start_position = 0.0;
  auto* position = app.add_option("--start-position", start_position,
                                  "The device's servos all started at this position");
  CLI11_PARSE(app, argc, argv);
  if (*offset) expect.start_offset = start_offset;
  if (*position) expect.start_position = start_position;
  if (!*drive_option && !*command_option) {
    std::fprintf(stderr, "mocap-vm-usb-check: --drive-log or --command-log is required\n");
    return 2;
  }
  try {
    const RigConfig rig = load_rig_file(rig_file);
    Checker check(name);
    DriveLog drive;
    if (*command_option) {
      // mocapd: its commands must be the envelope's answer to the logged clip values, and the
      // run must show what every mocapd run shows (e-stop, real motion, unplug handling).
      const mocap::vm::CommandLog commands = mocap::vm::read_command_log(command_file);
      std::vector<std::string> problems = mocap::vm::replay_command_log(rig, commands);
      const mocap::vm::Session session =
          mocap::vm::check_session(rig, commands, expect.reconnect, 20.0, problems);
      for (const std::string& problem : problems) check.fail(problem);
      if (problems.empty())
        check.note("mocapd's commands are the envelope replay of the logged clip; " +
                   rig.actuators.front().name + " spans " + mocap::vm::fmt(session.lowest) +
                   " .. " + mocap::vm::fmt(session.highest));
      drive = drive_log_from(commands);
    } else {
      drive = read_drive_log(drive_file);
    }
    const DeviceLog device = read_device_log(device_file, kind == "hid");
    check_common(check, rig, drive, expect);
    if (kind == "hid")
      check_hid(check, rig, drive, device, expect);
    else
      check_maestro(check, rig, drive, device, expect);
    if (check.failures() > 0) {
      std::printf("usb-check: %s: %d problem(s)\n", name.c_str(), check.failures());
      return 1;
    }
    std::printf("usb-check: %s: OK\n", name.c_str());
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "mocap-vm-usb-check: %s\n", error.what());
    return 2;
  }
}
