// StreamEngine with StreamEngineOptions::spin: the first thread wakes early and polls the clock,
// but every frame still leaves on its slot of the rate's grid, never the spin before it.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>

#include "socket_streams.hpp"

namespace mocap::daemon {
namespace {

using std::chrono::milliseconds;

TEST(StreamEngineSpin, FramesLeaveOnTheirSlotsNotTheSpinBefore) {
  const auto clip = make_demo_clip();
  SocketPair pair;
  ASSERT_GE(pair.server, 0);
  ServerStats stats;
  // A spin of a fifth of the period: a thread that sent on waking would stamp every frame
  // 2 ms before its slot, in the last fifth of the previous period.
  StreamEngine engine(stats, StreamEngineOptions{.spin = milliseconds(2)});
  engine.start();
  const auto entry = make_socket_entry(clip, 100.0, pair.server, 1);
  engine.add(entry);
  const auto poses = read_poses(pair.client, 21, milliseconds(5000));
  engine.remove(*entry);
  engine.stop();
  ASSERT_EQ(poses.size(), 21u);

  constexpr std::uint64_t kPeriodNs = 10'000'000;
  constexpr std::uint64_t kSpinNs = 2'000'000;
  int early = 0;
  int on_slot = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) {  // the first frame is sent at once, off-grid
    const std::uint64_t phase = poses[i].server_time_ns % kPeriodNs;
    if (phase >= kPeriodNs - kSpinNs) ++early;
    if (phase < kPeriodNs / 2) ++on_slot;
    EXPECT_GT(poses[i].server_time_ns, poses[i - 1].server_time_ns) << "frame " << i;
  }
  // A loaded machine may make a frame or two late by most of a period, not half of them.
  EXPECT_LE(early, 2) << "frames stamped in the spin before their slot";
  EXPECT_GE(on_slot, 17) << "frames not within half a period after their slot";
  EXPECT_EQ(stats.frames_dropped, 0u);
}

}  // namespace
}  // namespace mocap::daemon
