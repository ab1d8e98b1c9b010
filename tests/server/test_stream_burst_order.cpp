// StreamEngine in-process over socketpairs: streams of one rate subscribed at different times
// share their rate's grid (one burst per tick), and inside a burst they go in the order they
// were added, the same every tick.

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <thread>
#include <vector>

#include "socket_streams.hpp"

namespace mocap::daemon {
namespace {

constexpr double kRateHz = 20.0;
constexpr auto kPeriodNs = static_cast<std::int64_t>(1e9 / kRateHz);  // exact at 20 Hz
constexpr int kStreams = 8;
constexpr int kFramesEach = 12;

TEST(StreamBurstOrder, OneRateSharesOneGridAndKeepsItsOrderInEveryBurst) {
  const auto clip = make_demo_clip();
  std::vector<SocketPair> pairs(kStreams);
  ServerStats stats;
  StreamEngine engine(stats);
  engine.start();
  std::vector<std::shared_ptr<StreamEntry>> entries;
  for (int i = 0; i < kStreams; ++i) {
    const SocketPair& pair = pairs[static_cast<std::size_t>(i)];
    ASSERT_GE(pair.server, 0);
    entries.push_back(
        make_socket_entry(clip, kRateHz, pair.server, static_cast<std::uint32_t>(i + 1)));
    engine.add(entries.back());
    // Subscribed 7 ms apart: their own schedules would spread a tick's frames over 49 ms.
    std::this_thread::sleep_for(std::chrono::milliseconds(7));
  }
  // Grid tick (stamp rounded down to the period) -> stamps of that tick's frames, by stream.
  std::map<std::int64_t, std::map<int, std::int64_t>> ticks;
  for (int i = 0; i < kStreams; ++i) {
    const auto poses = read_poses(pairs[static_cast<std::size_t>(i)].client, kFramesEach);
    ASSERT_EQ(static_cast<int>(poses.size()), kFramesEach) << "stream " << i;
    for (std::size_t k = 1; k < poses.size(); ++k) {  // frame 0 goes at once, off the grid
      const auto stamp = static_cast<std::int64_t>(poses[k].server_time_ns);
      ticks[stamp / kPeriodNs][i] = stamp;
    }
  }
  for (auto& entry : entries) engine.remove(*entry);
  engine.stop();

  int full_ticks = 0;
  for (const auto& [tick, stamps] : ticks) {
    if (static_cast<int>(stamps.size()) != kStreams) continue;  // the first and last ticks
    ++full_ticks;
    std::int64_t previous = 0;
    for (const auto& [stream, stamp] : stamps) {
      EXPECT_GE(stamp, previous) << "tick " << tick << ": stream " << stream
                                 << " went before a stream added earlier";
      previous = stamp;
    }
    const std::int64_t spread = stamps.rbegin()->second - stamps.begin()->second;
    EXPECT_LT(spread, 5'000'000) << "tick " << tick << ": one burst spread over " << spread
                                 << " ns";
  }
  // 8 streams, 11 grid frames each, subscribed within ~56 ms: most ticks hold all of them.
  EXPECT_GE(full_ticks, 5);
}

}  // namespace
}  // namespace mocap::daemon
