#pragma once
// NTP-style clock offset estimation from TIME / TIME_REPLY exchanges (protocol/SPEC.md 5.16).

#include <cstdint>
#include <optional>
#include <span>

namespace mocap::client {

// One exchange: t0 client send, t1 server receive, t2 server send, t3 client receive (ns).
// The client and server clocks have unrelated epochs.
struct TimeSample {
  std::uint64_t t0 = 0;
  std::uint64_t t1 = 0;
  std::uint64_t t2 = 0;
  std::uint64_t t3 = 0;

  // ((t1 - t0) + (t2 - t3)) / 2: server clock minus client clock.
  std::int64_t offset_ns() const noexcept;
  // (t3 - t0) - (t2 - t1): round trip without the server's processing time.
  std::int64_t delay_ns() const noexcept;
};

// The sample with the smallest delay (the least queueing, so the most symmetric paths);
// nullopt for no samples.
std::optional<TimeSample> best_sample(std::span<const TimeSample> samples) noexcept;

struct ClockSync {
  std::int64_t offset_ns = 0;  // server clock - client clock
  std::int64_t delay_ns = 0;   // round trip of the chosen sample
  int sample_count = 0;

  // Client-clock (steady_clock) nanoseconds of a server timestamp such as POSE server_time_ns.
  std::int64_t server_to_local(std::uint64_t server_ns) const noexcept;
  std::uint64_t local_to_server(std::int64_t local_ns) const noexcept;
};

ClockSync clock_sync_from(std::span<const TimeSample> samples);  // needs at least one sample

}  // namespace mocap::client
