#include "tls_context.hpp"

#include <openssl/bio.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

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

// The names of a user and of a group, or their numbers when they have none.
std::string user_name(uid_t uid) {
  std::vector<char> buffer(16384);
  passwd entry{};
  passwd* found = nullptr;
  if (::getpwuid_r(uid, &entry, buffer.data(), buffer.size(), &found) == 0 && found != nullptr)
    return found->pw_name;
  return std::to_string(uid);
}

std::string group_name(gid_t gid) {
  std::vector<char> buffer(16384);
  group entry{};
  group* found = nullptr;
  if (::getgrgid_r(gid, &entry, buffer.data(), buffer.size(), &found) == 0 && found != nullptr)
    return found->gr_name;
  return std::to_string(gid);
}

// PostgreSQL's and OpenSSH's rule for a private key: a key owned by the user mocapd runs as is
// private to it (0600), and one owned by root may also be read by its group (0640 root:mocapd,
// the packaged /etc/mocapd/tls); any other owner, or any access by other users, and mocapd
// refuses it, since whoever can read the key can impersonate the server. Returns why, or "".
std::string private_key_exposure(const struct stat& file) {
  const uid_t runs_as = ::geteuid();
  const mode_t mode = file.st_mode & 07777;
  std::string problem;
  if (file.st_uid != runs_as && file.st_uid != 0) {
    problem = fmt::format("owned by {}, neither the user mocapd runs as nor root",
                          user_name(file.st_uid));
  } else if ((mode & S_IRWXO) != 0) {
    problem =
        (mode & S_IROTH) != 0 ? "readable by other users" : "writable or executable by other users";
  } else if ((mode & S_IRWXG & ~(file.st_uid == 0 ? S_IRGRP : 0)) != 0) {
    problem = (mode & S_IRGRP) != 0 && file.st_uid != 0
                  ? "readable by its group, and owned by the user mocapd runs as, not root"
                  : "writable or executable by its group";
  } else {
    return "";
  }
  return fmt::format(
      "{} (mode {:04o}); make it 0600 for the user mocapd runs as ({}), or 0640 root:{}", problem,
      mode, user_name(runs_as), group_name(::getegid()));
}

// A PEM key is a few kilobytes: past this the file is something else (and fits an int for BIO).
constexpr std::size_t kMaxKeyFileBytes = 1 << 20;

// The key file's bytes, read from the descriptor whose owner and mode were checked, so the file
// checked is the file read.
std::string read_private_key_file(const std::string& origin, const std::filesystem::path& file) {
  // O_NONBLOCK: opening a FIFO put there by mistake must not hang start-up (fstat refuses it).
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) {
    if (errno == ENOENT) fail(origin, file, "no such file");
    fail(origin, file, fmt::format("cannot read it: {}", std::strerror(errno)));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat status {};
  if (::fstat(fd, &status) != 0)
    fail(origin, file, fmt::format("cannot read it: {}", std::strerror(errno)));
  if (!S_ISREG(status.st_mode)) fail(origin, file, "not a regular file");
  if (std::string problem = private_key_exposure(status); !problem.empty())
    fail(origin, file, problem);
  char chunk[4096];
  std::string bytes;
  // Room for all of it at once: no reallocation leaves a copy of the key behind uncleansed.
  bytes.reserve(std::min<std::size_t>(static_cast<std::size_t>(status.st_size), kMaxKeyFileBytes) +
                sizeof chunk);
  for (;;) {
    const ssize_t got = ::read(fd, chunk, sizeof chunk);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      ::OPENSSL_cleanse(bytes.data(), bytes.size());
      fail(origin, file, fmt::format("cannot read it: {}", std::strerror(errno)));
    }
    if (got == 0) break;
    bytes.append(chunk, static_cast<std::size_t>(got));
    if (bytes.size() > kMaxKeyFileBytes) {
      ::OPENSSL_cleanse(bytes.data(), bytes.size());
      fail(origin, file, fmt::format("larger than {} bytes: not a private key", kMaxKeyFileBytes));
    }
  }
  ::OPENSSL_cleanse(chunk, sizeof chunk);
  return bytes;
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
  // Read apart from using it, so a key that is no key and a key of another certificate are told
  // apart.
  std::string key_text = read_private_key_file(settings.private_key_origin, settings.private_key);
  EVP_PKEY* key = nullptr;
  if (BIO* memory = ::BIO_new_mem_buf(key_text.data(), static_cast<int>(key_text.size()))) {
    key = ::PEM_read_bio_PrivateKey(memory, nullptr, nullptr, nullptr);
    ::BIO_free(memory);
  }
  ::OPENSSL_cleanse(key_text.data(), key_text.size());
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
