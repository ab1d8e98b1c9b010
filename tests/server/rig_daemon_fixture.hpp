#pragma once
// The real mocapd driving the shared simulated rig (tests/fixtures/sim_rig.toml, path from
// MOCAP_SIM_RIG_PATH): a gtest fixture that starts it from a test's mocapd.toml, and the
// request helpers the rig tests share.

#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daemon_harness.hpp"

namespace mocap::test {

constexpr const char* kRigToken = "s3cret";

inline std::filesystem::path sim_rig_path() { return MOCAP_SIM_RIG_PATH; }

struct ActuatorLimits {
  std::string name;
  double min = 0, max = 0, max_velocity = 0;
};

// The actuators of the shared rig file with their limits, in file order.
inline std::vector<ActuatorLimits> sim_rig_limits() {
  const toml::table rig = toml::parse_file(sim_rig_path().string());
  std::vector<ActuatorLimits> out;
  for (const toml::node& node : *rig["actuators"].as_array()) {
    const toml::table& a = *node.as_table();
    out.push_back({a["name"].value_or(std::string()), a["min_position"].value_or(0.0),
                   a["max_position"].value_or(0.0), a["max_velocity"].value_or(0.0)});
  }
  return out;
}

class RigDaemonTest : public ::testing::Test {
 protected:
  // Writes `config` as mocapd.toml into a fresh directory (relative paths in it, e.g. the
  // command log, land there) and starts mocapd on it; `[rig] file` should be rig_file_line().
  void start(const std::string& config) {
    dir_ = make_temp_dir();
    std::ofstream(dir_ / "mocapd.toml") << config;
    daemon_ = std::make_unique<DaemonProcess>(std::vector<std::string>{
        "--listen", "127.0.0.1:0", "--config", (dir_ / "mocapd.toml").string()});
    client_ = std::make_unique<Client>(daemon_->endpoints().at(0));
    welcome_ = client_->handshake();
  }
  static std::string rig_file_line() { return "file = \"" + sim_rig_path().string() + "\"\n"; }
  static std::string token_line() { return std::string("auth_token = \"") + kRigToken + "\"\n"; }

  void TearDown() override {
    client_.reset();
    daemon_.reset();
    std::error_code ignored;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ignored);
  }

  protocol::Message call(protocol::Body body) {
    const std::uint32_t id = next_id_++;
    client_->send(id, std::move(body));
    return client_->expect_reply(id, std::chrono::seconds(5));
  }
  static std::string describe(const protocol::Message& reply) {
    if (auto* error = std::get_if<protocol::Error>(&reply.body)) return error->text;
    return std::string(protocol::message_type_name(protocol::message_type(reply.body)));
  }
  // The state of a RIG_STATUS answering `command` (fault, with a test failure, otherwise).
  static protocol::RigState status_of(const protocol::Message& reply,
                                      protocol::RigCommand command) {
    const auto* status = std::get_if<protocol::RigStatus>(&reply.body);
    EXPECT_NE(status, nullptr) << protocol::rig_command_name(command)
                               << " not answered with RIG_STATUS: " << describe(reply);
    if (!status) return protocol::RigState::fault;
    EXPECT_EQ(status->command, command);
    return status->state;
  }
  static protocol::Error error_of(const protocol::Message& reply) {
    EXPECT_TRUE(std::holds_alternative<protocol::Error>(reply.body)) << describe(reply);
    if (auto* error = std::get_if<protocol::Error>(&reply.body)) return *error;
    return {};
  }
  protocol::Message control(protocol::RigCommand command, const std::string& token = kRigToken,
                            double seek_time = 0.0) {
    return call(protocol::RigControl{token, command, seek_time});
  }
  std::map<std::string, std::string> stats() {
    return stats_text(std::get<protocol::StatsReply>(call(protocol::StatsRequest{}).body));
  }
  // Polls STATS until `key` has `value` (the rig thread applies state changes on its ticks).
  bool wait_for_stat(const std::string& key, const std::string& value,
                     std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (stats()[key] == value) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  // The command log's complete lines: the rig thread goes on logging while the test reads, so
  // the last line may be only partly written.
  std::vector<std::string> command_log_lines() const {
    std::ifstream in(dir_ / "rig.log");
    EXPECT_TRUE(in) << "no command log";
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    std::vector<std::string> lines;
    for (std::size_t start = 0, end; (end = text.find('\n', start)) != std::string::npos;
         start = end + 1)
      lines.push_back(text.substr(start, end - start));
    return lines;
  }

  std::filesystem::path dir_;
  std::unique_ptr<DaemonProcess> daemon_;
  std::unique_ptr<Client> client_;
  protocol::Welcome welcome_;
  std::uint32_t next_id_ = 10;
};

}  // namespace mocap::test
