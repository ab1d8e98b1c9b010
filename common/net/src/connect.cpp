#include "mocap/net/connect.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <memory>
#include <string>

#include "mocap/net/owned_fd.hpp"

namespace mocap::net {

namespace {

using Clock = std::chrono::steady_clock;

int milliseconds_until(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
  if (left.count() <= 0) return 0;
  return left.count() > 1'000'000 ? 1'000'000 : static_cast<int>(left.count());
}

void set_blocking(int fd, bool blocking) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  ::fcntl(fd, F_SETFL, blocking ? (flags & ~O_NONBLOCK) : (flags | O_NONBLOCK));
}

// Waits for a non-blocking TCP connect in progress; 0 or the errno of the failure.
int finish_connect(int fd, Clock::time_point deadline) {
  pollfd entry{.fd = fd, .events = POLLOUT, .revents = 0};
  int ready = 0;
  do {
    ready = ::poll(&entry, 1, milliseconds_until(deadline));
  } while (ready < 0 && errno == EINTR);
  if (ready == 0) return ETIMEDOUT;
  if (ready < 0) return errno;
  int error = 0;
  socklen_t error_length = sizeof error;
  ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &error_length);
  return error;
}

// Non-blocking connect bounded by the deadline, the socket left blocking again on success;
// 0 or the errno of the failure. A Unix socket with a full listen backlog answers EAGAIN, which
// poll cannot wait for, so that connect is retried every millisecond instead.
int connect_with_deadline(int fd, const sockaddr* address, socklen_t length,
                          Clock::time_point deadline) {
  set_blocking(fd, false);
  while (::connect(fd, address, length) != 0) {
    if (errno == EAGAIN && address->sa_family == AF_UNIX) {
      if (Clock::now() >= deadline) return ETIMEDOUT;
      ::poll(nullptr, 0, 1);
      continue;
    }
    if (errno != EINPROGRESS && errno != EINTR) return errno;
    if (const int error = finish_connect(fd, deadline); error != 0) return error;
    break;
  }
  set_blocking(fd, true);
  return 0;
}

OwnedFd open_stream_socket(int family, int protocol, const ConnectOptions& options) {
  OwnedFd socket(::socket(family, SOCK_STREAM | SOCK_CLOEXEC, protocol));
  if (socket.get() >= 0 && options.receive_buffer_bytes > 0)
    ::setsockopt(socket.get(), SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes,
                 sizeof options.receive_buffer_bytes);
  return socket;
}

int connect_unix(const std::string& path, const ConnectOptions& options, Clock::time_point deadline,
                 const std::string& where) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.size() > kMaxUnixPathBytes)
    throw ConnectError(where + "unix socket path longer than " + std::to_string(kMaxUnixPathBytes) +
                       " bytes");
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  OwnedFd socket = open_stream_socket(AF_UNIX, 0, options);
  if (socket.get() < 0) throw ConnectError(where + std::strerror(errno));
  const int error = connect_with_deadline(socket.get(), reinterpret_cast<sockaddr*>(&address),
                                          sizeof address, deadline);
  if (error != 0) throw ConnectError(where + std::strerror(error));
  return socket.release();
}

int connect_tcp(const Endpoint& endpoint, const ConnectOptions& options, Clock::time_point deadline,
                const std::string& where) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(endpoint.port);
  if (const int status = ::getaddrinfo(endpoint.host.c_str(), port.c_str(), &hints, &found);
      status != 0)
    throw ConnectError(where + "cannot resolve host: " + ::gai_strerror(status));
  const std::unique_ptr<addrinfo, decltype(&::freeaddrinfo)> results(found, &::freeaddrinfo);

  int last_error = 0;
  for (const addrinfo* candidate = found; candidate; candidate = candidate->ai_next) {
    OwnedFd socket = open_stream_socket(candidate->ai_family, candidate->ai_protocol, options);
    if (socket.get() < 0) {
      last_error = errno;
      continue;
    }
    last_error =
        connect_with_deadline(socket.get(), candidate->ai_addr, candidate->ai_addrlen, deadline);
    if (last_error != 0) continue;
    const int on = 1;
    ::setsockopt(socket.get(), IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    return socket.release();
  }
  throw ConnectError(where + (last_error != 0 ? std::strerror(last_error) : "no address"));
}

}  // namespace

int connect_stream(const Endpoint& endpoint, const ConnectOptions& options) {
  const Clock::time_point deadline = Clock::now() + options.timeout;
  const std::string where = "cannot connect to " + endpoint.to_string() + ": ";
  if (endpoint.kind == Endpoint::Kind::unix_socket)
    return connect_unix(endpoint.path, options, deadline, where);
  return connect_tcp(endpoint, options, deadline, where);
}

}  // namespace mocap::net
