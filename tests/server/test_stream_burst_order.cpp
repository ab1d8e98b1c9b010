// StreamEngine in-process over socketpairs: streams of one rate subscribed at different times
// share their rate's grid (one burst per tick), and inside a burst they go in the order they
// were added, the same every tick.

#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <thread>
#include <vector>

#include "demo_stream.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "stream_engine.hpp"

namespace mocap::daemon {
namespace {

constexpr double kRateHz = 20.0;
constexpr auto kPeriodNs = static_cast<std::int64_t>(1e9 / kRateHz);  // exact at 20 Hz
constexpr int kStreams = 8;
constexpr int kFramesEach = 12;

struct Pair {
  int server = -1, client = -1;
  ~Pair() {
    if (server >= 0) ::close(server);
    if (client >= 0) ::close(client);
  }
};

std::shared_ptr<StreamEntry> make_entry(const std::shared_ptr<const LoadedClip>& clip, int fd,
                                        std::uint32_t id) {
  return std::make_shared<StreamEntry>(make_demo_stream(clip, kRateHz, 0.0, SteadyClock::now(), id),
                                       std::make_shared<SessionOutput>(fd),
                                       std::weak_ptr<StreamOwner>{});
}

// The first `count` POSE frames read from `fd` (fewer if 5 s pass first).
std::vector<protocol::Pose> read_poses(int fd, int count) {
  protocol::FrameParser parser;
  std::vector<protocol::Pose> poses;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (static_cast<int>(poses.size()) < count && std::chrono::steady_clock::now() < give_up) {
    std::byte chunk[8192];
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, MSG_DONTWAIT);
    if (n <= 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    // The parser buffers a partial frame itself (need_more consumes everything it is given).
    std::span<const std::byte> input(chunk, static_cast<std::size_t>(n));
    while (!input.empty()) {
      protocol::Message message;
      const protocol::ParseResult result = parser.parse(input, message);
      if (result.status == protocol::ParseStatus::need_more) break;
      EXPECT_EQ(result.status, protocol::ParseStatus::complete) << result.reason;
      if (result.status != protocol::ParseStatus::complete) return poses;
      poses.push_back(std::get<protocol::Pose>(message.body));
      input = input.subspan(result.consumed);
    }
  }
  if (static_cast<int>(poses.size()) > count) poses.resize(static_cast<std::size_t>(count));
  return poses;
}

TEST(StreamBurstOrder, OneRateSharesOneGridAndKeepsItsOrderInEveryBurst) {
  const auto clip = make_demo_clip();
  std::vector<Pair> pairs(kStreams);  // outlives the engine, so no send hits a closed socket
  ServerStats stats;
  StreamEngine engine(stats);
  engine.start();
  std::vector<std::shared_ptr<StreamEntry>> entries;
  for (int i = 0; i < kStreams; ++i) {
    int fds[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
    pairs[static_cast<std::size_t>(i)].server = fds[0];
    pairs[static_cast<std::size_t>(i)].client = fds[1];
    entries.push_back(make_entry(clip, fds[0], static_cast<std::uint32_t>(i + 1)));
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
