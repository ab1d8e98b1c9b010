#include "connection.hpp"

#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>

#include "mocap/net/connect.hpp"
#include "mocap/protocol/encode.hpp"
#include "suite.hpp"

namespace mocap::conformance {
namespace {

using Clock = std::chrono::steady_clock;

int remaining_ms(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<Millis>(deadline - Clock::now()).count();
  return left <= 0 ? 0 : static_cast<int>(left);
}

}  // namespace

Connection::Connection(const client::Endpoint& endpoint, Millis timeout, int receive_buffer,
                       const net::TlsClientOptions& tls)
    : timeout_(timeout) {
  const auto deadline = Clock::now() + timeout;
  try {
    fd_.reset(net::connect_stream(endpoint,
                                  {.timeout = timeout, .receive_buffer_bytes = receive_buffer}));
    if (endpoint.tls) tls_ = std::make_unique<net::TlsClient>(fd_.get(), endpoint, tls, deadline);
  } catch (const net::ConnectError& error) {
    throw CaseFailure(error.what());
  } catch (const net::TlsError& error) {
    throw CaseFailure(error.what());
  }
}

std::optional<std::size_t> Connection::read_some(std::span<std::byte> buffer,
                                                 Clock::time_point deadline) {
  if (tls_) {
    try {
      for (;;) {
        std::size_t got = 0;
        const net::TlsClient::Status status = tls_->read_some(buffer, got);
        if (status == net::TlsClient::Status::done) return got;
        if (status == net::TlsClient::Status::closed) return 0;
        if (!net::wait_for_tls(fd_.get(), status, deadline)) return std::nullopt;
      }
    } catch (const net::TlsError&) {
      return 0;  // a reset after the server's ERROR + close, as below
    }
  }
  pollfd pfd{fd_.get(), POLLIN, 0};
  if (::poll(&pfd, 1, remaining_ms(deadline)) <= 0) return std::nullopt;
  const ssize_t n = ::recv(fd_.get(), buffer.data(), buffer.size(), 0);
  return n <= 0 ? 0 : static_cast<std::size_t>(n);
}

void Connection::send_bytes(std::span<const std::byte> bytes) {
  std::size_t sent = 0;
  const auto deadline = Clock::now() + timeout_;
  if (tls_) {
    try {
      tls_->write_all(bytes, deadline);
    } catch (const net::TlsError& error) {
      throw CaseFailure(error.what());
    }
    return;
  }
  while (sent < bytes.size()) {
    const ssize_t n =
        ::send(fd_.get(), bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd pfd{fd_.get(), POLLOUT, 0};
      if (::poll(&pfd, 1, remaining_ms(deadline)) <= 0)
        throw CaseFailure("server did not read " + std::to_string(bytes.size() - sent) +
                          " bytes within the timeout");
      continue;
    }
    throw CaseFailure(std::string("send failed: ") + std::strerror(errno));
  }
}

void Connection::send_byte_by_byte(std::span<const std::byte> bytes) {
  for (std::size_t i = 0; i < bytes.size(); ++i) send_bytes(bytes.subspan(i, 1));
}

std::vector<std::byte> Connection::encode(std::uint32_t request_id, protocol::Body body) {
  std::vector<std::byte> frame;
  protocol::encode(protocol::Message{request_id, std::move(body)}, frame);
  return frame;
}

std::uint32_t Connection::send(protocol::Body body) {
  const std::uint32_t id = next_id();
  send(id, std::move(body));
  return id;
}

void Connection::send(std::uint32_t request_id, protocol::Body body) {
  send_bytes(encode(request_id, std::move(body)));
}

std::optional<protocol::Message> Connection::receive(Millis timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (!pending_.empty()) {
      protocol::Message message;
      const protocol::ParseResult result = parser_.parse(pending_, message);
      pending_.erase(pending_.begin(),
                     pending_.begin() + static_cast<std::ptrdiff_t>(result.consumed));
      if (result.status == protocol::ParseStatus::complete) return message;
      if (result.status == protocol::ParseStatus::bad)
        throw CaseFailure("server sent an invalid frame (SPEC 2.2/3): " + result.reason);
    }
    if (eof_) return std::nullopt;
    std::byte buffer[65536];
    const std::optional<std::size_t> got = read_some(buffer, deadline);
    if (!got) return std::nullopt;
    const auto n = static_cast<std::ptrdiff_t>(*got);
    if (n <= 0) {
      // A reset after the server's ERROR + close counts as the end of the stream too.
      eof_ = true;
      if (parser_.buffered() > 0)
        throw CaseFailure("connection ended inside a frame from the server (" +
                          std::to_string(parser_.buffered()) + " bytes of it received)");
      return std::nullopt;
    }
    pending_.insert(pending_.end(), buffer, buffer + n);
  }
}

protocol::Message Connection::next_reply(const std::string& waiting_for) {
  const auto deadline = Clock::now() + timeout_;
  for (;;) {
    auto message = receive(Millis(remaining_ms(deadline)));
    if (!message) {
      if (eof_) throw CaseFailure("server closed the connection while waiting for " + waiting_for);
      throw CaseFailure("no answer to " + waiting_for + " within " +
                        std::to_string(timeout_.count()) + " ms");
    }
    if (!std::holds_alternative<protocol::Pose>(message->body)) return *message;
  }
}

protocol::Message Connection::reply_to(std::uint32_t request_id, const std::string& waiting_for) {
  protocol::Message message = next_reply(waiting_for);
  if (message.request_id != request_id)
    throw CaseFailure(waiting_for + " (request id " + std::to_string(request_id) +
                      ") answered with request id " + std::to_string(message.request_id) +
                      " (SPEC 2.1)");
  return message;
}

bool Connection::closed_within(Millis timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!eof_ && Clock::now() < deadline) receive(Millis(remaining_ms(deadline)));
  return eof_;
}

protocol::Welcome Connection::handshake(std::uint16_t version) {
  const std::uint32_t id = next_id();
  send(id, protocol::Hello{{version}, "mocap-conformance/0.1"});
  const protocol::Message reply = reply_to(id, "HELLO");
  const auto welcome =
      require_body<protocol::Welcome>(reply, "HELLO must be answered with WELCOME (SPEC 5.1)");
  if (!protocol::is_known_version(welcome.version))
    throw CaseFailure("WELCOME picked protocol version " + std::to_string(welcome.version) +
                      ", which this suite does not speak (SPEC 5.2: one the client offered)");
  parser_.set_version(welcome.version);
  return welcome;
}

void Connection::shutdown_write() { ::shutdown(fd_.get(), SHUT_WR); }

std::vector<std::byte> raw_frame(std::uint16_t type, std::uint16_t flags, std::uint32_t request_id,
                                 std::span<const std::byte> payload,
                                 std::optional<std::uint32_t> claimed_size) {
  std::vector<std::byte> frame(protocol::kHeaderSize);
  protocol::write_header(
      {claimed_size.value_or(static_cast<std::uint32_t>(payload.size())), type, flags, request_id},
      std::span<std::byte, protocol::kHeaderSize>(frame.data(), protocol::kHeaderSize));
  frame.insert(frame.end(), payload.begin(), payload.end());
  return frame;
}

}  // namespace mocap::conformance
