#pragma once
// The client side of TLS to a tls:// mocapd (protocol/SPEC.md 1.1), on OpenSSL, over a socket
// that net::connect_stream connected: the C++ client library, mocapctl and mocap-conformance
// all speak it through this one class. The server's certificate is always checked, against
// `ca_file` (or the system's CAs) and for the name the client asked for. A write to a server
// that has closed is an error (`closed`, or TlsError), never SIGPIPE: the callers need not
// ignore that signal.

#include <chrono>
#include <cstddef>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

#include "mocap/net/endpoint.hpp"

namespace mocap::net {

struct TlsClientOptions {
  std::string ca_file;           // PEM CAs that may sign the server's certificate; empty: the
                                 //   system's trusted CAs
  std::string certificate_file;  // PEM client certificate (then its chain), for a server that
                                 //   asks for one; empty: none
  std::string private_key_file;  // PEM key of certificate_file; empty: in certificate_file
  std::string server_name;       // the name the certificate must be for (also sent as SNI);
                                 //   empty: the endpoint's host
};

// "TLS handshake with tls://HOST:PORT failed: certificate verify failed: hostname mismatch",
// "TLS: tlsv13 alert certificate required (the server refused this client)", ...
class TlsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class TlsClient {
 public:
  using Clock = std::chrono::steady_clock;

  // Makes `fd` (connected, owned by the caller, who keeps it open as long as this object)
  // non-blocking and performs the handshake before `deadline`. Throws TlsError: a file that
  // cannot be loaded, a refused or failed handshake, the deadline.
  TlsClient(int fd, const Endpoint& endpoint, const TlsClientOptions& options,
            Clock::time_point deadline);
  ~TlsClient();
  TlsClient(TlsClient&&) noexcept;
  TlsClient& operator=(TlsClient&&) noexcept;

  enum class Status { done, want_read, want_write, closed };
  // One write of up to bytes.size() bytes: `done` with `written` > 0, else what to poll for
  // before calling again with the same bytes. Throws TlsError on a broken session.
  Status write_some(std::span<const std::byte> bytes, std::size_t& written);
  // One read: `done` with `got` > 0, `closed` at the end of the stream, else what to poll for.
  Status read_some(std::span<std::byte> buffer, std::size_t& got);
  // Sends close_notify: the server reads the end of the stream, and what it still sends can be
  // read with read_some. `done` once sent, `closed` when the server has gone, else what to poll
  // for before calling again (only then: a call after `done` would wait for the server's end).
  Status shutdown();
  // Bytes already decrypted and waiting: read_some returns them without the socket being
  // readable, so poll(2) must not be asked first.
  bool has_buffered() const noexcept;
  // Writes every byte before `deadline` (poll(2) while the socket is full); TlsError when it
  // cannot.
  void write_all(std::span<const std::byte> bytes, Clock::time_point deadline);
  // The protocol version agreed ("TLSv1.3").
  std::string version() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Waits with poll(2) for `fd` to become ready for what `status` asks (want_read or want_write)
// until `deadline`; false when it passed.
bool wait_for_tls(int fd, TlsClient::Status status, TlsClient::Clock::time_point deadline);

}  // namespace mocap::net
