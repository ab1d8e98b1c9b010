#include "frame_channel.hpp"

#include <span>
#include <string>
#include <utility>

#include "mocap/client/errors.hpp"
#include "mocap/protocol/encode.hpp"

namespace mocap::client::detail {

namespace {
constexpr std::size_t kReadChunk = 64 * 1024;
}

FrameChannel::FrameChannel(Socket socket) : socket_(std::move(socket)), inbox_(kReadChunk) {}

void FrameChannel::send(const protocol::Message& message, Clock::time_point deadline) {
  outbox_.clear();
  protocol::encode(message, outbox_, parser_.version());
  socket_.send_all(outbox_, deadline);
}

void FrameChannel::send_batch(const std::vector<protocol::Message>& messages,
                              Clock::time_point deadline) {
  outbox_.clear();
  for (const protocol::Message& message : messages)
    protocol::encode(message, outbox_, parser_.version());
  socket_.send_all(outbox_, deadline);
}

std::optional<protocol::Message> FrameChannel::parse_buffered() {
  while (inbox_begin_ < inbox_end_) {
    protocol::Message message;
    const std::span<const std::byte> pending(inbox_.data() + inbox_begin_,
                                             inbox_end_ - inbox_begin_);
    const protocol::ParseResult result = parser_.parse(pending, message);
    inbox_begin_ += result.consumed;
    if (result.status == protocol::ParseStatus::complete) return message;
    if (result.status == protocol::ParseStatus::bad) {
      close();
      throw ProtocolError("invalid frame from the server (" +
                          std::string(protocol::error_code_name(result.error)) +
                          "): " + result.reason);
    }
  }
  inbox_begin_ = inbox_end_ = 0;
  return std::nullopt;
}

std::optional<protocol::Message> FrameChannel::receive(Clock::time_point deadline) {
  while (true) {
    if (std::optional<protocol::Message> message = parse_buffered()) return message;
    if (!socket_.is_open()) throw ConnectionError("connection closed");
    const std::optional<std::size_t> got = socket_.receive_some(inbox_, deadline);
    if (!got) return std::nullopt;
    if (*got == 0) {
      const bool mid_frame = parser_.buffered() > 0;
      close();
      throw ConnectionError(mid_frame ? "server closed the connection in the middle of a frame"
                                      : "server closed the connection");
    }
    last_receive_time_ = Clock::now();
    bytes_received_ += *got;
    inbox_begin_ = 0;
    inbox_end_ = *got;
  }
}

}  // namespace mocap::client::detail
