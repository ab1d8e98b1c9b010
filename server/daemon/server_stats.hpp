#pragma once
// Server-wide counters reported by STATS. Updated from the I/O thread and the worker pool.

#include <array>
#include <atomic>
#include <cstdint>

#include "dds_settings.hpp"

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
  // TLS (tls:// listeners); STATS shows them when there is one.
  std::atomic<std::uint64_t> tls_listeners{0};
  std::atomic<std::uint64_t> tls_handshakes{0};          // completed
  std::atomic<std::uint64_t> tls_handshake_failures{0};  // refused, broken or timed out
  std::atomic<std::uint64_t> tls_certificate_reloads{0};
  std::atomic<std::uint64_t> tls_certificate_reload_failures{0};
  // Roles and tokens (access_control.hpp); STATS shows them when a token can authenticate or a
  // request was refused.
  std::atomic<std::uint64_t> auth_tokens{0};    // credentials with a token (auth_token too)
  std::atomic<std::uint64_t> auth_refused{0};   // requests answered ERROR unauthorized
  std::atomic<std::uint64_t> auth_failures{0};  // wrong tokens
  std::atomic<std::uint64_t> auth_delayed{0};   // refusals of wrong tokens sent late (backoff)
  // OSC output (osc_publisher.hpp), over every [[osc]] block; STATS shows them when there is one.
  std::atomic<std::uint64_t> osc_outputs{0};
  std::atomic<std::uint64_t> osc_bundles_sent{0};
  std::atomic<std::uint64_t> osc_messages_sent{0};
  std::atomic<std::uint64_t> osc_send_errors{0};    // bundles not handed to the socket
  std::atomic<std::uint64_t> osc_slots_skipped{0};  // ticks too late to be sent at all
  // DDS output (dds_publisher.hpp): one slot per [[dds]] block, the first dds_publications used.
  struct DdsPublication {
    std::atomic<std::uint64_t> running{0};  // 1 while its thread publishes
    std::atomic<std::uint64_t> domain_id{0};
    std::atomic<std::uint64_t> joint_states_written{0};
    std::atomic<std::uint64_t> joint_states_matched{0};  // subscribers matched right now
    std::atomic<std::uint64_t> tf_written{0};
    std::atomic<std::uint64_t> tf_matched{0};
    std::atomic<std::uint64_t> write_errors{0};
    std::atomic<std::uint64_t> slots_skipped{0};
    std::atomic<std::uint64_t> rate_mhz{0};  // ticks per 1000 s over the last second
  };
  std::atomic<std::uint64_t> dds_publications{0};
  std::array<DdsPublication, kMaxDdsPublications> dds{};
};

// Resident set size of this process in bytes (0 when /proc is unavailable).
std::uint64_t resident_set_bytes() noexcept;

}  // namespace mocap::daemon
