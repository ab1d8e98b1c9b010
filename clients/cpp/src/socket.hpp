#pragma once
// A connected stream socket (TCP or Unix), or TLS over TCP (a tls:// endpoint), with
// deadline-bounded blocking I/O via poll(2).

#include <chrono>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>

#include "mocap/client/endpoint.hpp"
#include "mocap/net/owned_fd.hpp"
#include "mocap/net/tls_client.hpp"

namespace mocap::client::detail {

using Clock = std::chrono::steady_clock;

class Socket {
 public:
  // Tries every address the host resolves to, then (endpoint.tls) the TLS handshake with `tls`,
  // all within `timeout`; throws ConnectionError naming the endpoint (and what TLS refused).
  static Socket connect(const Endpoint& endpoint, std::chrono::milliseconds timeout,
                        const net::TlsClientOptions& tls = {});

  Socket() = default;

  bool is_open() const noexcept { return fd_.is_open(); }
  void close() noexcept {
    tls_.reset();
    fd_.reset();
  }

  // Sends every byte before `deadline` or throws ConnectionError.
  void send_all(std::span<const std::byte> bytes, Clock::time_point deadline);
  // Bytes read into `buffer` (0 = the peer closed), or nullopt when `deadline` passed first.
  std::optional<std::size_t> receive_some(std::span<std::byte> buffer, Clock::time_point deadline);

 private:
  explicit Socket(int fd) noexcept : fd_(fd) {}
  std::optional<std::size_t> receive_tls(std::span<std::byte> buffer, Clock::time_point deadline);
  // true when the fd is ready for `events` before the deadline.
  bool wait_for(short events, Clock::time_point deadline);

  net::OwnedFd fd_;
  std::unique_ptr<net::TlsClient> tls_;  // set for a tls:// endpoint
};

}  // namespace mocap::client::detail
