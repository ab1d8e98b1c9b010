#include "authorization.hpp"

#include <fmt/format.h>

#include "access_control.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::daemon {

bool token_accepted(std::string_view configured, std::string_view presented) noexcept {
  return configured.empty() || tokens_equal(presented, configured);
}

bool rig_command_needs_token(protocol::RigCommand command) noexcept {
  return role_needed(protocol::MessageType::rig_control, command) != Role::none;
}

std::string token_refusal_text(protocol::MessageType type) {
  return fmt::format("{}.token: missing or wrong auth token", protocol::message_type_name(type));
}

}  // namespace mocap::daemon
