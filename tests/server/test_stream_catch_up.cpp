// StreamEngine in-process over socketpairs: a catch_up stream whose thread was held up for a few
// periods gets its missed slots late, stamped on its schedule, instead of losing them. The
// thread is held up as in test_stream_standby.cpp: inside another stream's tick, on that
// stream's output lock, which the test holds.

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "socket_streams.hpp"

namespace mocap::daemon {
namespace {

constexpr double kRateHz = 50.0;
constexpr std::uint64_t kPeriodNs = 20'000'000;
// More than 2 periods, so at least one slot is missed; short enough that, with the queue's 3
// late slots, a loaded machine's extra delay after the hold still loses none.
constexpr auto kHold = std::chrono::milliseconds(45);

struct HeldRun {
  std::vector<protocol::Pose> poses;  // the second stream's, around the hold
  std::uint64_t caught_up = 0;        // ServerStats::frames_caught_up
  std::uint64_t dropped = 0;          // ServerStats::frames_dropped
};

HeldRun run_with_held_thread(bool catch_up) {
  const auto clip = make_demo_clip();
  SocketPair held_pair, second_pair;
  EXPECT_GE(held_pair.server, 0);
  EXPECT_GE(second_pair.server, 0);
  ServerStats stats;
  StreamEngine engine(stats);
  engine.start();
  // Added first, so it goes first in every tick: the thread blocks in its tick, not the other's.
  const auto held = make_socket_entry(clip, kRateHz, held_pair.server, 1);
  const auto second = make_socket_entry(clip, kRateHz, second_pair.server, 2, catch_up);
  engine.add(held);
  engine.add(second);
  HeldRun run;
  run.poses = read_poses(second_pair.client, 3);
  {
    const std::lock_guard hold(held->output->mutex);
    std::this_thread::sleep_for(kHold);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  const auto after = read_poses(second_pair.client, 1000, std::chrono::milliseconds(60));
  run.poses.insert(run.poses.end(), after.begin(), after.end());
  engine.remove(*held);
  engine.remove(*second);
  engine.stop();
  run.caught_up = stats.frames_caught_up;
  run.dropped = second->stream->frames_dropped();
  return run;
}

TEST(StreamCatchUp, MissedSlotsArriveLateOnTheirSchedule) {
  const HeldRun run = run_with_held_thread(true);
  ASSERT_GE(run.poses.size(), 5u);
  EXPECT_EQ(run.dropped, 0u);
  EXPECT_GE(run.caught_up, 1u) << "the hold did not make the stream miss a slot";
  std::uint64_t on_schedule = 0;  // neighbours exactly one period apart: slots sent late
  for (std::size_t i = 1; i < run.poses.size(); ++i) {
    const protocol::Pose& a = run.poses[i - 1];
    const protocol::Pose& b = run.poses[i];
    EXPECT_EQ(b.sequence, a.sequence + 1);
    EXPECT_EQ(b.dropped_frames, 0u);
    ASSERT_GT(b.server_time_ns, a.server_time_ns);
    if (b.server_time_ns - a.server_time_ns == kPeriodNs) ++on_schedule;
    // The clip clock follows the stamps, late frames included (speed 1).
    EXPECT_NEAR(b.clip_time - a.clip_time,
                static_cast<double>(b.server_time_ns - a.server_time_ns) * 1e-9, 1e-9);
  }
  // A late slot after another late slot, or after the last on-time frame's grid point, is one
  // period on: at least one pair when two or more were caught up.
  if (run.caught_up >= 2) {
    EXPECT_GE(on_schedule, 1u);
  }
}

TEST(StreamCatchUp, WithoutItTheSameHoldDropsSlots) {
  // So the test above can fail: the held thread does cost slots.
  const HeldRun run = run_with_held_thread(false);
  EXPECT_GE(run.dropped, 1u);
  EXPECT_EQ(run.caught_up, 0u);
}

}  // namespace
}  // namespace mocap::daemon
