#pragma once
// A connected stream socket (TCP or Unix) with deadline-bounded blocking I/O via poll(2).

#include <chrono>
#include <cstddef>
#include <optional>
#include <span>

#include "mocap/client/endpoint.hpp"
#include "mocap/net/owned_fd.hpp"

namespace mocap::client::detail {

using Clock = std::chrono::steady_clock;

class Socket {
 public:
  // Tries every address the host resolves to; throws ConnectionError naming the endpoint.
  static Socket connect(const Endpoint& endpoint, std::chrono::milliseconds timeout);

  Socket() = default;

  bool is_open() const noexcept { return fd_.is_open(); }
  void close() noexcept { fd_.reset(); }

  // Sends every byte before `deadline` or throws ConnectionError.
  void send_all(std::span<const std::byte> bytes, Clock::time_point deadline);
  // Bytes read into `buffer` (0 = the peer closed), or nullopt when `deadline` passed first.
  std::optional<std::size_t> receive_some(std::span<std::byte> buffer, Clock::time_point deadline);

 private:
  explicit Socket(int fd) noexcept : fd_(fd) {}
  // true when the fd is ready for `events` before the deadline.
  bool wait_for(short events, Clock::time_point deadline);

  net::OwnedFd fd_;
};

}  // namespace mocap::client::detail
