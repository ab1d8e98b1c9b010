#pragma once
// StreamEngine tests in-process: demo-clip streams whose POSE frames go over a socketpair, and
// a reader for the client end.

#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <span>
#include <thread>
#include <vector>

#include "demo_stream.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "stream_engine.hpp"

namespace mocap::daemon {

// Declare these before the engine, so they outlive it and no send hits a closed socket.
struct SocketPair {
  int server = -1, client = -1;
  SocketPair() {
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) == 0) {
      server = fds[0];
      client = fds[1];
    }
  }
  ~SocketPair() {
    if (server >= 0) ::close(server);
    if (client >= 0) ::close(client);
  }
  SocketPair(const SocketPair&) = delete;
  SocketPair& operator=(const SocketPair&) = delete;
};

inline std::shared_ptr<StreamEntry> make_socket_entry(
    const std::shared_ptr<const motion::Clip>& clip, double rate_hz, int fd, std::uint32_t id,
    bool catch_up = false) {
  return std::make_shared<StreamEntry>(
      make_demo_stream(clip, rate_hz, 0.0, SteadyClock::now(), id, catch_up),
      std::make_shared<SessionOutput>(fd), std::weak_ptr<StreamOwner>{});
}

// The first `count` POSE frames read from `fd` (fewer if `patience` passes first).
inline std::vector<protocol::Pose> read_poses(
    int fd, int count, std::chrono::milliseconds patience = std::chrono::milliseconds(5000)) {
  protocol::FrameParser parser;
  std::vector<protocol::Pose> poses;
  const auto give_up = std::chrono::steady_clock::now() + patience;
  while (static_cast<int>(poses.size()) < count && std::chrono::steady_clock::now() < give_up) {
    std::byte chunk[8192];
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, MSG_DONTWAIT);
    if (n <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    // The parser buffers a partial frame itself (need_more consumes everything it is given).
    std::span<const std::byte> input(chunk, static_cast<std::size_t>(n));
    while (!input.empty()) {
      protocol::Message message;
      const protocol::ParseResult result = parser.parse(input, message);
      if (result.status == protocol::ParseStatus::need_more) break;
      EXPECT_EQ(result.status, protocol::ParseStatus::complete) << result.reason;
      if (result.status != protocol::ParseStatus::complete) return poses;
      poses.push_back(std::get<protocol::Pose>(message.body));
      input = input.subspan(result.consumed);
    }
  }
  if (static_cast<int>(poses.size()) > count) poses.resize(static_cast<std::size_t>(count));
  return poses;
}

}  // namespace mocap::daemon
