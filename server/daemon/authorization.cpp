#include "authorization.hpp"

#include <fmt/format.h>

#include "mocap/protocol/wire.hpp"

namespace mocap::daemon {

bool token_accepted(std::string_view configured, std::string_view presented) noexcept {
  return configured.empty() || presented == configured;
}

bool rig_command_needs_token(protocol::RigCommand command) noexcept {
  return command != protocol::RigCommand::estop;
}

std::string token_refusal_text(protocol::MessageType type) {
  return fmt::format("{}.token: missing or wrong auth token", protocol::message_type_name(type));
}

}  // namespace mocap::daemon
