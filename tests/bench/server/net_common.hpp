#pragma once
// Plumbing shared by the pose-server load tools: blocking connect + handshake, non-blocking
// frame splitting and sending for epoll loops, request encoding, percentiles, /proc readings.
//
// The tools speak protocol/SPEC.md through mocap::protocol only (no client library), so what
// they measure is the server and the kernel, not a client's decoding.

#include <sys/epoll.h>
#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/protocol/messages.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::bench {

using Clock = std::chrono::steady_clock;

// A tool failure worth one line on stderr and exit status 1.
class ToolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::int64_t now_ns() noexcept;

// "HOST:PORT", "[V6]:PORT" or "unix:/PATH" (mocap::net syntax), connected within 5 s by
// net::connect_stream: blocking fd with TCP_NODELAY. Throws ToolError naming the endpoint.
int connect_to(const std::string& server);
void set_nonblocking(int fd);
void close_fd(int fd) noexcept;

// Blocking: every byte or ToolError.
void write_all(int fd, std::span<const std::byte> bytes);

// Splits a byte stream into frames without decoding payloads. Feed it what read() returned.
class FrameSplitter {
 public:
  struct Frame {
    protocol::FrameHeader header;
    std::span<const std::byte> payload;  // valid until the next feed()/next()
  };
  // Space to read into (at least `want` bytes).
  std::span<std::byte> space(std::size_t want = 64 * 1024);
  void commit(std::size_t bytes) noexcept { end_ += bytes; }
  // The next complete frame, or nullopt (then read more). Throws ToolError on bad magic.
  std::optional<Frame> next();

 private:
  std::vector<std::byte> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
};

// Bytes waiting to go out on a non-blocking socket in an epoll loop.
struct Outbox {
  std::vector<std::byte> bytes;
  std::size_t sent = 0;
  bool want_write = false;  // EPOLLOUT is asked for only while bytes remain
};

// Sends what `fd` takes now, then sets its interest in epoll `ep` to EPOLLIN, plus EPOLLOUT
// while bytes remain (`data` as it was registered). False on a send error (errno says which).
bool flush_outbox(int ep, int fd, epoll_data_t data, Outbox& out);

// Blocking HELLO/WELCOME on `fd`; throws ToolError with the server's ERROR text.
void handshake(int fd, const std::string& client_name);
// Blocking: reads until one whole frame arrives and decodes it. ToolError on EOF.
protocol::Message read_message(int fd, FrameSplitter& splitter);

std::vector<std::byte> encode_frame(std::uint32_t request_id, protocol::Body body);

protocol::QueryMode mode_from_name(const std::string& name);  // ToolError when unknown
protocol::PoseKind kind_from_name(const std::string& name);

// Nearest-rank percentile of an ascending vector (0 when empty).
double percentile(const std::vector<double>& sorted, double fraction);

// VmRSS of `pid` in KiB from /proc/PID/status; nullopt when the process is gone.
std::optional<std::uint64_t> resident_kib(pid_t pid);

// Writes one "key=value" line per figure to stdout after the human summary, so
// scripts/bench-server.sh can pick figures without parsing prose.
void print_figure(const char* key, double value);

}  // namespace mocap::bench
