// RIG_PLAYBACK on the real mocapd process (sim backend): choosing the clip, mode, speed and
// loop the rig plays, the errors that name the field, and the command log showing the rig
// following the chosen clip at the chosen speed.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <thread>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"
#include "mocap/rig/command_log.hpp"
#include "rig_daemon_fixture.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;
using protocol::QueryMode;
using protocol::RigCommand;
using protocol::RigState;
namespace command_log = rig::command_log;

constexpr const char* kToken = kRigToken;

// The shared rig, with clips run (looped) and walk (loop off) from synthetic gait files.
class DaemonRigPlayback : public RigDaemonTest {
 protected:
  void SetUp() override {
    const std::filesystem::path clips = make_temp_dir();
    clips_ = clips;
    const motion::AsfSkeleton skeleton = motion::make_synthetic_skeleton();
    std::ofstream(clips / "synth.asf") << motion::write_asf(skeleton);
    for (const motion::SynthKind kind : {motion::SynthKind::run, motion::SynthKind::walk}) {
      const double seconds = 2.0 * motion::synth_stride_seconds(kind);
      std::ofstream(clips / (std::string(motion::synth_kind_name(kind)) + ".amc"))
          << motion::write_amc(motion::make_synthetic_motion(skeleton, kind, seconds, 120.0),
                               skeleton);
    }
    const std::string asf = (clips / "synth.asf").string();
    start("[server]\n" + token_line() +  //
          "[[clip]]\nname = \"run\"\nskeleton = \"" + asf + "\"\nmotion = \"" +
          (clips / "run.amc").string() + "\"\n" +  //
          "[[clip]]\nname = \"walk\"\nskeleton = \"" + asf + "\"\nmotion = \"" +
          (clips / "walk.amc").string() + "\"\nloop = \"off\"\n" +  //
          "[rig]\n" + rig_file_line() + "clip = \"run\"\ncommand_log = \"rig.log\"\n");
  }
  void TearDown() override {
    RigDaemonTest::TearDown();
    std::error_code ignored;
    std::filesystem::remove_all(clips_, ignored);
  }

  protocol::Message select(const std::string& clip, QueryMode mode, double speed, bool loop,
                           const std::string& token = kToken) {
    return call(protocol::RigPlayback{token, clip, mode, speed, loop});
  }
  RigState control_state(RigCommand command) { return status_of(control(command), command); }

  std::filesystem::path clips_;
};

TEST_F(DaemonRigPlayback, AdvertisedAndVisibleInStats) {
  const auto& caps = welcome_.capabilities;
  EXPECT_NE(std::find(caps.begin(), caps.end(), "rig-playback"), caps.end());
  auto s = stats();
  EXPECT_EQ(s["rig.clip"], "run");
  EXPECT_EQ(s["rig.mode"], "raw");
  EXPECT_EQ(status_of(select("walk", QueryMode::fit, 0.5, false), RigCommand::select),
            RigState::disarmed);
  s = stats();
  EXPECT_EQ(s["rig.clip"], "walk");
  EXPECT_EQ(s["rig.mode"], "fit");
  EXPECT_EQ(s["rig.speed"], "0.5");
  EXPECT_EQ(s["rig.loop"], "0");
  EXPECT_EQ(s["rig.playback_time_s"], "0.000000");
  // Without loop a seek past the end of the new clip is refused; the old clip looped.
  const protocol::Error past = error_of(call(protocol::RigControl{kToken, RigCommand::seek, 50}));
  EXPECT_EQ(past.code, ErrorCode::invalid_argument);
  EXPECT_NE(past.text.find("\"walk\""), std::string::npos) << past.text;
  // Mode loop: the travelling loop never ends, so any time is a time in it.
  EXPECT_EQ(status_of(select("run", QueryMode::loop, 1.0, true), RigCommand::select),
            RigState::disarmed);
  EXPECT_EQ(control_state(RigCommand::seek), RigState::disarmed);
  EXPECT_EQ(status_of(call(protocol::RigControl{kToken, RigCommand::seek, 50}), RigCommand::seek),
            RigState::disarmed);
  EXPECT_EQ(stats()["rig.playback_time_s"], "50.000000");
  EXPECT_EQ(stats()["rig.mode"], "loop");
}

TEST_F(DaemonRigPlayback, ErrorsNameTheField) {
  protocol::Error e = error_of(select("jog", QueryMode::raw, 1.0, true));
  EXPECT_EQ(e.code, ErrorCode::unknown_clip);
  EXPECT_NE(e.text.find("RIG_PLAYBACK.clip"), std::string::npos) << e.text;
  e = error_of(select("walk", QueryMode::raw, 250.0, true));
  EXPECT_EQ(e.code, ErrorCode::invalid_argument);
  EXPECT_NE(e.text.find("RIG_PLAYBACK.speed"), std::string::npos) << e.text;
  e = error_of(select("walk", QueryMode::loop, 1.0, true));  // loop = "off" for walk
  EXPECT_EQ(e.code, ErrorCode::unsupported);
  EXPECT_NE(e.text.find("RIG_PLAYBACK.mode"), std::string::npos) << e.text;
  e = error_of(select("walk", QueryMode::raw, 1.0, true, "wrong"));
  EXPECT_EQ(e.code, ErrorCode::unauthorized);
  EXPECT_NE(e.text.find("RIG_PLAYBACK.token"), std::string::npos) << e.text;
  // RIG_STATUS's select is not a RIG_CONTROL command.
  e = error_of(call(protocol::RigControl{kToken, RigCommand::select, 0.0}));
  EXPECT_EQ(e.code, ErrorCode::invalid_argument);
  EXPECT_NE(e.text.find("RIG_CONTROL.command"), std::string::npos) << e.text;
  // A playing rig keeps its playback until stopped.
  ASSERT_EQ(control_state(RigCommand::arm), RigState::armed);
  ASSERT_EQ(control_state(RigCommand::start), RigState::running);
  e = error_of(select("walk", QueryMode::raw, 1.0, true));
  EXPECT_EQ(e.code, ErrorCode::rig_unavailable);
  EXPECT_NE(e.text.find("stop"), std::string::npos) << e.text;
  EXPECT_EQ(stats()["rig.clip"], "run");
  ASSERT_EQ(control_state(RigCommand::stop), RigState::armed);
  EXPECT_EQ(status_of(select("walk", QueryMode::raw, 1.0, true), RigCommand::select),
            RigState::armed);
  EXPECT_EQ(stats()["rig.clip"], "walk");
  EXPECT_EQ(control_state(RigCommand::disarm), RigState::disarmed);
}

// After selecting walk (fit, half speed) the logged poses advance by 0.5 x dt per tick and are
// walk's own fitted channel values (QUERY at the logged clip times).
TEST_F(DaemonRigPlayback, TheRigFollowsTheSelectedClipAtItsSpeed) {
  ASSERT_EQ(status_of(select("walk", QueryMode::fit, 0.5, true), RigCommand::select),
            RigState::disarmed);
  ASSERT_EQ(control_state(RigCommand::arm), RigState::armed);
  ASSERT_EQ(control_state(RigCommand::start), RigState::running);
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  ASSERT_EQ(control_state(RigCommand::disarm), RigState::disarmed);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));

  const std::vector<std::string> lines = command_log_lines();
  ASSERT_FALSE(lines.empty()) << "no command log";
  bool selected = false;
  std::vector<std::pair<double, double>> poses;  // rig time, clip time (after the select)
  std::vector<double> values;                    // lfemur.rx per pose
  for (const std::string& text : lines) {
    const command_log::Line line = command_log::parse(text);
    if (line.kind == command_log::Kind::clip) {
      selected = line.words == std::vector<std::string>{"walk", "fit"};
    } else if (line.kind == command_log::Kind::pose && selected) {
      poses.emplace_back(line.t, line.number);
      values.push_back(line.values.at(0));
    }
  }
  ASSERT_TRUE(selected) << "no \"clip walk fit\" line in the command log";
  ASSERT_GT(poses.size(), 100u);
  std::size_t advancing = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const double clip_step = poses[i].second - poses[i - 1].second;
    const double rig_step = poses[i].first - poses[i - 1].first;
    if (clip_step == 0.0) continue;  // soft start: time stands until tracking
    if (clip_step < 0.0) continue;   // wrapped at the clip end
    EXPECT_NEAR(clip_step, 0.5 * rig_step, 1e-9) << "pose " << i;
    ++advancing;
  }
  EXPECT_GT(advancing, 50u);

  protocol::Query query;
  query.clip = "walk";
  query.mode = QueryMode::fit;
  query.kind = protocol::PoseKind::dof_values;
  query.bones = {2};  // lfemur (rx ry rz)
  std::vector<std::size_t> picked;
  for (std::size_t i = 0; i < poses.size(); i += poses.size() / 10) {
    query.times.push_back(poses[i].second);
    picked.push_back(i);
  }
  const protocol::Message reply = call(query);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body)) << describe(reply);
  const auto& answer = std::get<protocol::Poses>(reply.body);
  ASSERT_EQ(answer.values.size(), 3 * picked.size());
  for (std::size_t k = 0; k < picked.size(); ++k)
    EXPECT_DOUBLE_EQ(answer.values[3 * k], values[picked[k]]) << "clip time " << query.times[k];
}

}  // namespace
}  // namespace mocap::test
