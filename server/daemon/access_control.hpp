#pragma once
// Who may do what, as the server applies it (protocol/SPEC.md "Roles", docs/server.md "Roles"):
// the role each request needs, the role a session has (its client certificate, else the
// anonymous role), the role a request's token grants (compared in constant time), the growing
// delay before refusing wrong tokens from one peer address, and the audit log line of every
// control action.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "access_settings.hpp"
#include "mocap/protocol/messages.hpp"
#include "server_stats.hpp"

namespace mocap::daemon {

struct ServerConfig;

// The role a request of `type` needs (a RIG_CONTROL's depends on its command: an e-stop needs
// none, so anyone connected can stop the rig).
Role role_needed(protocol::MessageType type, protocol::RigCommand command) noexcept;

// Whether two tokens are equal, in a time that depends only on their lengths.
bool tokens_equal(std::string_view a, std::string_view b) noexcept;

// The identities of a verified client certificate ("CN:NAME", "DNS:NAME", "email:ADDRESS"), for
// an OpenSSL session (SSL*); empty without a certificate or when it did not verify.
std::vector<std::string> verified_certificate_identities(const void* ssl);

// Who a session or a request acts as.
struct Principal {
  std::string credential = "anonymous";  // the credential's name
  Role role = Role::none;
};

// The delay rule of wrong tokens from one peer address (AccessSettings auth_*). A peer's count
// is forgotten only after a quiet spell (kFailureMemory): an accepted token does not reset it,
// or one valid observer token would let its holder guess the rig token at full speed.
class AuthFailureThrottle {
 public:
  explicit AuthFailureThrottle(const AccessSettings& settings) : settings_(settings) {}
  // Counts a wrong token from `peer`; how long its refusal waits.
  std::chrono::milliseconds record_failure(const std::string& peer,
                                           std::chrono::steady_clock::time_point now);
  // The delay of the `failure`th wrong token in a row (1-based).
  static std::chrono::milliseconds delay_of(const AccessSettings& settings,
                                            std::uint64_t failure) noexcept;

 private:
  struct Failures {
    std::uint64_t count = 0;
    std::chrono::steady_clock::time_point last;
  };
  void forget_stale(std::chrono::steady_clock::time_point now);

  AccessSettings settings_;
  std::mutex mutex_;
  std::unordered_map<std::string, Failures> failures_;
};

// A request's verdict (AccessControl::judge).
struct AccessVerdict {
  bool allowed = false;
  bool wrong_token = false;  // a token that names no credential
  Principal principal;       // who the request acts as
};

// Built from the config once; shared by every session (thread-safe).
class AccessControl {
 public:
  // Throws ConfigError when the legacy auth_token clashes with a credential.
  explicit AccessControl(const ServerConfig& config, ServerStats& stats);

  // Whether any token can authenticate (a credential with a token, or auth_token).
  bool has_tokens() const noexcept;
  // The principal of a new session: its client certificate's credential, else anonymous.
  Principal session_principal(const std::vector<std::string>& certificate_identities) const;
  // Judges a request needing `needed` from `session`, carrying `token` (empty: none). A token
  // raises the session's role to its credential's; with no token configured anywhere, tokens
  // are not looked at.
  AccessVerdict judge(Role needed, const Principal& session, std::string_view token) const;

  AuthFailureThrottle& throttle() noexcept { return throttle_; }
  ServerStats& stats() noexcept { return stats_; }

 private:
  std::vector<Credential> credentials_;  // [[server.credentials]], then auth_token
  Role anonymous_role_;
  ServerStats& stats_;
  AuthFailureThrottle throttle_;
};

// "RELOAD: needs role operator; this session is observer".
std::string role_refusal_text(std::string_view request, Role needed, Role held);

// Logs "audit: peer=P credential=C role=R request=\"WHAT\" result=RESULT" at info.
void audit_log(std::string_view peer, const Principal& principal, std::string_view request,
               std::string_view result);

}  // namespace mocap::daemon
