// Subscription's schedule in-process, on a fake clock: the first frame at once, the later ones
// on the rate's grid (multiples of the period) without drift, missed slots counted as drops,
// and the clip clock running from the first frame.

#include <gtest/gtest.h>

#include <chrono>

#include "demo_stream.hpp"
#include "mocap/protocol/frame_parser.hpp"

namespace mocap::daemon {
namespace {

using std::chrono::nanoseconds;

class SubscriptionSchedule : public ::testing::Test {
 protected:
  Subscription make(double rate_hz, SteadyClock::time_point subscribed_at) {
    return std::move(*make_demo_stream(clip_, rate_hz, 0.5, subscribed_at));
  }
  static SteadyClock::time_point at_ns(std::int64_t ns) {
    return SteadyClock::time_point(nanoseconds(ns));
  }
  std::shared_ptr<const LoadedClip> clip_ = make_demo_clip();
};

TEST_F(SubscriptionSchedule, FirstFrameAtOnceThenOnTheRateGrid) {
  const std::int64_t period = 10'000'000;  // 100 Hz
  const std::int64_t subscribed = 123 * period + 3'456'789;
  Subscription stream = make(100.0, at_ns(subscribed));
  EXPECT_EQ(stream.next_deadline(), at_ns(subscribed));
  stream.produce(at_ns(subscribed));
  EXPECT_EQ(stream.next_deadline(), at_ns(124 * period));  // the next grid point
  stream.produce(at_ns(124 * period + 2000));              // a little late: still slot 1
  EXPECT_EQ(stream.next_deadline(), at_ns(125 * period));
  EXPECT_EQ(stream.frames_dropped(), 0u);
}

TEST_F(SubscriptionSchedule, StreamsOfOneRateShareTheGrid) {
  const std::int64_t period = 8'333'333;  // 120 Hz as the server rounds it
  Subscription early = make(120.0, at_ns(50 * period + 100));
  Subscription late = make(120.0, at_ns(50 * period + 7'000'000));
  early.produce(at_ns(50 * period + 100));
  late.produce(at_ns(50 * period + 7'000'000));
  EXPECT_EQ(early.next_deadline(), late.next_deadline());
  EXPECT_EQ(early.next_deadline(), at_ns(51 * period));
  // Another rate has its own grid.
  Subscription other = make(100.0, at_ns(50 * period + 100));
  other.produce(at_ns(50 * period + 100));
  EXPECT_EQ(other.next_deadline(),
            at_ns((50 * period + 100) / 10'000'000 * 10'000'000 + 10'000'000));
}

TEST_F(SubscriptionSchedule, LateWakeUpsDoNotDrift) {
  const std::int64_t period = 8'333'333;  // 120 Hz as the server rounds it
  const std::int64_t first = 40 * period + 17;
  Subscription stream = make(120.0, at_ns(first));
  std::vector<std::byte> sent;
  stream.produce(at_ns(first));
  for (int i = 0; i < 1000; ++i) {
    stream.take_frame(sent);  // delivered, so no frame is pushed out of the queue
    sent.clear();
    stream.produce(stream.next_deadline() + nanoseconds(300'000));
  }
  EXPECT_EQ(stream.next_deadline(), at_ns(40 * period + 1001 * period));
  EXPECT_EQ(stream.frames_dropped(), 0u);
}

TEST_F(SubscriptionSchedule, MissedSlotsCountAsDropped) {
  const std::int64_t period = 10'000'000;
  const std::int64_t first = 5 * period + 1;
  Subscription stream = make(100.0, at_ns(first));
  stream.produce(at_ns(first));
  // Woken 3.5 periods after the grid point of the first frame: slots 1 and 2 were missed,
  // slot 3 is sent now.
  stream.produce(at_ns(5 * period + 3 * period + period / 2));
  EXPECT_EQ(stream.frames_dropped(), 2u);
  EXPECT_EQ(stream.next_deadline(), at_ns(5 * period + 4 * period));
}

TEST_F(SubscriptionSchedule, ClipClockRunsFromTheFirstFrame) {
  const std::int64_t period = 10'000'000;
  const std::int64_t first = 7 * period + 4'000'000;
  Subscription stream = make(100.0, at_ns(first));
  stream.produce(at_ns(first));
  stream.produce(at_ns(first + period + 2'000'000));  // slot 1 (due at 8 periods), 6 ms late
  std::vector<std::byte> bytes;
  stream.take_frame(bytes);
  stream.take_frame(bytes);
  protocol::FrameParser parser;
  std::vector<protocol::Pose> poses;
  std::span<const std::byte> input(bytes);
  while (!input.empty()) {
    protocol::Message message;
    const protocol::ParseResult result = parser.parse(input, message);
    ASSERT_EQ(result.status, protocol::ParseStatus::complete) << result.reason;
    poses.push_back(std::get<protocol::Pose>(message.body));
    input = input.subspan(result.consumed);
  }
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].sequence, 0u);
  EXPECT_EQ(poses[1].sequence, 1u);
  EXPECT_EQ(poses[0].server_time_ns, static_cast<std::uint64_t>(first));
  EXPECT_EQ(poses[1].server_time_ns, static_cast<std::uint64_t>(first + period + 2'000'000));
  EXPECT_EQ(poses[1].dropped_frames, 0u);
  EXPECT_DOUBLE_EQ(poses[0].clip_time, 0.5);
  EXPECT_NEAR(poses[1].clip_time, 0.512, 1e-12);  // start 0.5 + the 12 ms its stamp says
}

}  // namespace
}  // namespace mocap::daemon
