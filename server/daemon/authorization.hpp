#pragma once
// The token texts of the requests that change what the server serves or what the rig does:
// RELOAD, RIG_PLAYBACK and every RIG_CONTROL but an e-stop (protocol/SPEC.md RELOAD,
// RIG_CONTROL, RIG_PLAYBACK, "Roles"; docs/server.md). Who may send which request is decided
// by access_control.hpp; these are its single-token special cases.

#include <string>
#include <string_view>

#include "mocap/protocol/messages.hpp"

namespace mocap::daemon {

// Whether `presented` matches one configured token, compared in constant time (tokens_equal):
// any token when there is none (`[server] auth_token` empty), else exactly the configured one.
bool token_accepted(std::string_view configured, std::string_view presented) noexcept;

// Whether a RIG_CONTROL `command` needs role rig (role_needed). An e-stop does not: a stop can
// only make the rig stop, and a client without the token must still be able to send one.
bool rig_command_needs_token(protocol::RigCommand command) noexcept;

// The ERROR text refusing a request of `type` for a wrong token, naming the field
// ("RELOAD.token: missing or wrong auth token").
std::string token_refusal_text(protocol::MessageType type);

}  // namespace mocap::daemon
