#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/cyclic_timer.hpp"

namespace mocap::rig {
namespace {

constexpr std::int64_t kPeriod = 1'000'000;  // 1 ms

void burn_cpu_ns(std::int64_t amount) {
  const std::int64_t until = thread_cpu_ns() + amount;
  volatile std::uint64_t sink = 0;
  while (thread_cpu_ns() < until) sink = sink + 1;
}

TEST(Percentile, NearestRank) {
  EXPECT_EQ(percentile({}, 0.5), 0.0);
  EXPECT_EQ(percentile({7.0}, 0.99), 7.0);
  std::vector<double> values;
  for (int i = 100; i >= 1; --i) values.push_back(i);
  EXPECT_EQ(percentile(values, 0.5), 50.0);
  EXPECT_EQ(percentile(values, 0.99), 99.0);
  EXPECT_EQ(percentile(values, 1.0), 100.0);
  EXPECT_EQ(percentile(values, 0.0), 1.0);
}

TEST(CyclicTimer, CountsTicksAndKeepsToThePeriod) {
  CyclicTimer timer(kPeriod, 64);
  // Read before start(): the first deadline is one period from start(), so a stall between the
  // two must not shorten the measured span.
  const std::int64_t begin = monotonic_ns();
  timer.start();
  std::int64_t missed = 0;
  for (int i = 0; i < 20; ++i) missed += timer.wait();
  const std::int64_t elapsed = monotonic_ns() - begin;
  const CycleStatistics s = timer.statistics();
  EXPECT_EQ(s.ticks, 20u);
  EXPECT_EQ(s.missed_periods, static_cast<std::uint64_t>(missed));
  EXPECT_EQ(s.cpu_overruns, 0u);
  // Absolute deadlines: 20 periods take at least 20 ms, however the wake-ups fall.
  EXPECT_GE(elapsed, 20 * kPeriod - kPeriod / 10);
}

// Work that takes the CPU for 3 periods misses periods, and the timer says they are its own.
TEST(CyclicTimer, AttributesMissesAfterCpuOverrunsToTheTick) {
  CyclicTimer timer(kPeriod, 64);
  timer.start();
  timer.wait();
  burn_cpu_ns(3 * kPeriod);
  const std::int64_t missed = timer.wait();
  EXPECT_GE(missed, 2);
  const CycleStatistics s = timer.statistics();
  EXPECT_GE(s.cpu_overruns, 1u);
  EXPECT_GE(s.wall_overruns, 1u);
  EXPECT_GE(s.missed_after_cpu_overrun, static_cast<std::uint64_t>(missed));
  EXPECT_GE(s.work_cpu_max_us, 3000.0);
}

// Time away from the CPU (here a sleep, on a host a stall) is not the tick's own work.
TEST(CyclicTimer, DoesNotBlameTheTickForTimeOffTheCpu) {
  // A long period, so that no CPU noise (a sanitizer's first-call work, a loaded host) in the
  // tick can reach a whole period, and the only overrun is the time off the CPU.
  constexpr std::int64_t period = 20 * kPeriod;
  ::usleep(0);
  CyclicTimer timer(period, 64);
  timer.start();
  timer.wait();
  ::usleep(3 * period / 1000);
  const std::int64_t missed = timer.wait();
  EXPECT_GE(missed, 2);
  const CycleStatistics s = timer.statistics();
  EXPECT_GE(s.wall_overruns, 1u);
  EXPECT_EQ(s.cpu_overruns, 0u);
  EXPECT_EQ(s.missed_after_cpu_overrun, 0u);
  EXPECT_GE(s.missed_periods, static_cast<std::uint64_t>(missed));
}

TEST(CyclicTimer, HistoryIsARingOfTheLatestPeriods) {
  CyclicTimer timer(kPeriod, 4);
  timer.start();
  for (int i = 0; i < 12; ++i) timer.wait();
  CyclicTimer::Window window;
  timer.copy_window(window);
  EXPECT_EQ(window.work_us.size(), 4u);
  EXPECT_LE(window.jitter_us.size(), 4u);
  EXPECT_EQ(timer.counters().ticks, 12u);
}

// mocapd's STATS reads the rig thread's timer: with a statistics lock, wait() updates the
// counters only while it holds that lock, so a reader holding it holds back the tick.
TEST(CyclicTimer, UpdatesItsStatisticsOnlyUnderTheGivenLock) {
  std::mutex lock;
  CyclicTimer timer(kPeriod, 64, &lock);
  timer.start();
  std::atomic<bool> returned{false};
  std::unique_lock held(lock);
  std::thread ticker([&] {
    timer.wait();
    returned = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(30));  // 30 periods
  EXPECT_FALSE(returned) << "wait() went on while another thread held the statistics lock";
  EXPECT_EQ(timer.counters().ticks, 0u);
  held.unlock();
  ticker.join();
  EXPECT_TRUE(returned);
  const std::lock_guard reading(lock);
  EXPECT_EQ(timer.counters().ticks, 1u);
}

// A reader under the lock sees each tick's counters and windows together, never half of one.
TEST(CyclicTimer, AReaderUnderTheLockSeesWholeTicks) {
  constexpr std::size_t kHistory = 16;
  constexpr std::uint64_t kTicks = 200;
  std::mutex lock;
  CyclicTimer timer(kPeriod / 5, kHistory, &lock);
  std::atomic<bool> done{false};
  std::thread ticker([&] {
    timer.start();
    for (std::uint64_t i = 0; i < kTicks; ++i) timer.wait();
    done = true;
  });
  std::uint64_t last_ticks = 0;
  CyclicTimer::Window window;
  std::vector<double> jitter;
  bool whole = true;  // stop reading at the first torn tick, but let the ticker finish
  do {
    std::this_thread::yield();  // let the ticker take the lock between reads
    const std::lock_guard reading(lock);
    const CycleStatistics counts = timer.counters();
    timer.copy_window(window);
    timer.copy_jitter_window(jitter);
    whole &= counts.ticks >= last_ticks;
    EXPECT_GE(counts.ticks, last_ticks);
    last_ticks = counts.ticks;
    whole &= window.work_us.size() == std::min<std::uint64_t>(counts.ticks, kHistory);
    EXPECT_EQ(window.work_us.size(), std::min<std::uint64_t>(counts.ticks, kHistory));
    whole &= window.jitter_us.size() <= window.work_us.size() && jitter == window.jitter_us;
    EXPECT_LE(window.jitter_us.size(), window.work_us.size());
    EXPECT_EQ(jitter, window.jitter_us);
  } while (!done && whole);
  ticker.join();
  EXPECT_EQ(timer.counters().ticks, kTicks);
}

}  // namespace
}  // namespace mocap::rig
