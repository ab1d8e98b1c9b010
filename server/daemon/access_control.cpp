#include "access_control.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <openssl/crypto.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>
#include <spdlog/spdlog.h>

#include "access_config.hpp"
#include "config.hpp"

namespace mocap::daemon {
namespace {

using protocol::MessageType;

// A peer's wrong tokens are forgotten after this long without another, and at most this many
// peers are remembered (the stalest go first), so the table cannot grow without bound.
constexpr std::chrono::minutes kFailureMemory{15};
constexpr std::size_t kMaxRememberedPeers = 4096;

std::string asn1_text(const ASN1_STRING* text) {
  const unsigned char* bytes = ASN1_STRING_get0_data(text);
  return std::string(reinterpret_cast<const char*>(bytes),
                     static_cast<std::size_t>(ASN1_STRING_length(text)));
}

void append_subject_common_names(X509* certificate, std::vector<std::string>& out) {
  X509_NAME* subject = X509_get_subject_name(certificate);
  for (int at = X509_NAME_get_index_by_NID(subject, NID_commonName, -1); at >= 0;
       at = X509_NAME_get_index_by_NID(subject, NID_commonName, at))
    out.push_back("CN:" + asn1_text(X509_NAME_ENTRY_get_data(X509_NAME_get_entry(subject, at))));
}

void append_alternative_names(X509* certificate, std::vector<std::string>& out) {
  auto* names = static_cast<GENERAL_NAMES*>(
      X509_get_ext_d2i(certificate, NID_subject_alt_name, nullptr, nullptr));
  if (names == nullptr) return;
  for (int i = 0; i < sk_GENERAL_NAME_num(names); ++i) {
    const GENERAL_NAME* name = sk_GENERAL_NAME_value(names, i);
    if (name->type == GEN_DNS) out.push_back("DNS:" + asn1_text(name->d.dNSName));
    if (name->type == GEN_EMAIL) out.push_back("email:" + asn1_text(name->d.rfc822Name));
  }
  GENERAL_NAMES_free(names);
}

}  // namespace

Role role_needed(MessageType type, protocol::RigCommand command) noexcept {
  switch (type) {
    case MessageType::hello:
    case MessageType::error:
      return Role::none;
    case MessageType::reload:
      return Role::operator_;
    case MessageType::rig_control:
      return command == protocol::RigCommand::estop ? Role::none : Role::rig;
    case MessageType::rig_playback:
      return Role::rig;
    default:
      return Role::observer;
  }
}

bool tokens_equal(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  return a.empty() || CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

std::vector<std::string> verified_certificate_identities(const void* ssl_handle) {
  std::vector<std::string> identities;
  auto* ssl = static_cast<SSL*>(const_cast<void*>(ssl_handle));
  if (ssl == nullptr || SSL_get_verify_result(ssl) != X509_V_OK) return identities;
  X509* certificate = SSL_get0_peer_certificate(ssl);
  if (certificate == nullptr) return identities;
  append_subject_common_names(certificate, identities);
  append_alternative_names(certificate, identities);
  return identities;
}

// ------------------------------------------------------------------------------ throttle

std::chrono::milliseconds AuthFailureThrottle::delay_of(const AccessSettings& settings,
                                                        std::uint64_t failure) noexcept {
  if (failure <= settings.auth_free_failures) return std::chrono::milliseconds(0);
  // At most 600000 ms (< 2^20) shifted by at most 40: no overflow.
  const std::uint64_t doublings =
      std::min<std::uint64_t>(failure - settings.auth_free_failures - 1, 40);
  return std::chrono::milliseconds(
      std::min<std::uint64_t>(static_cast<std::uint64_t>(settings.auth_backoff_ms) << doublings,
                              settings.auth_backoff_max_ms));
}

std::chrono::milliseconds AuthFailureThrottle::record_failure(
    const std::string& peer, std::chrono::steady_clock::time_point now) {
  const std::lock_guard lock(mutex_);
  if (failures_.size() >= kMaxRememberedPeers) forget_stale(now);
  Failures& failures = failures_[peer];
  if (failures.count > 0 && now - failures.last > kFailureMemory) failures.count = 0;
  ++failures.count;
  failures.last = now;
  return delay_of(settings_, failures.count);
}

void AuthFailureThrottle::forget_stale(std::chrono::steady_clock::time_point now) {
  std::erase_if(failures_,
                [now](const auto& entry) { return now - entry.second.last > kFailureMemory; });
  if (failures_.size() < kMaxRememberedPeers) return;
  const auto stalest =
      std::min_element(failures_.begin(), failures_.end(),
                       [](const auto& a, const auto& b) { return a.second.last < b.second.last; });
  failures_.erase(stalest);
}

// ------------------------------------------------------------------------------ access control

AccessControl::AccessControl(const ServerConfig& config, ServerStats& stats)
    : credentials_(config.access.credentials), stats_(stats), throttle_(config.access) {
  if (!config.auth_token.empty()) {
    for (const Credential& credential : credentials_) {
      if (tokens_equal(credential.token, config.auth_token))
        throw ConfigError(fmt::format(
            "{}: server.credentials: the token is the same as server.auth_token (which already "
            "grants role rig)",
            credential.origin));
    }
    Credential legacy;
    legacy.name = "auth_token";
    legacy.token = config.auth_token;
    legacy.role = Role::rig;
    credentials_.push_back(std::move(legacy));
  }
  stats_.auth_tokens = static_cast<std::uint64_t>(
      std::count_if(credentials_.begin(), credentials_.end(),
                    [](const Credential& credential) { return !credential.token.empty(); }));
  const bool anything_authenticates = !credentials_.empty();
  anonymous_role_ =
      config.access.anonymous_role.value_or(anything_authenticates ? Role::observer : Role::rig);
}

bool AccessControl::has_tokens() const noexcept {
  return std::any_of(credentials_.begin(), credentials_.end(),
                     [](const Credential& credential) { return !credential.token.empty(); });
}

Principal AccessControl::session_principal(
    const std::vector<std::string>& certificate_identities) const {
  Principal principal;
  principal.role = anonymous_role_;
  for (const Credential& credential : credentials_) {
    if (credential.client_cert.empty() || credential.role <= principal.role) continue;
    if (std::find(certificate_identities.begin(), certificate_identities.end(),
                  credential.client_cert) != certificate_identities.end())
      principal = Principal{credential.name, credential.role};
  }
  return principal;
}

AccessVerdict AccessControl::judge(Role needed, const Principal& session,
                                   std::string_view token) const {
  AccessVerdict verdict;
  verdict.principal = session;
  if (!token.empty() && has_tokens()) {
    // Every token is compared, so the time taken does not tell which one (if any) matched.
    const Credential* match = nullptr;
    for (const Credential& credential : credentials_)
      if (!credential.token.empty() && tokens_equal(credential.token, token)) match = &credential;
    if (match == nullptr) {
      verdict.wrong_token = true;
      return verdict;
    }
    if (match->role > session.role) verdict.principal = Principal{match->name, match->role};
  }
  verdict.allowed = verdict.principal.role >= needed;
  return verdict;
}

std::string role_refusal_text(std::string_view request, Role needed, Role held) {
  return fmt::format("{}: needs role {}; this session is {}", request, role_name(needed),
                     role_name(held));
}

void audit_log(std::string_view peer, const Principal& principal, std::string_view request,
               std::string_view result) {
  spdlog::info("audit: peer={} credential={} role={} request=\"{}\" result={}", peer,
               principal.credential, role_name(principal.role), request, result);
}

}  // namespace mocap::daemon
