// Rig rates on the real mocapd: a rate outside [10, 2000] Hz stops the start with an error
// naming the key (1e-300 Hz made the rig thread sleep forever and the sim servo loop forever,
// so an e-stop was never answered and SIGTERM hung; 1e9 Hz burnt a core), and at the slowest
// and the fastest accepted rate an e-stop is answered and SIGTERM ends mocapd promptly.

#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <string>

#include "limited_daemon.hpp"
#include "rig_daemon_fixture.hpp"
#include "rig_session.hpp"

namespace mocap::test {
namespace {

using protocol::RigCommand;
using protocol::RigState;

// The shared sim rig at another rate (watchdog_periods scaled to keep 0.1 s).
std::string sim_rig_at(const std::string& rate, int watchdog_periods) {
  std::ifstream in(sim_rig_path());
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const auto replace = [&](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error("sim rig lacks " + from);
    text.replace(at, from.size(), to);
  };
  replace("update_rate_hz = 200.0", "update_rate_hz = " + rate);
  replace("watchdog_periods = 20", "watchdog_periods = " + std::to_string(watchdog_periods));
  return text;
}

class DaemonRigRates : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = make_temp_dir(); }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  std::vector<std::string> args_for(const std::string& rate, int watchdog_periods) {
    std::ofstream(dir_ / "rig.toml") << sim_rig_at(rate, watchdog_periods);
    std::ofstream(dir_ / "mocapd.toml")
        << "[server]\nauth_token = \"" << kRigToken << "\"\n[rig]\nfile = \""
        << (dir_ / "rig.toml").string() << "\"\n";
    return {"--listen", "127.0.0.1:0", "--config", (dir_ / "mocapd.toml").string()};
  }
  std::filesystem::path dir_;
};

TEST_F(DaemonRigRates, RatesOutsideTheRangeStopTheStart) {
  for (const std::string rate : {"1e-300", "1e9", "5.0", "2500.0"}) {
    SCOPED_TRACE(rate);
    LimitedDaemon daemon(args_for(rate, 1), std::nullopt);
    EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(10)), 1)
        << "mocapd started a rig at " << rate << " Hz";
    const std::string err = daemon.stderr_text();
    EXPECT_NE(err.find("rig.update_rate_hz"), std::string::npos) << err;
    EXPECT_NE(err.find("must be in [10, 2000] Hz"), std::string::npos) << err;
  }
}

TEST_F(DaemonRigRates, EstopAndSigtermArePromptAtTheRangeEnds) {
  for (const auto& [rate, periods] : {std::pair{"10", 2}, std::pair{"2000.0", 200}}) {
    SCOPED_TRACE(rate);
    LimitedDaemon daemon(args_for(rate, periods), std::nullopt);
    const std::vector<std::string> endpoints = daemon.endpoints();
    ASSERT_FALSE(endpoints.empty()) << daemon.stderr_text();
    {
      RigSession session(endpoints.front());
      ASSERT_EQ(session.control(RigCommand::arm), RigState::armed);
      ASSERT_EQ(session.control(RigCommand::start), RigState::running);
      const auto asked = std::chrono::steady_clock::now();
      EXPECT_EQ(session.control(RigCommand::estop), RigState::estopped);
      // Answered on the next tick: at most one 100 ms period at 10 Hz (plus a loaded host).
      EXPECT_LT(std::chrono::steady_clock::now() - asked, std::chrono::milliseconds(600));
      ASSERT_EQ(session.control(RigCommand::disarm), RigState::disarmed);
      ASSERT_EQ(session.control(RigCommand::arm), RigState::armed);
      ASSERT_EQ(session.control(RigCommand::start), RigState::running);
      const auto stopping = std::chrono::steady_clock::now();
      daemon.signal(SIGTERM);
      EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(5)), 0) << daemon.stderr_text();
      EXPECT_LT(std::chrono::steady_clock::now() - stopping, std::chrono::seconds(2));
    }
  }
}

}  // namespace
}  // namespace mocap::test
