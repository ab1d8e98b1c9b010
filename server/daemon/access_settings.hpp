#pragma once
// Who may do what (docs/server.md "Roles"): the credentials of [[server.credentials]] and the
// role of sessions that present none, as parsed from the config (access_config.hpp) and applied
// by AccessControl (access_control.hpp).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mocap::daemon {

// Ordered: each role may do everything the ones below it may (SPEC.md "Roles").
enum class Role : std::uint8_t { none, observer, operator_, rig };

// "none", "observer", "operator", "rig" (access_config.cpp).
std::string_view role_name(Role role) noexcept;
std::optional<Role> role_from_name(std::string_view name) noexcept;

// One [[server.credentials]] entry: a token, or a client certificate's identity, with a role.
struct Credential {
  std::string name;         // in the audit log; unique
  std::string token;        // the secret a request carries in its token field; or empty
  std::string client_cert;  // "CN:NAME", "DNS:NAME" or "email:ADDRESS"; or empty
  Role role = Role::observer;
  std::string origin;  // "FILE:LINE:COLUMN" of the entry
};

struct AccessSettings {
  std::vector<Credential> credentials;
  // The role of a session no client certificate maps; unset ("auto"): rig when no token or
  // credential is configured at all (nothing could authenticate), else observer.
  std::optional<Role> anonymous_role;
  // Wrong tokens from one peer address answered at once; each further one's refusal is delayed,
  // from auth_backoff_ms doubling up to auth_backoff_max_ms (docs/server.md "Roles").
  std::uint32_t auth_free_failures = 3;
  std::uint32_t auth_backoff_ms = 100;
  std::uint32_t auth_backoff_max_ms = 10000;
};

}  // namespace mocap::daemon
