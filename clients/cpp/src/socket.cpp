#include "socket.hpp"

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
#include <string>
#include <utility>

#include "mocap/client/errors.hpp"

namespace mocap::client::detail {

namespace {

std::string errno_text(int error) { return std::strerror(error); }

int milliseconds_until(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
  if (left.count() <= 0) return 0;
  return left.count() > 1'000'000 ? 1'000'000 : static_cast<int>(left.count());
}

void set_blocking(int fd, bool blocking) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  ::fcntl(fd, F_SETFL, blocking ? (flags & ~O_NONBLOCK) : (flags | O_NONBLOCK));
}

// Non-blocking connect bounded by the deadline; returns 0 or the errno of the failure.
int connect_with_deadline(int fd, const sockaddr* address, socklen_t length,
                          Clock::time_point deadline) {
  set_blocking(fd, false);
  if (::connect(fd, address, length) != 0) {
    if (errno != EINPROGRESS) return errno;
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
    if (error != 0) return error;
  }
  set_blocking(fd, true);
  return 0;
}

}  // namespace

Socket Socket::connect(const Endpoint& endpoint, std::chrono::milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  const std::string where = "cannot connect to " + endpoint.to_string() + ": ";

  if (endpoint.kind == Endpoint::Kind::unix_socket) {
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (endpoint.path.size() >= sizeof address.sun_path)
      throw ConnectionError(where + "socket path longer than " +
                            std::to_string(sizeof address.sun_path - 1) + " bytes");
    std::memcpy(address.sun_path, endpoint.path.c_str(), endpoint.path.size() + 1);
    Socket socket(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!socket.is_open()) throw ConnectionError(where + errno_text(errno));
    const int error = connect_with_deadline(socket.fd_, reinterpret_cast<sockaddr*>(&address),
                                            sizeof address, deadline);
    if (error != 0) throw ConnectionError(where + errno_text(error));
    return socket;
  }

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* results = nullptr;
  const std::string port = std::to_string(endpoint.port);
  if (const int status = ::getaddrinfo(endpoint.host.c_str(), port.c_str(), &hints, &results);
      status != 0)
    throw ConnectionError(where + "cannot resolve host: " + ::gai_strerror(status));

  int last_error = 0;
  for (const addrinfo* candidate = results; candidate; candidate = candidate->ai_next) {
    Socket socket(::socket(candidate->ai_family, candidate->ai_socktype | SOCK_CLOEXEC,
                           candidate->ai_protocol));
    if (!socket.is_open()) {
      last_error = errno;
      continue;
    }
    last_error =
        connect_with_deadline(socket.fd_, candidate->ai_addr, candidate->ai_addrlen, deadline);
    if (last_error != 0) continue;
    // POSE streams are many small latency-sensitive frames (SPEC section 1).
    const int on = 1;
    ::setsockopt(socket.fd_, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on);
    ::freeaddrinfo(results);
    return socket;
  }
  ::freeaddrinfo(results);
  throw ConnectionError(where + errno_text(last_error));
}

Socket::Socket(Socket&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

Socket& Socket::operator=(Socket&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

Socket::~Socket() { close(); }

void Socket::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool Socket::wait_for(short events, Clock::time_point deadline) {
  pollfd entry{.fd = fd_, .events = events, .revents = 0};
  while (true) {
    const int ready = ::poll(&entry, 1, milliseconds_until(deadline));
    if (ready > 0) return true;
    if (ready == 0) return false;
    if (errno != EINTR) throw ConnectionError("poll failed: " + errno_text(errno));
  }
}

void Socket::send_all(std::span<const std::byte> bytes, Clock::time_point deadline) {
  if (!is_open()) throw ConnectionError("send on a closed connection");
  while (!bytes.empty()) {
    if (!wait_for(POLLOUT, deadline))
      throw ConnectionError("send timed out with " + std::to_string(bytes.size()) +
                            " bytes unsent");
    const ssize_t sent = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (sent < 0) {
      if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
      throw ConnectionError("send failed: " + errno_text(errno));
    }
    bytes = bytes.subspan(static_cast<std::size_t>(sent));
  }
}

std::optional<std::size_t> Socket::receive_some(std::span<std::byte> buffer,
                                                Clock::time_point deadline) {
  if (!is_open()) throw ConnectionError("receive on a closed connection");
  while (true) {
    if (!wait_for(POLLIN, deadline)) return std::nullopt;
    const ssize_t got = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (got >= 0) return static_cast<std::size_t>(got);
    if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
    throw ConnectionError("receive failed: " + errno_text(errno));
  }
}

}  // namespace mocap::client::detail
