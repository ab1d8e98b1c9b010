// mocap-bench-baseline: the serve loops mocapd is measured against. It answers every framed
// request (SPEC.md section 2 header) with one frame of --response-payload bytes carrying the
// request id, and does nothing else, so the same load tool can drive it and mocapd.
//
//   --loop epoll     one thread, level-triggered epoll, non-blocking sockets, coalesced writes
//   --loop asio      one thread, standalone Asio io_context, the pattern mocapd's sessions use
//   --loop blocking  a thread per connection doing blocking recv/send: the bare ping-pong

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <arpa/inet.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <CLI/CLI.hpp>
#include <asio/buffer.hpp>
#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/write.hpp>

#include "net_common.hpp"
#include "tool_cli.hpp"

namespace mocap::bench {
namespace {

struct Options {
  std::string loop = "epoll";
  std::string listen = "127.0.0.1:0";
  std::string port_file;
  std::uint32_t response_payload = 1845;
};

// The canned answer, with the request id patched in per reply.
std::vector<std::byte> response_template(std::uint32_t payload) {
  std::vector<std::byte> frame(protocol::kHeaderSize + payload, std::byte{0});
  protocol::write_header(
      {payload, static_cast<std::uint16_t>(protocol::MessageType::poses), 0, 0},
      std::span<std::byte, protocol::kHeaderSize>(frame.data(), protocol::kHeaderSize));
  return frame;
}

void append_reply(const std::vector<std::byte>& canned, std::uint32_t request_id,
                  std::vector<std::byte>& out) {
  const std::size_t at = out.size();
  out.insert(out.end(), canned.begin(), canned.end());
  std::memcpy(out.data() + at + 12, &request_id, 4);  // little-endian hosts only (x86, arm)
}

int listen_tcp(const std::string& text, std::uint16_t& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) throw ToolError("--listen: expected HOST:PORT, got " + text);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(std::stoi(text.substr(colon + 1))));
  if (::inet_pton(AF_INET, text.substr(0, colon).c_str(), &address.sin_addr) != 1)
    throw ToolError("--listen: not an IPv4 address: " + text.substr(0, colon));
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int on = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
      ::listen(fd, 1024) != 0)
    throw ToolError("bind " + text + ": " + std::strerror(errno));
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  port = ntohs(address.sin_port);
  return fd;
}

void set_nodelay(int fd) {
  const int on = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
}

// ------------------------------------------------------------------------------------ epoll

struct EpollConnection {
  int fd = -1;
  FrameSplitter in;
  Outbox out;
};

void run_epoll(int listener, const std::vector<std::byte>& canned) {
  const int ep = ::epoll_create1(EPOLL_CLOEXEC);
  set_nonblocking(listener);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.fd = listener;
  ::epoll_ctl(ep, EPOLL_CTL_ADD, listener, &ev);
  std::unordered_map<int, std::unique_ptr<EpollConnection>> connections;
  std::vector<epoll_event> events(256);
  const auto drop = [&](EpollConnection& c) {
    ::epoll_ctl(ep, EPOLL_CTL_DEL, c.fd, nullptr);
    ::close(c.fd);
    connections.erase(c.fd);
  };
  const auto pump = [&](EpollConnection& c) {
    epoll_data_t data{};
    data.fd = c.fd;
    return flush_outbox(ep, c.fd, data, c.out);
  };
  for (;;) {
    const int ready = ::epoll_wait(ep, events.data(), static_cast<int>(events.size()), -1);
    if (ready < 0 && errno == EINTR) continue;
    for (int i = 0; i < ready; ++i) {
      const int fd = events[static_cast<std::size_t>(i)].data.fd;
      if (fd == listener) {
        for (;;) {
          const int client = ::accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
          if (client < 0) break;
          set_nodelay(client);
          auto c = std::make_unique<EpollConnection>();
          c->fd = client;
          epoll_event add{};
          add.events = EPOLLIN;
          add.data.fd = client;
          ::epoll_ctl(ep, EPOLL_CTL_ADD, client, &add);
          connections.emplace(client, std::move(c));
        }
        continue;
      }
      const auto it = connections.find(fd);
      if (it == connections.end()) continue;
      EpollConnection& c = *it->second;
      if (events[static_cast<std::size_t>(i)].events & EPOLLIN) {
        const auto space = c.in.space();
        const ssize_t n = ::recv(fd, space.data(), space.size(), 0);
        if (n <= 0 && !(n < 0 && (errno == EAGAIN || errno == EINTR))) {
          drop(c);
          continue;
        }
        if (n > 0) {
          c.in.commit(static_cast<std::size_t>(n));
          try {
            while (auto frame = c.in.next())
              append_reply(canned, frame->header.request_id, c.out.bytes);
          } catch (const ToolError&) {
            drop(c);
            continue;
          }
        }
      }
      if (!pump(c)) drop(c);
    }
  }
}

// ------------------------------------------------------------------------------------- asio

class AsioConnection : public std::enable_shared_from_this<AsioConnection> {
 public:
  AsioConnection(asio::ip::tcp::socket socket, const std::vector<std::byte>& canned)
      : socket_(std::move(socket)), canned_(canned) {
    socket_.set_option(asio::ip::tcp::no_delay(true));
  }
  void start() { read(); }

 private:
  void read() {
    const auto space = in_.space();
    socket_.async_read_some(asio::buffer(space.data(), space.size()),
                            [self = shared_from_this()](const asio::error_code& ec, std::size_t n) {
                              self->on_read(ec, n);
                            });
  }
  void on_read(const asio::error_code& ec, std::size_t n) {
    if (ec) return;
    in_.commit(n);
    try {
      while (auto frame = in_.next()) append_reply(canned_, frame->header.request_id, pending_);
    } catch (const ToolError&) {
      return;
    }
    flush();
    read();
  }
  // One write in flight; replies that arrive meanwhile are coalesced into the next one.
  void flush() {
    if (writing_ || pending_.empty()) return;
    writing_ = true;
    sending_.swap(pending_);
    pending_.clear();
    asio::async_write(socket_, asio::buffer(sending_),
                      [self = shared_from_this()](const asio::error_code& ec, std::size_t) {
                        self->writing_ = false;
                        if (!ec) self->flush();
                      });
  }

  asio::ip::tcp::socket socket_;
  const std::vector<std::byte>& canned_;
  FrameSplitter in_;
  std::vector<std::byte> pending_, sending_;
  bool writing_ = false;
};

void accept_next(asio::ip::tcp::acceptor& acceptor, const std::vector<std::byte>& canned) {
  acceptor.async_accept([&](const asio::error_code& ec, asio::ip::tcp::socket socket) {
    if (!ec) std::make_shared<AsioConnection>(std::move(socket), canned)->start();
    accept_next(acceptor, canned);
  });
}

void run_asio(int listener, const std::vector<std::byte>& canned) {
  asio::io_context io(1);
  asio::ip::tcp::acceptor acceptor(io, asio::ip::tcp::v4(), listener);
  accept_next(acceptor, canned);
  io.run();
}

// --------------------------------------------------------------------------------- blocking

void serve_blocking(int fd, const std::vector<std::byte>& canned) {
  set_nodelay(fd);
  FrameSplitter in;
  std::vector<std::byte> out;
  for (;;) {
    const auto space = in.space();
    const ssize_t n = ::recv(fd, space.data(), space.size(), 0);
    if (n <= 0) break;
    in.commit(static_cast<std::size_t>(n));
    out.clear();
    try {
      while (auto frame = in.next()) append_reply(canned, frame->header.request_id, out);
      write_all(fd, out);
    } catch (const ToolError&) {
      break;
    }
  }
  ::close(fd);
}

void run_blocking(int listener, const std::vector<std::byte>& canned) {
  for (;;) {
    const int client = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    std::thread(serve_blocking, client, std::cref(canned)).detach();
  }
}

int run(int argc, char** argv) {
  CLI::App app{
      "mocap-bench-baseline: minimal framed request/response servers (epoll, Asio, "
      "blocking) to measure mocapd against"};
  Options options;
  app.add_option("--loop", options.loop, "epoll, asio or blocking")
      ->check(CLI::IsMember({"epoll", "asio", "blocking"}))
      ->capture_default_str();
  app.add_option("--listen", options.listen, "IPv4 HOST:PORT (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--port-file", options.port_file, "Write HOST:PORT here once listening");
  app.add_option("--response-payload", options.response_payload,
                 "Payload bytes of each reply (header excluded)")
      ->check(CLI::Range(0u, protocol::kMaxPayloadSize))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  ::signal(SIGPIPE, SIG_IGN);
  return report_failure("mocap-bench-baseline", [&] {
    std::uint16_t port = 0;
    const int listener = listen_tcp(options.listen, port);
    const std::string bound =
        options.listen.substr(0, options.listen.rfind(':')) + ":" + std::to_string(port);
    if (!options.port_file.empty()) {
      const std::string temp = options.port_file + ".tmp";
      std::ofstream(temp) << bound << '\n';
      std::rename(temp.c_str(), options.port_file.c_str());
    }
    std::fprintf(stderr, "mocap-bench-baseline: %s loop on %s, %u-byte replies\n",
                 options.loop.c_str(), bound.c_str(), options.response_payload);
    const auto canned = response_template(options.response_payload);
    if (options.loop == "epoll") run_epoll(listener, canned);
    if (options.loop == "asio") run_asio(listener, canned);
    run_blocking(listener, canned);
    return 0;
  });
}

}  // namespace
}  // namespace mocap::bench

int main(int argc, char** argv) { return mocap::bench::run(argc, argv); }
