#pragma once
// Listening sockets (TCP v4/v6 and Unix domain) that hand accepted streams to a callback.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <asio/basic_socket_acceptor.hpp>
#include <asio/generic/stream_protocol.hpp>
#include <asio/io_context.hpp>
#include <asio/steady_timer.hpp>

#include "config.hpp"

namespace mocap::daemon {

using StreamSocket = asio::generic::stream_protocol::socket;

// Who is on the other end, as the per-peer connection limit counts peers: a TCP peer by its IP
// address ("192.0.2.7", "2001:db8::1"; an IPv4-mapped IPv6 address as the IPv4 one), a Unix
// socket peer by the user it connects as ("uid 1000"). "?" when the system cannot tell.
std::string peer_of(StreamSocket& socket);

class Listener {
 public:
  using AcceptHandler = std::function<void(StreamSocket, bool is_tcp)>;

  // Binds and listens; throws std::runtime_error naming the endpoint on failure. A stale Unix
  // socket file left by a previous run is replaced; any other existing file is an error.
  Listener(asio::io_context& io, const EndpointSpec& spec, AcceptHandler on_accept);
  ~Listener();
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;

  void start();
  void stop();
  // The bound address in --listen syntax, with the real port ("127.0.0.1:40123",
  // "tls://[::1]:40124").
  const std::string& bound() const noexcept { return bound_; }
  // A TCP listener on an address other machines can reach (not 127.0.0.0/8 or ::1).
  bool reachable_off_machine() const noexcept { return reachable_off_machine_; }

 private:
  void accept_next();

  asio::io_context& io_;
  EndpointSpec spec_;
  asio::basic_socket_acceptor<asio::generic::stream_protocol> acceptor_;
  asio::steady_timer retry_timer_;
  AcceptHandler on_accept_;
  std::string bound_;
  bool reachable_off_machine_ = false;
  bool stopped_ = false;
};

}  // namespace mocap::daemon
