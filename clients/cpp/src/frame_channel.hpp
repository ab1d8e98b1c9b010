#pragma once
// Whole protocol messages over a Socket: encodes outgoing frames, and feeds received bytes to a
// FrameParser. Any bad frame from the server closes the channel (the client cannot answer it).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"
#include "socket.hpp"

namespace mocap::client::detail {

class FrameChannel {
 public:
  explicit FrameChannel(Socket socket);

  bool is_open() const noexcept { return socket_.is_open(); }
  void close() noexcept { socket_.close(); }
  // The protocol version WELCOME picked: frames are encoded and decoded in its layouts
  // (std::invalid_argument for a version the codec does not speak).
  void set_version(std::uint16_t version) { parser_.set_version(version); }

  // Encodes and sends one frame; EncodeError (invalid message) leaves the channel usable.
  void send(const protocol::Message& message, Clock::time_point deadline);
  // Several frames in one write (pipelining).
  void send_batch(const std::vector<protocol::Message>& messages, Clock::time_point deadline);

  // The next message, or nullopt when `deadline` passes first. ConnectionError when the server
  // closed the connection, ProtocolError for an invalid frame (the channel is then closed).
  std::optional<protocol::Message> receive(Clock::time_point deadline);

  // Steady-clock time at which the last returned message's final bytes were read.
  Clock::time_point last_receive_time() const noexcept { return last_receive_time_; }
  std::uint64_t bytes_received() const noexcept { return bytes_received_; }

 private:
  std::optional<protocol::Message> parse_buffered();

  Socket socket_;
  protocol::FrameParser parser_;
  std::vector<std::byte> inbox_;
  std::size_t inbox_begin_ = 0;
  std::size_t inbox_end_ = 0;
  std::vector<std::byte> outbox_;
  Clock::time_point last_receive_time_{};
  std::uint64_t bytes_received_ = 0;
};

}  // namespace mocap::client::detail
