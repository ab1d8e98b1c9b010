#pragma once
// A one-connection protocol server on 127.0.0.1 driven by a test's handler, for client behaviour
// a real mocapd never shows on demand (replies out of order, POSE frames between replies).

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <thread>
#include <vector>

#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::test {

class ScriptedServer {
 public:
  // Called for every frame the client sends; returns the frames to send back (in order).
  using Handler = std::function<std::vector<protocol::Message>(const protocol::Message&)>;

  explicit ScriptedServer(Handler handler) : handler_(std::move(handler)) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    if (listen_fd_ < 0 || ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), length) != 0 ||
        ::listen(listen_fd_, 1) != 0 ||
        ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0)
      throw std::runtime_error("ScriptedServer: cannot listen on 127.0.0.1");
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this] { serve(); });
  }

  ~ScriptedServer() {
    ::shutdown(listen_fd_, SHUT_RDWR);
    if (connection_fd_ >= 0) ::shutdown(connection_fd_, SHUT_RDWR);
    thread_.join();
    ::close(listen_fd_);
    if (connection_fd_ >= 0) ::close(connection_fd_);
  }

  std::uint16_t port() const noexcept { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

  static protocol::Message welcome(std::uint32_t request_id) {
    return {request_id, protocol::Welcome{.version = 1,
                                          .max_payload_size = protocol::kMaxPayloadSize,
                                          .server_name = "scripted 0.0",
                                          .capabilities = {"query", "subscribe", "time", "stats"}}};
  }

 private:
  void serve() {
    connection_fd_ = ::accept(listen_fd_, nullptr, nullptr);
    if (connection_fd_ < 0) return;
    protocol::FrameParser parser;
    std::vector<std::byte> chunk(4096);
    while (true) {
      const ssize_t got = ::recv(connection_fd_, chunk.data(), chunk.size(), 0);
      if (got <= 0) return;
      std::span<const std::byte> input(chunk.data(), static_cast<std::size_t>(got));
      while (!input.empty()) {
        protocol::Message message;
        const protocol::ParseResult result = parser.parse(input, message);
        input = input.subspan(result.consumed);
        if (result.status != protocol::ParseStatus::complete) continue;
        std::vector<std::byte> out;
        for (const protocol::Message& reply : handler_(message)) protocol::encode(reply, out);
        if (!out.empty() && ::send(connection_fd_, out.data(), out.size(), MSG_NOSIGNAL) < 0)
          return;
      }
    }
  }

  Handler handler_;
  int listen_fd_ = -1;
  std::atomic<int> connection_fd_{-1};
  std::uint16_t port_ = 0;
  std::thread thread_;
};

}  // namespace mocap::test
