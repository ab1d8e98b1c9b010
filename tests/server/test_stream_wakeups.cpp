// StreamEngine in-process over socketpairs: a stream thread is woken only when a stream is put
// in its heap due before it would look anyway. These check the cases where it must be woken.

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "allowed_cpus.hpp"
#include "socket_streams.hpp"

namespace mocap::daemon {
namespace {

using std::chrono::milliseconds;

TEST(StreamEngineWakeups, AddWakesAThreadSleepingTowardsALaterDeadline) {
  const auto clip = make_demo_clip();
  SocketPair slow_pair, fast_pair;
  ASSERT_GE(slow_pair.server, 0);
  ASSERT_GE(fast_pair.server, 0);
  ServerStats stats;
  StreamEngine engine(stats);
  engine.start();
  // After its first frame the thread sleeps towards this stream's next frame, a second away.
  const auto slow = make_socket_entry(clip, 1.0, slow_pair.server, 1);
  engine.add(slow);
  ASSERT_EQ(read_poses(slow_pair.client, 1).size(), 1u);
  std::this_thread::sleep_for(milliseconds(50));

  const auto fast = make_socket_entry(clip, 100.0, fast_pair.server, 2);
  const auto added = std::chrono::steady_clock::now();
  engine.add(fast);
  const auto poses = read_poses(fast_pair.client, 5, milliseconds(2000));
  const auto took = std::chrono::steady_clock::now() - added;
  engine.remove(*slow);
  engine.remove(*fast);
  engine.stop();
  ASSERT_EQ(poses.size(), 5u);
  // 5 frames at 100 Hz take 40 ms; a thread left asleep would have sent none for ~950 ms.
  EXPECT_LT(took, milliseconds(500));
}

TEST(StreamEngineWakeups, AStreamTheStandbyHandsBackWakesTheThreadItBacksUp) {
  if (allowed_cpu_count() < 2) GTEST_SKIP() << "the standby needs two CPUs; this process has one";
  const auto clip = make_demo_clip();
  SocketPair held_pair, pair;
  ASSERT_GE(held_pair.server, 0);
  ASSERT_GE(pair.server, 0);
  ServerStats stats;
  StreamEngine engine(stats, StreamEngineOptions{.standby_delay = milliseconds(3)});
  engine.start();
  const auto held = make_socket_entry(clip, 100.0, held_pair.server, 1);
  const auto entry = make_socket_entry(clip, 100.0, pair.server, 2);
  engine.add(held);
  engine.add(entry);
  ASSERT_EQ(read_poses(pair.client, 3).size(), 3u);

  // Get the thread waiting with no deadline while the standby holds the only stream: block the
  // thread in `held`'s tick, so the standby takes `entry`; block the standby in `entry`'s tick;
  // let the thread go and remove `held`, so the thread's heaps are empty.
  std::unique_lock hold_thread(held->output->mutex);
  std::this_thread::sleep_for(milliseconds(30));
  std::unique_lock hold_standby(entry->output->mutex);
  std::this_thread::sleep_for(milliseconds(30));
  hold_thread.unlock();
  engine.remove(*held);
  std::this_thread::sleep_for(milliseconds(30));
  const std::uint64_t standby_before = stats.frames_standby;
  hold_standby.unlock();  // the standby sends, then puts `entry` back in the heap

  const auto poses = read_poses(pair.client, 1000, milliseconds(500));
  engine.remove(*entry);
  engine.stop();
  EXPECT_GE(poses.size(), 30u);
  // Put back, `entry` is due before the waiting thread would look (never): it must be woken,
  // or the standby sends every frame from then on, 3 ms late. A loaded machine may make the
  // thread that late now and then, not for half the frames.
  EXPECT_LT(stats.frames_standby - standby_before, poses.size() / 2)
      << "the thread was not woken for the stream the standby put back";
}

}  // namespace
}  // namespace mocap::daemon
