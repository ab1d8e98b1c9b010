#include "rig_command_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "mocap/rig/cyclic_timer.hpp"

namespace mocap::daemon {

RigCommandLog::RigCommandLog(std::filesystem::path path, std::chrono::milliseconds flush_interval,
                             const std::string& header)
    : path_(std::move(path)),
      flush_interval_ns_(
          std::chrono::duration_cast<std::chrono::nanoseconds>(flush_interval).count()) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error(
        fmt::format("rig.command_log {}: cannot create: {}", path_.string(), std::strerror(errno)));
  status_.state = "ok";
  buffer_ = header;
  if (!flush()) {
    const std::string reason = status_.last_error;
    close();
    throw std::runtime_error(reason);
  }
  started_ = true;
}

RigCommandLog::~RigCommandLog() { close(); }

void RigCommandLog::append(std::string_view lines) {
  if (status_.state != "ok") {
    status_.lines_dropped +=
        static_cast<std::uint64_t>(std::count(lines.begin(), lines.end(), '\n'));
    return;
  }
  buffer_ += lines;
}

void RigCommandLog::flush_if_due(std::int64_t now_ns) {
  if (buffer_.empty()) return;
  if (now_ns - last_flush_ns_ >= flush_interval_ns_ || buffer_.size() >= kRigCommandLogFlushBytes)
    flush();
}

bool RigCommandLog::flush() {
  last_flush_ns_ = rig::monotonic_ns();
  if (status_.state != "ok") return false;
  if (buffer_.empty()) return true;
  const bool written = write_buffer();
  buffer_.clear();
  return written;
}

bool RigCommandLog::write_buffer() {
  // One write(2) for the whole buffer, which ends at a line end; a short write (the file size
  // limit or the disk reached mid-buffer) is retried for the rest, and the retry's error is the
  // reason the log stops.
  std::size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    const int error = n < 0 ? errno : ENOSPC;
    // Keep only whole lines: cut what this flush wrote back to its last complete line.
    const std::size_t last_newline = done == 0 ? std::string::npos : buffer_.rfind('\n', done - 1);
    const std::size_t whole = last_newline == std::string::npos ? 0 : last_newline + 1;
    const auto keep = static_cast<off_t>(status_.bytes + whole);
    if (done > whole && (::ftruncate(fd_, keep) != 0 || ::lseek(fd_, keep, SEEK_SET) < 0)) {
      fail(fmt::format("write failed ({}), then cutting the partly written line failed",
                       std::strerror(error)),
           errno);
      return false;
    }
    status_.bytes += whole;
    const auto lines = static_cast<std::uint64_t>(
        std::count(buffer_.begin() + static_cast<std::ptrdiff_t>(whole), buffer_.end(), '\n'));
    status_.lines_dropped += lines;
    fail("write failed", error);
    return false;
  }
  status_.bytes += done;
  return true;
}

void RigCommandLog::fail(const std::string& what, int error) {
  ++status_.errors;
  const bool first = status_.state == "ok";
  status_.state = "failed";
  status_.last_error =
      fmt::format("rig.command_log {}: {}: {}", path_.string(), what, std::strerror(error));
  if (!started_) return;  // the header: the constructor throws with last_error
  if (first)
    spdlog::error(
        "{}; the command log stops after its last whole line ({} bytes), the rig goes on "
        "(STATS rig.command_log = failed)",
        status_.last_error, status_.bytes);
  else
    spdlog::error("{}", status_.last_error);
}

void RigCommandLog::close() {
  if (fd_ < 0) return;
  flush();
  // Errors a file system reports late (NFS, a full disk on write-back) surface here.
  if (status_.state == "ok" && ::fsync(fd_) != 0 && errno != EINVAL) fail("fsync failed", errno);
  if (::close(fd_) != 0 && status_.state == "ok") fail("close failed", errno);
  fd_ = -1;
}

}  // namespace mocap::daemon
