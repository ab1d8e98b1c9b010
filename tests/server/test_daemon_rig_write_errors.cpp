// Write errors on the real mocapd: a port file that cannot be written stops the start with the
// reason; a command log that hits a full disk (RLIMIT_FSIZE: EFBIG, as ENOSPC would) is
// reported in the log and in STATS and keeps only whole lines while the rig goes on; and after
// kill -9 the command log ends with a whole line and misses at most one flush interval.

#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "limited_daemon.hpp"
#include "mocap/rig/command_log.hpp"
#include "rig_daemon_fixture.hpp"
#include "rig_session.hpp"

namespace mocap::test {
namespace {

using protocol::RigCommand;
using protocol::RigState;
namespace command_log = rig::command_log;

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Every line of a command log, each checked against the one line format; the file must end
// with a newline (no torn last line).
std::vector<command_log::Line> parse_whole_log(const std::string& text) {
  std::vector<command_log::Line> lines;
  if (text.empty()) return lines;
  EXPECT_EQ(text.back(), '\n') << "torn last line: ..." << text.substr(text.size() - 80);
  std::size_t start = 0;
  for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1) {
    try {
      lines.push_back(command_log::parse(std::string_view(text).substr(start, end - start)));
    } catch (const std::invalid_argument& error) {
      ADD_FAILURE() << "line " << lines.size() + 1 << ": " << error.what();
    }
  }
  return lines;
}

std::size_t count_kind(const std::vector<command_log::Line>& lines, command_log::Kind kind) {
  std::size_t n = 0;
  for (const command_log::Line& line : lines) n += line.kind == kind ? 1 : 0;
  return n;
}

std::string rig_config(const std::filesystem::path& log, int flush_ms) {
  return "[server]\nauth_token = \"" + std::string(kRigToken) + "\"\n[rig]\nfile = \"" +
         sim_rig_path().string() + "\"\ncommand_log = \"" + log.string() +
         "\"\ncommand_log_flush_ms = " + std::to_string(flush_ms) + "\n";
}

// 8 bytes fit, "127.0.0.1:PORT\n" does not: the write is cut short, then fails with EFBIG.
TEST(DaemonWriteErrors, PortFileThatCannotBeWrittenStopsTheStart) {
  LimitedDaemon daemon({"--listen", "127.0.0.1:0"}, 8);
  EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(15)), 1) << daemon.stderr_text();
  const std::string err = daemon.stderr_text();
  EXPECT_NE(err.find("--port-file " + daemon.port_file().string()), std::string::npos) << err;
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(daemon.port_file())) << "a partial port file is left";
  EXPECT_FALSE(std::filesystem::exists(daemon.port_file().string() + ".tmp"));
}

TEST(DaemonWriteErrors, PortFileIsWholeAndVerified) {
  LimitedDaemon daemon({"--listen", "127.0.0.1:0", "--listen", "127.0.0.1:0"}, std::nullopt);
  const std::vector<std::string> endpoints = daemon.endpoints();
  ASSERT_EQ(endpoints.size(), 2u) << daemon.stderr_text();
  EXPECT_EQ(read_all(daemon.port_file()), endpoints[0] + "\n" + endpoints[1] + "\n");
  EXPECT_FALSE(std::filesystem::exists(daemon.port_file().string() + ".tmp"));
}

// The disk fills while the rig plays: the log keeps its whole lines, says why it stopped (log
// and STATS), and the rig goes on.
TEST(DaemonWriteErrors, CommandLogOnAFullDiskIsReportedAndKeepsWholeLines) {
  constexpr rlim_t kLimit = 24 * 1024;
  const std::filesystem::path dir = make_temp_dir();
  const std::filesystem::path log = dir / "rig.log";
  std::ofstream(dir / "mocapd.toml") << rig_config(log, 20);
  LimitedDaemon daemon({"--listen", "127.0.0.1:0", "--config", (dir / "mocapd.toml").string()},
                       kLimit);
  const std::vector<std::string> endpoints = daemon.endpoints();
  ASSERT_FALSE(endpoints.empty()) << daemon.stderr_text();
  RigSession session(endpoints.front());
  EXPECT_EQ(session.stats()["rig.command_log"], "ok");
  ASSERT_EQ(session.control(RigCommand::arm), RigState::armed);
  ASSERT_EQ(session.control(RigCommand::start), RigState::running);

  // ~180 bytes a tick at 200 Hz: 24 KiB last well under a second.
  std::map<std::string, std::string> s;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while ((s = session.stats())["rig.command_log"] != "failed" &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_EQ(s["rig.command_log"], "failed") << "the full disk went unnoticed";
  EXPECT_GE(std::stoull(s["rig.command_log_errors"]), 1u);
  EXPECT_NE(s["rig.command_log_error"].find(log.string()), std::string::npos)
      << s["rig.command_log_error"];
  EXPECT_NE(s["rig.command_log_error"].find("File too large"), std::string::npos)
      << s["rig.command_log_error"];
  EXPECT_EQ(s["rig.state"], "running");  // the rig goes on without its log
  const std::uint64_t ticks = std::stoull(s["rig.ticks"]);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  s = session.stats();
  EXPECT_GT(std::stoull(s["rig.ticks"]), ticks);
  EXPECT_GT(std::stoull(s["rig.command_log_lines_dropped"]), 0u);

  const std::string err = daemon.stderr_text();
  EXPECT_NE(err.find("rig.command_log " + log.string()), std::string::npos) << err;
  EXPECT_NE(err.find("File too large"), std::string::npos) << err;

  const std::string text = read_all(log);
  EXPECT_LE(text.size(), kLimit);
  EXPECT_EQ(std::to_string(text.size()), s["rig.command_log_bytes"]);
  const std::vector<command_log::Line> lines = parse_whole_log(text);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines[0].kind, command_log::Kind::rig);
  EXPECT_GT(count_kind(lines, command_log::Kind::tick), 20u);
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

// Flushed every 20 ms: after SIGKILL, no torn line and at most 20 ms (4 ticks at 200 Hz, plus
// the tick in progress) missing from what STATS counted just before.
TEST(DaemonWriteErrors, KillNineLeavesWholeLinesAndAtMostOneFlushInterval) {
  const std::filesystem::path dir = make_temp_dir();
  const std::filesystem::path log = dir / "rig.log";
  std::ofstream(dir / "mocapd.toml") << rig_config(log, 20);
  for (int attempt = 0; attempt < 3; ++attempt) {
    SCOPED_TRACE(attempt);
    DaemonProcess daemon({"--listen", "127.0.0.1:0", "--config", (dir / "mocapd.toml").string()});
    RigSession session(daemon.endpoints().at(0));
    ASSERT_EQ(session.control(RigCommand::arm), RigState::armed);
    ASSERT_EQ(session.control(RigCommand::start), RigState::running);
    std::this_thread::sleep_for(std::chrono::milliseconds(600 + 37 * attempt));
    const std::uint64_t ticks = std::stoull(session.stats()["rig.ticks"]);
    daemon.signal(SIGKILL);
    EXPECT_EQ(daemon.wait_exit(), -1);  // killed

    const std::vector<command_log::Line> lines = parse_whole_log(read_all(log));
    const std::size_t logged = count_kind(lines, command_log::Kind::tick);
    EXPECT_GE(logged + 5, ticks) << logged << " tick lines logged, STATS counted " << ticks;
    EXPECT_GT(count_kind(lines, command_log::Kind::pose), 50u);
  }
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

// /dev/full fails every write with ENOSPC, as a full disk does: the header cannot be written.
TEST(DaemonWriteErrors, CommandLogOnDevFullStopsTheStart) {
  if (::access("/dev/full", W_OK) != 0) GTEST_SKIP() << "no writable /dev/full here";
  const std::filesystem::path dir = make_temp_dir();
  std::ofstream(dir / "mocapd.toml") << rig_config("/dev/full", 100);
  LimitedDaemon daemon({"--listen", "127.0.0.1:0", "--config", (dir / "mocapd.toml").string()},
                       std::nullopt);
  EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(15)), 1);
  const std::string err = daemon.stderr_text();
  EXPECT_NE(err.find("rig.command_log /dev/full: write failed: No space left on device"),
            std::string::npos)
      << err;
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

TEST(DaemonWriteErrors, CommandLogThatCannotBeCreatedStopsTheStart) {
  const std::filesystem::path dir = make_temp_dir();
  std::ofstream(dir / "mocapd.toml") << rig_config(dir / "no" / "such" / "dir" / "rig.log", 100);
  LimitedDaemon daemon({"--listen", "127.0.0.1:0", "--config", (dir / "mocapd.toml").string()},
                       std::nullopt);
  EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(15)), 1);
  const std::string err = daemon.stderr_text();
  EXPECT_NE(err.find("rig.command_log"), std::string::npos) << err;
  EXPECT_NE(err.find("No such file or directory"), std::string::npos) << err;
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);
}

}  // namespace
}  // namespace mocap::test
