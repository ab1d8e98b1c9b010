#pragma once
// The daemon's logger. On a terminal, a pipe or a file: spdlog's usual stderr lines with time,
// name and level. Under systemd, when stderr is the journal's stream (JOURNAL_STREAM names
// stderr's device:inode, systemd.exec(5)): each line starts with its syslog priority ("<4>"
// warning, sd-daemon(3)) and carries no timestamp, so the journal files it at that priority
// (`journalctl -p warning`) and stamps it itself.

#include <sys/stat.h>

#include <memory>
#include <string>

#include <spdlog/common.h>
#include <spdlog/logger.h>

namespace mocap::daemon {

// Whether `journal_stream` (JOURNAL_STREAM's value, "DEVICE:INODE" in decimal) names the file
// `file` describes. False for null, malformed or other files: output that was redirected
// somewhere else keeps the terminal format.
bool names_journal_stream(const char* journal_stream, const struct stat& file) noexcept;

// The syslog priority of a spdlog level: critical 2, error 3, warning 4, info 6, debug and
// trace 7.
int syslog_priority(spdlog::level::level_enum level) noexcept;

// The logger `name` writing to stderr in the format above for where stderr goes.
std::shared_ptr<spdlog::logger> make_daemon_logger(const std::string& name);

}  // namespace mocap::daemon
