#include "access_config.hpp"

#include <array>
#include <map>

#include <fmt/format.h>

#include "config.hpp"
#include "config_fields.hpp"

namespace mocap::daemon {
namespace {

using namespace config_fields;

constexpr std::array<std::string_view, 4> kRoleNames{"none", "observer", "operator", "rig"};

Role require_role(const std::string& file, const toml::node& node, const std::string& key) {
  return *role_from_name(require_choice(file, node, key, {"none", "observer", "operator", "rig"}));
}

Credential parse_credential(const std::string& file, const toml::table& table,
                            const std::string& prefix) {
  Credential credential;
  credential.origin = where(file, table.source());
  bool has_role = false;
  for (auto&& [key, node] : table) {
    const std::string name = prefix + "." + std::string(key.str());
    if (key == "name") {
      credential.name = require_string(file, node, name);
      if (credential.name.empty()) fail_at(file, node, name, "must not be empty");
    } else if (key == "token") {
      credential.token = require_string(file, node, name);
      if (credential.token.empty())
        fail_at(file, node, name, "must not be empty (an empty token would match no request)");
    } else if (key == "client_cert") {
      credential.client_cert = require_string(file, node, name);
      if (const std::string problem = client_cert_problem(credential.client_cert); !problem.empty())
        fail_at(file, node, name, problem);
    } else if (key == "role") {
      credential.role = require_role(file, node, name);
      has_role = true;
    } else {
      fail_at(file, node, name, "unknown key (expected name, token or client_cert, and role)");
    }
  }
  const auto missing = [&](std::string_view why) {
    throw ConfigError(fmt::format("{}: {}: {}", credential.origin, prefix, why));
  };
  if (credential.name.empty()) missing("name: missing (every credential needs a name)");
  if (!has_role) missing("role: missing (observer, operator or rig)");
  if (credential.role == Role::none) missing("role: none grants nothing; remove the credential");
  if (credential.token.empty() == credential.client_cert.empty())
    missing("needs exactly one of token and client_cert");
  return credential;
}

void parse_credentials(const std::string& file, const toml::node& node, AccessSettings& out) {
  const toml::array* list = node.as_array();
  if (!list || !list->is_array_of_tables())
    fail_at(file, node, "server.credentials",
            "expected an array of tables ([[server.credentials]] sections)");
  std::map<std::string, std::string> origin_of_name, origin_of_token, origin_of_cert;
  const auto unique = [](std::map<std::string, std::string>& seen, const std::string& value,
                         const Credential& credential, const std::string& what) {
    if (value.empty()) return;
    const auto [it, inserted] = seen.emplace(value, credential.origin);
    if (!inserted)
      throw ConfigError(fmt::format("{}: {}: the same as the credential at {}", credential.origin,
                                    what, it->second));
  };
  for (std::size_t i = 0; i < list->size(); ++i) {
    const std::string prefix = fmt::format("server.credentials[{}]", i);
    Credential credential = parse_credential(file, *list->get(i)->as_table(), prefix);
    unique(origin_of_name, credential.name, credential,
           fmt::format("{}.name \"{}\"", prefix, credential.name));
    unique(origin_of_token, credential.token, credential, prefix + ".token");
    unique(origin_of_cert, credential.client_cert, credential,
           fmt::format("{}.client_cert \"{}\"", prefix, credential.client_cert));
    out.credentials.push_back(std::move(credential));
  }
}

}  // namespace

bool is_access_key(std::string_view key) noexcept {
  return key == "credentials" || key == "anonymous_role" || key == "auth_free_failures" ||
         key == "auth_backoff_ms" || key == "auth_backoff_max_ms";
}

void parse_access_key(const std::string& file, std::string_view key, const toml::node& node,
                      AccessSettings& out) {
  const std::string name = "server." + std::string(key);
  if (key == "credentials")
    parse_credentials(file, node, out);
  else if (key == "anonymous_role") {
    // "auto" is the default spelled out (access_settings.hpp).
    const std::string role =
        require_choice(file, node, name, {"auto", "none", "observer", "operator", "rig"});
    out.anonymous_role = role_from_name(role);
  } else if (key == "auth_free_failures")
    out.auth_free_failures = require_uint(file, node, name, 0, 1000);
  else if (key == "auth_backoff_ms")
    out.auth_backoff_ms = require_uint(file, node, name, 1, 600000);
  else if (key == "auth_backoff_max_ms")
    out.auth_backoff_max_ms = require_uint(file, node, name, 1, 600000);
}

std::string_view role_name(Role role) noexcept {
  return kRoleNames[static_cast<std::size_t>(role)];
}

std::optional<Role> role_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kRoleNames.size(); ++i)
    if (kRoleNames[i] == name) return static_cast<Role>(i);
  return std::nullopt;
}

std::string client_cert_problem(std::string_view identity) {
  for (std::string_view kind : {"CN:", "DNS:", "email:"})
    if (identity.starts_with(kind)) {
      if (identity.size() == kind.size()) return fmt::format("the name after {} is empty", kind);
      return {};
    }
  return fmt::format("\"{}\": expected CN:NAME, DNS:NAME or email:ADDRESS",
                     identity.substr(0, 200));
}

}  // namespace mocap::daemon
