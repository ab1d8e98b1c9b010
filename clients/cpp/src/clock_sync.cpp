#include "mocap/client/clock_sync.hpp"

#include <stdexcept>

namespace mocap::client {

namespace {

// a - b of two readings of possibly unrelated clocks, as a signed count. Unsigned subtraction
// wraps, so the cast is exact whenever the true difference fits in int64.
std::int64_t difference(std::uint64_t a, std::uint64_t b) noexcept {
  return static_cast<std::int64_t>(a - b);
}

// (a + b) / 2 without overflowing when both are near the int64 limits.
std::int64_t half_sum(std::int64_t a, std::int64_t b) noexcept {
  return a / 2 + b / 2 + (a % 2 + b % 2) / 2;
}

}  // namespace

std::int64_t TimeSample::offset_ns() const noexcept {
  return half_sum(difference(t1, t0), difference(t2, t3));
}

std::int64_t TimeSample::delay_ns() const noexcept {
  return difference(t3, t0) - difference(t2, t1);
}

std::optional<TimeSample> best_sample(std::span<const TimeSample> samples) noexcept {
  std::optional<TimeSample> best;
  for (const TimeSample& sample : samples)
    if (!best || sample.delay_ns() < best->delay_ns()) best = sample;
  return best;
}

std::int64_t ClockSync::server_to_local(std::uint64_t server_ns) const noexcept {
  return static_cast<std::int64_t>(server_ns - static_cast<std::uint64_t>(offset_ns));
}

std::uint64_t ClockSync::local_to_server(std::int64_t local_ns) const noexcept {
  return static_cast<std::uint64_t>(local_ns) + static_cast<std::uint64_t>(offset_ns);
}

ClockSync clock_sync_from(std::span<const TimeSample> samples) {
  const std::optional<TimeSample> best = best_sample(samples);
  if (!best) throw std::invalid_argument("clock sync: no TIME samples");
  return {.offset_ns = best->offset_ns(),
          .delay_ns = best->delay_ns(),
          .sample_count = static_cast<int>(samples.size())};
}

}  // namespace mocap::client
