#include "net_common.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "mocap/net/connect.hpp"
#include "mocap/net/endpoint.hpp"
#include "mocap/protocol/decode.hpp"
#include "mocap/protocol/encode.hpp"

namespace mocap::bench {

std::int64_t now_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

int connect_to(const std::string& server) {
  net::Endpoint endpoint;
  try {
    endpoint = net::parse_endpoint(server, net::Role::connect);
  } catch (const net::EndpointError& e) {
    throw ToolError("server address '" + server + "': " + e.what());
  }
  try {
    return net::connect_stream(endpoint, {});
  } catch (const net::ConnectError& e) {
    throw ToolError(e.what());
  }
}

void set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0)
    throw ToolError("fcntl(O_NONBLOCK): " + std::string(std::strerror(errno)));
}

void close_fd(int fd) noexcept {
  if (fd >= 0) ::close(fd);
}

void write_all(int fd, std::span<const std::byte> bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw ToolError("send: " + std::string(std::strerror(errno)));
    }
    bytes = bytes.subspan(static_cast<std::size_t>(n));
  }
}

bool flush_outbox(int ep, int fd, epoll_data_t data, Outbox& out) {
  while (out.sent < out.bytes.size()) {
    const ssize_t n =
        ::send(fd, out.bytes.data() + out.sent, out.bytes.size() - out.sent, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EAGAIN) break;
      if (errno == EINTR) continue;
      return false;
    }
    out.sent += static_cast<std::size_t>(n);
  }
  if (out.sent == out.bytes.size()) out.bytes.clear(), out.sent = 0;
  const bool want = !out.bytes.empty();
  if (want != out.want_write) {
    epoll_event mod{};
    mod.events = EPOLLIN | (want ? EPOLLOUT : 0u);
    mod.data = data;
    ::epoll_ctl(ep, EPOLL_CTL_MOD, fd, &mod);
    out.want_write = want;
  }
  return true;
}

std::span<std::byte> FrameSplitter::space(std::size_t want) {
  if (begin_ == end_) begin_ = end_ = 0;
  if (buffer_.size() - end_ < want) {
    // Compact first; grow only when a frame is larger than what is free.
    if (begin_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    if (buffer_.size() - end_ < want) buffer_.resize(end_ + want);
  }
  return std::span(buffer_).subspan(end_, buffer_.size() - end_);
}

std::optional<FrameSplitter::Frame> FrameSplitter::next() {
  const std::size_t have = end_ - begin_;
  if (have < protocol::kHeaderSize) return std::nullopt;
  const std::span<const std::byte> head(buffer_.data() + begin_, protocol::kHeaderSize);
  if (!protocol::has_magic_prefix(head))
    throw ToolError("stream lost: a frame does not start with MCAP");
  const protocol::FrameHeader header =
      protocol::read_header(std::span<const std::byte, protocol::kHeaderSize>(head));
  if (have < protocol::kHeaderSize + header.payload_size) {
    // Make sure space() can hold the whole frame on the next read.
    if (buffer_.size() - begin_ < protocol::kHeaderSize + header.payload_size) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, have);
      end_ = have;
      begin_ = 0;
      buffer_.resize(std::max(buffer_.size(), protocol::kHeaderSize + header.payload_size));
    }
    return std::nullopt;
  }
  Frame frame{header, std::span<const std::byte>(buffer_.data() + begin_ + protocol::kHeaderSize,
                                                 header.payload_size)};
  begin_ += protocol::kHeaderSize + header.payload_size;
  return frame;
}

protocol::Message read_message(int fd, FrameSplitter& splitter) {
  for (;;) {
    if (auto frame = splitter.next()) {
      const auto type = protocol::message_type_from_code(frame->header.type_code);
      if (!type)
        throw ToolError("server sent unknown type " + std::to_string(frame->header.type_code));
      protocol::Message message;
      message.request_id = frame->header.request_id;
      if (auto error = protocol::decode_payload(*type, frame->payload, message.body))
        throw ToolError("server sent a bad frame: " + *error);
      return message;
    }
    const auto space = splitter.space();
    const ssize_t n = ::recv(fd, space.data(), space.size(), 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw ToolError(n == 0 ? "server closed the connection" : std::strerror(errno));
    splitter.commit(static_cast<std::size_t>(n));
  }
}

std::vector<std::byte> encode_frame(std::uint32_t request_id, protocol::Body body) {
  std::vector<std::byte> frame;
  protocol::encode(protocol::Message{request_id, std::move(body)}, frame);
  return frame;
}

void handshake(int fd, const std::string& client_name) {
  write_all(fd, encode_frame(1, protocol::Hello{{protocol::kProtocolVersion}, client_name}));
  FrameSplitter splitter;
  const protocol::Message reply = read_message(fd, splitter);
  if (const auto* error = std::get_if<protocol::Error>(&reply.body))
    throw ToolError("HELLO refused: " + error->text);
  if (!std::holds_alternative<protocol::Welcome>(reply.body))
    throw ToolError("HELLO answered with something other than WELCOME");
}

protocol::QueryMode mode_from_name(const std::string& name) {
  if (name == "raw") return protocol::QueryMode::raw;
  if (name == "fit") return protocol::QueryMode::fit;
  if (name == "loop") return protocol::QueryMode::loop;
  throw ToolError("--mode: expected raw, fit or loop, got '" + name + "'");
}

protocol::PoseKind kind_from_name(const std::string& name) {
  if (name == "dof_values") return protocol::PoseKind::dof_values;
  if (name == "local_quaternions") return protocol::PoseKind::local_quaternions;
  if (name == "world_transforms") return protocol::PoseKind::world_transforms;
  if (name == "world_tips") return protocol::PoseKind::world_tips;
  throw ToolError(
      "--kind: expected dof_values, local_quaternions, world_transforms or "
      "world_tips, got '" +
      name + "'");
}

double percentile(const std::vector<double>& sorted, double fraction) {
  if (sorted.empty()) return 0.0;
  const auto rank =
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank == 0 ? 0 : rank - 1)];
}

std::optional<std::uint64_t> resident_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stoull(line.substr(6));
  return std::nullopt;
}

void print_figure(const char* key, double value) { std::printf("%s=%.6g\n", key, value); }

}  // namespace mocap::bench
