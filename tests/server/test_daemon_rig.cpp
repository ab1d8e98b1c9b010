// The real mocapd process driving a rig on the in-process sim backend: arming, playback,
// RIG_CONTROL over the protocol (auth, e-stop, seek), rig state in STATS, SIGUSR1, and the
// command log checked against QUERY answers and the rig's limits.

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <fstream>
#include <map>
#include <memory>
#include <thread>

#include "mocap/rig/command_log.hpp"
#include "rig_daemon_fixture.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;
using protocol::RigCommand;
using protocol::RigState;
namespace command_log = rig::command_log;

constexpr const char* kToken = kRigToken;

std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The shared rig (two simulated servos on the demo clip's left leg, tight velocity limits so
// the envelope visibly limits the run's hip swing) playing the embedded demo clip in a loop.
class DaemonRig : public RigDaemonTest {
 protected:
  void SetUp() override {
    ASSERT_EQ(limits_.size(), 2u);
    ASSERT_EQ(limits_[0].name, "hip");
    ASSERT_EQ(limits_[1].name, "knee");
    start("[server]\n" + token_line() + "[rig]\n" + rig_file_line() +
          "command_log = \"rig.log\"\nloop = true\n");
  }

  RigState expect_status(RigCommand command, const std::string& token = kToken,
                         double seek_time = 0.0) {
    return status_of(control(command, token, seek_time), command);
  }
  protocol::Error expect_error(RigCommand command, const std::string& token = kToken,
                               double seek_time = 0.0) {
    return error_of(control(command, token, seek_time));
  }

  const std::vector<ActuatorLimits> limits_ = sim_rig_limits();
};

TEST_F(DaemonRig, AdvertisesRigControlAndReportsTheRigInStats) {
  const auto& caps = welcome_.capabilities;
  EXPECT_NE(std::find(caps.begin(), caps.end(), "rig-control"), caps.end());
  auto s = stats();
  EXPECT_EQ(s["rig.name"], "test-legs");
  EXPECT_EQ(s["rig.backend"], "sim");
  EXPECT_EQ(s["rig.state"], "disarmed");
  EXPECT_EQ(s["rig.clip"], "demo");
  EXPECT_EQ(s["rig.actuator_count"], "2");
  EXPECT_EQ(s["rig.actuator.knee.commanded"], "10");  // home until armed
  ASSERT_TRUE(wait_for_stat("rig.envelope_state", "disarmed"));
  // The rig thread ticks on its own; under load its first tick may come after the STATS above.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::stoull(stats()["rig.ticks"]) == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_GT(std::stoull(stats()["rig.ticks"]), 0u);
}

TEST_F(DaemonRig, ControlNeedsTheTokenExceptEstop) {
  EXPECT_EQ(expect_error(RigCommand::arm, "wrong").code, ErrorCode::unauthorized);
  EXPECT_EQ(expect_error(RigCommand::start, "").code, ErrorCode::unauthorized);
  EXPECT_EQ(stats()["rig.state"], "disarmed");
  // Stopping is always allowed.
  EXPECT_EQ(expect_status(RigCommand::estop, ""), RigState::estopped);
  EXPECT_EQ(expect_error(RigCommand::disarm, "wrong").code, ErrorCode::unauthorized);
  EXPECT_EQ(stats()["rig.state"], "estopped");
}

TEST_F(DaemonRig, ArmPlayEstopAndAcknowledge) {
  EXPECT_EQ(expect_error(RigCommand::start).code, ErrorCode::rig_unavailable);
  EXPECT_EQ(expect_status(RigCommand::arm), RigState::armed);
  EXPECT_EQ(expect_status(RigCommand::start), RigState::running);
  ASSERT_TRUE(wait_for_stat("rig.envelope_state", "tracking"));
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  auto s = stats();
  EXPECT_EQ(s["rig.state"], "running");
  EXPECT_EQ(s["rig.playing"], "1");
  EXPECT_GT(std::stod(s["rig.playback_time_s"]), 0.2);
  for (int a = 0; a < 2; ++a) {
    const std::string name = a == 0 ? "hip" : "knee";
    const double commanded = std::stod(s["rig.actuator." + name + ".commanded"]);
    EXPECT_GE(commanded, limits_[a].min);
    EXPECT_LE(commanded, limits_[a].max);
    EXPECT_NE(s["rig.actuator." + name + ".actual"], "unknown");
    // The simulated servo follows within a few degrees (first-order lag).
    EXPECT_LT(std::abs(std::stod(s["rig.actuator." + name + ".error"])), 25.0) << name;
  }

  EXPECT_EQ(expect_status(RigCommand::estop, ""), RigState::estopped);
  s = stats();
  EXPECT_EQ(s["rig.envelope_state"], "estopped");
  EXPECT_EQ(s["rig.playing"], "0");
  EXPECT_NE(std::stoull(s["rig.faults"]) & 4u, 0u);  // fault::estop
  // Arming is refused until the e-stop is acknowledged with disarm.
  const protocol::Error refused = expect_error(RigCommand::arm);
  EXPECT_EQ(refused.code, ErrorCode::rig_unavailable);
  EXPECT_NE(refused.text.find("e-stopped"), std::string::npos) << refused.text;
  EXPECT_EQ(expect_status(RigCommand::disarm), RigState::disarmed);
  EXPECT_EQ(expect_status(RigCommand::arm), RigState::armed);
  EXPECT_EQ(expect_status(RigCommand::disarm), RigState::disarmed);
}

TEST_F(DaemonRig, SeekChecksTheTime) {
  EXPECT_EQ(expect_status(RigCommand::seek, kToken, 1.25), RigState::disarmed);
  EXPECT_EQ(stats()["rig.playback_time_s"], "1.250000");
  const protocol::Error bad = expect_error(RigCommand::seek, kToken, -1.0);
  EXPECT_EQ(bad.code, ErrorCode::invalid_argument);
  EXPECT_NE(bad.text.find("seek_time"), std::string::npos) << bad.text;
  EXPECT_EQ(expect_status(RigCommand::seek, kToken, 100.25), RigState::disarmed);  // loops
  const double wrapped = std::stod(stats()["rig.playback_time_s"]);
  EXPECT_GE(wrapped, 0.0);
  EXPECT_LT(wrapped, 100.0);
}

TEST_F(DaemonRig, Sigusr1Estops) {
  EXPECT_EQ(expect_status(RigCommand::arm), RigState::armed);
  daemon_->signal(SIGUSR1);
  EXPECT_TRUE(wait_for_stat("rig.state", "estopped"));
  EXPECT_EQ(stats()["rig.envelope_state"], "estopped");
}

// Every logged pose is the clip's own motion (QUERY dof_values at the logged clip time gives
// the same channel values) and every commanded position lies inside the limits and moves at
// most max_velocity x dt per tick.
TEST_F(DaemonRig, CommandLogMatchesTheClipAndTheLimits) {
  ASSERT_EQ(expect_status(RigCommand::arm), RigState::armed);
  ASSERT_EQ(expect_status(RigCommand::start), RigState::running);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(expect_status(RigCommand::disarm), RigState::disarmed);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));

  const std::vector<std::string> lines = command_log_lines();
  ASSERT_FALSE(lines.empty()) << "no command log";
  std::string channels_line;
  std::vector<std::pair<double, std::vector<double>>> poses;  // clip time, channel values
  std::vector<std::vector<double>> motion;                    // positions per motion tick
  std::vector<double> motion_dt;
  for (const std::string& text : lines) {
    const command_log::Line line = command_log::parse(text);  // the one line format
    if (line.kind == command_log::Kind::channels) {
      channels_line = text;
    } else if (line.kind == command_log::Kind::pose) {
      poses.emplace_back(line.number, line.values);
    } else if (line.kind == command_log::Kind::tick && line.words.at(0) == "motion") {
      motion.push_back(command_log::tick_positions(line));
      motion_dt.push_back(line.number);
    }
  }
  EXPECT_EQ(channels_line, "channels lfemur.rx ltibia.rx");
  ASSERT_GT(poses.size(), 100u);
  ASSERT_GT(motion.size(), 100u);

  double lowest = INFINITY, highest = -INFINITY;
  for (std::size_t i = 0; i < motion.size(); ++i) {
    ASSERT_EQ(motion[i].size(), 2u);
    for (int a = 0; a < 2; ++a) {
      EXPECT_GE(motion[i][a], limits_[a].min) << "tick " << i;
      EXPECT_LE(motion[i][a], limits_[a].max) << "tick " << i;
      if (i > 0) {
        EXPECT_LE(std::abs(motion[i][a] - motion[i - 1][a]),
                  limits_[a].max_velocity * motion_dt[i] * (1 + 1e-9) + 1e-9)
            << "tick " << i;
      }
    }
    lowest = std::min(lowest, motion[i][0]);
    highest = std::max(highest, motion[i][0]);
  }
  // The hip follows the run: it swings across a good part of its range.
  EXPECT_GT(highest - lowest, 15.0);

  // A QUERY of the same clip times must give the logged channel values (lfemur is bone 2 of the
  // demo skeleton: root, lhipjoint, lfemur (rx ry rz), ltibia (rx)).
  protocol::Query query;
  query.clip = "demo";
  query.mode = protocol::QueryMode::raw;
  query.kind = protocol::PoseKind::dof_values;
  query.bones = {2, 3};
  for (std::size_t i = 0; i < poses.size(); i += poses.size() / 20)
    query.times.push_back(poses[i].first);
  client_->send(99, query);
  const protocol::Message reply = client_->expect_reply(99);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body));
  const auto& answer = std::get<protocol::Poses>(reply.body);
  const std::size_t per_pose = answer.values.size() / query.times.size();
  ASSERT_EQ(per_pose, 4u);  // lfemur rx ry rz, ltibia rx
  for (std::size_t k = 0, i = 0; i < poses.size() && k < query.times.size();
       i += poses.size() / 20, ++k) {
    EXPECT_DOUBLE_EQ(answer.values[k * per_pose + 0], poses[i].second.at(0)) << "lfemur.rx";
    EXPECT_DOUBLE_EQ(answer.values[k * per_pose + 3], poses[i].second.at(1)) << "ltibia.rx";
  }
}

TEST(DaemonRigAbsent, NoRigMeansNoCapabilityAndUnsupported) {
  DaemonProcess daemon({"--listen", "127.0.0.1:0"});
  Client client(daemon.endpoints().at(0));
  const protocol::Welcome welcome = client.handshake();
  EXPECT_EQ(std::find(welcome.capabilities.begin(), welcome.capabilities.end(), "rig-control"),
            welcome.capabilities.end());
  client.send(5, protocol::RigControl{"", RigCommand::estop, 0.0});
  const protocol::Message reply = client.expect_reply(5);
  ASSERT_TRUE(std::holds_alternative<protocol::Error>(reply.body));
  EXPECT_EQ(std::get<protocol::Error>(reply.body).code, ErrorCode::unsupported);
}

TEST(DaemonRigAbsent, BadRigFilesStopTheStart) {
  const std::filesystem::path dir = make_temp_dir();
  {
    DaemonProcess daemon({"--listen", "127.0.0.1:0", "--rig", (dir / "missing.toml").string()},
                         false);
    EXPECT_EQ(daemon.wait_exit(), 1);
  }
  // A rig whose channel the clip lacks is refused at start.
  std::string rig = read_file(sim_rig_path());
  rig.replace(rig.find("lfemur.rx"), 9, "nosuch.rx");
  write_file(dir / "bad.toml", rig);
  {
    DaemonProcess daemon({"--listen", "127.0.0.1:0", "--rig", (dir / "bad.toml").string()}, false);
    EXPECT_EQ(daemon.wait_exit(), 1);
  }
  write_file(dir / "cfg.toml", "[rig]\nfile = \"x.toml\"\nspeed = -1\n");
  {
    DaemonProcess daemon({"--config", (dir / "cfg.toml").string()}, false);
    EXPECT_EQ(daemon.wait_exit(), 2);
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

}  // namespace
}  // namespace mocap::test
