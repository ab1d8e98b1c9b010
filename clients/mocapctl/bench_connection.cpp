#include "bench_connection.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

#include "bench_socket.hpp"
#include "mocap/client/errors.hpp"
#include "mocap/protocol/decode.hpp"
#include "mocap/protocol/encode.hpp"

namespace mocap::ctl {
namespace {

template <class T>
T load(const std::byte* at) noexcept {
  T value;
  std::memcpy(&value, at, sizeof value);
  if constexpr (std::endian::native == std::endian::big) {
    T swapped = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i)
      swapped = static_cast<T>((swapped << 8) | ((value >> (8 * i)) & 0xFF));
    value = swapped;
  }
  return value;
}

// One recv takes whatever has arrived (many pipelined replies); a partial frame stays in place
// and only it moves to the front when the free space runs low.
constexpr std::size_t kReceiveBuffer = 512 * 1024;
constexpr std::size_t kMinFree = 64 * 1024;

}  // namespace

std::string count_poses(std::span<const std::byte> payload, std::uint32_t& poses) {
  // SPEC.md 4.3 + 5.9: kind u8, flags u8, bone_count u16, bones u16[n], values_per_bone u8[n],
  // time_count u32, then time_count x (clip_time f64, values f64[v]).
  if (payload.size() < 8) return "POSES: payload of " + std::to_string(payload.size()) + " bytes";
  const std::size_t bones = load<std::uint16_t>(payload.data() + 2);
  const std::size_t header = 4 + 3 * bones + 4;
  if (payload.size() < header) return "POSES: layout truncated";
  std::size_t per_pose = 0;
  for (std::size_t b = 0; b < bones; ++b)
    per_pose += static_cast<std::size_t>(payload[4 + 2 * bones + b]);
  poses = load<std::uint32_t>(payload.data() + 4 + 3 * bones);
  const std::size_t expected = header + static_cast<std::size_t>(poses) * 8 * (1 + per_pose);
  if (payload.size() != expected)
    return "POSES: " + std::to_string(payload.size()) + " payload bytes, the layout and " +
           std::to_string(poses) + " poses need " + std::to_string(expected);
  return {};
}

BenchConnection::BenchConnection(const client::Endpoint& endpoint, int timeout_ms,
                                 const net::TlsClientOptions& tls, bool full_decode)
    : socket_(endpoint, timeout_ms, tls),
      timeout_ms_(timeout_ms),
      full_decode_(full_decode),
      in_(kReceiveBuffer) {
  std::vector<std::byte> hello;
  protocol::encode(
      protocol::Message{1, protocol::Hello{{protocol::kProtocolVersion}, "mocapctl-bench"}}, hello);
  socket_.send_all(hello, timeout_ms_, "HELLO not sent");
  const Frame frame = wait_frame();
  const auto type = protocol::message_type_from_code(frame.header.type_code);
  if (!type || (*type != protocol::MessageType::welcome && *type != protocol::MessageType::error))
    throw client::ProtocolError("HELLO answered with type " +
                                std::to_string(frame.header.type_code));
  if (auto error = protocol::decode_payload(*type, frame.payload, body_))
    throw client::ProtocolError("bad reply to HELLO: " + *error);
  if (const auto* refused = std::get_if<protocol::Error>(&body_))
    throw client::ServerError(refused->code, frame.header.request_id, refused->failed_type,
                              refused->text);
  if (begin_ != end_) throw client::ProtocolError("unrequested frame after WELCOME");
  begin_ = end_ = 0;
}

std::size_t BenchConnection::send_some(std::span<const std::byte> bytes) {
  return socket_.send_available(bytes);
}

bool BenchConnection::take_frame(Frame& frame) {
  const std::size_t have = end_ - begin_;
  if (have < protocol::kHeaderSize) return false;
  const std::byte* at = in_.data() + begin_;
  if (!protocol::has_magic_prefix(std::span(at, 4)))
    throw client::ProtocolError("reply without the MCAP magic");
  const protocol::FrameHeader header =
      protocol::read_header(std::span<const std::byte, protocol::kHeaderSize>(at, 16));
  if (header.payload_size > protocol::kMaxPayloadSize)
    throw client::ProtocolError("reply payload of " + std::to_string(header.payload_size) +
                                " bytes exceeds the limit");
  const std::size_t whole = protocol::kHeaderSize + header.payload_size;
  if (have < whole) return false;
  begin_ += whole;
  frame = {header, std::span(at + protocol::kHeaderSize, header.payload_size)};
  return true;
}

void BenchConnection::make_room() {
  std::size_t need = kMinFree;
  if (end_ - begin_ >= protocol::kHeaderSize)  // a partial frame: room for all of it
    need = std::max(need, protocol::kHeaderSize + load<std::uint32_t>(in_.data() + begin_ + 4) -
                              (end_ - begin_));
  if (begin_ == end_) begin_ = end_ = 0;
  if (in_.size() - end_ >= need) return;
  // Only the partial frame at the end moves (a few bytes to one frame).
  if (begin_ != 0) {
    std::memmove(in_.data(), in_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (in_.size() - end_ < need) in_.resize(end_ + std::max(need, kReceiveBuffer));
}

bool BenchConnection::read_available() {
  make_room();
  return socket_.receive_available(in_, end_);
}

BenchConnection::Frame BenchConnection::wait_frame() {
  Frame frame;
  while (!take_frame(frame)) {
    socket_.wait_readable(timeout_ms_, "no reply to HELLO");
    read_available();
  }
  return frame;
}

void BenchConnection::receive(std::vector<Reply>& replies) {
  // A read stops early only with the buffer full; TLS may then still hold decrypted replies.
  do {
    if (!read_available()) return;
    Frame frame;
    while (take_frame(frame)) replies.push_back(check_reply(frame));
  } while (socket_.has_buffered());
}

BenchConnection::Reply BenchConnection::check_reply(const Frame& frame) {
  Reply reply{frame.header.request_id, 0};
  const auto type = protocol::message_type_from_code(frame.header.type_code);
  if (type == protocol::MessageType::poses && !full_decode_) {
    if (auto problem = count_poses(frame.payload, reply.poses); !problem.empty())
      throw client::ProtocolError(problem);
    return reply;
  }
  if (!type)
    throw client::ProtocolError("reply of unknown type " + std::to_string(frame.header.type_code));
  if (auto error = protocol::decode_payload(*type, frame.payload, body_))
    throw client::ProtocolError("bad reply: " + *error);
  if (const auto* poses = std::get_if<protocol::Poses>(&body_)) {
    reply.poses = static_cast<std::uint32_t>(poses->clip_times.size());
    return reply;
  }
  if (const auto* error = std::get_if<protocol::Error>(&body_))
    throw client::ServerError(error->code, frame.header.request_id, error->failed_type,
                              error->text);
  throw client::ProtocolError("QUERY answered with " +
                              std::string(protocol::message_type_name(*type)));
}

}  // namespace mocap::ctl
