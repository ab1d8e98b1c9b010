#pragma once
// The STATS_REPLY answer (docs/server.md "STATS" lists its keys): the server's counters, the
// asking session's own figures, every clip's entries and, with a rig, the rig's. Kept apart from
// server_stats.hpp, which the stream threads include for the counters alone.

#include <chrono>
#include <cstddef>
#include <optional>

#include "clip_store.hpp"
#include "mocap/protocol/messages.hpp"
#include "rig_driver.hpp"
#include "server_stats.hpp"

namespace mocap::daemon {

// What one STATS_REPLY reports, read by the session that answers.
struct StatsSnapshot {
  const ServerStats& counters;
  std::chrono::steady_clock::time_point started_at;
  std::size_t reply_bytes_held = 0;       // by every session (docs/server.md "Memory bounds")
  std::size_t session_subscriptions = 0;  // of the asking session
  const ClipSet& clips;
  const RigDriver* rig = nullptr;  // nullptr when no rig is configured
};

protocol::StatsReply build_stats_reply(const StatsSnapshot& snapshot);

}  // namespace mocap::daemon
