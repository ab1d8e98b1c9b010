// Shared data: mocapd driving the CMU kick 10_01 in loop mode onto a simulated rig (issue #25:
// "driven onto a rig ... like any other loop"). 10_01's cycle closes through a synthesised
// transition; the rig plays it endlessly through its seams. Checked from the command log:
// the rig is fed the loop QUERY serves at the logged loop times, through at least two seams;
// the envelope keeps tracking (no hold, no fault) and its setpoints follow the kick in every
// cycle; and no setpoint step at a seam is larger than the steps inside the cycles.
// Skipped when the shared data directory is absent.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "mocap/rig/command_log.hpp"
#include "rig_daemon_fixture.hpp"
#include "shared_data.hpp"

namespace mocap::test {
namespace {

namespace command_log = rig::command_log;
using protocol::RigCommand;
using protocol::RigState;

// Hips and knees of both legs, limits wide enough for the kick (the recording's joints move
// at most ~720 deg/s), so the envelope follows rather than shapes it.
constexpr const char* kKickRig = R"(
[rig]
name = "kick-legs"
update_rate_hz = 200.0
watchdog_periods = 20
watchdog_action = "home"

[transports.sim]
kind = "sim"
)";

struct Joint {
  const char* actuator;
  const char* channel;
  double min, max;
};
constexpr Joint kJoints[] = {{"left_hip", "lfemur.rx", -100.0, 60.0},
                             {"left_knee", "ltibia.rx", 0.0, 150.0},
                             {"right_hip", "rfemur.rx", -100.0, 60.0},
                             {"right_knee", "rtibia.rx", 0.0, 150.0}};
constexpr std::size_t kRightHip = 2;

std::string kick_rig_file() {
  std::string text = kKickRig;
  for (std::size_t i = 0; i < std::size(kJoints); ++i) {
    const Joint& j = kJoints[i];
    text += "\n[[actuators]]\nname = \"" + std::string(j.actuator) + "\"\nsource = \"" + j.channel +
            "\"\ntransport = \"sim\"\naddress = " + std::to_string(i) +
            "\nprotocol = \"sim\"\nunits = \"deg\"\nmin_position = " + std::to_string(j.min) +
            "\nmax_position = " + std::to_string(j.max) +
            "\nmax_velocity = 1500.0\nmax_acceleration = 200000.0\nhome_position = 20.0\n";
  }
  return text;
}

struct LoggedPose {
  double loop_time;
  std::vector<double> channels;   // the clip's channels the rig reads, at loop_time
  std::vector<double> setpoints;  // the envelope's positions on the tick that followed
};

class LoopSharedRig : public RigDaemonTest {
 protected:
  void SetUp() override {
    MOCAP_REQUIRE_SHARED_DATA();
    rig_dir_ = make_temp_dir();
    std::ofstream(rig_dir_ / "kick_rig.toml") << kick_rig_file();
    start("[server]\n" + token_line() + "[[clip]]\nname = \"kick\"\nskeleton = \"" +
          shared_mocap("cmu_10/10.asf").string() + "\"\nmotion = \"" +
          shared_mocap("cmu_10/10_01.amc").string() + "\"\nloop = \"auto\"\n" + "[rig]\nfile = \"" +
          (rig_dir_ / "kick_rig.toml").string() +
          "\"\nclip = \"kick\"\nmode = \"loop\"\ncommand_log = \"rig.log\"\n");
    const auto listed = call(protocol::ListClips{});
    ASSERT_TRUE(std::holds_alternative<protocol::Clips>(listed.body)) << describe(listed);
    const protocol::ClipInfo& info = std::get<protocol::Clips>(listed.body).clips.at(0);
    ASSERT_TRUE(info.loop.has_loop);
    period_ = info.loop.period_s;
    transition_s_ = info.loop.transition_s;
  }
  void TearDown() override {
    RigDaemonTest::TearDown();
    std::error_code ignored;
    if (!rig_dir_.empty()) std::filesystem::remove_all(rig_dir_, ignored);
  }

  // Pose lines with the setpoints of the motion tick after each, up to the disarm; any other
  // tick or envelope state while playing (hold, fault, home) fails the test.
  std::vector<LoggedPose> logged_poses() {
    std::vector<LoggedPose> poses;
    bool tracking = false;
    for (const std::string& text : command_log_lines()) {
      const command_log::Line line = command_log::parse(text);
      if (line.kind == command_log::Kind::envelope_disarm) break;
      if (line.kind == command_log::Kind::pose) {
        poses.push_back({line.number, line.values, {}});
      } else if (line.kind == command_log::Kind::state) {
        if (line.words.at(0) == "tracking")
          tracking = true;
        else if (tracking)
          ADD_FAILURE() << "the envelope left tracking: " << text;
      } else if (line.kind == command_log::Kind::tick && !poses.empty()) {
        if (line.words.at(0) == "motion") {
          if (poses.back().setpoints.empty())
            poses.back().setpoints = command_log::tick_positions(line);
        } else if (tracking) {
          ADD_FAILURE() << "a tick other than motion while tracking: " << text;
        }
      }
    }
    while (!poses.empty() && poses.back().setpoints.empty()) poses.pop_back();
    EXPECT_TRUE(tracking) << "the envelope never tracked";
    return poses;
  }

  std::filesystem::path rig_dir_;
  double period_ = 0.0;
  double transition_s_ = 0.0;
};

TEST_F(LoopSharedRig, TheRigPlaysTheKickLoopThroughItsSeams) {
  ASSERT_GT(transition_s_, 0.0) << "10_01 should close through a synthesised transition";
  ASSERT_EQ(status_of(control(RigCommand::arm), RigCommand::arm), RigState::armed);
  ASSERT_EQ(status_of(control(RigCommand::start), RigCommand::start), RigState::running);
  ASSERT_TRUE(wait_for_stat("rig.envelope_state", "tracking"));
  // Two seams and a little more, at the recording's speed (polled: a loaded host's rig thread
  // may run late).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::stod(stats()["rig.playback_time_s"]) < 2.0 * period_ + 0.3 &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(stats()["rig.state"], "running");
  ASSERT_EQ(status_of(control(RigCommand::disarm), RigCommand::disarm), RigState::disarmed);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));

  // Pose lines carry the channels the rig reads in the clip's order, the actuators' order here.
  std::string channels_line;
  for (const std::string& text : command_log_lines())
    if (command_log::parse(text).kind == command_log::Kind::channels) channels_line = text;
  ASSERT_EQ(channels_line, "channels lfemur.rx ltibia.rx rfemur.rx rtibia.rx");
  const std::vector<LoggedPose> poses = logged_poses();
  ASSERT_GT(poses.size(), 200u);
  ASSERT_GT(poses.back().loop_time, 2.0 * period_) << "the rig did not reach the second seam";
  for (std::size_t i = 1; i < poses.size(); ++i)
    ASSERT_GE(poses[i].loop_time, poses[i - 1].loop_time) << "loop time went back at pose " << i;

  // The rig reads the loop QUERY serves: the four channels at the logged loop times, 40 of
  // them spread over the run and every pose within 20 ms of a seam.
  protocol::Query query;
  query.clip = "kick";
  query.mode = protocol::QueryMode::loop;
  query.kind = protocol::PoseKind::dof_values;
  std::vector<std::size_t> picked;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double phase = std::fmod(poses[i].loop_time, period_);
    const bool near_seam = phase < 0.02 || period_ - phase < 0.02;
    if (near_seam || i % (poses.size() / 40) == 0) picked.push_back(i);
  }
  ASSERT_GT(picked.size(), 45u);
  for (const std::size_t i : picked) query.times.push_back(poses[i].loop_time);
  // The rig's channels are rx of these bones, the first DOF of each (SKELETON gives indices).
  const auto skeleton_reply = call(protocol::GetSkeleton{"kick"});
  ASSERT_TRUE(std::holds_alternative<protocol::Skeleton>(skeleton_reply.body))
      << describe(skeleton_reply);
  const auto& bones = std::get<protocol::Skeleton>(skeleton_reply.body).bones;
  for (const Joint& joint : kJoints) {
    const std::string bone =
        std::string(joint.channel).substr(0, std::string(joint.channel).find('.'));
    const auto found = std::find_if(bones.begin(), bones.end(),
                                    [&](const protocol::Bone& b) { return b.name == bone; });
    ASSERT_NE(found, bones.end()) << bone;
    ASSERT_EQ(found->dofs.at(0), protocol::Dof::rx) << bone;
    query.bones.push_back(static_cast<std::uint16_t>(found - bones.begin()));
  }
  const protocol::Message reply = call(query);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body)) << describe(reply);
  const auto& answer = std::get<protocol::Poses>(reply.body);
  const std::size_t per_pose = answer.layout.values_per_pose();
  ASSERT_EQ(answer.values.size(), per_pose * picked.size());
  for (std::size_t k = 0; k < picked.size(); ++k) {
    std::size_t offset = k * per_pose;
    for (std::size_t a = 0; a < std::size(kJoints); ++a) {
      ASSERT_DOUBLE_EQ(poses[picked[k]].channels.at(a), answer.values[offset])
          << kJoints[a].channel << " at loop time " << query.times[k];
      offset += answer.layout.values_per_bone.at(a);
    }
  }

  // The setpoints follow the kick every cycle: the kicking (right) hip flexes to within 10 %
  // of the recording's deepest flexion of the loop in each complete cycle.
  double deepest_fed = 0.0;
  for (const LoggedPose& pose : poses)
    deepest_fed = std::min(deepest_fed, pose.channels[kRightHip]);
  ASSERT_LT(deepest_fed, -30.0) << "the kick flexes the right hip past 30 degrees";
  const auto cycles = static_cast<std::size_t>(poses.back().loop_time / period_);
  ASSERT_GE(cycles, 2u);
  for (std::size_t cycle = 0; cycle < cycles; ++cycle) {
    double deepest = 0.0;
    for (const LoggedPose& pose : poses)
      if (static_cast<std::size_t>(pose.loop_time / period_) == cycle)
        deepest = std::min(deepest, pose.setpoints[kRightHip]);
    std::printf("cycle %zu: right hip setpoint reaches %.1f deg (loop fed %.1f)\n", cycle, deepest,
                deepest_fed);
    EXPECT_LE(deepest, 0.9 * deepest_fed) << "no kick on the rig in cycle " << cycle;
  }

  // At the seams the rig is fed no larger a step than inside the cycles, and the envelope
  // follows it there no further behind than elsewhere (its setpoints, limited, would spread a
  // jump over several ticks; the fed channels would show it).
  struct Largest {
    double fed_step = 0.0, lag = 0.0;
  } inside, at_seam;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    if (poses[i].loop_time < 0.5) continue;  // the soft start from home, before tracking
    const bool crosses =
        std::floor(poses[i].loop_time / period_) != std::floor(poses[i - 1].loop_time / period_);
    Largest& largest = crosses ? at_seam : inside;
    for (std::size_t a = 0; a < std::size(kJoints); ++a) {
      largest.fed_step =
          std::max(largest.fed_step, std::abs(poses[i].channels[a] - poses[i - 1].channels[a]));
      largest.lag = std::max(largest.lag, std::abs(poses[i].setpoints[a] - poses[i].channels[a]));
    }
  }
  std::printf(
      "largest fed step: %.2f deg at a seam, %.2f deg inside the cycles; envelope lag %.2f / "
      "%.2f deg\n",
      at_seam.fed_step, inside.fed_step, at_seam.lag, inside.lag);
  EXPECT_GT(at_seam.fed_step, 0.0);
  EXPECT_LE(at_seam.fed_step, inside.fed_step);
  EXPECT_LE(at_seam.lag, inside.lag);
}

}  // namespace
}  // namespace mocap::test
