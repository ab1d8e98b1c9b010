#pragma once
// SPEC 1.2's roles as the suite names them: parsed from --role-token / --session-role
// (main.cpp) and checked against by the role cases (cases_roles.cpp).

#include <array>
#include <optional>
#include <string_view>

namespace mocap::conformance {

// Each allowing everything the one before it does.
enum class Role { none, observer, operator_, rig };

inline constexpr std::array<Role, 4> kRoles{Role::none, Role::observer, Role::operator_, Role::rig};

constexpr std::string_view role_name(Role role) {
  switch (role) {
    case Role::none:
      return "none";
    case Role::observer:
      return "observer";
    case Role::operator_:
      return "operator";
    case Role::rig:
      return "rig";
  }
  return "?";
}

// The role called `name` in SPEC 1.2's table, if any.
constexpr std::optional<Role> role_named(std::string_view name) {
  for (const Role role : kRoles)
    if (role_name(role) == name) return role;
  return std::nullopt;
}

}  // namespace mocap::conformance
