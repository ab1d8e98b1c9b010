// Subscription's schedule in-process, on a fake clock: the first frame at once, the later ones
// on the rate's grid (multiples of the period) without drift, missed slots counted as drops
// (or, with catch_up, sent late with their own stamps), and the clip clock running from the
// first frame.

#include <gtest/gtest.h>

#include <chrono>

#include "decoded_frames.hpp"
#include "demo_stream.hpp"

namespace mocap::daemon {
namespace {

using std::chrono::nanoseconds;

class SubscriptionSchedule : public ::testing::Test {
 protected:
  Subscription make(double rate_hz, SteadyClock::time_point subscribed_at, bool catch_up = false) {
    return std::move(*make_demo_stream(clip_, rate_hz, 0.5, subscribed_at, 1, catch_up));
  }
  // Takes every queued frame and decodes it.
  static std::vector<protocol::Pose> take_all(Subscription& stream) {
    std::vector<std::byte> bytes;
    while (stream.has_queued()) stream.take_frame(bytes);
    std::vector<protocol::Pose> poses;
    for (protocol::Message& message : test::decoded_frames(bytes))
      poses.push_back(std::get<protocol::Pose>(std::move(message.body)));
    return poses;
  }
  static SteadyClock::time_point at_ns(std::int64_t ns) {
    return SteadyClock::time_point(nanoseconds(ns));
  }
  std::shared_ptr<const motion::Clip> clip_ = make_demo_clip();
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

TEST_F(SubscriptionSchedule, CatchUpSendsMissedSlotsLateWithTheirOwnStamps) {
  const std::int64_t period = 10'000'000;
  const std::int64_t first = 5 * period + 1;
  Subscription stream = make(100.0, at_ns(first), true);
  stream.produce(at_ns(first));
  ASSERT_EQ(take_all(stream).size(), 1u);
  // Woken 3.5 periods after the first frame's grid point: slots 1 and 2 go late, then slot 3.
  const std::int64_t woken = 5 * period + 3 * period + period / 2;
  stream.produce(at_ns(woken));
  EXPECT_EQ(stream.frames_dropped(), 0u);
  EXPECT_EQ(stream.next_deadline(), at_ns(9 * period));
  const std::vector<protocol::Pose> poses = take_all(stream);
  ASSERT_EQ(poses.size(), 3u);
  const std::int64_t stamps[] = {6 * period, 7 * period, woken};
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(poses[i].sequence, i + 1);
    EXPECT_EQ(poses[i].dropped_frames, 0u);
    EXPECT_EQ(poses[i].server_time_ns, static_cast<std::uint64_t>(stamps[i]));
    // The clip time is the one of its stamp: start 0.5 plus the time since the first frame.
    EXPECT_NEAR(poses[i].clip_time, 0.5 + static_cast<double>(stamps[i] - first) * 1e-9, 1e-12);
  }
  EXPECT_EQ(stream.frames_caught_up(), 2u);
  EXPECT_EQ(stream.frames_sent(), 4u);
}

TEST_F(SubscriptionSchedule, CatchUpKeepsOnlyWhatTheQueueHolds) {
  const std::int64_t period = 10'000'000;
  const std::int64_t first = 5 * period + 1;
  Subscription stream = make(100.0, at_ns(first), true);
  stream.produce(at_ns(first));
  take_all(stream);
  // 10.5 periods late: slots 1-9 missed. The newest kQueue - 1 go late, the rest are dropped.
  stream.produce(at_ns(5 * period + 10 * period + period / 2));
  const std::uint64_t late = kSubscriptionQueueFrames - 1;
  EXPECT_EQ(stream.frames_dropped(), 9u - late);
  const std::vector<protocol::Pose> poses = take_all(stream);
  ASSERT_EQ(poses.size(), late + 1);
  EXPECT_EQ(poses[0].sequence, 10u - late);
  EXPECT_EQ(poses[0].dropped_frames, 9u - late);
  EXPECT_EQ(poses[0].server_time_ns, static_cast<std::uint64_t>((15 - late) * period));
  EXPECT_EQ(poses.back().sequence, 10u);
  EXPECT_EQ(poses.back().dropped_frames, 0u);
  EXPECT_EQ(stream.frames_caught_up(), late);
}

TEST_F(SubscriptionSchedule, CatchUpStopsAtTheClipEnd) {
  const std::int64_t period = 10'000'000;
  const std::int64_t first = 5 * period + 1;
  protocol::Subscribe request = demo_stream_request(100.0, 0.0);
  request.repeat = false;
  request.catch_up = true;
  const double duration = clip_->raw.duration();
  request.start_time = duration - 0.015;  // slot 1 is inside the clip, slot 2 past its end
  protocol::PoseLayout layout;
  ASSERT_FALSE(make_layout(*clip_, request.kind, false, {}, "SUBSCRIBE", layout));
  Subscription stream(1, 1, request, clip_, std::move(layout), at_ns(first));
  stream.produce(at_ns(first));
  take_all(stream);
  stream.produce(at_ns(5 * period + 4 * period + period / 2));  // slots 1-3 missed
  EXPECT_TRUE(stream.finished());
  const std::vector<protocol::Pose> poses = take_all(stream);
  ASSERT_EQ(poses.size(), 2u);  // slot 1, then slot 2 clamped to the end; nothing after it
  EXPECT_EQ(poses[1].server_time_ns, static_cast<std::uint64_t>(7 * period));
  EXPECT_NEAR(poses[1].clip_time, duration, 1e-9);
}

TEST_F(SubscriptionSchedule, ClipClockRunsFromTheFirstFrame) {
  const std::int64_t period = 10'000'000;
  const std::int64_t first = 7 * period + 4'000'000;
  Subscription stream = make(100.0, at_ns(first));
  stream.produce(at_ns(first));
  stream.produce(at_ns(first + period + 2'000'000));  // slot 1 (due at 8 periods), 6 ms late
  const std::vector<protocol::Pose> poses = take_all(stream);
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
