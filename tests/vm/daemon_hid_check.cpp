// mocap-vm-daemon-hid-check: checks what a uhid servo board (mocap-rig-sim --uhid log: "out T
// slot0 slot1 ...", "unplugged", "plugged", "timeout") received while mocapd drove it, against
// mocapd's rig command log and the rig file. Asserts: replaying the logged channel values
// through ChannelMapping and a fresh SafetyEnvelope gives exactly the logged commands (the rig
// follows the mapped clip motion within the envelope); every slot the board decoded lies inside
// its actuator's limits and the board's reports are, in order, the commanded setpoints (none
// invented, >= 90 % present); the commands really move; an unplug disarmed the rig, it was
// re-armed from read-back positions after the replug and the board got motion again; the
// e-stop ended the motion and the board let go (timeout after its last report).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "mocap/rig/channel_mapping.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace {

using namespace mocap::rig;

struct Event {
  std::string kind;  // pose, tick, envelope-*, lost, reconnected
  double t = 0.0;
  std::string command;         // tick
  double dt = 0.0;             // tick
  std::vector<double> values;  // pose: channels; tick: positions; envelope-arm: positions
};

struct CommandLog {
  std::vector<std::string> channels;
  std::vector<Event> events;
};

CommandLog read_command_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the command log " + path);
  CommandLog log;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    Event event;
    words >> event.kind;
    if (event.kind == "channels") {
      std::string name;
      while (words >> name) log.channels.push_back(name);
      continue;
    }
    if (event.kind != "pose" && event.kind != "tick" && !event.kind.starts_with("envelope-") &&
        event.kind != "lost" && event.kind != "reconnected")
      continue;
    words >> event.t;
    if (event.kind == "pose") {
      double clip_time = 0;
      words >> clip_time;
    }
    if (event.kind == "tick") words >> event.command >> event.dt;
    std::string text;
    std::vector<double> numbers;
    while (words >> text) numbers.push_back(text == "nan" ? NAN : std::stod(text));
    if (event.kind == "tick")
      for (std::size_t i = 0; i < numbers.size(); i += 2) event.values.push_back(numbers[i]);
    else
      event.values = numbers;
    log.events.push_back(std::move(event));
  }
  return log;
}

struct BoardOut {
  std::size_t line = 0;
  std::vector<long> slots;
};

struct BoardLog {
  std::vector<BoardOut> outs;
  std::vector<std::pair<std::string, std::size_t>> marks;  // unplugged/plugged/timeout, line
};

BoardLog read_board_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the board log " + path);
  BoardLog log;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    std::istringstream words(line);
    std::string kind;
    double t = 0;
    words >> kind >> t;
    if (kind == "out") {
      BoardOut out{number, {}};
      long value = 0;
      while (words >> value) out.slots.push_back(value);
      log.outs.push_back(std::move(out));
    } else if (kind == "unplugged" || kind == "plugged" || kind == "timeout") {
      log.marks.emplace_back(kind, number);
    }
  }
  return log;
}

std::string fmt(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

struct Checker {
  std::vector<std::string> failures;
  void expect(bool ok, const std::string& what) {
    if (!ok) failures.push_back(what);
  }
};

void check_replay(const RigConfig& config, const CommandLog& log, Checker& check) {
  const ChannelMapping mapping(config, log.channels);
  SafetyEnvelope envelope(config);
  std::size_t compared = 0, reported = 0;
  static const char* const kNames[] = {"none", "motion", "disable", "estop"};
  for (const Event& event : log.events) {
    if (event.kind == "envelope-arm") {
      std::vector<std::optional<double>> positions;
      for (double p : event.values)
        positions.push_back(std::isnan(p) ? std::nullopt : std::optional<double>(p));
      check.expect(envelope.arm(positions), "replay: the envelope refused the logged arm");
    } else if (event.kind == "envelope-disarm") {
      envelope.disarm();
    } else if (event.kind == "envelope-estop") {
      envelope.estop();
    } else if (event.kind == "envelope-reset") {
      envelope.reset_estop();
    } else if (event.kind == "pose") {
      envelope.submit_pose(mapping.combine(event.values));
    } else if (event.kind == "tick") {
      const EnvelopeOutput out = envelope.tick(event.dt);
      bool same = event.command == kNames[static_cast<int>(out.command)] &&
                  event.values.size() == out.setpoints.size();
      for (std::size_t i = 0; same && i < out.setpoints.size(); ++i)
        same = std::abs(event.values[i] - out.setpoints[i].position) <=
               1e-9 * (1.0 + std::abs(out.setpoints[i].position));
      ++compared;
      if (!same && reported++ < 3)
        check.expect(false, "replay: tick at t=" + fmt(event.t) + ": mocapd commanded " +
                                event.command + ", the envelope replay gives " +
                                kNames[static_cast<int>(out.command)]);
    }
  }
  check.expect(compared > 10, "replay: only " + std::to_string(compared) + " ticks logged");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Checks a uhid board log against mocapd's rig command log"};
  std::string rig_file, command_log_file, board_log_file, name = "run";
  bool expect_replug = false;
  app.add_option("--rig", rig_file, "Rig file")->required()->check(CLI::ExistingFile);
  app.add_option("--command-log", command_log_file, "mocapd [rig] command_log")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--board-log", board_log_file, "mocap-rig-sim --uhid --log output")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--name", name, "Name printed with the verdict");
  app.add_flag("--expect-replug", expect_replug, "The board was unplugged and plugged back");
  CLI11_PARSE(app, argc, argv);
  try {
    const RigConfig config = load_rig_file(rig_file);
    const CommandLog log = read_command_log(command_log_file);
    const BoardLog board = read_board_log(board_log_file);
    Checker check;
    check_replay(config, log, check);

    // Motion commands in order, as the counts the board must decode.
    std::vector<std::vector<long>> commanded;
    std::vector<double> motion_t;
    std::optional<double> estop_at, lost_at, reconnected_at, rearmed_at;
    double lowest = INFINITY, highest = -INFINITY;
    std::size_t motion_after_estop = 0;
    for (const Event& event : log.events) {
      if (event.kind == "envelope-estop" && !estop_at) estop_at = event.t;
      if (event.kind == "lost" && !lost_at) lost_at = event.t;
      if (event.kind == "reconnected" && lost_at && !reconnected_at) reconnected_at = event.t;
      if (event.kind == "envelope-arm" && reconnected_at && !rearmed_at) {
        rearmed_at = event.t;
        for (std::size_t i = 0; i < event.values.size(); ++i)
          check.expect(!std::isnan(event.values[i]),
                       "re-arm after the replug: actuator '" + config.actuators[i].name +
                           "' had no read-back position (soft start must begin there)");
      }
      if (event.kind != "tick" || event.command != "motion") continue;
      if (estop_at) ++motion_after_estop;
      std::vector<long> counts;
      for (std::size_t i = 0; i < event.values.size(); ++i)
        counts.push_back(counts_position(config.actuators[i], event.values[i]));
      lowest = std::min(lowest, event.values[0]);
      highest = std::max(highest, event.values[0]);
      commanded.push_back(std::move(counts));
      motion_t.push_back(event.t);
    }
    check.expect(estop_at.has_value(), "no e-stop in the command log");
    check.expect(motion_after_estop == 0,
                 std::to_string(motion_after_estop) + " motion ticks after the e-stop");
    check.expect(highest - lowest > 20.0, "actuator '" + config.actuators[0].name +
                                              "' barely moved (" + fmt(lowest) + " .. " +
                                              fmt(highest) + "): it does not follow the run");

    // Every report inside the limits and matching the commands, in order.
    std::size_t next = 0, matched = 0, invented = 0, outside = 0;
    std::size_t last_matched_line = 0, first_matched_after_rearm = 0;
    for (const BoardOut& out : board.outs) {
      for (std::size_t a = 0; a < config.actuators.size(); ++a) {
        const ActuatorConfig& actuator = config.actuators[a];
        const auto slot = static_cast<std::size_t>(actuator.address);
        const long value = slot < out.slots.size() ? out.slots[slot] : -1;
        if (value < actuator.min_position || value > actuator.max_position) {
          if (outside++ < 3)
            check.expect(false, "board line " + std::to_string(out.line) + ": '" + actuator.name +
                                    "' = " + std::to_string(value) + " is outside [" +
                                    fmt(actuator.min_position) + ", " + fmt(actuator.max_position) +
                                    "]");
        }
      }
      std::size_t found = next;
      const auto same = [&](std::size_t k) {
        for (std::size_t a = 0; a < config.actuators.size(); ++a)
          if (out.slots.at(static_cast<std::size_t>(config.actuators[a].address)) !=
              commanded[k][a])
            return false;
        return true;
      };
      while (found < commanded.size() && !same(found)) ++found;
      if (found == commanded.size()) {
        if (invented++ < 3)
          check.expect(false, "board line " + std::to_string(out.line) +
                                  ": not a commanded setpoint (in order)");
        continue;
      }
      ++matched;
      last_matched_line = out.line;
      if (rearmed_at && motion_t[found] > *rearmed_at && first_matched_after_rearm == 0)
        first_matched_after_rearm = out.line;
      next = found + 1;
    }
    check.expect(matched * 10 >= commanded.size() * 9,
                 "the board decoded " + std::to_string(matched) + " of " +
                     std::to_string(commanded.size()) + " commanded setpoints");
    const auto mark_after = [&](const std::string& kind, std::size_t line) {
      for (const auto& [what, at] : board.marks)
        if (what == kind && at > line) return at;
      return std::size_t{0};
    };
    check.expect(mark_after("timeout", last_matched_line) != 0,
                 "the board did not time out after its last report (the stop did not reach it)");
    if (expect_replug) {
      const std::size_t unplugged = mark_after("unplugged", 0);
      const std::size_t plugged = unplugged ? mark_after("plugged", unplugged) : 0;
      check.expect(unplugged != 0 && plugged != 0, "the board log shows no unplug + replug");
      check.expect(lost_at.has_value(), "mocapd did not log the unplug");
      check.expect(reconnected_at.has_value(), "mocapd did not log the reconnect");
      check.expect(rearmed_at.has_value(), "the rig was not armed again after the replug");
      // Between the loss and the re-arm the rig was disarmed: no motion at all.
      if (lost_at && rearmed_at)
        for (double t : motion_t)
          if (t > *lost_at + 0.02 && t < *rearmed_at) {
            check.expect(false, "motion at t=" + fmt(t) + " between the unplug and the re-arm");
            break;
          }
      check.expect(first_matched_after_rearm > plugged,
                   "no commanded report reached the board after the replug");
    }
    for (const std::string& failure : check.failures)
      std::printf("daemon-hid-check: %s: FAIL: %s\n", name.c_str(), failure.c_str());
    if (!check.failures.empty()) return 1;
    std::printf("daemon-hid-check: %s: PASS (%zu reports, %zu of %zu setpoints, hip %s..%s)\n",
                name.c_str(), board.outs.size(), matched, commanded.size(), fmt(lowest).c_str(),
                fmt(highest).c_str());
    return 0;
  } catch (const std::exception& error) {
    std::printf("daemon-hid-check: %s: FAIL: %s\n", name.c_str(), error.what());
    return 1;
  }
}
