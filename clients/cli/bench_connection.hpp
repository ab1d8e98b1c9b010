#pragma once
// One `mocapctl bench` connection: a blocking socket that speaks SPEC.md frames directly, so the
// load generator spends its time on the wire rather than on decoding what it only counts.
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

#include "mocap/client/endpoint.hpp"
#include "mocap/protocol/messages.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::ctl {

class BenchConnection {
 public:
  // Connects and performs HELLO/WELCOME; throws client::ConnectionError / ServerError /
  // ProtocolError like the client library.
  BenchConnection(const client::Endpoint& endpoint, int timeout_ms, bool full_decode);
  ~BenchConnection();
  BenchConnection(BenchConnection&& other) noexcept;
  BenchConnection& operator=(BenchConnection&&) = delete;
  BenchConnection(const BenchConnection&) = delete;
  BenchConnection& operator=(const BenchConnection&) = delete;

  // Writes `bytes` (several encoded requests) completely.
  void send(std::span<const std::byte> bytes);
  // Reads one POSES reply: its request id and pose count. ERROR -> ServerError.
  struct Reply {
    std::uint32_t request_id = 0;
    std::uint32_t poses = 0;
  };
  Reply receive_poses();

 private:
  // The next whole frame (header read, payload in the buffer until the next call).
  struct Frame {
    protocol::FrameHeader header;
    std::span<const std::byte> payload;
  };
  Frame next_frame();

  int fd_ = -1;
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
