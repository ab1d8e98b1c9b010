#include "bench_socket.hpp"

#include <fcntl.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>

#include "mocap/client/errors.hpp"
#include "mocap/net/connect.hpp"

namespace mocap::ctl {

namespace {

std::string errno_text() { return std::strerror(errno); }

void make_non_blocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0)
    throw client::ConnectionError("fcntl O_NONBLOCK: " + errno_text());
}

}  // namespace

BenchSocket::BenchSocket(const client::Endpoint& endpoint, int timeout_ms,
                         const net::TlsClientOptions& tls)
    : peer_(endpoint.to_string()) {
  const auto timeout = std::chrono::milliseconds(timeout_ms);
  const auto deadline = net::TlsClient::Clock::now() + timeout;
  try {
    fd_ = net::OwnedFd(net::connect_stream(endpoint, {.timeout = timeout}));
    if (endpoint.tls)  // makes the socket non-blocking itself
      tls_ = std::make_unique<net::TlsClient>(fd_.get(), endpoint, tls, deadline);
    else
      make_non_blocking(fd_.get());
  } catch (const net::ConnectError& error) {
    throw client::ConnectionError(error.what());
  } catch (const net::TlsError& error) {
    throw client::ConnectionError(error.what());
  }
}

BenchSocket::BenchSocket(BenchSocket&&) noexcept = default;
BenchSocket& BenchSocket::operator=(BenchSocket&&) noexcept = default;
BenchSocket::~BenchSocket() = default;

std::string BenchSocket::tls_version() const { return tls_ ? tls_->version() : std::string(); }

std::size_t BenchSocket::send_available(std::span<const std::byte> bytes) {
  std::size_t written = 0;
  if (tls_) {
    try {
      while (written < bytes.size()) {
        std::size_t wrote = 0;
        const net::TlsClient::Status status = tls_->write_some(bytes.subspan(written), wrote);
        if (status == net::TlsClient::Status::closed)
          throw client::ConnectionError(peer_ + ": the server closed the connection");
        send_waits_for_input_ = status == net::TlsClient::Status::want_read;
        if (status != net::TlsClient::Status::done) break;
        written += wrote;
      }
    } catch (const net::TlsError& error) {
      throw client::ConnectionError(error.what());
    }
    return written;
  }
  while (written < bytes.size()) {
    const ssize_t n =
        ::send(fd_.get(), bytes.data() + written, bytes.size() - written, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      throw client::ConnectionError(peer_ + ": send: " + errno_text());
    }
    written += static_cast<std::size_t>(n);
  }
  return written;
}

bool BenchSocket::receive_available(std::vector<std::byte>& buffer, std::size_t& end) {
  if (tls_) {
    // One SSL_read yields at most one TLS record (16 KiB): read on until OpenSSL needs the
    // socket again, so that level-triggered epoll reports whatever is still to come.
    const std::size_t before = end;
    try {
      while (end < buffer.size()) {
        std::size_t got = 0;
        const net::TlsClient::Status status = tls_->read_some(std::span(buffer).subspan(end), got);
        if (status == net::TlsClient::Status::closed)
          throw client::ConnectionError(peer_ + ": the server closed the connection");
        receive_waits_for_output_ = status == net::TlsClient::Status::want_write;
        if (status != net::TlsClient::Status::done) break;
        end += got;
      }
    } catch (const net::TlsError& error) {
      throw client::ConnectionError(error.what());
    }
    return end != before;
  }
  ssize_t n;
  do n = ::recv(fd_.get(), buffer.data() + end, buffer.size() - end, 0);
  while (n < 0 && errno == EINTR);
  if (n == 0) throw client::ConnectionError(peer_ + ": the server closed the connection");
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK) return false;
    throw client::ConnectionError(peer_ + ": recv: " + errno_text());
  }
  end += static_cast<std::size_t>(n);
  return true;
}

bool BenchSocket::has_buffered() const noexcept { return tls_ && tls_->has_buffered(); }

void BenchSocket::send_all(std::span<const std::byte> bytes, int timeout_ms,
                           const std::string& what) {
  const auto deadline = net::TlsClient::Clock::now() + std::chrono::milliseconds(timeout_ms);
  if (tls_) {
    try {
      tls_->write_all(bytes, deadline);
    } catch (const net::TlsError& error) {
      throw client::ConnectionError(error.what());
    }
    return;
  }
  for (bytes = bytes.subspan(send_available(bytes)); !bytes.empty();
       bytes = bytes.subspan(send_available(bytes)))
    wait_for(net::TlsClient::Status::want_write, deadline, timeout_ms, what);
}

void BenchSocket::wait_readable(int timeout_ms, const std::string& what) {
  if (has_buffered()) return;
  wait_for(receive_waits_for_output_ ? net::TlsClient::Status::want_write
                                     : net::TlsClient::Status::want_read,
           net::TlsClient::Clock::now() + std::chrono::milliseconds(timeout_ms), timeout_ms, what);
}

void BenchSocket::wait_for(net::TlsClient::Status status,
                           net::TlsClient::Clock::time_point deadline, int timeout_ms,
                           const std::string& what) {
  if (!net::wait_for_tls(fd_.get(), status, deadline))
    throw client::ConnectionError(peer_ + ": " + what + " within " + std::to_string(timeout_ms) +
                                  " ms");
}

}  // namespace mocap::ctl
