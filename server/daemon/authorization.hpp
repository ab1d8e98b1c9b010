#pragma once
// The token check of the requests that change what the server serves or what the rig does:
// RELOAD, RIG_PLAYBACK and every RIG_CONTROL but an e-stop (protocol/SPEC.md RELOAD,
// RIG_CONTROL, RIG_PLAYBACK; docs/server.md). The one place that decides whether a request's
// token opens it.

#include <string>
#include <string_view>

#include "mocap/protocol/messages.hpp"

namespace mocap::daemon {

// Whether a request carrying `presented` may run: any token when the server has none
// (`[server] auth_token` empty), else exactly the configured one.
bool token_accepted(std::string_view configured, std::string_view presented) noexcept;

// Whether a RIG_CONTROL `command` needs the token. An e-stop does not: a stop can only make the
// rig stop, and a client without the token must still be able to send one (SPEC.md).
bool rig_command_needs_token(protocol::RigCommand command) noexcept;

// The ERROR text refusing a request of `type` for its token, naming the field
// ("RELOAD.token: missing or wrong auth token").
std::string token_refusal_text(protocol::MessageType type);

}  // namespace mocap::daemon
