#pragma once
// The byte stream a session speaks the protocol over: the accepted socket itself, or TLS over it
// (Asio's ssl::stream on OpenSSL, for a tls:// listener). The session's logic is the same for
// both; only the calls below tell them apart. A TLS session keeps the ssl::context it was
// accepted with, so a certificate reload (SIGHUP) changes nothing for sessions already open.
//
// The stream thread sends POSE frames straight on a plain socket (stream_output.hpp); TLS
// records can only be written by the session on its strand, so a TLS session gives the stream
// thread no descriptor (direct_send_fd() is empty) and every frame goes through async_write.

#include <memory>
#include <optional>
#include <utility>
#include <variant>

#include <asio/ssl/context.hpp>
#include <asio/ssl/stream.hpp>
#include <asio/write.hpp>

#include "listener.hpp"

namespace mocap::daemon {

class SessionStream {
 public:
  using TlsStream = asio::ssl::stream<StreamSocket>;

  // `tls` null: the plain socket.
  SessionStream(StreamSocket socket, std::shared_ptr<asio::ssl::context> tls)
      : tls_context_(std::move(tls)),
        stream_(tls_context_
                    ? Stream(std::in_place_type<TlsStream>, std::move(socket), *tls_context_)
                    : Stream(std::in_place_type<StreamSocket>, std::move(socket))) {}

  bool is_tls() const noexcept { return tls_context_ != nullptr; }
  // The TCP or Unix socket under it all.
  StreamSocket& socket() noexcept {
    if (auto* tls = std::get_if<TlsStream>(&stream_)) return tls->next_layer();
    return std::get<StreamSocket>(stream_);
  }
  // Where the stream thread may send bytes directly; none for TLS.
  std::optional<int> direct_send_fd() noexcept {
    if (is_tls()) return std::nullopt;
    return socket().native_handle();
  }
  // The OpenSSL session (SSL*), or null for a plain socket; for tls_failure_text().
  const void* ssl() noexcept {
    auto* tls = std::get_if<TlsStream>(&stream_);
    return tls != nullptr ? tls->native_handle() : nullptr;
  }

  // The server side of the TLS handshake; only for is_tls().
  template <typename Handler>
  void async_handshake(Handler&& handler) {
    std::get<TlsStream>(stream_).async_handshake(asio::ssl::stream_base::server,
                                                 std::forward<Handler>(handler));
  }

  template <typename Buffer, typename Handler>
  void async_read_some(const Buffer& buffer, Handler&& handler) {
    std::visit(
        [&](auto& stream) { stream.async_read_some(buffer, std::forward<Handler>(handler)); },
        stream_);
  }

  template <typename Buffer, typename Handler>
  void async_write(const Buffer& buffer, Handler&& handler) {
    std::visit(
        [&](auto& stream) { asio::async_write(stream, buffer, std::forward<Handler>(handler)); },
        stream_);
  }

  // Ends the sending direction so the peer reads what was sent and then the end of the stream:
  // TLS sends its close_notify (the operation ends when the peer answers, or is aborted by
  // close()), a plain socket half-closes.
  template <typename Handler>
  void shutdown_send(Handler&& handler) {
    if (auto* tls = std::get_if<TlsStream>(&stream_)) {
      tls->async_shutdown(std::forward<Handler>(handler));
      return;
    }
    asio::error_code ignored;
    socket().shutdown(asio::socket_base::shutdown_send, ignored);
  }

  void close() noexcept {
    asio::error_code ignored;
    socket().close(ignored);
  }

 private:
  using Stream = std::variant<StreamSocket, TlsStream>;

  std::shared_ptr<asio::ssl::context> tls_context_;  // before stream_, which refers to it
  Stream stream_;
};

}  // namespace mocap::daemon
