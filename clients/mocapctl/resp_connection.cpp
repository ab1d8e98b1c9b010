#include "resp_connection.hpp"

#include <algorithm>
#include <charconv>
#include <cstring>

#include "bench_socket.hpp"
#include "mocap/client/errors.hpp"

namespace mocap::ctl {

namespace {

constexpr std::size_t kReceiveBuffer = 512 * 1024;
constexpr std::size_t kMinFree = 64 * 1024;

std::string printable(std::span<const std::byte> bytes) {
  std::string text;
  for (const std::byte b : bytes.first(std::min<std::size_t>(bytes.size(), 80))) {
    const auto c = static_cast<char>(b);
    if (c == '\r' || c == '\n') break;
    text += (c >= 0x20 && c < 0x7F) ? c : '?';
  }
  return text;
}

}  // namespace

void append_resp_get(const std::string& key, std::vector<std::byte>& out) {
  const std::string request =
      "*2\r\n$3\r\nGET\r\n$" + std::to_string(key.size()) + "\r\n" + key + "\r\n";
  const auto* bytes = reinterpret_cast<const std::byte*>(request.data());
  out.insert(out.end(), bytes, bytes + request.size());
}

RespConnection::RespConnection(const client::Endpoint& endpoint, int timeout_ms,
                               const net::TlsClientOptions& tls, const std::string& key)
    : socket_(endpoint, timeout_ms, tls), in_(kReceiveBuffer) {
  std::vector<std::byte> get;
  append_resp_get(key, get);
  socket_.send_all(get, timeout_ms, "redis: GET not sent");
  std::size_t length = 0;
  while ((length = complete_reply(true)) == 0) {
    socket_.wait_readable(timeout_ms, "redis: no reply to GET");
    make_room();
    socket_.receive_available(in_, end_);
  }
  if (begin_ + length != end_) throw client::ProtocolError("redis: unrequested reply after GET");
  begin_ = end_ = 0;
}

std::size_t RespConnection::send_some(std::span<const std::byte> bytes) {
  return socket_.send_available(bytes);
}

std::size_t RespConnection::complete_reply(bool learn_size) {
  const std::span<const std::byte> have(in_.data() + begin_, end_ - begin_);
  if (have.empty()) return 0;
  const char type = static_cast<char>(have[0]);
  const auto* text = reinterpret_cast<const char*>(have.data());
  const auto* line_end =
      static_cast<const char*>(std::memchr(text, '\n', std::min<std::size_t>(have.size(), 64)));
  if (line_end == nullptr) {
    if (have.size() >= 64) throw client::ProtocolError("redis: reply line without an end");
    return 0;
  }
  if (type == '-') throw client::ProtocolError("redis answered with an error: " + printable(have));
  if (type != '$')
    throw client::ProtocolError("redis: GET answered with '" + printable(have) +
                                "', not a bulk string");
  long length = -2;
  const auto parsed = std::from_chars(text + 1, line_end, length);
  if (parsed.ec != std::errc{} || length < -1)
    throw client::ProtocolError("redis: bad bulk length in '" + printable(have) + "'");
  if (length == -1) throw client::ProtocolError("redis: GET of a key that does not exist");
  const auto size = static_cast<std::size_t>(length);
  if (learn_size)
    value_size_ = size;
  else if (size != value_size_)
    throw client::ProtocolError("redis: value of " + std::to_string(size) + " bytes, not " +
                                std::to_string(value_size_));
  const std::size_t whole = static_cast<std::size_t>(line_end + 1 - text) + size + 2;
  return have.size() >= whole ? whole : 0;
}

void RespConnection::make_room() {
  if (begin_ == end_) begin_ = end_ = 0;
  const std::size_t need = std::max(kMinFree, value_size_ + 64);
  if (in_.size() - end_ >= need) return;
  if (begin_ != 0) {  // only the partial reply at the end moves
    std::memmove(in_.data(), in_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (in_.size() - end_ < need) in_.resize(end_ + std::max(need, kReceiveBuffer));
}

void RespConnection::receive(std::vector<BenchConnection::Reply>& replies) {
  // A read stops early only with the buffer full; TLS may then still hold decrypted replies.
  do {
    make_room();
    if (!socket_.receive_available(in_, end_)) return;
    while (const std::size_t length = complete_reply(false)) {
      begin_ += length;
      replies.push_back({BenchConnection::Reply::kInOrder, 1});
    }
  } while (socket_.has_buffered());
}

}  // namespace mocap::ctl
