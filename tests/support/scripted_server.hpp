#pragma once
// A protocol server on 127.0.0.1 driven by a test's handler, for behaviour a real mocapd never
// shows on demand: replies out of order, POSE frames between replies, or rules broken on purpose.
// Accepts any number of connections; the handler sees every frame of every one, one at a time.

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::test {

class ScriptedServer {
 public:
  // Called for every frame a client sends; returns the frames to send back (in order).
  using Handler = std::function<std::vector<protocol::Message>(const protocol::Message&)>;

  explicit ScriptedServer(Handler handler) : handler_(std::move(handler)) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    if (listen_fd_ < 0 || ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), length) != 0 ||
        ::listen(listen_fd_, 16) != 0 ||
        ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      if (listen_fd_ >= 0) ::close(listen_fd_);
      throw std::runtime_error("ScriptedServer: cannot listen on 127.0.0.1");
    }
    port_ = ntohs(address.sin_port);
    acceptor_ = std::thread([this] { accept_loop(); });
  }

  ScriptedServer(const ScriptedServer&) = delete;
  ScriptedServer& operator=(const ScriptedServer&) = delete;

  ~ScriptedServer() {
    ::shutdown(listen_fd_, SHUT_RDWR);
    acceptor_.join();
    // The acceptor is gone, so the lists no longer change.
    for (const int fd : connections_) ::shutdown(fd, SHUT_RDWR);
    for (std::thread& session : sessions_) session.join();
    for (const int fd : connections_) ::close(fd);
    ::close(listen_fd_);
  }

  std::uint16_t port() const noexcept { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

  // Later replies are encoded in the layout of `version` (CLIPS differs: SPEC.md 5.5).
  static protocol::Message welcome(std::uint32_t request_id,
                                   std::uint16_t version = protocol::kProtocolVersion) {
    return {request_id, protocol::Welcome{.version = version,
                                          .max_payload_size = protocol::kMaxPayloadSize,
                                          .server_name = "scripted 0.0",
                                          .capabilities = {"query", "subscribe", "time", "stats"}}};
  }

 private:
  void accept_loop() {
    for (;;) {
      const int fd = ::accept(listen_fd_, nullptr, nullptr);
      if (fd < 0) return;  // shut down by the destructor
      connections_.push_back(fd);
      sessions_.emplace_back([this, fd] { serve(fd); });
    }
  }

  void serve(int fd) {
    protocol::FrameParser parser;
    std::uint16_t version = protocol::kProtocolVersion;
    std::vector<std::byte> chunk(65536);
    for (;;) {
      const ssize_t got = ::recv(fd, chunk.data(), chunk.size(), 0);
      if (got <= 0) return;
      std::span<const std::byte> input(chunk.data(), static_cast<std::size_t>(got));
      while (!input.empty()) {
        protocol::Message message;
        const protocol::ParseResult result = parser.parse(input, message);
        input = input.subspan(result.consumed);
        if (result.status == protocol::ParseStatus::bad && !result.recoverable) return;
        if (result.status != protocol::ParseStatus::complete) continue;
        std::vector<std::byte> out;
        {
          const std::scoped_lock lock(handler_mutex_);
          for (const protocol::Message& reply : handler_(message)) {
            protocol::encode(reply, out, version);
            if (const auto* welcome = std::get_if<protocol::Welcome>(&reply.body))
              version = welcome->version;
          }
        }
        if (!out.empty() && ::send(fd, out.data(), out.size(), MSG_NOSIGNAL) < 0) return;
      }
    }
  }

  Handler handler_;
  std::mutex handler_mutex_;
  int listen_fd_ = -1;
  std::uint16_t port_ = 0;
  std::thread acceptor_;
  // Written only by the acceptor thread, read by the destructor after joining it.
  std::vector<int> connections_;
  std::vector<std::thread> sessions_;
};

}  // namespace mocap::test
