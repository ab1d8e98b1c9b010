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

#include "envelope_replay.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/setpoint_encoding.hpp"

namespace {

using namespace mocap::rig;
using mocap::vm::fmt;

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

struct Checker {
  std::vector<std::string> failures;
  void expect(bool ok, const std::string& what) {
    if (!ok) failures.push_back(what);
  }
};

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
    const mocap::vm::CommandLog log = mocap::vm::read_command_log(command_log_file);
    const BoardLog board = read_board_log(board_log_file);
    Checker check;
    check.failures = mocap::vm::replay_command_log(config, log);
    const mocap::vm::Session session =
        mocap::vm::check_session(config, log, expect_replug, 20.0, check.failures);

    // Motion commands in order, as the counts the board must decode.
    std::vector<std::vector<long>> commanded;
    for (const mocap::vm::CommandEvent& event : log.events) {
      if (event.kind != "tick" || event.command != "motion") continue;
      std::vector<long> counts;
      for (std::size_t i = 0; i < event.values.size(); ++i)
        counts.push_back(counts_position(config.actuators[i], event.values[i]));
      commanded.push_back(std::move(counts));
    }
    const std::vector<double>& motion_t = session.motion_t;
    const std::optional<double>& rearmed_at = session.rearmed_at;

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
      check.expect(first_matched_after_rearm > plugged,
                   "no commanded report reached the board after the replug");
    }
    for (const std::string& failure : check.failures)
      std::printf("daemon-hid-check: %s: FAIL: %s\n", name.c_str(), failure.c_str());
    if (!check.failures.empty()) return 1;
    std::printf("daemon-hid-check: %s: PASS (%zu reports, %zu of %zu setpoints, hip %s..%s)\n",
                name.c_str(), board.outs.size(), matched, commanded.size(),
                fmt(session.lowest).c_str(), fmt(session.highest).c_str());
    return 0;
  } catch (const std::exception& error) {
    std::printf("daemon-hid-check: %s: FAIL: %s\n", name.c_str(), error.what());
    return 1;
  }
}
