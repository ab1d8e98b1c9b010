#pragma once
// The TLS side of mocapd's tls:// listeners: the OpenSSL context made from [server.tls]
// (through Asio's ssl::context), and the words a failed TLS handshake is logged with.

#include <memory>
#include <string>
#include <system_error>

#include <asio/ssl/context.hpp>

#include "config.hpp"

namespace mocap::daemon {

// Loads the certificate chain, the private key (checked against the certificate) and the client
// CA, and sets the minimum version and the client-certificate policy; the cipher policy is
// OpenSSL's default. Refuses a private key file that other users may read (owner and mode,
// checked on the descriptor it is read from: docs/server.md "Running on a network"). Throws
// ConfigError naming the key, the file and the reason (OpenSSL's, or the file's mode).
std::shared_ptr<asio::ssl::context> make_tls_context(const TlsSettings& settings);

// Why a TLS handshake (or a TLS read or write) failed: OpenSSL's reason, and the certificate
// check's verdict when it was that ("certificate verify failed (SSL routines): certificate has
// expired"). `ssl` is the session's SSL object, or null.
std::string tls_failure_text(const std::error_code& ec, const void* ssl);

}  // namespace mocap::daemon
