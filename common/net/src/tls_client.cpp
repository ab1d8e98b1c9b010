#include "mocap/net/tls_client.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <openssl/err.h>
#include <openssl/ssl.h>
#include <openssl/x509_vfy.h>
#include <openssl/x509v3.h>
#include <poll.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>

namespace mocap::net {

namespace {

// OpenSSL's queued reasons, oldest first; `fallback` when it queued none.
std::string openssl_reasons(const std::string& fallback) {
  std::string text;
  while (const unsigned long code = ::ERR_get_error()) {
    const char* reason = ::ERR_reason_error_string(code);
    if (reason == nullptr) continue;
    if (!text.empty()) text += "; ";
    text += reason;
  }
  return text.empty() ? fallback : text;
}

bool is_ip_literal(const std::string& host) {
  unsigned char bytes[16];
  return ::inet_pton(AF_INET, host.c_str(), bytes) == 1 ||
         ::inet_pton(AF_INET6, host.c_str(), bytes) == 1;
}

int milliseconds_until(TlsClient::Clock::time_point deadline) {
  const auto left =
      std::chrono::ceil<std::chrono::milliseconds>(deadline - TlsClient::Clock::now());
  if (left.count() <= 0) return 0;
  return left.count() > 1'000'000 ? 1'000'000 : static_cast<int>(left.count());
}

// OpenSSL's socket BIO writes with write(2), which raises SIGPIPE (and by default ends the
// process) once the peer has closed. This BIO is that one with its write made by
// send(MSG_NOSIGNAL): the peer's close is then an EPIPE, which status_of reports as `closed`.
int send_without_sigpipe(BIO* bio, const char* data, int size) {
  int fd = -1;
  ::BIO_ctrl(bio, BIO_C_GET_FD, 0, &fd);  // BIO_get_fd without its C cast
  errno = 0;
  const ssize_t sent = ::send(fd, data, static_cast<std::size_t>(size), MSG_NOSIGNAL);
  BIO_clear_retry_flags(bio);
  if (sent <= 0 && ::BIO_sock_should_retry(static_cast<int>(sent)) != 0) BIO_set_retry_write(bio);
  return static_cast<int>(sent);
}

// Made once and kept for the life of the process, as OpenSSL keeps its own BIO_s_socket().
const BIO_METHOD* socket_without_sigpipe() {
  static const BIO_METHOD* const method = [] {
    const BIO_METHOD* socket = ::BIO_s_socket();
    const int index = ::BIO_get_new_index();
    if (index == -1) return static_cast<BIO_METHOD*>(nullptr);  // the caller reports it
    BIO_METHOD* made =
        ::BIO_meth_new(index | BIO_TYPE_SOURCE_SINK | BIO_TYPE_DESCRIPTOR, "socket, no SIGPIPE");
    if (made == nullptr) return made;
    ::BIO_meth_set_write(made, send_without_sigpipe);
    ::BIO_meth_set_read(made, ::BIO_meth_get_read(socket));
    ::BIO_meth_set_puts(made, ::BIO_meth_get_puts(socket));
    ::BIO_meth_set_ctrl(made, ::BIO_meth_get_ctrl(socket));
    ::BIO_meth_set_create(made, ::BIO_meth_get_create(socket));
    ::BIO_meth_set_destroy(made, ::BIO_meth_get_destroy(socket));
    return made;
  }();
  return method;
}

}  // namespace

struct TlsClient::State {
  SSL_CTX* context = nullptr;
  SSL* ssl = nullptr;
  std::string peer;  // "tls://HOST:PORT", for errors
  ~State() {
    if (ssl != nullptr) ::SSL_free(ssl);
    if (context != nullptr) ::SSL_CTX_free(context);
  }

  // The status an SSL call's `result` means; throws TlsError for a failure.
  Status status_of(int result, const char* what) {
    const int error = ::SSL_get_error(ssl, result);
    switch (error) {
      case SSL_ERROR_WANT_READ:
        return Status::want_read;
      case SSL_ERROR_WANT_WRITE:
        return Status::want_write;
      case SSL_ERROR_ZERO_RETURN:
        return Status::closed;
      case SSL_ERROR_SYSCALL:
        if (errno == 0 || errno == ECONNRESET || errno == EPIPE) {
          ::ERR_clear_error();
          return Status::closed;
        }
        throw TlsError(std::string("TLS ") + what + " with " + peer +
                       " failed: " + std::strerror(errno));
      default: {
        std::string reason = openssl_reasons("error " + std::to_string(error));
        // A server that refuses the client's certificate says so with an alert after the
        // client's side of the handshake is done (TLS 1.3): on the first read.
        if (reason.find("alert") != std::string::npos)
          reason += " (the server refused this client's TLS session)";
        throw TlsError(std::string("TLS ") + what + " with " + peer + " failed: " + reason);
      }
    }
  }
};

TlsClient::TlsClient(int fd, const Endpoint& endpoint, const TlsClientOptions& options,
                     Clock::time_point deadline)
    : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.peer = endpoint.to_string();
  const std::string where = "TLS to " + s.peer + ": ";
  ::ERR_clear_error();
  s.context = ::SSL_CTX_new(::TLS_client_method());
  if (s.context == nullptr) throw TlsError(where + openssl_reasons("cannot make a TLS context"));
  ::SSL_CTX_set_min_proto_version(s.context, TLS1_2_VERSION);
  // A server that closes without close_notify ends the stream like one that sends it: every
  // frame says how long it is, so a cut is seen by the frame parser anyway.
  ::SSL_CTX_set_options(s.context, SSL_OP_IGNORE_UNEXPECTED_EOF);
  ::SSL_CTX_set_mode(s.context,
                     SSL_MODE_ENABLE_PARTIAL_WRITE | SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER);
  ::SSL_CTX_set_verify(s.context, SSL_VERIFY_PEER, nullptr);
  if (options.ca_file.empty()) {
    ::SSL_CTX_set_default_verify_paths(s.context);
  } else if (::SSL_CTX_load_verify_locations(s.context, options.ca_file.c_str(), nullptr) != 1) {
    throw TlsError(where + "CA file " + options.ca_file + ": " + openssl_reasons("cannot load it"));
  }
  if (!options.certificate_file.empty()) {
    if (::SSL_CTX_use_certificate_chain_file(s.context, options.certificate_file.c_str()) != 1)
      throw TlsError(where + "certificate " + options.certificate_file + ": " +
                     openssl_reasons("cannot load it"));
    const std::string& key =
        options.private_key_file.empty() ? options.certificate_file : options.private_key_file;
    if (::SSL_CTX_use_PrivateKey_file(s.context, key.c_str(), SSL_FILETYPE_PEM) != 1)
      throw TlsError(where + "private key " + key + ": " + openssl_reasons("cannot load it"));
    if (::SSL_CTX_check_private_key(s.context) != 1)
      throw TlsError(where + "private key " + key + " does not match the certificate " +
                     options.certificate_file);
  } else if (!options.private_key_file.empty()) {
    throw TlsError(where + "a private key (" + options.private_key_file +
                   ") without a client certificate");
  }

  s.ssl = ::SSL_new(s.context);
  if (s.ssl == nullptr) throw TlsError(where + openssl_reasons("cannot make a TLS session"));
  const std::string name = options.server_name.empty() ? endpoint.host : options.server_name;
  if (is_ip_literal(name)) {
    ::X509_VERIFY_PARAM_set1_ip_asc(::SSL_get0_param(s.ssl), name.c_str());
  } else {
    // SSL_set_tlsext_host_name without its C cast.
    ::SSL_ctrl(s.ssl, SSL_CTRL_SET_TLSEXT_HOSTNAME, TLSEXT_NAMETYPE_host_name,
               const_cast<char*>(name.c_str()));
    ::SSL_set1_host(s.ssl, name.c_str());
  }
  const int flags = ::fcntl(fd, F_GETFL, 0);
  ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  const BIO_METHOD* method = socket_without_sigpipe();
  BIO* bio = method != nullptr ? ::BIO_new(method) : nullptr;
  if (bio == nullptr) throw TlsError(where + openssl_reasons("cannot make a socket BIO"));
  ::BIO_int_ctrl(bio, BIO_C_SET_FD, BIO_NOCLOSE, fd);  // BIO_set_fd: the caller closes `fd`
  ::SSL_set_bio(s.ssl, bio, bio);                      // the session owns the BIO

  for (;;) {
    errno = 0;
    const int result = ::SSL_connect(s.ssl);
    if (result == 1) break;
    const int error = ::SSL_get_error(s.ssl, result);
    if (error == SSL_ERROR_WANT_READ || error == SSL_ERROR_WANT_WRITE) {
      if (!wait_for_tls(fd, error == SSL_ERROR_WANT_READ ? Status::want_read : Status::want_write,
                        deadline))
        throw TlsError("TLS handshake with " + s.peer + " failed: timed out");
      continue;
    }
    std::string reason = openssl_reasons(
        error == SSL_ERROR_SYSCALL || error == SSL_ERROR_ZERO_RETURN
            ? std::string("the server closed the connection (is it a tls:// listener?)")
            : "error " + std::to_string(error));
    const long verdict = ::SSL_get_verify_result(s.ssl);
    if (verdict != X509_V_OK)
      reason += std::string(": ") + ::X509_verify_cert_error_string(verdict);
    if (verdict == X509_V_ERR_HOSTNAME_MISMATCH || verdict == X509_V_ERR_IP_ADDRESS_MISMATCH)
      reason += " (the certificate is not for " + name + ")";
    throw TlsError("TLS handshake with " + s.peer + " failed: " + reason);
  }
}

TlsClient::~TlsClient() = default;
TlsClient::TlsClient(TlsClient&&) noexcept = default;
TlsClient& TlsClient::operator=(TlsClient&&) noexcept = default;

TlsClient::Status TlsClient::write_some(std::span<const std::byte> bytes, std::size_t& written) {
  written = 0;
  if (bytes.empty()) return Status::done;
  std::size_t done = 0;
  ::ERR_clear_error();  // SSL_get_error reads the thread's queue: only this call's errors
  errno = 0;
  const int result = ::SSL_write_ex(state_->ssl, bytes.data(), bytes.size(), &done);
  if (result == 1) {
    written = done;
    return Status::done;
  }
  return state_->status_of(result, "write");
}

TlsClient::Status TlsClient::read_some(std::span<std::byte> buffer, std::size_t& got) {
  got = 0;
  std::size_t done = 0;
  ::ERR_clear_error();
  errno = 0;
  const int result = ::SSL_read_ex(state_->ssl, buffer.data(), buffer.size(), &done);
  if (result == 1) {
    got = done;
    return Status::done;
  }
  return state_->status_of(result, "read");
}

TlsClient::Status TlsClient::shutdown() {
  ::ERR_clear_error();
  errno = 0;
  // 0: close_notify sent, the server's not yet seen (read_some reports it as `closed`); 1: both.
  const int result = ::SSL_shutdown(state_->ssl);
  if (result >= 0) return Status::done;
  return state_->status_of(result, "close_notify");
}

bool TlsClient::has_buffered() const noexcept { return ::SSL_pending(state_->ssl) > 0; }

void TlsClient::write_all(std::span<const std::byte> bytes, Clock::time_point deadline) {
  const int fd = ::SSL_get_fd(state_->ssl);
  while (!bytes.empty()) {
    std::size_t written = 0;
    const Status status = write_some(bytes, written);
    if (status == Status::done) {
      bytes = bytes.subspan(written);
      continue;
    }
    if (status == Status::closed) throw TlsError("TLS write to " + state_->peer + ": closed");
    if (!wait_for_tls(fd, status, deadline))
      throw TlsError("TLS write to " + state_->peer + " timed out with " +
                     std::to_string(bytes.size()) + " bytes unsent");
  }
}

std::string TlsClient::version() const { return ::SSL_get_version(state_->ssl); }

bool wait_for_tls(int fd, TlsClient::Status status, TlsClient::Clock::time_point deadline) {
  pollfd entry{
      .fd = fd,
      .events = static_cast<short>(status == TlsClient::Status::want_write ? POLLOUT : POLLIN),
      .revents = 0};
  for (;;) {
    const int ready = ::poll(&entry, 1, milliseconds_until(deadline));
    if (ready > 0) return true;
    if (ready == 0) return false;
    if (errno != EINTR) return false;
  }
}

}  // namespace mocap::net
