#pragma once
// The name mocapd gives itself in WELCOME, STATS ("version") and its start-up log.

namespace mocap::daemon {

inline constexpr const char* kServerName = "mocapd 0.1.0";

}  // namespace mocap::daemon
