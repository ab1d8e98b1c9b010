// Nothing non-finite reaches the wire (SPEC 3, 4.2), in-process. Loading bounds every file
// value (kMaxMagnitude), so no loaded clip overflows; the clip here is built in code around a
// fitted form whose channels reach 3.2e38: finite as stored (float control points) and in
// double precision, but the fit-mode world kinds are evaluated in single precision
// (FittedWorldJob), where "push" (translated up to 3.2e38 mid-clip, 0 at the ends) overflows on
// top of "slide" (5e37). So
// its poses overflow at some times only; they are answered with `internal` naming the clip and
// time, in QUERY batches of every size, and a stream stops instead of sending one, while the
// finite times are still served. Loop streams whose clip time overflows stop the same way.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "clip_store.hpp"
#include "decoded_frames.hpp"
#include "mocap/motion/clip_builder.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/quantized_channels.hpp"
#include "pose_service.hpp"
#include "subscription.hpp"

namespace mocap::daemon {
namespace {

using protocol::ErrorCode;
using protocol::PoseKind;
using protocol::QueryMode;

constexpr double kFps = 120.0;
constexpr double kFrame = 1.0 / kFps;
constexpr std::size_t kFrames = 5;
constexpr double kOverflowingTime = 2.0 * kFrame;  // "push" at its peak
constexpr double kFiniteTimes[] = {0.0, 0.25 * kFrame, 4.0 * kFrame};

::testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << text << "\" does not contain \"" << part << "\"";
}

// root -> "slide" -> "push", each one unit along +x with a tx dof.
motion::AsfSkeleton sliding_skeleton() {
  motion::AsfSkeleton asf;
  asf.version = "1.10";
  asf.name = "sliding";
  motion::AsfBone root;
  root.name = "root";
  root.dofs = {motion::Dof::tx};
  asf.bones.push_back(root);
  for (const char* name : {"slide", "push"}) {
    motion::AsfBone bone;
    bone.id = static_cast<int>(asf.bones.size());
    bone.name = name;
    bone.direction = {1.0, 0.0, 0.0};
    bone.length = 1.0;
    bone.dofs = {motion::Dof::tx};
    bone.parent = bone.id - 1;
    asf.bones.push_back(bone);
  }
  return asf;
}

std::shared_ptr<const motion::Clip> overflow_clip() {
  static const std::shared_ptr<const motion::Clip> clip = [] {
    const motion::AsfSkeleton asf = sliding_skeleton();
    motion::AmcMotion still;  // every frame 0: a valid clip to start from
    for (std::size_t b = 0; b < asf.bones.size(); ++b) {
      still.channel_offset.push_back(b);
      still.file_bone_order.push_back(static_cast<int>(b));
    }
    still.channels_per_frame = asf.bones.size();
    still.frame_count = kFrames;
    still.values.assign(kFrames * still.channels_per_frame, 0.0);
    motion::ClipOrigin origin;
    origin.fps = kFps;
    auto built = std::make_shared<motion::Clip>(
        motion::ClipBuilder::from_motion("overflow", asf, still, origin));
    motion::ClipBuilder::add_loop(*built, motion::LoopBuild{});  // off
    // Channel splines (8 uniform control points over the clip): root tx 0, slide tx 5e37,
    // push tx 1.1e38 x codes 0 0 0 3 3 0 0 0 (3.16e38 at the middle, 0 at both ends).
    const std::vector<motion::QuantizedChannel> channels{
        {8, 0, 0.0f, 0.0f}, {8, 0, 5e37f, 0.0f}, {8, 2, 0.0f, 1.1e38f}};
    const std::vector<std::vector<std::uint32_t>> codes{std::vector<std::uint32_t>(8, 0),
                                                        std::vector<std::uint32_t>(8, 0),
                                                        {0, 0, 0, 3, 3, 0, 0, 0}};
    built->fitted = motion::FittedClip(
        built->skeleton, motion::AngleUnit::degrees, kFps, kFrames,
        motion::QuantizedChannels((kFrames - 1) / kFps, channels, codes), motion::FitReport{});
    return built;
  }();
  return clip;
}

protocol::Query tips_query(std::vector<double> times, bool velocities = false) {
  protocol::Query query;
  query.clip = "overflow";
  query.mode = QueryMode::fit;
  query.kind = PoseKind::world_tips;
  query.velocities = velocities;
  query.times = std::move(times);
  return query;
}

TEST(PoseFiniteness, FirstNonFiniteFindsTheFirstBadValueAnywhere) {
  std::vector<double> values(53);  // three whole blocks of 16 and a tail
  for (std::size_t i = 0; i < values.size(); ++i)
    values[i] = i % 3 == 0   ? std::numeric_limits<double>::max()
                : i % 3 == 1 ? -std::numeric_limits<double>::denorm_min()
                             : -0.0;
  EXPECT_EQ(first_non_finite(values), values.size());
  EXPECT_EQ(first_non_finite({}), 0u);
  for (const double bad :
       {std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
        std::numeric_limits<double>::quiet_NaN()})
    for (std::size_t at = 0; at < values.size(); ++at) {
      std::vector<double> with_bad = values;
      with_bad[at] = bad;
      with_bad.back() = bad;  // a later one does not hide the first
      EXPECT_EQ(first_non_finite(with_bad), at) << bad << " at " << at;
    }
}

TEST(PoseFiniteness, TheClipIsServedWhereItIsFinite) {
  std::vector<std::byte> frame;
  const std::vector<double> times(std::begin(kFiniteTimes), std::end(kFiniteTimes));
  ASSERT_FALSE(answer_query(overflow_clip(), tips_query(times), 7, frame));
  const auto messages = test::decoded_frames(frame);
  ASSERT_EQ(messages.size(), 1u);
  const auto& poses = std::get<protocol::Poses>(messages[0].body);
  ASSERT_EQ(poses.values.size(), times.size() * 3 * 3);
  EXPECT_NEAR(poses.values[3 * 2] / 5e37, 1.0, 1e-6) << "push's tip at time 0: 5e37 + 2";
  // The double evaluation (with velocities) is finite at the overflowing time too.
  frame.clear();
  EXPECT_FALSE(answer_query(overflow_clip(), tips_query({kOverflowingTime}, true), 8, frame));
}

TEST(PoseFiniteness, QueriesOfAnOverflowingTimeAreInternalNamingClipAndTime) {
  // One time, a few (the cached-prefix path) and a big batch (encoded in one pass).
  std::vector<double> big(12, 0.0);
  big[10] = kOverflowingTime;
  const std::vector<std::pair<std::vector<double>, std::size_t>> batches{
      {{kOverflowingTime}, 0}, {{0.0, kFrame * 0.25, kOverflowingTime}, 2}, {big, 10}};
  for (const auto& [times, bad] : batches) {
    std::vector<std::byte> frame;
    std::optional<RequestError> error;
    ASSERT_NO_THROW(error = answer_query(overflow_clip(), tips_query(times), 9, frame));
    ASSERT_TRUE(error) << times.size() << " times: a non-finite pose was encoded";
    EXPECT_EQ(error->code, ErrorCode::internal);
    EXPECT_TRUE(contains(error->text, "QUERY.times[" + std::to_string(bad) + "]: clip " +
                                          "\"overflow\" (fit mode, world_tips): the pose at " +
                                          "clip time 0.016666666666666666 is not finite"));
    EXPECT_TRUE(contains(error->text, "bone 2 \"push\", value 0 of its 3: "));
    EXPECT_TRUE(frame.empty()) << "nothing may be left in the output";
  }
}

TEST(PoseFiniteness, AReusedSamplerStillChecksEveryPose) {
  // The session keeps its sampler and encoded prefix while clip, mode and layout repeat.
  QueryScratch scratch;
  std::vector<std::byte> frame;
  const auto clip = overflow_clip();
  ASSERT_FALSE(answer_query(clip, tips_query({0.0, kFrame * 0.25}), 3, scratch, frame));
  frame.clear();
  const auto error = answer_query(clip, tips_query({0.0, kOverflowingTime}), 4, scratch, frame);
  ASSERT_TRUE(error);
  EXPECT_EQ(error->code, ErrorCode::internal);
  EXPECT_TRUE(contains(error->text, "QUERY.times[1]"));
  EXPECT_TRUE(frame.empty());
}

TEST(PoseFiniteness, AStreamStopsAtThePoseItCannotSend) {
  const auto clip = overflow_clip();
  // Time 0 first, then 10 ms later the overflowing time.
  protocol::Subscribe request;
  request.clip = "overflow";
  request.mode = QueryMode::fit;
  request.kind = PoseKind::world_tips;
  request.rate_hz = 100.0;
  request.speed = kOverflowingTime / 0.01;
  protocol::PoseLayout layout;
  ASSERT_FALSE(make_layout(*clip, request.kind, false, {}, "SUBSCRIBE", layout));
  const SteadyClock::time_point start{std::chrono::seconds(1000)};
  Subscription stream(1, 5, request, clip, layout, start);
  std::vector<std::byte> out;
  stream.produce(start);
  ASSERT_NO_THROW(stream.take_frame(out));
  const std::size_t sent_bytes = out.size();
  stream.produce(start + std::chrono::milliseconds(10));
  ASSERT_TRUE(stream.has_queued());
  try {
    stream.take_frame(out);
    FAIL() << "a non-finite pose was encoded";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(),
                         "clip \"overflow\" (fit mode, world_tips): the pose at clip "
                         "time 0.01666"));
    EXPECT_TRUE(contains(e.what(), "\"push\""));
  }
  EXPECT_EQ(out.size(), sent_bytes);
  EXPECT_FALSE(stream.has_queued()) << "nothing of the stream may follow";
  EXPECT_TRUE(stream.finished());
  EXPECT_EQ(stream.frames_sent(), 1u);
  const auto messages = test::decoded_frames(out);
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(std::get<protocol::Pose>(messages[0].body).clip_time, 0.0);
}

TEST(PoseFiniteness, ALoopStreamWhoseClipTimeOverflowsStops) {
  const auto clip = make_demo_clip();
  ASSERT_TRUE(clip->loop);
  protocol::Subscribe request;
  request.clip = std::string(kDemoClipName);
  request.mode = QueryMode::loop;
  request.kind = PoseKind::world_tips;
  request.rate_hz = 100.0;
  request.speed = std::numeric_limits<double>::max();  // finite, as SUBSCRIBE requires
  protocol::PoseLayout layout;
  ASSERT_FALSE(make_layout(*clip, request.kind, false, {0}, "SUBSCRIBE", layout));
  const SteadyClock::time_point start{std::chrono::seconds(1000)};
  Subscription stream(1, 5, request, clip, layout, start);
  std::vector<std::byte> out;
  stream.produce(start);
  ASSERT_NO_THROW(stream.take_frame(out));
  stream.produce(start + std::chrono::seconds(2));  // clip time max() * 2 = inf
  try {
    stream.take_frame(out);
    FAIL() << "a POSE with a non-finite clip time was encoded";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(
        e.what(),
        "clip \"demo\" (loop mode): the clip time start_time + speed x elapsed overflowed to inf"));
  }
  EXPECT_TRUE(stream.finished());
  EXPECT_FALSE(stream.has_queued());
}

}  // namespace
}  // namespace mocap::daemon
