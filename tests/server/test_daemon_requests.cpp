// The real mocapd process answering requests: handshake, clips, skeleton, QUERY, TIME, STATS.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>

#include "daemon_harness.hpp"
#include "demo_reference.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"
#include "shared_data.hpp"

namespace mocap::test {
namespace {

using protocol::ErrorCode;

class DaemonRequests : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    daemon_ = std::make_unique<DaemonProcess>(
        std::vector<std::string>{"--listen", "127.0.0.1:0", "--listen",
                                 "unix:" + (std::filesystem::temp_directory_path() /
                                            ("mocapd-test-" + std::to_string(::getpid()) + ".sock"))
                                               .string()});
  }
  static void TearDownTestSuite() { daemon_.reset(); }

  static const std::string& tcp() { return daemon_->endpoints().at(0); }

  static protocol::Error expect_error(const protocol::Message& reply) {
    EXPECT_TRUE(std::holds_alternative<protocol::Error>(reply.body))
        << "expected ERROR, got type " << static_cast<int>(protocol::message_type(reply.body));
    if (auto* error = std::get_if<protocol::Error>(&reply.body)) return *error;
    return {};
  }

  static std::unique_ptr<DaemonProcess> daemon_;
};
std::unique_ptr<DaemonProcess> DaemonRequests::daemon_;

TEST_F(DaemonRequests, HandshakeOverTcpAndUnixSocket) {
  for (const std::string& endpoint : daemon_->endpoints()) {
    Client client(endpoint);
    const protocol::Welcome welcome = client.handshake();
    EXPECT_EQ(welcome.version, protocol::kProtocolVersion) << endpoint;
    EXPECT_EQ(welcome.server_name, "mocapd 0.1.0");
    for (const char* capability : {"query", "subscribe", "catch-up", "time", "stats", "reload"})
      EXPECT_NE(std::find(welcome.capabilities.begin(), welcome.capabilities.end(), capability),
                welcome.capabilities.end())
          << capability;
  }
}

TEST_F(DaemonRequests, PicksTheSupportedVersionOutOfSeveral) {
  Client client(tcp());
  client.send(3, protocol::Hello{{5, 1}, "multi"});
  const auto reply = client.expect_reply(3);
  ASSERT_TRUE(std::holds_alternative<protocol::Welcome>(reply.body));
  EXPECT_EQ(std::get<protocol::Welcome>(reply.body).version, 1);
}

TEST_F(DaemonRequests, VersionMismatchIsRefusedAndDisconnected) {
  Client client(tcp());
  client.send(9, protocol::Hello{{3, 4}, "future"});
  const auto error = expect_error(client.expect_reply(9));
  EXPECT_EQ(error.code, ErrorCode::unsupported_version);
  EXPECT_EQ(error.text, "server speaks versions 1, 2");
  EXPECT_TRUE(client.closed_by_server());
}

TEST_F(DaemonRequests, RequestsBeforeHelloNeedTheHandshake) {
  Client client(tcp());
  client.send(4, protocol::ListClips{});
  EXPECT_EQ(expect_error(client.expect_reply(4)).code, ErrorCode::handshake_required);
  client.handshake();
  client.send(5, protocol::Hello{{1}, "again"});
  EXPECT_EQ(expect_error(client.expect_reply(5)).code, ErrorCode::unexpected_message);
}

TEST_F(DaemonRequests, ListsTheDemoClip) {
  const DemoReference reference;
  Client client(tcp());
  client.handshake();
  client.send(2, protocol::ListClips{});
  const auto reply = client.expect_reply(2);
  ASSERT_TRUE(std::holds_alternative<protocol::Clips>(reply.body));
  const auto& clips = std::get<protocol::Clips>(reply.body).clips;
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].name, "demo");
  EXPECT_EQ(clips[0].fps, 120.0);
  EXPECT_EQ(clips[0].frame_count, reference.clip.frame_count());
  EXPECT_DOUBLE_EQ(clips[0].duration_s, reference.clip.duration());
  EXPECT_TRUE(clips[0].loop.has_loop);  // details in test_daemon_fit_loop.cpp
}

TEST_F(DaemonRequests, SkeletonMatchesTheAsf) {
  const DemoReference reference;
  Client client(tcp());
  client.handshake();
  client.send(3, protocol::GetSkeleton{"demo"});
  const auto reply = client.expect_reply(3);
  ASSERT_TRUE(std::holds_alternative<protocol::Skeleton>(reply.body));
  const auto& skeleton = std::get<protocol::Skeleton>(reply.body);
  EXPECT_EQ(skeleton.clip, "demo");
  EXPECT_EQ(skeleton.length_unit, reference.asf.units.length);
  ASSERT_EQ(skeleton.bones.size(), reference.asf.bones.size());
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    EXPECT_EQ(skeleton.bones[b].name, reference.asf.bones[b].name);
    EXPECT_EQ(skeleton.bones[b].parent, reference.asf.bones[b].parent);
    EXPECT_EQ(skeleton.bones[b].length, reference.asf.bones[b].length);
    EXPECT_EQ(skeleton.bones[b].dofs.size(), reference.asf.bones[b].dofs.size());
  }
  client.send(4, protocol::GetSkeleton{"jog"});
  const auto error = expect_error(client.expect_reply(4));
  EXPECT_EQ(error.code, ErrorCode::unknown_clip);
  EXPECT_NE(error.text.find("\"jog\""), std::string::npos) << error.text;
}

TEST_F(DaemonRequests, RawWorldTransformsEqualInProcessForwardKinematics) {
  const DemoReference reference;
  Client client(tcp());
  client.handshake();
  protocol::Query query =
      demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_transforms);
  query.times = {0.0, 0.0123, 1.0 / 120.0, 1.5, 2.7, 99.0, -1.0};
  client.send(10, query);
  const auto reply = client.expect_reply(10);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body));
  const auto& poses = std::get<protocol::Poses>(reply.body);
  const std::size_t bones = reference.skeleton.bone_count();
  ASSERT_EQ(poses.layout.bones.size(), bones);
  ASSERT_EQ(poses.clip_times.size(), query.times.size());
  ASSERT_EQ(poses.values.size(), query.times.size() * bones * 7);
  double worst = 0.0;
  for (std::size_t i = 0; i < query.times.size(); ++i) {
    const double expected_time = std::clamp(query.times[i], 0.0, reference.clip.duration());
    EXPECT_EQ(poses.clip_times[i], expected_time);
    const auto world = reference.world_at(expected_time);
    for (std::size_t b = 0; b < bones; ++b) {
      const double* v = &poses.values[(i * bones + b) * 7];
      const double expected[7] = {world[b].rotation.x, world[b].rotation.y, world[b].rotation.z,
                                  world[b].rotation.w, world[b].origin.x,   world[b].origin.y,
                                  world[b].origin.z};
      for (int k = 0; k < 7; ++k) worst = std::max(worst, std::abs(v[k] - expected[k]));
    }
  }
  EXPECT_LE(worst, 1e-9);
}

TEST_F(DaemonRequests, TipSubsetAndDofVelocities) {
  const DemoReference reference;
  Client client(tcp());
  client.handshake();
  const int lfoot = reference.skeleton.find_bone("lfoot");
  ASSERT_GE(lfoot, 0);
  protocol::Query tips;
  tips.clip = "demo";
  tips.mode = protocol::QueryMode::raw;
  tips.kind = protocol::PoseKind::world_tips;
  tips.bones = {static_cast<std::uint16_t>(lfoot), 0};
  tips.times = {0.8};
  client.send(11, tips);
  const auto reply = client.expect_reply(11);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body));
  const auto& poses = std::get<protocol::Poses>(reply.body);
  EXPECT_EQ(poses.layout.bones, tips.bones);
  ASSERT_EQ(poses.values.size(), 6u);
  const auto world = reference.world_at(0.8);
  EXPECT_NEAR(poses.values[0], world[static_cast<std::size_t>(lfoot)].tip.x, 1e-9);
  EXPECT_NEAR(poses.values[2], world[static_cast<std::size_t>(lfoot)].tip.z, 1e-9);
  EXPECT_NEAR(poses.values[4], world[0].tip.y, 1e-9);

  // Root dofs with velocities: [tx ty tz rx ry rz, d/dt ...]; tz travels forward at run speed.
  protocol::Query dofs;
  dofs.clip = "demo";
  dofs.mode = protocol::QueryMode::raw;
  dofs.kind = protocol::PoseKind::dof_values;
  dofs.velocities = true;
  dofs.bones = {0};
  dofs.times = {1.0 + 0.5 / 120.0};  // mid-frame: the raw clip is linear there
  client.send(12, dofs);
  const auto dof_reply = client.expect_reply(12);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(dof_reply.body));
  const auto& dof_poses = std::get<protocol::Poses>(dof_reply.body);
  const std::size_t n = reference.skeleton.bone(0).channel_count;
  ASSERT_EQ(dof_poses.values.size(), 2 * n);
  const auto f0 = reference.clip.frame_channels(120);
  const auto f1 = reference.clip.frame_channels(121);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_NEAR(dof_poses.values[k], 0.5 * (f0[k] + f1[k]), 1e-9) << k;
    EXPECT_NEAR(dof_poses.values[n + k], (f1[k] - f0[k]) * 120.0, 1e-6) << k;
  }
}

TEST_F(DaemonRequests, InvalidQueriesAreAnsweredWithNamedErrors) {
  Client client(tcp());
  client.handshake();
  protocol::Query query;
  query.clip = "demo";
  query.mode = protocol::QueryMode::raw;
  query.times = {0.0};
  query.bones = {500};
  client.send(20, query);
  auto error = expect_error(client.expect_reply(20));
  EXPECT_EQ(error.code, ErrorCode::invalid_argument);
  EXPECT_NE(error.text.find("QUERY.bones[0]"), std::string::npos) << error.text;

  // The encoder refuses repeated bones, so patch them into the bytes: bones[1] = bones[0].
  query.bones = {1, 2};
  std::vector<std::byte> frame;
  protocol::encode(protocol::Message{21, query}, frame);
  const std::size_t bones_at = protocol::kHeaderSize + 2 + query.clip.size() + 3 + 2;
  frame[bones_at + 2] = frame[bones_at];
  client.send_bytes(frame);
  const auto repeated = expect_error(client.expect_reply(21));
  EXPECT_TRUE(repeated.code == ErrorCode::invalid_argument ||
              repeated.code == ErrorCode::malformed_payload)
      << static_cast<int>(repeated.code);
  EXPECT_NE(repeated.text.find("bones"), std::string::npos) << repeated.text;

  query.bones = {};
  query.mode = protocol::QueryMode::loop;
  query.kind = protocol::PoseKind::dof_values;
  client.send(22, query);
  // Served (LoopDofSampleJob); SPEC.md lets a server refuse it, mocapd does not.
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(client.expect_reply(22).body));

  query.mode = protocol::QueryMode::raw;
  query.clip = "nope";
  client.send(23, query);
  EXPECT_EQ(expect_error(client.expect_reply(23)).code, ErrorCode::unknown_clip);

  client.send(24, protocol::RigControl{"x", protocol::RigCommand::estop, 0.0});
  EXPECT_EQ(expect_error(client.expect_reply(24)).code, ErrorCode::unsupported);
  client.send(25, protocol::Unsubscribe{77});
  EXPECT_EQ(expect_error(client.expect_reply(25)).code, ErrorCode::unknown_subscription);
}

TEST_F(DaemonRequests, PipelinedRequestsAreAllAnsweredById) {
  Client client(tcp());
  client.handshake();
  std::vector<std::byte> batch;
  constexpr std::uint32_t kCount = 40;
  for (std::uint32_t i = 0; i < kCount; ++i) {
    protocol::Query query = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
    query.times = {0.01 * i};
    protocol::encode(protocol::Message{100 + i, query}, batch);
    protocol::encode(protocol::Message{1000 + i, protocol::TimeRequest{i}}, batch);
  }
  client.send_bytes(batch);
  std::vector<bool> seen_query(kCount, false), seen_time(kCount, false);
  for (std::uint32_t n = 0; n < 2 * kCount; ++n) {
    const auto message = client.receive();
    ASSERT_TRUE(message) << "only " << n << " replies";
    const std::uint32_t id = message->request_id;
    if (id >= 1000) {
      ASSERT_TRUE(std::holds_alternative<protocol::TimeReply>(message->body));
      EXPECT_EQ(std::get<protocol::TimeReply>(message->body).client_send_ns, id - 1000);
      seen_time.at(id - 1000) = true;
    } else {
      ASSERT_TRUE(std::holds_alternative<protocol::Poses>(message->body)) << id;
      EXPECT_DOUBLE_EQ(std::get<protocol::Poses>(message->body).clip_times[0], 0.01 * (id - 100));
      seen_query.at(id - 100) = true;
    }
  }
  EXPECT_EQ(std::count(seen_query.begin(), seen_query.end(), true), kCount);
  EXPECT_EQ(std::count(seen_time.begin(), seen_time.end(), true), kCount);
}

TEST_F(DaemonRequests, TimeReplyUsesTheMonotonicClock) {
  Client client(tcp());
  client.handshake();
  std::uint64_t previous = 0;
  for (std::uint32_t i = 0; i < 5; ++i) {
    client.send(30 + i, protocol::TimeRequest{123456789u + i});
    const auto reply = client.expect_reply(30 + i);
    ASSERT_TRUE(std::holds_alternative<protocol::TimeReply>(reply.body));
    const auto& time = std::get<protocol::TimeReply>(reply.body);
    EXPECT_EQ(time.client_send_ns, 123456789u + i);
    EXPECT_GE(time.server_send_ns, time.server_receive_ns);
    EXPECT_GT(time.server_receive_ns, previous);
    previous = time.server_receive_ns;
  }
}

TEST_F(DaemonRequests, StatsReportCountersAndClips) {
  Client client(tcp());
  client.handshake();
  client.send(40, protocol::StatsRequest{});
  const auto reply = client.expect_reply(40);
  ASSERT_TRUE(std::holds_alternative<protocol::StatsReply>(reply.body));
  std::map<std::string, std::variant<std::uint64_t, std::string>> entries;
  for (const auto& entry : std::get<protocol::StatsReply>(reply.body).entries)
    entries[entry.key] = entry.value;
  for (const char* key : {"uptime_s", "connections_total", "connections_active", "requests",
                          "errors", "frames_sent", "frames_dropped", "frames_standby",
                          "frames_caught_up", "rss_bytes", "clip_count", "clip.demo.frames"})
    ASSERT_TRUE(entries.count(key)) << key;
  EXPECT_GE(std::get<std::uint64_t>(entries["connections_active"]), 1u);
  EXPECT_GE(std::get<std::uint64_t>(entries["requests"]), 2u);
  EXPECT_GT(std::get<std::uint64_t>(entries["rss_bytes"]), 1000000u);
  EXPECT_EQ(std::get<std::uint64_t>(entries["clip_count"]), 1u);
  EXPECT_EQ(std::get<std::string>(entries["version"]), "mocapd 0.1.0");
}

}  // namespace
}  // namespace mocap::test

namespace mocap::test {
namespace {

// A real CMU clip given with --clip: the daemon's raw world tips equal in-process FK.
TEST(DaemonSharedData, RealClipQueryMatchesInProcessForwardKinematics) {
  MOCAP_REQUIRE_SHARED_DATA();
  const auto asf_path = shared_mocap("cmu_09/09-run.asf");
  const auto amc_path = shared_mocap("cmu_09/09_06-run.amc");
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--clip",
                        "run=" + asf_path.string() + ":" + amc_path.string() + "@120"});
  const motion::AsfSkeleton asf = motion::read_asf_file(asf_path);
  const motion::AmcMotion amc = motion::read_amc_file(amc_path, asf);
  const motion::Skeleton skeleton(asf);
  const motion::RawClip clip(skeleton, amc, 120.0);

  Client client(daemon.endpoints().at(0));
  client.handshake();
  protocol::Query query;
  query.clip = "run";
  query.mode = protocol::QueryMode::raw;
  query.kind = protocol::PoseKind::world_tips;
  for (int i = 0; i < 20; ++i) query.times.push_back(0.037 * i);
  client.send(50, query);
  const auto reply = client.expect_reply(50);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body));
  const auto& poses = std::get<protocol::Poses>(reply.body);
  const std::size_t bones = skeleton.bone_count();
  ASSERT_EQ(poses.values.size(), query.times.size() * bones * 3);
  std::vector<motion::LocalPose> local(bones);
  std::vector<motion::WorldPose> world(bones);
  double worst = 0.0;
  for (std::size_t i = 0; i < query.times.size(); ++i) {
    ASSERT_TRUE((motion::RawSampleJob{&clip, poses.clip_times[i], local}.Run()));
    ASSERT_TRUE((motion::LocalToWorldJob{&skeleton, local, world}.Run()));
    for (std::size_t b = 0; b < bones; ++b)
      for (int k = 0; k < 3; ++k)
        worst = std::max(worst,
                         std::abs(poses.values[(i * bones + b) * 3 + static_cast<std::size_t>(k)] -
                                  world[b].tip[k]));
  }
  EXPECT_LE(worst, 1e-9);
}

// A clip file that does not parse stops startup with its file:line:column.
TEST(DaemonSharedData, TruncatedClipFailsStartupNamingTheFile) {
  MOCAP_REQUIRE_SHARED_DATA();
  const auto dir = make_temp_dir();
  std::ofstream(dir / "broken.amc") << ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 0 0 0 0 zero 0\n";
  DaemonProcess daemon({"--clip", "bad=" + shared_mocap("cmu_09/09-run.asf").string() + ":" +
                                      (dir / "broken.amc").string()},
                       false);
  EXPECT_EQ(daemon.wait_exit(), 1);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mocap::test
