#pragma once
// One connection of `mocapctl bench --redis`: the lean RESP client the pose benchmark is
// compared with. It is driven by the same epoll loop, batches and timing as the mocapd
// connections (bench_command.cpp), so both servers face identical clients: a GET per request,
// written in pipelined batches, every reply checked in place (a bulk string of the key's length)
// and counted, its bytes not copied.
//
// RESP has no request ids: replies come in request order, so every reply is reported with
// request id Reply::kInOrder and the loop takes it as the next unanswered request of its batch.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "bench_connection.hpp"
#include "bench_socket.hpp"
#include "mocap/client/endpoint.hpp"
#include "mocap/net/tls_client.hpp"

namespace mocap::ctl {

class RespConnection {
 public:
  // Connects (with TLS for a tls:// endpoint, checked as `tls` says), then checks with one GET,
  // waited for, that `key` holds a string value; throws client::ConnectionError, or
  // client::ProtocolError for a redis error or a reply that is not one.
  RespConnection(const client::Endpoint& endpoint, int timeout_ms, const net::TlsClientOptions& tls,
                 const std::string& key);

  int fd() const noexcept { return socket_.fd(); }
  const BenchSocket& socket() const noexcept { return socket_; }
  std::size_t value_size() const noexcept { return value_size_; }

  std::size_t send_some(std::span<const std::byte> bytes);
  // Non-blocking reads of what has arrived (including what TLS holds decrypted); appends a
  // Reply{kInOrder, 1} per complete, checked GET reply.
  void receive(std::vector<BenchConnection::Reply>& replies);

 private:
  // Length of the complete reply at begin_ (0 while incomplete); throws on a reply that is not
  // a bulk string of value_size_ bytes (or, before value_size_ is known, of any size).
  std::size_t complete_reply(bool learn_size);
  void make_room();

  BenchSocket socket_;
  std::vector<std::byte> in_;
  std::size_t begin_ = 0, end_ = 0;
  std::size_t value_size_ = 0;
};

// The GET request of `key` in RESP ("*2\r\n$3\r\nGET\r\n$N\r\nKEY\r\n"), appended to `out`.
void append_resp_get(const std::string& key, std::vector<std::byte>& out);

}  // namespace mocap::ctl
