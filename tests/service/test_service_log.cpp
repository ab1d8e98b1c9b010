// mocapd's log under systemd (docs/server.md "Running as a service"): with JOURNAL_STREAM naming
// its stderr, every line carries a syslog priority prefix and no timestamp, so the journal files
// it at that priority; otherwise the terminal format stays.

#include <gtest/gtest.h>

#include <csignal>
#include <regex>
#include <sstream>

#include "service_log.hpp"
#include "service_process.hpp"

namespace mocap::test {
namespace {

using namespace std::chrono_literals;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The first line holding `needle`, or "" when none does.
std::string line_with(const std::string& log, const std::string& needle) {
  for (const std::string& line : lines_of(log))
    if (line.find(needle) != std::string::npos) return line;
  return {};
}

// spdlog's terminal pattern starts with "[YYYY-MM-DD HH:MM:SS.mmm]".
const std::regex kTimestamp(R"(\[\d{4}-\d{2}-\d{2} \d{2}:\d{2}:\d{2})");

// Runs the daemon with the sim rig, e-stops it (a warning), reloads with no clip to find (an
// error), stops it, and returns its log.
std::string log_of_a_session(ServiceLaunch launch) {
  const std::filesystem::path port_file = make_service_temp_dir() / "endpoints";
  launch.args.insert(launch.args.end(),
                     {"--listen", "127.0.0.1:0", "--port-file", port_file.string(), "--rig",
                      MOCAP_SIM_RIG_PATH, "--log-level", "debug"});
  ServiceProcess daemon(MOCAPD_PATH, std::move(launch));
  daemon.wait_for_lines(port_file);
  daemon.signal(SIGUSR1);
  std::this_thread::sleep_for(200ms);  // the handlers log in the order the signals arrive
  daemon.signal(SIGHUP);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (daemon.log().find("reload failed") == std::string::npos &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(20ms);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait_exit(), 0) << daemon.log();
  std::filesystem::remove_all(port_file.parent_path());
  return daemon.log();
}

TEST(JournalLog, NamesJournalStreamOnlyForThatFile) {
  struct stat file {};
  file.st_dev = 2049;
  file.st_ino = 123456;
  EXPECT_TRUE(daemon::names_journal_stream("2049:123456", file));
  EXPECT_FALSE(daemon::names_journal_stream("2049:123457", file));
  EXPECT_FALSE(daemon::names_journal_stream("2048:123456", file));
  EXPECT_FALSE(daemon::names_journal_stream(nullptr, file));
  for (const char* malformed : {"", "2049", "2049:", ":123456", "2049:123456x", "a:b", "8:1:2"})
    EXPECT_FALSE(daemon::names_journal_stream(malformed, file)) << malformed;
}

TEST(JournalLog, SyslogPriorities) {
  EXPECT_EQ(daemon::syslog_priority(spdlog::level::critical), 2);
  EXPECT_EQ(daemon::syslog_priority(spdlog::level::err), 3);
  EXPECT_EQ(daemon::syslog_priority(spdlog::level::warn), 4);
  EXPECT_EQ(daemon::syslog_priority(spdlog::level::info), 6);
  EXPECT_EQ(daemon::syslog_priority(spdlog::level::debug), 7);
  EXPECT_EQ(daemon::syslog_priority(spdlog::level::trace), 7);
}

TEST(JournalLog, JournalStreamLinesCarryPriorityAndNoTimestamp) {
  const std::string log = log_of_a_session(ServiceLaunch{.journal_stream_is_stderr = true});
  ASSERT_FALSE(log.empty());
  const std::regex prefixed(R"(<[0-7]>.*)");
  for (const std::string& line : lines_of(log)) {
    EXPECT_TRUE(std::regex_match(line, prefixed)) << "unprefixed line: " << line;
    EXPECT_FALSE(std::regex_search(line, kTimestamp)) << "second timestamp: " << line;
    EXPECT_EQ(line.find("[mocapd]"), std::string::npos) << line;
  }
  EXPECT_TRUE(line_with(log, "listening on").starts_with("<6>")) << log;
  EXPECT_TRUE(line_with(log, "rig e-stop").starts_with("<4>")) << log;
  EXPECT_TRUE(line_with(log, "reload failed").starts_with("<3>")) << log;
  EXPECT_TRUE(line_with(log, "clip list").starts_with("<7>")) << log;  // a debug line
}

TEST(JournalLog, CriticalIsPriorityTwo) {
  const std::filesystem::path dir = make_service_temp_dir();
  ServiceProcess daemon(MOCAPD_PATH,
                        ServiceLaunch{.args = {"--config", (dir / "missing.toml").string()},
                                      .journal_stream_is_stderr = true});
  EXPECT_EQ(daemon.wait_exit(), 2);
  EXPECT_TRUE(daemon.log().starts_with("<2>configuration error: ")) << daemon.log();
  std::filesystem::remove_all(dir);
}

TEST(JournalLog, StderrElsewhereKeepsTheTerminalFormat) {
  // JOURNAL_STREAM is inherited by whatever the service runs; a daemon whose stderr was
  // redirected to another file writes for a reader, not for the journal.
  const std::filesystem::path dir = make_service_temp_dir();
  { std::ofstream(dir / "journal") << ""; }
  const std::string log = log_of_a_session(ServiceLaunch{.other_journal = dir / "journal"});
  std::filesystem::remove_all(dir);
  const std::string listening = line_with(log, "listening on");
  EXPECT_TRUE(std::regex_search(listening, kTimestamp)) << log;
  EXPECT_NE(listening.find("[info]"), std::string::npos) << listening;
  EXPECT_EQ(log.find("<6>"), std::string::npos) << log;
}

}  // namespace
}  // namespace mocap::test
