#pragma once
// The socket both `mocapctl bench` wires share (SPEC.md frames in bench_connection.hpp, RESP in
// resp_connection.hpp): plain TCP, a Unix socket, or TLS around TCP (net::TlsClient, the one
// TLS client of the project: same verification as every other mocapctl command). It is
// non-blocking from the start; the blocking helpers serve the handshakes that come before the
// timed run, the non-blocking calls the epoll loop (bench_command.cpp).
//
// TLS and epoll: OpenSSL may hold decrypted bytes that the kernel no longer reports as readable,
// so a read goes on until OpenSSL asks for more from the socket (or the buffer is full), and
// has_buffered() tells the caller that what is left must be read without waiting for epoll.

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "mocap/client/endpoint.hpp"
#include "mocap/net/owned_fd.hpp"
#include "mocap/net/tls_client.hpp"

namespace mocap::ctl {

class BenchSocket {
 public:
  // Connects and, for a tls:// endpoint, performs the TLS handshake (checking the server's
  // certificate as `tls` says), all within `timeout_ms`. client::ConnectionError when it cannot:
  // "TLS handshake with tls://HOST:PORT failed: certificate verify failed: ...".
  BenchSocket(const client::Endpoint& endpoint, int timeout_ms, const net::TlsClientOptions& tls);
  BenchSocket(BenchSocket&&) noexcept;
  BenchSocket& operator=(BenchSocket&&) noexcept;
  ~BenchSocket();

  int fd() const noexcept { return fd_.get(); }
  // "TLSv1.3", or empty for a plain socket.
  std::string tls_version() const;

  // Writes as much of `bytes` as the socket takes without blocking; returns the count written.
  std::size_t send_available(std::span<const std::byte> bytes);
  // Reads what has arrived into buffer[end..] without blocking; advances `end`, false when
  // nothing had. Throws client::ConnectionError naming the endpoint when the peer closed the
  // connection or the read failed.
  bool receive_available(std::vector<std::byte>& buffer, std::size_t& end);
  // TLS bytes already decrypted and not yet read: epoll will not report them.
  bool has_buffered() const noexcept;

  // What the last non-blocking call left waiting. Plain sockets, and TLS most of the time, wait
  // for the direction they move bytes in; but OpenSSL's one state machine may need to read
  // before a write can go on (a renegotiation, a KeyUpdate) and to write before a read can. The
  // epoll loop waits for exactly that: waiting for output while a write waits for input would
  // wake it at once, again and again, while the socket stays writable.
  bool send_waits_for_input() const noexcept { return send_waits_for_input_; }
  bool receive_waits_for_output() const noexcept { return receive_waits_for_output_; }

  // Blocking helpers for the handshakes before the timed run, within timeout_ms. They throw
  // ConnectionError("<endpoint>: <what> within <timeout_ms> ms"), e.g. what = "no reply to
  // HELLO"; a TLS write net::TlsClient::write_all's "TLS write to ... timed out ...".
  void send_all(std::span<const std::byte> bytes, int timeout_ms, const std::string& what);
  void wait_readable(int timeout_ms, const std::string& what);

 private:
  void wait_for(net::TlsClient::Status status, net::TlsClient::Clock::time_point deadline,
                int timeout_ms, const std::string& what);

  std::string peer_;  // the endpoint as text, for errors
  net::OwnedFd fd_;
  std::unique_ptr<net::TlsClient> tls_;
  bool send_waits_for_input_ = false;      // the last TLS write returned want_read
  bool receive_waits_for_output_ = false;  // the last TLS read returned want_write
};

}  // namespace mocap::ctl
