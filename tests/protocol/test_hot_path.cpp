// POSE/POSES: the span encoders match the generic encoder, and steady-state decoding into an
// existing message does not allocate.
#include <gtest/gtest.h>

#include <limits>

#include "allocation_counter.hpp"
#include "mocap/protocol/decode.hpp"
#include "protocol_test_helpers.hpp"

namespace mocap::protocol {
namespace {

Pose make_pose(std::uint64_t sequence, double offset) {
  Pose pose;
  pose.subscription_id = 3;
  pose.sequence = sequence;
  pose.server_time_ns = 1000 + sequence;
  pose.clip_time = 0.01 * static_cast<double>(sequence);
  pose.dropped_frames = static_cast<std::uint32_t>(sequence % 3);
  pose.layout.kind = PoseKind::world_transforms;
  pose.layout.velocities = true;
  for (std::uint16_t bone = 0; bone < 31; ++bone) {
    pose.layout.bones.push_back(bone);
    pose.layout.values_per_bone.push_back(14);
  }
  for (std::size_t i = 0; i < 31 * 14; ++i) pose.values.push_back(offset + static_cast<double>(i));
  return pose;
}

TEST(ProtocolHotPath, SpanEncodersMatchGenericEncode) {
  const Pose pose = make_pose(5, 0.5);
  std::vector<std::byte> from_spans;
  encode_pose(9,
              PoseStamp{pose.subscription_id, pose.sequence, pose.server_time_ns, pose.clip_time,
                        pose.dropped_frames},
              view_of(pose.layout), pose.values, from_spans);
  EXPECT_EQ(from_spans, test::encoded(Message{9, pose}));

  Poses poses;
  poses.layout = PoseLayout{PoseKind::dof_values, false, {0, 1, 2}, {6, 0, 3}};
  poses.clip_times = {0.0, 0.25, 0.5};
  for (int i = 0; i < 27; ++i) poses.values.push_back(i * 0.125);
  std::vector<std::byte> poses_from_spans;
  encode_poses(4, view_of(poses.layout), poses.clip_times, poses.values, poses_from_spans);
  EXPECT_EQ(poses_from_spans, test::encoded(Message{4, poses}));
}

TEST(ProtocolHotPath, SpanEncoderChecksValueCount) {
  const Pose pose = make_pose(1, 0.0);
  std::vector<std::byte> out{std::byte{1}};
  const std::span<const double> short_values(pose.values.data(), pose.values.size() - 1);
  EXPECT_THROW(encode_pose(1, PoseStamp{3, 0, 0, 0.0, 0}, view_of(pose.layout), short_values, out),
               EncodeError);
  EXPECT_EQ(out.size(), 1u) << "a failed encode must leave the buffer as it was";
}

TEST(ProtocolHotPath, TrustedEncodersWriteTheSameBytes) {
  const Pose pose = make_pose(7, 0.25);
  const PoseStamp stamp{pose.subscription_id, pose.sequence, pose.server_time_ns, pose.clip_time,
                        pose.dropped_frames};
  std::vector<std::byte> checked, trusted;
  encode_pose(9, stamp, view_of(pose.layout), pose.values, checked);
  encode_pose(9, stamp, view_of(pose.layout), pose.values, trusted, ValueCheck::trusted);
  EXPECT_EQ(trusted, checked);

  Poses poses;
  poses.layout = PoseLayout{PoseKind::world_tips, false, {4, 2}, {3, 3}};
  poses.clip_times = {0.5, 1.5};
  poses.values = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  std::vector<std::byte> poses_trusted{std::byte{7}};  // appends after what is there
  encode_poses(4, view_of(poses.layout), poses.clip_times, poses.values, poses_trusted,
               ValueCheck::trusted);
  ASSERT_EQ(poses_trusted.front(), std::byte{7});
  EXPECT_EQ(std::vector<std::byte>(poses_trusted.begin() + 1, poses_trusted.end()),
            test::encoded(Message{4, poses}));
}

TEST(ProtocolHotPath, TrustedEncodersStillCheckCountsButNotValues) {
  Pose pose = make_pose(1, 0.0);
  std::vector<std::byte> out;
  const std::span<const double> short_values(pose.values.data(), pose.values.size() - 1);
  EXPECT_THROW(encode_pose(1, PoseStamp{3, 0, 0, 0.0, 0}, view_of(pose.layout), short_values, out,
                           ValueCheck::trusted),
               EncodeError);
  EXPECT_TRUE(out.empty());
  // A non-finite value is the caller's bug: copied as is, and the decoder refuses the frame.
  pose.values[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(encode_pose(1, PoseStamp{3, 0, 0, 0.0, 0}, view_of(pose.layout), pose.values, out),
               EncodeError);
  encode_pose(1, PoseStamp{3, 0, 0, 0.0, 0}, view_of(pose.layout), pose.values, out,
              ValueCheck::trusted);
  Body body;
  const auto error = decode_payload(MessageType::pose, std::span(out).subspan(kHeaderSize), body);
  ASSERT_TRUE(error.has_value());
  EXPECT_NE(error->find("values[5]"), std::string::npos) << *error;
}

TEST(ProtocolHotPath, PrefixedPosesEqualAFreshEncode) {
  Poses poses;
  poses.layout = PoseLayout{PoseKind::world_transforms, false, {0, 3, 1}, {7, 7, 7}};
  poses.clip_times = {0.5, 1.5};
  for (int i = 0; i < 42; ++i) poses.values.push_back(i * 0.5 - 3.0);
  const PosesPrefix prefix = encode_poses_prefix(view_of(poses.layout), 2);
  std::vector<std::byte> out{std::byte{7}};  // appends after what is there
  append_poses(prefix, 11, poses.clip_times, poses.values, out);
  append_poses(prefix, 12, poses.clip_times, poses.values, out);  // the prefix is reusable
  const std::vector<std::byte> first = test::encoded(Message{11, poses});
  const std::vector<std::byte> second = test::encoded(Message{12, poses});
  ASSERT_EQ(out.size(), 1 + first.size() + second.size());
  EXPECT_EQ(std::vector<std::byte>(out.begin() + 1, out.begin() + 1 + first.size()), first);
  EXPECT_EQ(std::vector<std::byte>(out.begin() + 1 + first.size(), out.end()), second);

  // Counts other than the prefix's are refused and leave the buffer as it was.
  const std::size_t before = out.size();
  EXPECT_THROW(append_poses(prefix, 13, std::span(poses.clip_times).first(1),
                            std::span(poses.values).first(21), out),
               EncodeError);
  EXPECT_THROW(append_poses(prefix, 13, poses.clip_times, std::span(poses.values).first(41), out),
               EncodeError);
  EXPECT_EQ(out.size(), before);
  // The layout is still checked once, when the prefix is made.
  const PoseLayout bad{PoseKind::world_tips, false, {0}, {7}};
  EXPECT_THROW(encode_poses_prefix(view_of(bad), 1), EncodeError);
}

// What a server checks against kMaxPayloadSize before sampling is the size the encoder writes.
TEST(ProtocolHotPath, PosesPayloadSizeIsTheEncodedPayload) {
  const std::vector<PoseLayout> layouts{
      PoseLayout{PoseKind::world_transforms, false, {0, 3, 1}, {7, 7, 7}},
      PoseLayout{PoseKind::world_tips, true, {2}, {6}},
      PoseLayout{PoseKind::dof_values, false, {4}, {3}},
  };
  for (const PoseLayout& layout : layouts) {
    for (const std::size_t times : {1u, 5u, 100u}) {
      Poses poses;
      poses.layout = layout;
      poses.clip_times.assign(times, 0.25);
      poses.values.assign(times * layout.values_per_pose(), 1.0);
      EXPECT_EQ(poses_payload_size(view_of(layout), times),
                test::encoded(Message{1, poses}).size() - kHeaderSize)
          << layout.bones.size() << " bones, " << times << " times";
    }
  }
  // A count no frame could carry saturates instead of wrapping to a small size.
  EXPECT_EQ(poses_payload_size(view_of(layouts[0]), std::numeric_limits<std::size_t>::max() / 8),
            std::numeric_limits<std::size_t>::max());
}

TEST(ProtocolHotPath, RestampedPoseEqualsAFreshEncode) {
  const Pose pose = make_pose(3, 1.0);
  std::vector<std::byte> frame;
  encode_pose(9, PoseStamp{pose.subscription_id, 3, 100, 0.5, 0}, view_of(pose.layout), pose.values,
              frame, ValueCheck::trusted);
  const PoseStamp other{17, 123456789012ull, 987654321ull, 2.75, 4};
  overwrite_pose_stamp(frame, 77, other);
  std::vector<std::byte> fresh;
  encode_pose(77, other, view_of(pose.layout), pose.values, fresh);
  EXPECT_EQ(frame, fresh);

  EXPECT_THROW(overwrite_pose_stamp(std::span(frame).first(40), 1, other), EncodeError);
  EXPECT_THROW(overwrite_pose_stamp(frame, 1, PoseStamp{0, 0, 0, 0.0, 0}), EncodeError);
  std::vector<std::byte> not_a_pose = test::encoded(Message{1, TimeRequest{5}});
  not_a_pose.resize(kHeaderSize + 40);
  EXPECT_THROW(overwrite_pose_stamp(not_a_pose, 1, other), EncodeError);
}

TEST(ProtocolHotPath, SteadyStreamDecodesWithoutAllocating) {
  std::vector<std::vector<std::byte>> frames;
  for (std::uint64_t seq = 0; seq < 50; ++seq) {
    frames.push_back(test::encoded(Message{9, make_pose(seq, static_cast<double>(seq))}));
  }
  FrameParser parser;
  Message message;
  // The first frame sizes the message's vectors (and the parser's buffers when split).
  ASSERT_EQ(parser.parse(frames[0], message).status, ParseStatus::complete);

  const std::size_t before = mocap::test::allocation_count();
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const ParseResult result = parser.parse(frames[i], message);
    ASSERT_EQ(result.status, ParseStatus::complete);
  }
  EXPECT_EQ(mocap::test::allocation_count() - before, 0u)
      << "decoding POSE into a reused message allocated";
  EXPECT_EQ(message, (Message{9, make_pose(49, 49.0)}));
}

TEST(ProtocolHotPath, SplitFramesReuseTheParserBuffer) {
  std::vector<std::byte> stream;
  for (std::uint64_t seq = 0; seq < 20; ++seq) encode(Message{9, make_pose(seq, 1.0)}, stream);
  FrameParser parser;
  Message message;
  auto feed = [&](std::span<const std::byte> bytes) {
    while (!bytes.empty()) {
      const ParseResult result = parser.parse(bytes, message);
      ASSERT_NE(result.status, ParseStatus::bad) << result.reason;
      bytes = bytes.subspan(result.consumed);
    }
  };
  // 1000-byte chunks split every payload. The first frames size the parser's buffer and the
  // message; after that nothing may allocate.
  const auto all = std::span<const std::byte>(stream);
  const std::size_t warm_up = 3 * (stream.size() / 20);
  std::size_t before = 0;
  for (std::size_t at = 0; at < all.size(); at += 1000) {
    if (at >= warm_up && before == 0) before = mocap::test::allocation_count();
    feed(all.subspan(at, std::min<std::size_t>(1000, all.size() - at)));
  }
  EXPECT_EQ(mocap::test::allocation_count() - before, 0u);
  EXPECT_EQ(std::get<Pose>(message.body).sequence, 19u);
}

TEST(ProtocolHotPath, PosesDecodeReusesVectors) {
  Poses poses;
  poses.layout = PoseLayout{PoseKind::world_tips, false, {0, 1, 2, 3}, {3, 3, 3, 3}};
  for (int t = 0; t < 100; ++t) poses.clip_times.push_back(t * 0.01);
  poses.values.assign(100 * 12, 0.5);
  const auto bytes = test::encoded(Message{1, poses});
  const auto payload = std::span<const std::byte>(bytes).subspan(kHeaderSize);
  Body body = Poses{};
  ASSERT_FALSE(decode_payload(MessageType::poses, payload, body));
  const double* values_before = std::get<Poses>(body).values.data();
  const std::size_t before = mocap::test::allocation_count();
  ASSERT_FALSE(decode_payload(MessageType::poses, payload, body));
  EXPECT_EQ(mocap::test::allocation_count() - before, 0u);
  EXPECT_EQ(std::get<Poses>(body).values.data(), values_before);
  EXPECT_EQ(body, Body{poses});
}

}  // namespace
}  // namespace mocap::protocol
