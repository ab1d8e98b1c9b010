#pragma once
// The rig's STATS_REPLY entries ("rig.*" keys, docs/server.md lists them).

#include <vector>

#include "mocap/protocol/messages.hpp"
#include "rig_driver.hpp"

namespace mocap::daemon {

void append_rig_stats(const RigStatusSnapshot& status, std::vector<protocol::StatEntry>& entries);

}  // namespace mocap::daemon
