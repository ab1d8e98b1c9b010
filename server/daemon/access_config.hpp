#pragma once
// Parsing of the [server] keys about who may do what (access_settings.hpp): credentials,
// anonymous_role and the auth_backoff_* keys. Errors are located as
// "FILE:LINE:COLUMN: server.credentials[N].KEY: problem" (a ConfigError).

#include <optional>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "access_settings.hpp"

namespace mocap::daemon {

// Whether `key` of [server] is one parse_access_key reads.
bool is_access_key(std::string_view key) noexcept;
void parse_access_key(const std::string& file, std::string_view key, const toml::node& node,
                      AccessSettings& out);

// Why `identity` cannot be a credential's client_cert ("CN:", "DNS:" or "email:" and a
// non-empty name), or empty when it can.
std::string client_cert_problem(std::string_view identity);

}  // namespace mocap::daemon
