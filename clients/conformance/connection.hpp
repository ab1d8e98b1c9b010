#pragma once
// A raw protocol connection for conformance cases: blocking POSIX socket with deadlines (or TLS
// over it, for a tls:// server: the same bytes inside TLS records), frames encoded and parsed
// with mocap::protocol, and direct byte access for malformed-frame cases.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mocap/client/endpoint.hpp"
#include "mocap/net/owned_fd.hpp"
#include "mocap/net/tls_client.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::conformance {

using Millis = std::chrono::milliseconds;

class Connection {
 public:
  // Connects within `timeout` (net::connect_stream: TCP_NODELAY on TCP). receive_buffer > 0 sets
  // SO_RCVBUF before connecting, which keeps the TCP window small for slow-consumer cases.
  // A tls:// endpoint also does the TLS handshake with `tls`. Throws CaseFailure.
  Connection(const client::Endpoint& endpoint, Millis timeout, int receive_buffer = 0,
             const net::TlsClientOptions& tls = {});

  Millis timeout() const noexcept { return timeout_; }
  std::uint32_t next_id() noexcept { return ++last_id_; }

  void send_bytes(std::span<const std::byte> bytes);
  // One send() per byte, so the peer sees the frame arrive in single-byte segments.
  void send_byte_by_byte(std::span<const std::byte> bytes);
  // Encodes and sends; returns the request id used.
  std::uint32_t send(protocol::Body body);
  void send(std::uint32_t request_id, protocol::Body body);

  // The next frame, or nullopt on timeout or end of stream (eof() tells which). A frame the
  // protocol parser rejects is a CaseFailure: a server must never send one.
  std::optional<protocol::Message> receive(Millis timeout);
  std::optional<protocol::Message> receive() { return receive(timeout_); }
  // The next frame that is not a POSE; CaseFailure on timeout or EOF.
  protocol::Message next_reply(const std::string& waiting_for);
  // next_reply(), which must carry `request_id`.
  protocol::Message reply_to(std::uint32_t request_id, const std::string& waiting_for);
  // True if the server closes the connection within `timeout` (frames before EOF are skipped).
  bool closed_within(Millis timeout);
  bool eof() const noexcept { return eof_; }
  // Bytes that arrived but do not yet form a complete frame.
  std::size_t pending_bytes() const noexcept { return pending_.size(); }

  // HELLO offering `version` (the newest by default), expecting WELCOME; later frames are decoded
  // in the layout of the version it picked.
  protocol::Welcome handshake(std::uint16_t version = protocol::kProtocolVersion);
  void shutdown_write();

  static std::vector<std::byte> encode(std::uint32_t request_id, protocol::Body body);

 private:
  // One read of what has arrived into `buffer`: its size, 0 at the end of the stream (or a
  // reset), nullopt when nothing came before `deadline`.
  std::optional<std::size_t> read_some(std::span<std::byte> buffer,
                                       std::chrono::steady_clock::time_point deadline);

  net::OwnedFd fd_;
  std::unique_ptr<net::TlsClient> tls_;
  Millis timeout_;
  std::uint32_t last_id_ = 1000;
  protocol::FrameParser parser_;
  std::vector<std::byte> pending_;
  bool eof_ = false;
};

// A hand-made frame: any type code, flags and claimed size (malformed-frame cases).
std::vector<std::byte> raw_frame(std::uint16_t type, std::uint16_t flags, std::uint32_t request_id,
                                 std::span<const std::byte> payload,
                                 std::optional<std::uint32_t> claimed_size = {});

}  // namespace mocap::conformance
