#pragma once
// The rig's command log file (`[rig] command_log`): whole lines (formatted by
// mocap/rig/command_log.hpp), buffered by the rig thread and written at most every
// `command_log_flush_ms` (or sooner when kRigCommandLogFlushBytes are waiting), each flush one
// write(2) of whole lines. Every write is checked: a failure (disk full, file size limit, I/O
// error) cuts the file back to its last whole line, is logged, shows in STATS (rig.command_log =
// failed, rig.command_log_errors) and stops the log there (a log with a hole in it would replay
// wrong); the rig goes on. Used by the rig thread only (and by start/stop around it): no locking.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace mocap::daemon {

// A flush happens at the latest when this many bytes wait, whatever the interval.
inline constexpr std::size_t kRigCommandLogFlushBytes = 256 * 1024;

struct RigCommandLogStatus {
  std::string state = "off";        // "off" (no command_log), "ok", "failed"
  std::uint64_t errors = 0;         // failed writes, truncations, fsync/close failures
  std::uint64_t bytes = 0;          // whole lines in the file
  std::uint64_t lines_dropped = 0;  // lines not written because the log had failed
  std::string last_error;           // the newest failure, naming the file and the reason
};

class RigCommandLog {
 public:
  // Creates (truncates) `path` and writes `header` at once. Throws std::runtime_error naming
  // the file and the reason when it cannot open or write it.
  RigCommandLog(std::filesystem::path path, std::chrono::milliseconds flush_interval,
                const std::string& header);
  ~RigCommandLog();  // close()
  RigCommandLog(const RigCommandLog&) = delete;
  RigCommandLog& operator=(const RigCommandLog&) = delete;

  // `lines`: one or more whole lines, each ending in '\n'.
  void append(std::string_view lines);
  // Writes the buffered lines when the flush interval has passed since the last flush (or
  // enough bytes wait). `now_ns`: CLOCK_MONOTONIC.
  void flush_if_due(std::int64_t now_ns);
  // Writes the buffered lines now; false after a failure.
  bool flush();
  // Flushes, fsyncs and closes; failures are reported like write failures. Idempotent.
  void close();

  const RigCommandLogStatus& status() const noexcept { return status_; }

 private:
  bool write_buffer();
  void fail(const std::string& what, int error);

  std::filesystem::path path_;
  std::int64_t flush_interval_ns_;
  int fd_ = -1;
  std::string buffer_;  // whole lines not yet written
  std::int64_t last_flush_ns_ = 0;
  bool started_ = false;  // the header is written: failures from here on are logged
  RigCommandLogStatus status_;
};

}  // namespace mocap::daemon
