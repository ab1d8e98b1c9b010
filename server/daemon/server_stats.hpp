#pragma once
// Server-wide counters reported by STATS. Updated from the I/O thread and the worker pool.

#include <atomic>
#include <cstdint>

namespace mocap::daemon {

struct ServerStats {
  std::atomic<std::uint64_t> connections_total{0};
  std::atomic<std::uint64_t> connections_active{0};
  std::atomic<std::uint64_t> connections_rejected{0};
  std::atomic<std::uint64_t> requests{0};
  std::atomic<std::uint64_t> errors{0};  // ERROR frames sent
  std::atomic<std::uint64_t> frames_sent{0};
  std::atomic<std::uint64_t> frames_dropped{0};
  std::atomic<std::uint64_t> frames_standby{0};    // sent by the stream standby (stream_engine.hpp)
  std::atomic<std::uint64_t> frames_caught_up{0};  // missed slots sent late (SUBSCRIBE catch_up)
  std::atomic<std::uint64_t> subscriptions_active{0};
  std::atomic<std::uint64_t> reloads{0};
  std::atomic<std::uint64_t> reload_failures{0};
  // OSC output (osc_publisher.hpp), over every [[osc]] block; STATS shows them when there is one.
  std::atomic<std::uint64_t> osc_outputs{0};
  std::atomic<std::uint64_t> osc_bundles_sent{0};
  std::atomic<std::uint64_t> osc_messages_sent{0};
  std::atomic<std::uint64_t> osc_send_errors{0};    // bundles not handed to the socket
  std::atomic<std::uint64_t> osc_slots_skipped{0};  // ticks too late to be sent at all
};

// Resident set size of this process in bytes (0 when /proc is unavailable).
std::uint64_t resident_set_bytes() noexcept;

}  // namespace mocap::daemon
