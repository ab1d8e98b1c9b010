// mocapd's rig command log (`[rig] command_log`) for the VM checkers: reading it, replaying it
// through ChannelMapping and a fresh SafetyEnvelope (every logged command must be the replay's),
// and the checks every mocapd run shares whatever the device: the e-stop ends the motion, the
// rig really moves, and an unplug disarms it until it is re-armed from read-back positions.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/rig/channel_mapping.hpp"
#include "mocap/rig/command_log.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/safety_envelope.hpp"

namespace mocap::vm {

inline std::string fmt(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

// Calls on_line(kind, rest) for every line of a log file, kind being its first word.
inline void for_each_log_line(
    const std::string& path, const std::string& what,
    const std::function<void(const std::string& kind, std::istringstream& rest)>& on_line) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the " + what + " " + path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string kind;
    words >> kind;
    on_line(kind, words);
  }
}

struct CommandEvent {
  std::string kind;  // pose, tick, envelope-*, lost, reconnected, state, poses-stopped
  double t = 0.0;
  std::string command;         // tick: none/motion/disable/estop; state: the new state
  double dt = 0.0;             // tick
  std::vector<double> values;  // pose: channels; tick: positions; envelope-arm: nan = unknown
};

struct CommandLog {
  double rate_hz = 0.0;
  std::vector<std::string> channels;
  std::vector<CommandEvent> events;
};

// Read through the one definition of the line format (mocap/rig/command_log.hpp): a line that
// does not follow it is an error naming its line number; clip and client-lost lines are not
// used by the checks.
inline CommandLog read_command_log(const std::string& path) {
  namespace format = rig::command_log;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the command log " + path);
  CommandLog log;
  std::string text;
  for (int number = 1; std::getline(in, text); ++number) {
    format::Line line;
    try {
      line = format::parse(text);
    } catch (const std::invalid_argument& error) {
      throw std::runtime_error(path + ":" + std::to_string(number) + ": " + error.what());
    }
    switch (line.kind) {
      case format::Kind::rig:
        log.rate_hz = line.number;
        break;
      case format::Kind::channels:
        log.channels.insert(log.channels.end(), line.words.begin(), line.words.end());
        break;
      case format::Kind::clip:
      case format::Kind::client_lost:
        break;
      default: {
        CommandEvent event{std::string(format::kind_name(line.kind)), line.t, {}, 0.0, {}};
        if (line.kind == format::Kind::tick) {
          event.command = line.words.at(0);
          event.dt = line.number;
          event.values = format::tick_positions(line);
        } else if (line.kind == format::Kind::state) {
          event.command = line.words.at(0);
        } else {
          event.values = line.values;  // pose: channel values; envelope-arm: positions
        }
        log.events.push_back(std::move(event));
      }
    }
  }
  return log;
}

// The logged channel values, mapped and fed to a fresh envelope with the logged arm positions,
// events and dts, must give exactly the logged commands. Returns the problems found.
inline std::vector<std::string> replay_command_log(const rig::RigConfig& config,
                                                   const CommandLog& log) {
  const rig::ChannelMapping mapping(config, log.channels);
  rig::SafetyEnvelope envelope(config);
  std::vector<std::string> problems;
  std::size_t compared = 0, reported = 0;
  static const char* const kNames[] = {"none", "motion", "disable", "estop"};
  for (const CommandEvent& event : log.events) {
    if (event.kind == "envelope-arm") {
      std::vector<std::optional<double>> positions;
      for (double p : event.values)
        positions.push_back(std::isnan(p) ? std::nullopt : std::optional<double>(p));
      if (!envelope.arm(positions))
        problems.push_back("replay: the envelope refused the logged arm");
    } else if (event.kind == "envelope-disarm") {
      envelope.disarm();
    } else if (event.kind == "envelope-estop") {
      envelope.estop();
    } else if (event.kind == "envelope-reset") {
      envelope.reset_estop();
    } else if (event.kind == "pose") {
      envelope.submit_pose(mapping.combine(event.values));
    } else if (event.kind == "tick") {
      const rig::EnvelopeOutput out = envelope.tick(event.dt);
      const char* replayed = kNames[static_cast<int>(out.command)];
      bool same = event.command == replayed && event.values.size() == out.setpoints.size();
      for (std::size_t i = 0; same && i < out.setpoints.size(); ++i)
        same = std::abs(event.values[i] - out.setpoints[i].position) <=
               1e-9 * (1.0 + std::abs(out.setpoints[i].position));
      ++compared;
      if (!same && reported++ < 3)
        problems.push_back("replay: tick at t=" + fmt(event.t) + ": mocapd commanded " +
                           event.command +
                           (event.values.empty() ? "" : " " + fmt(event.values[0])) +
                           ", the envelope replay gives " + replayed +
                           (out.setpoints.empty() ? "" : " " + fmt(out.setpoints[0].position)));
    }
  }
  if (compared <= 10)
    problems.push_back("replay: only " + std::to_string(compared) + " ticks logged");
  return problems;
}

// What one mocapd run did, as the device checks need it.
struct Session {
  std::optional<double> estop_at, lost_at, reconnected_at, rearmed_at;
  std::vector<double> motion_t;                   // time of every motion tick, in order
  double lowest = INFINITY, highest = -INFINITY;  // the first actuator's commands
};

// Checks every mocapd run shares: an e-stop ended the motion, the first actuator moved more
// than `min_span` (it follows the clip, not a hold), and with `expect_replug` the loss and the
// reconnect were logged, nothing moved between the loss and the re-arm, and the re-arm started
// from positions read back from the device.
inline Session check_session(const rig::RigConfig& config, const CommandLog& log,
                             bool expect_replug, double min_span,
                             std::vector<std::string>& problems) {
  Session s;
  std::size_t motion_after_estop = 0;
  for (const CommandEvent& event : log.events) {
    if (event.kind == "envelope-estop" && !s.estop_at) s.estop_at = event.t;
    if (event.kind == "lost" && !s.lost_at) s.lost_at = event.t;
    if (event.kind == "reconnected" && s.lost_at && !s.reconnected_at) s.reconnected_at = event.t;
    if (event.kind == "envelope-arm" && s.reconnected_at && !s.rearmed_at) {
      s.rearmed_at = event.t;
      for (std::size_t i = 0; i < event.values.size(); ++i)
        if (std::isnan(event.values[i]))
          problems.push_back("re-arm after the replug: actuator '" + config.actuators[i].name +
                             "' had no read-back position (soft start must begin there)");
    }
    if (event.kind != "tick" || event.command != "motion" || event.values.empty()) continue;
    if (s.estop_at) ++motion_after_estop;
    s.lowest = std::min(s.lowest, event.values[0]);
    s.highest = std::max(s.highest, event.values[0]);
    s.motion_t.push_back(event.t);
  }
  if (!s.estop_at) problems.push_back("no e-stop in the command log");
  if (motion_after_estop > 0)
    problems.push_back(std::to_string(motion_after_estop) + " motion ticks after the e-stop");
  if (!(s.highest - s.lowest > min_span))
    problems.push_back("actuator '" + config.actuators[0].name + "' barely moved (" +
                       fmt(s.lowest) + " .. " + fmt(s.highest) + "): it does not follow the run");
  if (expect_replug) {
    if (!s.lost_at) problems.push_back("mocapd did not log the unplug");
    if (!s.reconnected_at) problems.push_back("mocapd did not log the reconnect");
    if (!s.rearmed_at) problems.push_back("the rig was not armed again after the replug");
    // Between the loss and the re-arm the rig was disarmed: no motion at all.
    if (s.lost_at && s.rearmed_at)
      for (double t : s.motion_t)
        if (t > *s.lost_at + 0.02 && t < *s.rearmed_at) {
          problems.push_back("motion at t=" + fmt(t) + " between the unplug and the re-arm");
          break;
        }
  }
  return s;
}

}  // namespace mocap::vm
