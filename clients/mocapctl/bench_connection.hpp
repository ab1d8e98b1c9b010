#pragma once
// One `mocapctl bench` connection: a socket (plain or TLS, bench_socket.hpp) that speaks SPEC.md
// frames directly, so the load generator spends its time on the wire rather than on decoding
// what it only counts. After the TLS and HELLO/WELCOME handshakes (waited for) the connection is
// driven by the caller's epoll loop (bench_command.cpp): send_some() writes what the socket
// takes, receive() reads what has arrived and checks every complete reply in place in the
// receive buffer.
//
// By default a reply is checked, not decoded: it must be POSES (an ERROR is decoded and thrown)
// with a valid layout header whose payload size matches its time count exactly; the pose values
// are not parsed. `full_decode` decodes and validates every POSES completely (every double
// checked finite), the cost a real client pays.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "bench_socket.hpp"
#include "mocap/client/endpoint.hpp"
#include "mocap/net/tls_client.hpp"
#include "mocap/protocol/messages.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::ctl {

class BenchConnection {
 public:
  // Connects (with TLS for a tls:// endpoint, checked as `tls` says) and performs HELLO/WELCOME;
  // throws client::ConnectionError / ServerError / ProtocolError like the client library.
  BenchConnection(const client::Endpoint& endpoint, int timeout_ms,
                  const net::TlsClientOptions& tls, bool full_decode);

  int fd() const noexcept { return socket_.fd(); }
  const BenchSocket& socket() const noexcept { return socket_; }

  // Writes as much of `bytes` as the socket takes without blocking; returns the count written.
  std::size_t send_some(std::span<const std::byte> bytes);

  struct Reply {
    // A wire without request ids (RESP) answers in request order: its replies carry kInOrder
    // and stand for the next unanswered request of their batch. SPEC.md ids are never 0 here.
    static constexpr std::uint32_t kInOrder = 0;
    std::uint32_t request_id = 0;
    std::uint32_t poses = 0;  // values, for RESP: 1 per GET
  };
  // Non-blocking reads of what has arrived (including what TLS holds decrypted, which epoll does
  // not report); appends every complete, checked POSES reply to `replies`. A closed connection
  // or a bad reply throws; ERROR -> ServerError.
  void receive(std::vector<Reply>& replies);

 private:
  struct Frame {
    protocol::FrameHeader header;
    std::span<const std::byte> payload;
  };
  // The next complete frame in the buffer, if any (checks magic and size limit).
  bool take_frame(Frame& frame);
  // Makes room after end_ for the rest of a partial frame at begin_, and for at least kMinFree
  // bytes (moves the partial frame to the front).
  void make_room();
  Reply check_reply(const Frame& frame);
  // One non-blocking read into the buffer (room made first); false when nothing had arrived.
  // Throws ConnectionError when the server closed the connection or the read failed.
  bool read_available();
  // Blocking read of one frame, for the handshake.
  Frame wait_frame();

  BenchSocket socket_;
  int timeout_ms_ = 5000;
  bool full_decode_ = false;
  std::vector<std::byte> in_;
  std::size_t begin_ = 0, end_ = 0;
  protocol::Body body_;  // reused by full decode
};

// Pose count of a POSES payload from its layout header and time count, after checking that the
// payload is exactly as long as they say. Empty string on success, else the reason.
std::string count_poses(std::span<const std::byte> payload, std::uint32_t& poses);

}  // namespace mocap::ctl
