// Field validation: the encoder refuses what the decoder would reject, and both name the field.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "mocap/protocol/decode.hpp"
#include "protocol_test_helpers.hpp"

namespace mocap::protocol {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Encoding `body` throws EncodeError whose message starts with `field`, leaving `out` intact.
void expect_encode_rejects(const Body& body, const std::string& field) {
  std::vector<std::byte> out{std::byte{7}};
  try {
    encode(Message{1, body}, out);
    ADD_FAILURE() << "encode accepted a message with a bad " << field;
  } catch (const EncodeError& error) {
    const std::string what = error.what();
    EXPECT_EQ(what.rfind(field, 0), 0u)
        << "expected the reason to start with " << field << ", got: " << what;
    EXPECT_NE(what.find(": "), std::string::npos) << what;
  }
  EXPECT_EQ(out, std::vector<std::byte>{std::byte{7}});
}

void expect_decode_rejects(MessageType type, std::span<const std::byte> payload,
                           const std::string& field) {
  Body body;
  const auto problem = decode_payload(type, payload, body);
  ASSERT_TRUE(problem) << "decode accepted a payload with a bad " << field;
  EXPECT_EQ(problem->rfind(field, 0), 0u) << "expected " << field << ", got: " << *problem;
}

Skeleton valid_skeleton() {
  for (const auto& sample : sample_messages()) {
    if (const auto* skeleton = std::get_if<Skeleton>(&sample.message.body)) return *skeleton;
  }
  return {};
}

Clips valid_clips() {
  for (const auto& sample : sample_messages()) {
    if (const auto* clips = std::get_if<Clips>(&sample.message.body)) return *clips;
  }
  return {};
}

TEST(ProtocolValidation, Hello) {
  expect_encode_rejects(Hello{{}, "c"}, "HELLO.version_count");
  expect_encode_rejects(Hello{{1, 0}, "c"}, "HELLO.versions[1]");
  expect_encode_rejects(Hello{std::vector<std::uint16_t>(65, 1), "c"}, "HELLO.version_count");
  expect_encode_rejects(Hello{{1}, std::string(70000, 'a')}, "HELLO.client_name");
}

TEST(ProtocolValidation, Utf8) {
  for (const char* bad :
       {"\xC0\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\xE2\x82", "\x80", "ok\xFF"}) {
    SCOPED_TRACE(bad);
    expect_encode_rejects(Hello{{1}, bad}, "HELLO.client_name");
  }
  // Multi-byte characters are fine.
  std::vector<std::byte> out;
  EXPECT_NO_THROW(
      encode(Message{1, Hello{{1}, "na\xC3\xAFve \xE2\x98\x83 \xF0\x9F\x98\x80"}}, out));
}

TEST(ProtocolValidation, WelcomeAndError) {
  expect_encode_rejects(Welcome{0, kMaxPayloadSize, "s", {}}, "WELCOME.version");
  expect_encode_rejects(Welcome{1, 10, "s", {}}, "WELCOME.max_payload_size");
  expect_encode_rejects(Welcome{1, kMaxPayloadSize + 1, "s", {}}, "WELCOME.max_payload_size");
  expect_encode_rejects(Welcome{1, kMaxPayloadSize, "s", {"query", ""}}, "WELCOME.capabilities[1]");
  expect_encode_rejects(Error{ErrorCode::none, 0, "x"}, "ERROR.code");
  // Codes a newer server may define are legal.
  std::vector<std::byte> out;
  EXPECT_NO_THROW(encode(Message{1, Error{static_cast<ErrorCode>(4000), 0, ""}}, out));
}

TEST(ProtocolValidation, Clips) {
  auto with = [](auto change) {
    Clips clips = valid_clips();
    change(clips.clips[1]);
    return clips;
  };
  expect_encode_rejects(with([](ClipInfo& c) { c.name.clear(); }), "CLIPS.clips[1].name");
  expect_encode_rejects(with([](ClipInfo& c) { c.duration_s = -1; }), "CLIPS.clips[1].duration_s");
  expect_encode_rejects(with([](ClipInfo& c) { c.fps = 0; }), "CLIPS.clips[1].fps");
  expect_encode_rejects(with([](ClipInfo& c) { c.fps = kInf; }), "CLIPS.clips[1].fps");
  expect_encode_rejects(with([](ClipInfo& c) { c.loop.period_s = 1; }), "CLIPS.clips[1].has_loop");
  expect_encode_rejects(with([](ClipInfo& c) { c.loop.has_loop = true; }),
                        "CLIPS.clips[1].loop_period_s");
  expect_encode_rejects(with([](ClipInfo& c) { c.loop.stride[1] = kNan; }),
                        "CLIPS.clips[1].loop_stride[1]");
  expect_encode_rejects(with([](ClipInfo& c) { c.loop.yaw_per_cycle_rad = kInf; }),
                        "CLIPS.clips[1].loop_yaw_per_cycle_rad");
  expect_encode_rejects(with([](ClipInfo& c) { c.fit_rms_error = -0.1; }),
                        "CLIPS.clips[1].fit_rms_error");
  expect_encode_rejects(with([](ClipInfo& c) { c.fit_max_error = kNan; }),
                        "CLIPS.clips[1].fit_max_error");
}

TEST(ProtocolValidation, Skeleton) {
  auto with = [](auto change) {
    Skeleton skeleton = valid_skeleton();
    change(skeleton);
    return skeleton;
  };
  expect_encode_rejects(GetSkeleton{""}, "GET_SKELETON.clip");
  expect_encode_rejects(with([](Skeleton& s) { s.clip.clear(); }), "SKELETON.clip");
  expect_encode_rejects(with([](Skeleton& s) { s.length_unit = 0; }), "SKELETON.length_unit");
  expect_encode_rejects(with([](Skeleton& s) { s.angle_unit = static_cast<AngleUnit>(2); }),
                        "SKELETON.angle_unit");
  expect_encode_rejects(with([](Skeleton& s) { s.root_position[2] = kInf; }),
                        "SKELETON.root_position[2]");
  expect_encode_rejects(with([](Skeleton& s) { s.bones.clear(); }), "SKELETON.bone_count");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[0].parent = 1; }),
                        "SKELETON.bones[0].parent");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[2].parent = 2; }),
                        "SKELETON.bones[2].parent");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[2].parent = 3; }),
                        "SKELETON.bones[2].parent");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[2].parent = -2; }),
                        "SKELETON.bones[2].parent");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[1].name.clear(); }),
                        "SKELETON.bones[1].name");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[1].length = -1; }),
                        "SKELETON.bones[1].length");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[1].direction[0] = kNan; }),
                        "SKELETON.bones[1].direction[0]");
  expect_encode_rejects(with([](Skeleton& s) {
                          s.bones[1].axis_order = {'X', 'Y', 'Y'};
                        }),
                        "SKELETON.bones[1].axis_order");
  expect_encode_rejects(with([](Skeleton& s) {
                          s.bones[1].axis_order = {'x', 'y', 'z'};
                        }),
                        "SKELETON.bones[1].axis_order");
  expect_encode_rejects(with([](Skeleton& s) {
                          s.bones[1].dofs = {Dof::rx, Dof::ry, Dof::rx};
                        }),
                        "SKELETON.bones[1].dofs[2]");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[1].dofs.assign(8, Dof::rx); }),
                        "SKELETON.bones[1].dof_count");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[1].dofs[0] = static_cast<Dof>(7); }),
                        "SKELETON.bones[1].dofs[0]");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[1].limits.pop_back(); }),
                        "SKELETON.bones[1].limits");
  expect_encode_rejects(with([](Skeleton& s) { s.bones[1].limits[1].min = kNan; }),
                        "SKELETON.bones[1].limits[1].min");
  expect_encode_rejects(with([](Skeleton& s) {
                          s.bones[1].limits[2] = {5, 4};
                        }),
                        "SKELETON.bones[1].limits[2].min");
}

TEST(ProtocolValidation, QueryAndSubscribe) {
  const Query query{"run", QueryMode::fit, PoseKind::world_tips, false, {0, 1}, {0.0}};
  auto query_with = [&](auto change) {
    Query q = query;
    change(q);
    return q;
  };
  expect_encode_rejects(query_with([](Query& q) { q.clip.clear(); }), "QUERY.clip");
  expect_encode_rejects(query_with([](Query& q) { q.mode = static_cast<QueryMode>(3); }),
                        "QUERY.mode");
  expect_encode_rejects(query_with([](Query& q) { q.kind = static_cast<PoseKind>(4); }),
                        "QUERY.kind");
  expect_encode_rejects(query_with([](Query& q) { q.times.clear(); }), "QUERY.time_count");
  expect_encode_rejects(query_with([](Query& q) { q.times = {0.0, kInf}; }), "QUERY.times[1]");
  expect_encode_rejects(query_with([](Query& q) { q.bones = {4, 2, 4}; }), "QUERY.bones");

  const Subscribe subscribe{
      "run", QueryMode::loop, PoseKind::dof_values, false, false, 60.0, 0.0, 1.0, {}};
  auto sub_with = [&](auto change) {
    Subscribe s = subscribe;
    change(s);
    return s;
  };
  expect_encode_rejects(sub_with([](Subscribe& s) { s.rate_hz = 0; }), "SUBSCRIBE.rate_hz");
  expect_encode_rejects(sub_with([](Subscribe& s) { s.rate_hz = -5; }), "SUBSCRIBE.rate_hz");
  expect_encode_rejects(sub_with([](Subscribe& s) { s.rate_hz = kNan; }), "SUBSCRIBE.rate_hz");
  expect_encode_rejects(sub_with([](Subscribe& s) { s.start_time = kInf; }),
                        "SUBSCRIBE.start_time");
  expect_encode_rejects(sub_with([](Subscribe& s) { s.speed = kNan; }), "SUBSCRIBE.speed");
  expect_encode_rejects(sub_with([](Subscribe& s) { s.bones = {1, 1}; }), "SUBSCRIBE.bones");
  // Any positive rate is legal on the wire: 1 Hz to well past 2 kHz, fractional too.
  for (double rate : {0.5, 1.0, 29.97, 2000.0, 10000.0}) {
    std::vector<std::byte> out;
    EXPECT_NO_THROW(encode(Message{1, sub_with([&](Subscribe& s) { s.rate_hz = rate; })}, out));
  }
}

TEST(ProtocolValidation, PoseLayouts) {
  Pose pose;
  pose.subscription_id = 1;
  pose.layout = PoseLayout{PoseKind::world_tips, false, {0, 1}, {3, 3}};
  pose.values.assign(6, 0.0);
  auto pose_with = [&](auto change) {
    Pose p = pose;
    change(p);
    return p;
  };
  expect_encode_rejects(pose_with([](Pose& p) { p.subscription_id = 0; }), "POSE.subscription_id");
  expect_encode_rejects(pose_with([](Pose& p) { p.clip_time = kNan; }), "POSE.clip_time");
  expect_encode_rejects(pose_with([](Pose& p) { p.values.pop_back(); }), "POSE.values");
  expect_encode_rejects(pose_with([](Pose& p) { p.values[4] = kInf; }), "POSE.values[4]");
  expect_encode_rejects(pose_with([](Pose& p) { p.layout.values_per_bone.pop_back(); }),
                        "POSE.values_per_bone");
  expect_encode_rejects(pose_with([](Pose& p) { p.layout.values_per_bone[1] = 4; }),
                        "POSE.values_per_bone[1]");
  expect_encode_rejects(pose_with([](Pose& p) { p.layout.kind = static_cast<PoseKind>(9); }),
                        "POSE.kind");
  expect_encode_rejects(pose_with([](Pose& p) {
                          p.layout = PoseLayout{PoseKind::dof_values, false, {0}, {8}};
                          p.values.assign(8, 0.0);
                        }),
                        "POSE.values_per_bone[0]");
  expect_encode_rejects(pose_with([](Pose& p) {
                          p.layout = PoseLayout{PoseKind::dof_values, true, {0}, {3}};
                          p.values.assign(3, 0.0);
                        }),
                        "POSE.values_per_bone[0]");
  expect_encode_rejects(pose_with([](Pose& p) {
                          p.layout = PoseLayout{PoseKind::local_quaternions, true, {0}, {4}};
                          p.values.assign(4, 0.0);
                        }),
                        "POSE.values_per_bone[0]");

  Poses poses;
  poses.layout = pose.layout;
  poses.clip_times = {0.0, 1.0};
  poses.values.assign(12, 0.0);
  Poses no_times = poses;
  no_times.clip_times.clear();
  no_times.values.clear();
  expect_encode_rejects(no_times, "POSES.time_count");
  Poses short_values = poses;
  short_values.values.pop_back();
  expect_encode_rejects(short_values, "POSES.values");
  Poses bad_time = poses;
  bad_time.clip_times[1] = kNan;
  expect_encode_rejects(bad_time, "POSES.poses[1].clip_time");
  Poses bad_value = poses;
  bad_value.values[7] = kNan;
  expect_encode_rejects(bad_value, "POSES.poses[1].values[1]");
}

TEST(ProtocolValidation, SessionMessages) {
  expect_encode_rejects(Subscribed{0, 60.0}, "SUBSCRIBED.subscription_id");
  expect_encode_rejects(Subscribed{1, 0.0}, "SUBSCRIBED.rate_hz");
  expect_encode_rejects(Unsubscribe{0}, "UNSUBSCRIBE.subscription_id");
  expect_encode_rejects(Unsubscribed{0, 1, 1}, "UNSUBSCRIBED.subscription_id");
  expect_encode_rejects(TimeReply{1, 10, 9}, "TIME_REPLY.server_send_ns");
  expect_encode_rejects(StatsReply{{{"", std::uint64_t{1}}}}, "STATS_REPLY.entries[0].key");
  expect_encode_rejects(
      StatsReply{{{"a", std::uint64_t{1}}, {"b", std::string("x")}, {"a", std::string("y")}}},
      "STATS_REPLY.entries");
  expect_encode_rejects(RigControl{"t", static_cast<RigCommand>(7), 0.0}, "RIG_CONTROL.command");
  expect_encode_rejects(RigControl{"t", RigCommand::seek, kNan}, "RIG_CONTROL.seek_time");
  expect_encode_rejects(RigStatus{RigCommand::arm, static_cast<RigState>(5)}, "RIG_STATUS.state");
  expect_encode_rejects(RigPlayback{"t", "", QueryMode::raw, 1.0, true}, "RIG_PLAYBACK.clip");
  expect_encode_rejects(RigPlayback{"t", "run", static_cast<QueryMode>(3), 1.0, true},
                        "RIG_PLAYBACK.mode");
  expect_encode_rejects(RigPlayback{"t", "run", QueryMode::fit, 0.0, true}, "RIG_PLAYBACK.speed");
  expect_encode_rejects(RigPlayback{"t", "run", QueryMode::fit, kNan, true}, "RIG_PLAYBACK.speed");
}

TEST(ProtocolValidation, PayloadLimit) {
  Poses poses;
  poses.layout = PoseLayout{PoseKind::world_tips, false, {0}, {3}};
  const std::size_t times = kMaxPayloadSize / 32 + 1;  // 32 bytes per time point
  poses.clip_times.assign(times, 0.0);
  poses.values.assign(times * 3, 0.0);
  expect_encode_rejects(poses, "POSES");
}

TEST(ProtocolValidation, DecoderChecksTheSameRules) {
  using test::Bytes;
  expect_decode_rejects(MessageType::welcome, Bytes().u16(1).u32(100).str("s").u16(0),
                        "WELCOME.max_payload_size");
  expect_decode_rejects(MessageType::welcome,
                        Bytes().u16(1).u32(kMaxPayloadSize).str("s").u16(1).str(""),
                        "WELCOME.capabilities[0]");
  expect_decode_rejects(MessageType::stats_reply, Bytes().u32(1).str("k").u8(2).u64(0),
                        "STATS_REPLY.entries[0].value_type");
  expect_decode_rejects(MessageType::subscribed, Bytes().u32(0).f64(1.0),
                        "SUBSCRIBED.subscription_id");
  expect_decode_rejects(MessageType::rig_status, Bytes().u8(0).u8(9), "RIG_STATUS.state");
  expect_decode_rejects(MessageType::rig_status, Bytes().u8(7).u8(0), "RIG_STATUS.command");
  expect_decode_rejects(MessageType::rig_playback,
                        Bytes().str("t").str("run").u8(1).f64(-2.0).u8(0), "RIG_PLAYBACK.speed");
  expect_decode_rejects(MessageType::rig_playback, Bytes().str("t").str("run").u8(1).f64(1.0),
                        "RIG_PLAYBACK.loop");

  // A skeleton: header, then one root, then one child whose fields we break.
  auto skeleton = [](std::int32_t child_parent, std::uint8_t dof, double min, double max) {
    Bytes b;
    b.str("run").str("s").f64(1.0).u8(0);
    for (int i = 0; i < 6; ++i) b.f64(0.0);
    b.u16(2);
    b.str("root").i32(-1);
    for (int i = 0; i < 7; ++i) b.f64(0.0);
    b.u8('X').u8('Y').u8('Z').u8(0).u8(0);
    b.str("c").i32(child_parent);
    for (int i = 0; i < 7; ++i) b.f64(0.0);
    b.u8('Z').u8('X').u8('Y').u8(1).u8(dof).u8(1).f64(min).f64(max);
    return b;
  };
  Body body;
  ASSERT_FALSE(decode_payload(MessageType::skeleton, skeleton(0, 0, -kInf, kInf), body));
  expect_decode_rejects(MessageType::skeleton, skeleton(1, 0, 0, 1), "SKELETON.bones[1].parent");
  expect_decode_rejects(MessageType::skeleton, skeleton(0, 7, 0, 1), "SKELETON.bones[1].dofs[0]");
  expect_decode_rejects(MessageType::skeleton, skeleton(0, 0, kNan, 1),
                        "SKELETON.bones[1].limits[0].min");
  expect_decode_rejects(MessageType::skeleton, skeleton(0, 0, 2, 1),
                        "SKELETON.bones[1].limits[0].min");
}

TEST(ProtocolValidation, HostileCountsDoNotAllocate) {
  using test::Bytes;
  // Counts far beyond the bytes present are refused before anything is resized.
  expect_decode_rejects(MessageType::poses, Bytes().u8(0).u8(0).u16(0xFFFF), "POSES.bone_count");
  expect_decode_rejects(MessageType::poses, Bytes().u8(0).u8(0).u16(0).u32(0xFFFFFFFF),
                        "POSES.time_count");
  expect_decode_rejects(MessageType::stats_reply, Bytes().u32(0xFFFFFFFF),
                        "STATS_REPLY.entry_count");
  expect_decode_rejects(MessageType::query,
                        Bytes().str("r").u8(0).u8(0).u8(0).u16(0).u32(0x20000000),
                        "QUERY.time_count");
}

}  // namespace
}  // namespace mocap::protocol
