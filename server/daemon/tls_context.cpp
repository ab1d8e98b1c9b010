#include "tls_context.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace mocap::daemon {
namespace {

// Every reason OpenSSL queued since the last call, oldest first ("no start line; ...").
std::string openssl_reasons() {
  std::string text;
  while (const unsigned long code = ::ERR_get_error()) {
    const char* reason = ::ERR_reason_error_string(code);
    if (!text.empty()) text += "; ";
    text += reason != nullptr ? reason : fmt::format("OpenSSL error {:#x}", code);
  }
  return text.empty() ? "no reason given" : text;
}

[[noreturn]] void fail(const std::string& origin, const std::filesystem::path& file,
                       std::string_view problem) {
  throw ConfigError(fmt::format("{}: {}: {}", origin, file.string(), problem));
}

// A missing or unreadable file is named as such, before OpenSSL's less direct words for it.
void require_readable(const std::string& origin, const std::filesystem::path& file) {
  std::error_code ec;
  const auto status = std::filesystem::status(file, ec);
  if (ec || !std::filesystem::exists(status)) fail(origin, file, "no such file");
  if (!std::filesystem::is_regular_file(status)) fail(origin, file, "not a regular file");
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(origin, file, fmt::format("cannot read it: {}", std::strerror(errno)));
}

void warn_if_expired(SSL_CTX* context, const std::filesystem::path& file) {
  const X509* certificate = ::SSL_CTX_get0_certificate(context);
  if (certificate == nullptr) return;
  if (::X509_cmp_current_time(X509_get0_notAfter(certificate)) < 0)
    spdlog::warn("TLS: the certificate in {} has expired: clients that check it refuse mocapd",
                 file.string());
  else if (::X509_cmp_current_time(X509_get0_notBefore(certificate)) > 0)
    spdlog::warn("TLS: the certificate in {} is not valid yet", file.string());
}

}  // namespace

std::shared_ptr<asio::ssl::context> make_tls_context(const TlsSettings& settings) {
  auto context = std::make_shared<asio::ssl::context>(asio::ssl::context::tls_server);
  SSL_CTX* handle = context->native_handle();
  ::ERR_clear_error();
  context->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                       asio::ssl::context::no_sslv3 | asio::ssl::context::single_dh_use);
  // The validated choice ("1.2" or "1.3"); OpenSSL's defaults decide the ciphers.
  const int min_version = settings.min_version == "1.3" ? TLS1_3_VERSION : TLS1_2_VERSION;
  if (::SSL_CTX_set_min_proto_version(handle, min_version) != 1)
    throw ConfigError(fmt::format("{}: server.tls.min_version: \"{}\": {}", settings.origin,
                                  settings.min_version, openssl_reasons()));

  require_readable(settings.certificate_origin, settings.certificate);
  if (::SSL_CTX_use_certificate_chain_file(handle, settings.certificate.c_str()) != 1)
    fail(settings.certificate_origin, settings.certificate,
         "not a PEM certificate chain: " + openssl_reasons());
  require_readable(settings.private_key_origin, settings.private_key);
  // Read apart from using it, so a key that is no key and a key of another certificate are told
  // apart.
  EVP_PKEY* key = nullptr;
  if (BIO* file = ::BIO_new_file(settings.private_key.c_str(), "r")) {
    key = ::PEM_read_bio_PrivateKey(file, nullptr, nullptr, nullptr);
    ::BIO_free(file);
  }
  if (key == nullptr)
    fail(settings.private_key_origin, settings.private_key,
         "not an unencrypted PEM private key: " + openssl_reasons());
  const int used = ::SSL_CTX_use_PrivateKey(handle, key);
  ::EVP_PKEY_free(key);
  if (used != 1 || ::SSL_CTX_check_private_key(handle) != 1)
    fail(settings.private_key_origin, settings.private_key,
         fmt::format("does not match the certificate {}: {}", settings.certificate.string(),
                     openssl_reasons()));
  warn_if_expired(handle, settings.certificate);

  if (!settings.client_ca.empty()) {
    require_readable(settings.client_ca_origin, settings.client_ca);
    if (::SSL_CTX_load_verify_locations(handle, settings.client_ca.c_str(), nullptr) != 1)
      fail(settings.client_ca_origin, settings.client_ca,
           "not a PEM CA certificate file: " + openssl_reasons());
    // The CAs' names go to the client in the certificate request, so it can pick its certificate.
    if (STACK_OF(X509_NAME)* names = ::SSL_load_client_CA_file(settings.client_ca.c_str()))
      ::SSL_CTX_set_client_CA_list(handle, names);
    ::SSL_CTX_set_verify(
        handle,
        SSL_VERIFY_PEER | (settings.require_client_cert ? SSL_VERIFY_FAIL_IF_NO_PEER_CERT : 0),
        nullptr);
    // Session resumption with client certificates needs a context id (else OpenSSL refuses it).
    static constexpr unsigned char kSessionContext[] = "mocapd";
    ::SSL_CTX_set_session_id_context(handle, kSessionContext, sizeof kSessionContext - 1);
  } else {
    ::SSL_CTX_set_verify(handle, SSL_VERIFY_NONE, nullptr);
  }
  ::ERR_clear_error();
  return context;
}

std::string tls_failure_text(const std::error_code& ec, const void* ssl) {
  std::string text = ec.message();
  // What OpenSSL says of bytes that are no TLS record at all (a HELLO in clear, an HTTP request).
  if (text.find("wrong version number") != std::string::npos ||
      text.find("http request") != std::string::npos)
    text += " (a client without TLS?)";
  if (ssl != nullptr) {
    const long verdict = ::SSL_get_verify_result(static_cast<const SSL*>(ssl));
    if (verdict != X509_V_OK) text += fmt::format(": {}", ::X509_verify_cert_error_string(verdict));
  }
  return text;
}

}  // namespace mocap::daemon
