// The client deadman on the real mocapd (sim rig): when the session whose arm or start was
// accepted last ends while the rig moves, `[rig] on_client_lost` applies: stop (the default: no
// more poses, the watchdog brings the rig to rest and disables it), hold (paused, armed) or
// continue. Seen by another client through STATS, and in the command log.

#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "mocap/rig/command_log.hpp"
#include "rig_daemon_fixture.hpp"
#include "rig_session.hpp"

namespace mocap::test {
namespace {

using protocol::RigCommand;
using protocol::RigState;
namespace command_log = rig::command_log;

class DaemonRigDeadman : public RigDaemonTest {
 protected:
  // `policy` empty: the default.
  void start_with(const std::string& policy) {
    start("[server]\n" + token_line() + "[rig]\n" + rig_file_line() +
          "command_log = \"rig.log\"\ncommand_log_flush_ms = 10\n" +
          (policy.empty() ? "" : "on_client_lost = \"" + policy + "\"\n"));
  }
  std::unique_ptr<RigSession> new_session() {
    return std::make_unique<RigSession>(daemon_->endpoints().at(0));
  }
  // Arms and starts the rig from a new session, waits until it tracks; returns that session.
  std::unique_ptr<RigSession> play_from_new_session() {
    auto session = new_session();
    EXPECT_EQ(session->control(RigCommand::arm), RigState::armed);
    EXPECT_EQ(session->control(RigCommand::start), RigState::running);
    EXPECT_TRUE(wait_for_stat("rig.envelope_state", "tracking"));
    return session;
  }
  double playback_time() { return std::stod(stats()["rig.playback_time_s"]); }

  std::vector<command_log::Line> log_lines() const {
    std::vector<command_log::Line> lines;
    for (const std::string& text : command_log_lines()) lines.push_back(command_log::parse(text));
    return lines;
  }
};

TEST_F(DaemonRigDeadman, ByDefaultTheRigStopsWhenItsControllerDisconnects) {
  start_with("");
  auto s = stats();
  EXPECT_EQ(s["rig.on_client_lost"], "stop");
  EXPECT_EQ(s["rig.controller"], "0");
  auto controller = play_from_new_session();
  const std::string controller_id = stats()["rig.controller"];
  EXPECT_NE(controller_id, "0");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(stats()["rig.state"], "running");

  controller.reset();  // the client goes away without a word
  // The watchdog (20 periods at 200 Hz) brings the rig to rest and disables it.
  ASSERT_TRUE(wait_for_stat("rig.envelope_state", "watchdog_disabled"))
      << "the rig kept moving after its client left: state " << stats()["rig.state"];
  s = stats();
  EXPECT_EQ(s["rig.state"], "fault");
  EXPECT_EQ(s["rig.playing"], "0");
  EXPECT_EQ(s["rig.controller"], "0");
  EXPECT_EQ(s["rig.clients_lost"], "1");
  EXPECT_NE(s["rig.last_client_lost"].find("session " + controller_id), std::string::npos)
      << s["rig.last_client_lost"];
  EXPECT_NE(s["rig.last_client_lost"].find("poses stopped"), std::string::npos)
      << s["rig.last_client_lost"];
  const double stopped_at = playback_time();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(playback_time(), stopped_at);

  // The command log says so, and no pose follows.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // one flush interval and more
  const std::vector<command_log::Line> lines = log_lines();
  std::size_t lost = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i].kind == command_log::Kind::client_lost) lost = i;
  ASSERT_LT(lost, lines.size()) << "no client-lost line";
  EXPECT_EQ(std::to_string(lines[lost].count), controller_id);
  EXPECT_EQ(lines[lost].words.at(0), "stop");
  bool disabled = false;
  for (std::size_t i = lost + 1; i < lines.size(); ++i) {
    EXPECT_NE(lines[i].kind, command_log::Kind::pose) << "a pose after the client left";
    if (lines[i].kind == command_log::Kind::tick && lines[i].words.at(0) == "disable")
      disabled = true;
  }
  EXPECT_TRUE(disabled) << "the drives were not disabled";

  // Anyone may arm again (soft start from where the rig stopped).
  EXPECT_EQ(status_of(control(RigCommand::arm), RigCommand::arm), RigState::armed);
}

TEST_F(DaemonRigDeadman, ArmedButNotPlayingStopsToo) {
  start_with("stop");
  auto controller = new_session();
  ASSERT_EQ(controller->control(RigCommand::arm), RigState::armed);
  ASSERT_TRUE(wait_for_stat("rig.envelope_state", "tracking"));
  controller.reset();
  EXPECT_TRUE(wait_for_stat("rig.envelope_state", "watchdog_disabled"));
  EXPECT_EQ(stats()["rig.clients_lost"], "1");
}

TEST_F(DaemonRigDeadman, HoldPausesAndKeepsTheRigArmed) {
  start_with("hold");
  auto controller = play_from_new_session();
  controller.reset();
  ASSERT_TRUE(wait_for_stat("rig.clients_lost", "1"));
  auto s = stats();
  EXPECT_EQ(s["rig.playing"], "0");
  EXPECT_EQ(s["rig.state"], "armed");
  const double held_at = playback_time();
  // Far past the watchdog's 0.1 s: the paused pose keeps being submitted.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  s = stats();
  EXPECT_EQ(s["rig.envelope_state"], "tracking");
  EXPECT_EQ(s["rig.state"], "armed");
  EXPECT_EQ(std::stod(s["rig.playback_time_s"]), held_at);
  // Another client may take over.
  EXPECT_EQ(status_of(control(RigCommand::start), RigCommand::start), RigState::running);
}

TEST_F(DaemonRigDeadman, ContinueKeepsPlaying) {
  start_with("continue");
  auto controller = play_from_new_session();
  controller.reset();
  ASSERT_TRUE(wait_for_stat("rig.clients_lost", "1"));
  const double before = playback_time();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto s = stats();
  EXPECT_EQ(s["rig.state"], "running");
  EXPECT_GT(std::stod(s["rig.playback_time_s"]), before + 0.1);
}

// The session whose arm or start was accepted last controls the rig; others may come and go.
TEST_F(DaemonRigDeadman, OnlyTheLastSessionToArmOrStartIsWatched) {
  start_with("");
  auto first = play_from_new_session();
  auto second = new_session();
  ASSERT_EQ(second->control(RigCommand::start), RigState::running);  // takes over
  auto observer = new_session();
  observer->stats();
  observer.reset();
  first.reset();
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  auto s = stats();
  EXPECT_EQ(s["rig.state"], "running") << "a session that no longer controls stopped the rig";
  EXPECT_EQ(s["rig.clients_lost"], "0");
  second.reset();
  EXPECT_TRUE(wait_for_stat("rig.envelope_state", "watchdog_disabled"));
  EXPECT_EQ(stats()["rig.clients_lost"], "1");
}

// With a 2 s watchdog the stop takes a while: arm and start wait until it has finished, so a
// client cannot cut the deadman's stop short; then arm soft-starts as usual.
TEST_F(DaemonRigDeadman, ArmAndStartAreRefusedUntilTheStopHasFinished) {
  std::ifstream in(sim_rig_path());
  std::string rig{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  rig.replace(rig.find("watchdog_periods = 20"), 21, "watchdog_periods = 400");
  const std::filesystem::path rig_dir = make_temp_dir();
  std::ofstream(rig_dir / "slow-watchdog.toml") << rig;
  start("[server]\n" + token_line() + "[rig]\nfile = \"" +
        (rig_dir / "slow-watchdog.toml").string() + "\"\n");
  auto controller = play_from_new_session();
  controller.reset();
  ASSERT_TRUE(wait_for_stat("rig.clients_lost", "1"));
  for (const RigCommand command : {RigCommand::arm, RigCommand::start}) {
    const protocol::Error refused = error_of(control(command));
    EXPECT_EQ(refused.code, protocol::ErrorCode::rig_unavailable);
    EXPECT_NE(refused.text.find("stopping because its controlling client left"), std::string::npos)
        << refused.text;
  }
  EXPECT_TRUE(wait_for_stat("rig.envelope_state", "watchdog_disabled", std::chrono::seconds(10)));
  EXPECT_EQ(status_of(control(RigCommand::arm), RigCommand::arm), RigState::armed);
  std::error_code ignored;
  std::filesystem::remove_all(rig_dir, ignored);
}

// Nothing moves after a disarm or an e-stop: nobody is watched, a later disconnect changes
// nothing.
TEST_F(DaemonRigDeadman, DisarmEndsControl) {
  start_with("");
  auto controller = play_from_new_session();
  ASSERT_EQ(controller->control(RigCommand::disarm), RigState::disarmed);
  EXPECT_EQ(stats()["rig.controller"], "0");
  controller.reset();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(stats()["rig.clients_lost"], "0");
  EXPECT_EQ(stats()["rig.state"], "disarmed");
}

}  // namespace
}  // namespace mocap::test
