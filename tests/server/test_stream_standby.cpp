// StreamEngine in-process over socketpairs: the standby sends the frames a held-up stream thread
// cannot. The thread is held up for real: it blocks inside one stream's tick on that stream's
// output lock, which the test holds, while a second stream on the same thread falls due.

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "allowed_cpus.hpp"
#include "socket_streams.hpp"

namespace mocap::daemon {
namespace {

// 20 ms periods, so a standby 2 ms behind has 18 ms to send each frame on a loaded machine.
constexpr double kRateHz = 50.0;
constexpr auto kHold = std::chrono::milliseconds(400);  // 20 periods of the second stream
constexpr auto kStandbyDelay = std::chrono::milliseconds(2);

struct HeldThreadRun {
  std::uint64_t second_stream_drops = 0;  // as reported in its POSE frames
  int second_stream_frames = 0;
  std::uint64_t standby_frames = 0;  // ServerStats::frames_standby
};

// Two streams of one rate on one stream thread. Once both are flowing, the first one's output
// lock is held for kHold: the thread blocks in that stream's next tick. Then both are read.
HeldThreadRun run_with_held_thread(SteadyClock::duration standby_delay) {
  const auto clip = make_demo_clip();
  SocketPair held_pair, free_pair;
  EXPECT_GE(held_pair.server, 0);
  EXPECT_GE(free_pair.server, 0);
  ServerStats stats;
  StreamEngine engine(stats, StreamEngineOptions{.standby_delay = standby_delay});
  engine.start();
  // Added first, so it goes first in every tick: the thread picks it, not the free one.
  const auto held = make_socket_entry(clip, kRateHz, held_pair.server, 1);
  const auto free = make_socket_entry(clip, kRateHz, free_pair.server, 2);
  engine.add(held);
  engine.add(free);
  EXPECT_EQ(read_poses(free_pair.client, 5).size(), 5u);
  {
    const std::lock_guard hold(held->output->mutex);
    std::this_thread::sleep_for(kHold);
  }
  // What the free stream sent during the hold and a few periods after it.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto poses = read_poses(free_pair.client, 1000, std::chrono::milliseconds(100));
  engine.remove(*held);
  engine.remove(*free);
  engine.stop();

  HeldThreadRun run;
  run.second_stream_frames = static_cast<int>(poses.size());
  for (const protocol::Pose& pose : poses) run.second_stream_drops += pose.dropped_frames;
  run.standby_frames = stats.frames_standby;
  return run;
}

TEST(StreamStandby, SendsTheFramesOfAThreadThatIsHeldUp) {
  if (allowed_cpu_count() < 2) GTEST_SKIP() << "the standby needs two CPUs; this process has one";
  const HeldThreadRun run = run_with_held_thread(kStandbyDelay);
  // Usually the thread is the one held up and the standby sends the other stream; on a loaded
  // machine the standby may take the held stream first and the thread send the other. Either
  // way one runner held up must cost the other stream nothing.
  EXPECT_EQ(run.second_stream_drops, 0u) << "slots went by while one runner was held up";
  EXPECT_GE(run.second_stream_frames, 18);  // ~22 periods from the hold to the read
}

TEST(StreamStandby, WithoutOneAHeldThreadDropsTheOtherStreamsSlots) {
  // The same run without a standby: the slots are lost, so the test above can fail.
  const HeldThreadRun run = run_with_held_thread(SteadyClock::duration::zero());
  EXPECT_GE(run.second_stream_drops, 15u);
  EXPECT_EQ(run.standby_frames, 0u);
}

}  // namespace
}  // namespace mocap::daemon
