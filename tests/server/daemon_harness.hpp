#pragma once
// Test harness: runs the real mocapd binary on ephemeral endpoints and talks to it over a plain
// socket with mocap::protocol's encoder and FrameParser.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::test {

inline std::filesystem::path make_temp_dir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "mocapd-test-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

// A mocapd child process. Its endpoints come from --port-file.
class DaemonProcess {
 public:
  explicit DaemonProcess(std::vector<std::string> args, bool expect_start = true)
      : dir_(make_temp_dir()) {
    const std::string port_file = (dir_ / "endpoints").string();
    args.insert(args.begin(), {MOCAPD_PATH, "--port-file", port_file, "--log-level", "warn"});
    pid_ = ::fork();
    if (pid_ == 0) {
      // Dies with the test process, so a crashed or timed-out test leaves no daemon behind.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      std::vector<char*> argv;
      for (std::string& arg : args) argv.push_back(arg.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    if (!expect_start) return;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(15);
    while (std::chrono::steady_clock::now() < deadline) {
      std::ifstream in(port_file);
      std::string line;
      while (std::getline(in, line))
        if (!line.empty()) endpoints_.push_back(line);
      if (!endpoints_.empty()) return;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("mocapd exited before binding");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    throw std::runtime_error("mocapd did not write its port file in 15 s");
  }

  ~DaemonProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  const std::vector<std::string>& endpoints() const { return endpoints_; }
  const std::filesystem::path& dir() const { return dir_; }
  pid_t pid() const { return pid_; }
  void signal(int number) const { ::kill(pid_, number); }

  // Waits for exit; returns the exit status, or -1 on timeout / death by signal.
  int wait_exit(std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return -1;
  }

 private:
  std::filesystem::path dir_;
  pid_t pid_ = -1;
  std::vector<std::string> endpoints_;
};

// A blocking client connection with receive timeouts.
class Client {
 public:
  // endpoint as written by --port-file: "127.0.0.1:PORT", "[::1]:PORT" or "unix:/path".
  explicit Client(const std::string& endpoint, int receive_buffer = 0) {
    if (endpoint.starts_with("unix:")) {
      fd_ = ::socket(AF_UNIX, SOCK_STREAM, 0);
      sockaddr_un addr{};
      addr.sun_family = AF_UNIX;
      std::strncpy(addr.sun_path, endpoint.c_str() + 5, sizeof addr.sun_path - 1);
      connect_to(reinterpret_cast<sockaddr*>(&addr), sizeof addr, receive_buffer);
    } else if (endpoint.starts_with("[")) {
      const std::size_t close = endpoint.find(']');
      fd_ = ::socket(AF_INET6, SOCK_STREAM, 0);
      sockaddr_in6 addr{};
      addr.sin6_family = AF_INET6;
      addr.sin6_port = htons(static_cast<std::uint16_t>(std::stoi(endpoint.substr(close + 2))));
      ::inet_pton(AF_INET6, endpoint.substr(1, close - 1).c_str(), &addr.sin6_addr);
      connect_to(reinterpret_cast<sockaddr*>(&addr), sizeof addr, receive_buffer);
    } else {
      const std::size_t colon = endpoint.rfind(':');
      fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in addr{};
      addr.sin_family = AF_INET;
      addr.sin_port = htons(static_cast<std::uint16_t>(std::stoi(endpoint.substr(colon + 1))));
      ::inet_pton(AF_INET, endpoint.substr(0, colon).c_str(), &addr.sin_addr);
      connect_to(reinterpret_cast<sockaddr*>(&addr), sizeof addr, receive_buffer);
    }
  }
  ~Client() {
    if (fd_ >= 0) ::close(fd_);
  }
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  void send_bytes(const std::vector<std::byte>& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) throw std::runtime_error("send failed");
      sent += static_cast<std::size_t>(n);
    }
  }
  void send(std::uint32_t request_id, protocol::Body body) {
    std::vector<std::byte> frame;
    protocol::encode(protocol::Message{request_id, std::move(body)}, frame);
    send_bytes(frame);
  }

  // Next message, or nullopt on timeout or EOF (eof() tells which).
  std::optional<protocol::Message> receive(
      std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (!pending_.empty()) {
        protocol::Message message;
        const protocol::ParseResult result = parser_.parse(pending_, message);
        pending_.erase(pending_.begin(),
                       pending_.begin() + static_cast<std::ptrdiff_t>(result.consumed));
        if (result.status == protocol::ParseStatus::complete) return message;
        if (result.status == protocol::ParseStatus::bad)
          throw std::runtime_error("server sent a bad frame: " + result.reason);
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd pfd{fd_, POLLIN, 0};
      if (::poll(&pfd, 1, static_cast<int>(left.count())) <= 0) return std::nullopt;
      std::byte buffer[65536];
      const ssize_t n = ::recv(fd_, buffer, sizeof buffer, 0);
      if (n <= 0) {
        eof_ = true;
        return std::nullopt;
      }
      pending_.insert(pending_.end(), buffer, buffer + n);
    }
  }

  // Waits for the reply to `request_id`, skipping other frames (e.g. POSE).
  protocol::Message expect_reply(std::uint32_t request_id,
                                 std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto message = receive(std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now()));
      if (!message) break;
      if (message->request_id == request_id &&
          !std::holds_alternative<protocol::Pose>(message->body))
        return *message;
    }
    throw std::runtime_error("no reply to request " + std::to_string(request_id));
  }

  // True when the server closed the connection within `timeout` (frames before EOF are skipped).
  bool closed_by_server(std::chrono::milliseconds timeout = std::chrono::seconds(3)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!eof_ && std::chrono::steady_clock::now() < deadline)
      receive(std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now()));
    return eof_;
  }

  // Offers `version` alone; later frames are decoded in the layout of the one WELCOME picks.
  protocol::Welcome handshake(std::uint16_t version = protocol::kProtocolVersion) {
    send(1, protocol::Hello{{version}, "mocapd-test"});
    const protocol::Message reply = expect_reply(1);
    if (!std::holds_alternative<protocol::Welcome>(reply.body))
      throw std::runtime_error("HELLO not answered with WELCOME");
    const auto& welcome = std::get<protocol::Welcome>(reply.body);
    parser_.set_version(welcome.version);
    return welcome;
  }

  int fd() const { return fd_; }

 private:
  void connect_to(sockaddr* addr, socklen_t size, int receive_buffer) {
    if (receive_buffer > 0)
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof receive_buffer);
    if (::connect(fd_, addr, size) != 0) throw std::runtime_error("connect failed");
  }

  int fd_ = -1;
  protocol::FrameParser parser_;
  std::vector<std::byte> pending_;
  bool eof_ = false;
};

// Raw header bytes for hand-made bad frames.
inline std::vector<std::byte> raw_frame(std::uint16_t type, std::uint16_t flags,
                                        std::uint32_t request_id,
                                        const std::vector<std::byte>& payload,
                                        std::optional<std::uint32_t> claimed_size = {}) {
  std::vector<std::byte> frame(protocol::kHeaderSize);
  protocol::write_header(
      {claimed_size.value_or(static_cast<std::uint32_t>(payload.size())), type, flags, request_id},
      std::span<std::byte, protocol::kHeaderSize>(frame.data(), protocol::kHeaderSize));
  frame.insert(frame.end(), payload.begin(), payload.end());
  return frame;
}

// A QUERY of the embedded demo clip (no bones: all of them; times to be filled in).
inline protocol::Query demo_query(protocol::QueryMode mode, protocol::PoseKind kind) {
  protocol::Query query;
  query.clip = "demo";
  query.mode = mode;
  query.kind = kind;
  return query;
}

// STATS entries as text: counters in decimal, strings as they are.
inline std::map<std::string, std::string> stats_text(const protocol::StatsReply& reply) {
  std::map<std::string, std::string> out;
  for (const auto& entry : reply.entries)
    out[entry.key] = std::holds_alternative<std::uint64_t>(entry.value)
                         ? std::to_string(std::get<std::uint64_t>(entry.value))
                         : std::get<std::string>(entry.value);
  return out;
}

// One counter of a STATS answer; throws when STATS has no such key.
inline std::uint64_t stats_counter(Client& client, std::uint32_t request_id,
                                   const std::string& key) {
  client.send(request_id, protocol::StatsRequest{});
  const auto reply = client.expect_reply(request_id);
  for (const auto& entry : std::get<protocol::StatsReply>(reply.body).entries)
    if (entry.key == key) return std::get<std::uint64_t>(entry.value);
  throw std::runtime_error("STATS has no " + key);
}

}  // namespace mocap::test
