#include <cstdint>
#include <limits>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/client/clock_sync.hpp"

namespace mocap::client {
namespace {

// A server clock exactly `offset` ahead, with one-way delays `up` and `down` and processing
// time `work`: the NTP formulas must recover offset + (up - down) / 2 and up + down.
TimeSample exchange(std::uint64_t t0, std::int64_t offset, std::uint64_t up, std::uint64_t down,
                    std::uint64_t work) {
  const std::uint64_t t1 = t0 + up + static_cast<std::uint64_t>(offset);
  const std::uint64_t t2 = t1 + work;
  const std::uint64_t t3 = t0 + up + work + down;
  return {.t0 = t0, .t1 = t1, .t2 = t2, .t3 = t3};
}

TEST(ClockSync, SymmetricPathGivesTheExactOffset) {
  const TimeSample sample = exchange(1'000, 5'000'000, 300, 300, 50);
  EXPECT_EQ(sample.offset_ns(), 5'000'000);
  EXPECT_EQ(sample.delay_ns(), 600);
}

TEST(ClockSync, NegativeOffsetAndSpecExample) {
  // SPEC 5.16 example: t0 = 5e9, t1 = 7.0001e9, t2 = 7.00015e9; say t3 = 5.0003e9.
  const TimeSample spec{
      .t0 = 5'000'000'000, .t1 = 7'000'100'000, .t2 = 7'000'150'000, .t3 = 5'000'300'000};
  EXPECT_EQ(spec.offset_ns(),
            ((7'000'100'000 - 5'000'000'000) + (7'000'150'000 - 5'000'300'000)) / 2);
  EXPECT_EQ(spec.delay_ns(), 300'000 - 50'000);
  const TimeSample behind = exchange(9'000'000'000, -4'000'000'000, 100, 100, 0);
  EXPECT_EQ(behind.offset_ns(), -4'000'000'000);
}

TEST(ClockSync, UnrelatedEpochsNearTheLimitsDoNotOverflow) {
  // Each difference (t1 - t0, t2 - t3) fits in int64, but their plain sum would not.
  const std::uint64_t t0 = std::numeric_limits<std::uint64_t>::max() - 10'000;
  const std::int64_t offset = std::numeric_limits<std::int64_t>::min() + 1000;
  const TimeSample sample = exchange(t0, offset, 10, 10, 0);
  EXPECT_EQ(sample.offset_ns(), offset);
  EXPECT_EQ(sample.delay_ns(), 20);
}

TEST(ClockSync, PicksTheMinimumDelaySample) {
  const std::vector<TimeSample> samples{exchange(0, 1'000, 900, 100, 10),
                                        exchange(10'000, 1'000, 20, 20, 10),
                                        exchange(20'000, 1'000, 100, 700, 10)};
  const ClockSync sync = clock_sync_from(samples);
  EXPECT_EQ(sync.offset_ns, 1'000);
  EXPECT_EQ(sync.delay_ns, 40);
  EXPECT_EQ(sync.sample_count, 3);
  EXPECT_EQ(best_sample(samples)->t0, 10'000u);
}

TEST(ClockSync, ServerToLocalInvertsTheOffset) {
  const ClockSync sync{.offset_ns = 2'500, .delay_ns = 0, .sample_count = 1};
  EXPECT_EQ(sync.server_to_local(10'000), 7'500);
  EXPECT_EQ(sync.local_to_server(7'500), 10'000u);
  const ClockSync behind{.offset_ns = -2'500, .delay_ns = 0, .sample_count = 1};
  EXPECT_EQ(behind.server_to_local(10'000), 12'500);
}

TEST(ClockSync, NoSamplesIsAnError) {
  EXPECT_FALSE(best_sample({}).has_value());
  EXPECT_THROW(clock_sync_from({}), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::client
