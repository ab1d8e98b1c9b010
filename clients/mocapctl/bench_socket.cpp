#include "bench_socket.hpp"

#include <fcntl.h>
#include <sys/socket.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>

#include "mocap/client/errors.hpp"
#include "mocap/net/connect.hpp"

namespace mocap::ctl {

namespace {
std::string errno_text() { return std::strerror(errno); }
}  // namespace

int connect_bench_socket(const client::Endpoint& endpoint, int timeout_ms) {
  try {
    return net::connect_stream(endpoint, {.timeout = std::chrono::milliseconds(timeout_ms)});
  } catch (const net::ConnectError& error) {
    throw client::ConnectionError(error.what());
  }
}

void make_non_blocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0)
    throw client::ConnectionError("fcntl O_NONBLOCK: " + errno_text());
}

std::size_t send_available(int fd, std::span<const std::byte> bytes) {
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n =
        ::send(fd, bytes.data() + written, bytes.size() - written, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      throw client::ConnectionError("send: " + errno_text());
    }
    written += static_cast<std::size_t>(n);
  }
  return written;
}

bool receive_available(int fd, std::vector<std::byte>& buffer, std::size_t& end) {
  ssize_t n;
  do n = ::recv(fd, buffer.data() + end, buffer.size() - end, MSG_DONTWAIT);
  while (n < 0 && errno == EINTR);
  if (n == 0) throw client::ConnectionError("the server closed the connection");
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return false;
    throw client::ConnectionError("recv: " + errno_text());
  }
  end += static_cast<std::size_t>(n);
  return true;
}

}  // namespace mocap::ctl
