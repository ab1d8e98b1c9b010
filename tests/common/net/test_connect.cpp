// net::connect_stream against real sockets on this machine: TCP and Unix listeners it reaches
// (blocking, close-on-exec, TCP_NODELAY, SO_RCVBUF), the errors it names, and the deadline on a
// Unix listener whose backlog is full.

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/net/connect.hpp"

namespace mocap::net {
namespace {

using namespace std::chrono_literals;

// A descriptor the test owns.
struct Fd {
  int value = -1;
  explicit Fd(int fd) : value(fd) {}
  Fd(Fd&& other) noexcept : value(std::exchange(other.value, -1)) {}
  Fd& operator=(Fd&&) = delete;
  ~Fd() {
    if (value >= 0) ::close(value);
  }
};

// A TCP listener on 127.0.0.1 with a kernel-chosen port; listening only when `listen` is true
// (bound but not listening refuses connections).
struct LoopbackListener {
  Fd fd{::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)};
  std::uint16_t port = 0;

  explicit LoopbackListener(bool listen = true) {
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd.value, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    socklen_t length = sizeof address;
    ::getsockname(fd.value, reinterpret_cast<sockaddr*>(&address), &length);
    port = ntohs(address.sin_port);
    if (listen) {
      EXPECT_EQ(::listen(fd.value, 16), 0);
    }
  }
};

// A Unix listener in a fresh temporary folder.
struct UnixListener {
  std::filesystem::path folder;
  std::string path;
  Fd fd{::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0)};

  explicit UnixListener(int backlog) {
    std::string pattern = (std::filesystem::temp_directory_path() / "mocap-net-XXXXXX").string();
    folder = ::mkdtemp(pattern.data());
    path = (folder / "s.sock").string();
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
    EXPECT_EQ(::bind(fd.value, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    EXPECT_EQ(::listen(fd.value, backlog), 0);
  }
  ~UnixListener() { std::filesystem::remove_all(folder); }
};

Endpoint tcp(std::string host, std::uint16_t port) {
  return Endpoint{Endpoint::Kind::tcp, std::move(host), port, {}};
}

Endpoint unix_socket(std::string path) {
  return Endpoint{Endpoint::Kind::unix_socket, {}, 0, std::move(path)};
}

std::string connect_error(const Endpoint& endpoint, ConnectOptions options = {}) {
  try {
    const Fd connected(connect_stream(endpoint, options));
    return "connected";
  } catch (const ConnectError& error) {
    return error.what();
  }
}

void expect_blocking_and_close_on_exec(int fd) {
  EXPECT_EQ(::fcntl(fd, F_GETFL) & O_NONBLOCK, 0);
  EXPECT_NE(::fcntl(fd, F_GETFD) & FD_CLOEXEC, 0);
}

int socket_option(int fd, int level, int name) {
  int value = 0;
  socklen_t length = sizeof value;
  EXPECT_EQ(::getsockopt(fd, level, name, &value, &length), 0);
  return value;
}

TEST(ConnectStream, ReachesATcpListenerBlockingWithNoDelay) {
  const LoopbackListener listener;
  const Fd client(connect_stream(tcp("127.0.0.1", listener.port), {}));
  ASSERT_GE(client.value, 0);
  expect_blocking_and_close_on_exec(client.value);
  EXPECT_NE(socket_option(client.value, IPPROTO_TCP, TCP_NODELAY), 0);
  const Fd accepted(::accept(listener.fd.value, nullptr, nullptr));
  EXPECT_GE(accepted.value, 0);
}

TEST(ConnectStream, ResolvesAHostName) {
  // localhost may resolve to ::1 first, where nothing listens: the next address is tried.
  const LoopbackListener listener;
  const Fd client(connect_stream(tcp("localhost", listener.port), {}));
  EXPECT_GE(client.value, 0);
}

TEST(ConnectStream, SetsTheReceiveBufferBeforeConnecting) {
  const LoopbackListener listener;
  const Fd plain(connect_stream(tcp("127.0.0.1", listener.port), {}));
  const Fd small(connect_stream(tcp("127.0.0.1", listener.port), {.receive_buffer_bytes = 4096}));
  // Linux doubles the request for its bookkeeping; the default is far larger.
  EXPECT_LE(socket_option(small.value, SOL_SOCKET, SO_RCVBUF), 2 * 4096);
  EXPECT_GT(socket_option(plain.value, SOL_SOCKET, SO_RCVBUF), 2 * 4096);
}

TEST(ConnectStream, ReachesAUnixListener) {
  const UnixListener listener(16);
  const Fd client(connect_stream(unix_socket(listener.path), {.receive_buffer_bytes = 4096}));
  ASSERT_GE(client.value, 0);
  expect_blocking_and_close_on_exec(client.value);
  EXPECT_LE(socket_option(client.value, SOL_SOCKET, SO_RCVBUF), 2 * 4096);
}

TEST(ConnectStream, NamesTheEndpointAndTheReason) {
  const LoopbackListener not_listening(false);
  const std::string port = std::to_string(not_listening.port);
  EXPECT_EQ(connect_error(tcp("127.0.0.1", not_listening.port)),
            "cannot connect to 127.0.0.1:" + port + ": Connection refused");
  EXPECT_EQ(connect_error(unix_socket("/nonexistent/mocapd.sock")),
            "cannot connect to unix:/nonexistent/mocapd.sock: No such file or directory");
  EXPECT_EQ(connect_error(unix_socket("/" + std::string(kMaxUnixPathBytes, 'p'))),
            "cannot connect to unix:/" + std::string(kMaxUnixPathBytes, 'p') +
                ": unix socket path longer than 107 bytes");
  const std::string unresolved = connect_error(tcp("no-such-host.invalid", 1));
  EXPECT_EQ(unresolved.rfind("cannot connect to no-such-host.invalid:1: cannot resolve host: ", 0),
            0u)
      << unresolved;
}

// Connects non-blocking sockets until the listener's backlog refuses one; they stay queued.
std::vector<Fd> fill_backlog(const std::string& path) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  std::vector<Fd> queued;
  for (int i = 0; i < 64; ++i) {
    Fd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (::connect(fd.value, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      EXPECT_EQ(errno, EAGAIN);
      return queued;
    }
    queued.emplace_back(std::exchange(fd.value, -1));
  }
  ADD_FAILURE() << "the backlog never filled";
  return queued;
}

TEST(ConnectStream, WaitsForAFullUnixBacklogUntilTheTimeout) {
  // A non-blocking Unix connect to a full backlog fails with EAGAIN at once; a client must wait
  // for a slot as a blocking connect would, but no longer than its timeout.
  const UnixListener listener(0);
  const std::vector<Fd> queued = fill_backlog(listener.path);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(connect_error(unix_socket(listener.path), {.timeout = 150ms}),
            "cannot connect to unix:" + listener.path + ": Connection timed out");
  EXPECT_GE(std::chrono::steady_clock::now() - start, 150ms);
}

TEST(ConnectStream, TakesAUnixBacklogSlotThatFreesBeforeTheTimeout) {
  const UnixListener listener(0);
  const std::vector<Fd> queued = fill_backlog(listener.path);
  std::thread acceptor([&] {
    std::this_thread::sleep_for(50ms);
    const Fd accepted(::accept(listener.fd.value, nullptr, nullptr));
    EXPECT_GE(accepted.value, 0);
  });
  std::string outcome = connect_error(unix_socket(listener.path), {.timeout = 5000ms});
  acceptor.join();
  EXPECT_EQ(outcome, "connected");
}

}  // namespace
}  // namespace mocap::net
