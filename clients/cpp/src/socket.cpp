#include "socket.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "mocap/client/errors.hpp"
#include "mocap/net/connect.hpp"

namespace mocap::client::detail {

namespace {

std::string errno_text(int error) { return std::strerror(error); }

int milliseconds_until(Clock::time_point deadline) {
  const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
  if (left.count() <= 0) return 0;
  return left.count() > 1'000'000 ? 1'000'000 : static_cast<int>(left.count());
}

}  // namespace

Socket Socket::connect(const Endpoint& endpoint, std::chrono::milliseconds timeout,
                       const net::TlsClientOptions& tls) {
  const Clock::time_point deadline = Clock::now() + timeout;
  try {
    Socket socket(net::connect_stream(endpoint, {.timeout = timeout}));
    if (endpoint.tls)
      socket.tls_ = std::make_unique<net::TlsClient>(socket.fd_.get(), endpoint, tls, deadline);
    return socket;
  } catch (const net::ConnectError& error) {
    throw ConnectionError(error.what());
  } catch (const net::TlsError& error) {
    throw ConnectionError(error.what());
  }
}

bool Socket::wait_for(short events, Clock::time_point deadline) {
  pollfd entry{.fd = fd_.get(), .events = events, .revents = 0};
  while (true) {
    const int ready = ::poll(&entry, 1, milliseconds_until(deadline));
    if (ready > 0) return true;
    if (ready == 0) return false;
    if (errno != EINTR) throw ConnectionError("poll failed: " + errno_text(errno));
  }
}

void Socket::send_all(std::span<const std::byte> bytes, Clock::time_point deadline) {
  if (!is_open()) throw ConnectionError("send on a closed connection");
  if (tls_) {
    try {
      tls_->write_all(bytes, deadline);
    } catch (const net::TlsError& error) {
      throw ConnectionError(error.what());
    }
    return;
  }
  while (!bytes.empty()) {
    if (!wait_for(POLLOUT, deadline))
      throw ConnectionError("send timed out with " + std::to_string(bytes.size()) +
                            " bytes unsent");
    const ssize_t sent = ::send(fd_.get(), bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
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
  if (tls_) return receive_tls(buffer, deadline);
  while (true) {
    if (!wait_for(POLLIN, deadline)) return std::nullopt;
    const ssize_t got = ::recv(fd_.get(), buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (got >= 0) return static_cast<std::size_t>(got);
    if (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK) continue;
    throw ConnectionError("receive failed: " + errno_text(errno));
  }
}

std::optional<std::size_t> Socket::receive_tls(std::span<std::byte> buffer,
                                               Clock::time_point deadline) {
  try {
    while (true) {
      std::size_t got = 0;
      const net::TlsClient::Status status = tls_->read_some(buffer, got);
      if (status == net::TlsClient::Status::done) return got;
      if (status == net::TlsClient::Status::closed) return 0;
      if (!net::wait_for_tls(fd_.get(), status, deadline)) return std::nullopt;
    }
  } catch (const net::TlsError& error) {
    throw ConnectionError(error.what());
  }
}

}  // namespace mocap::client::detail
