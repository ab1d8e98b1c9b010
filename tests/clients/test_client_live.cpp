// The client library against the real mocapd serving its embedded demo clip.

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "child_process.hpp"
#include "mocap/client/client.hpp"

namespace mocap::client {
namespace {

#ifdef MOCAP_MOCAPD_PATH
constexpr const char* kMocapdPath = MOCAP_MOCAPD_PATH;
#else
constexpr const char* kMocapdPath = nullptr;
#endif

class ClientLive : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (kMocapdPath)
      daemon_ = std::make_unique<test::Daemon>(kMocapdPath, std::vector<std::string>{});
  }
  static void TearDownTestSuite() { daemon_.reset(); }

  void SetUp() override {
    if (!daemon_) GTEST_SKIP() << "mocapd was not built (no TARGET mocapd at configure time)";
    ClientOptions options;
    options.client_name = "mocap-client-test";
    client_ = std::make_unique<Client>(parse_endpoint(daemon_->address()), options);
  }

  static std::unique_ptr<test::Daemon> daemon_;
  std::unique_ptr<Client> client_;
};

std::unique_ptr<test::Daemon> ClientLive::daemon_;

TEST_F(ClientLive, Handshake) {
  EXPECT_EQ(client_->version(), protocol::kProtocolVersion);
  EXPECT_EQ(client_->welcome().server_name.rfind("mocapd", 0), 0u)
      << client_->welcome().server_name;
  for (const char* capability : {"query", "subscribe", "catch-up", "time", "stats"})
    EXPECT_TRUE(client_->has_capability(capability)) << capability;
}

TEST_F(ClientLive, ListAndSkeleton) {
  const auto clips = client_->list_clips();
  ASSERT_FALSE(clips.empty());
  EXPECT_EQ(clips[0].name, "demo");
  EXPECT_GT(clips[0].duration_s, 0.0);
  EXPECT_GT(clips[0].frame_count, 1u);
  const protocol::Skeleton skeleton = client_->get_skeleton("demo");
  EXPECT_EQ(skeleton.clip, "demo");
  ASSERT_EQ(skeleton.bones.size(), 31u);  // root + 30 synthetic CMU bones
  EXPECT_EQ(skeleton.bones[0].name, "root");
  EXPECT_EQ(skeleton.bones[0].parent, -1);
  EXPECT_DOUBLE_EQ(skeleton.length_unit, 0.45);
}

TEST_F(ClientLive, QueryAllBonesAndSubset) {
  const protocol::Poses all = client_->query({.clip = "demo",
                                              .mode = protocol::QueryMode::raw,
                                              .kind = protocol::PoseKind::world_tips,
                                              .bones = {},
                                              .times = {0.0, 0.5}});
  ASSERT_EQ(all.layout.bones.size(), 31u);
  ASSERT_EQ(all.values.size(), 2u * 31u * 3u);
  EXPECT_EQ(all.clip_times, (std::vector<double>{0.0, 0.5}));
  for (const double v : all.values) EXPECT_TRUE(std::isfinite(v));
  EXPECT_GT(all.values[31 * 3 + 2], all.values[2]) << "the root travels along +Z";

  const protocol::Poses subset = client_->query({.clip = "demo",
                                                 .mode = protocol::QueryMode::raw,
                                                 .kind = protocol::PoseKind::dof_values,
                                                 .velocities = true,
                                                 .bones = {2, 0},
                                                 .times = {0.25}});
  EXPECT_EQ(subset.layout.bones, (std::vector<std::uint16_t>{2, 0}));
  EXPECT_TRUE(subset.layout.velocities);
  EXPECT_EQ(subset.layout.values_per_bone[1], 12);  // root: 6 dofs and their derivatives
}

TEST_F(ClientLive, FitModeIsServedOrRefusedAsUnsupported) {
  // A server without a fitter (raw clips only) must refuse with `unsupported`, not fail otherwise.
  try {
    const protocol::Poses poses = client_->query({.clip = "demo",
                                                  .mode = protocol::QueryMode::fit,
                                                  .kind = protocol::PoseKind::world_tips,
                                                  .bones = {0},
                                                  .times = {0.5}});
    EXPECT_EQ(poses.clip_times, std::vector<double>{0.5});
  } catch (const ServerError& error) {
    EXPECT_EQ(error.code(), protocol::ErrorCode::unsupported) << error.what();
  }
}

TEST_F(ClientLive, UnknownClipSurfacesErrorCodeAndRequestId) {
  const std::uint32_t id =
      client_->send(protocol::Query{.clip = "jog", .bones = {}, .times = {0.0}});
  try {
    client_->wait(id);
    FAIL() << "no error for an unknown clip";
  } catch (const ServerError& error) {
    EXPECT_EQ(error.code(), protocol::ErrorCode::unknown_clip);
    EXPECT_EQ(error.request_id(), id);
    EXPECT_NE(error.text().find("jog"), std::string::npos) << error.text();
  }
  try {
    client_->get_skeleton("jog");
    FAIL() << "no error for an unknown clip";
  } catch (const ServerError& error) {
    EXPECT_EQ(error.code(), protocol::ErrorCode::unknown_clip);
  }
  EXPECT_THROW(
      client_->query(
          {.clip = "demo", .mode = protocol::QueryMode::raw, .bones = {999}, .times = {0.0}}),
      ServerError);
  EXPECT_FALSE(client_->list_clips().empty()) << "the session survives errors";
}

TEST_F(ClientLive, SubscribeTwentyFramesInOrder) {
  std::vector<protocol::Pose> frames;
  const protocol::Subscribed subscribed =
      client_->subscribe({.clip = "demo",
                          .mode = protocol::QueryMode::raw,
                          .kind = protocol::PoseKind::world_tips,
                          .repeat = true,
                          .rate_hz = 200.0,
                          .bones = {0, 1}},
                         [&](const protocol::Pose& pose) { frames.push_back(pose); });
  EXPECT_GT(subscribed.rate_hz, 0.0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (frames.size() < 20 && std::chrono::steady_clock::now() < deadline)
    client_->poll(std::chrono::milliseconds(500));
  ASSERT_GE(frames.size(), 20u);
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_GT(frames[i].sequence, frames[i - 1].sequence);
    EXPECT_GE(frames[i].server_time_ns, frames[i - 1].server_time_ns);
    EXPECT_EQ(frames[i].sequence - frames[i - 1].sequence, frames[i].dropped_frames + 1u);
  }
  EXPECT_EQ(frames[0].subscription_id, subscribed.subscription_id);
  EXPECT_EQ(frames[0].values.size(), 6u);
  const protocol::Unsubscribed ended = client_->unsubscribe(subscribed.subscription_id);
  EXPECT_EQ(ended.subscription_id, subscribed.subscription_id);
  EXPECT_GE(ended.frames_sent, 20u);
  EXPECT_FALSE(client_->subscription_active(subscribed.subscription_id));
  try {
    client_->unsubscribe(subscribed.subscription_id);
    FAIL() << "second unsubscribe accepted";
  } catch (const ServerError& error) {
    EXPECT_EQ(error.code(), protocol::ErrorCode::unknown_subscription);
  }
}

TEST_F(ClientLive, ClockSyncOnTheSameHostIsNearZero) {
  const ClockSync sync = client_->sync_clock(8);
  EXPECT_EQ(sync.sample_count, 8);
  EXPECT_GE(sync.delay_ns, 0);
  EXPECT_LT(sync.delay_ns, 50'000'000);
  // Both ends read CLOCK_MONOTONIC: the offset must be within the measurement's own error.
  EXPECT_LT(std::llabs(sync.offset_ns), std::max<std::int64_t>(sync.delay_ns, 1'000'000));
  const std::int64_t now = Client::local_now_ns();
  EXPECT_EQ(client_->server_to_local(sync.local_to_server(now)), now);
}

TEST_F(ClientLive, UnixSocketAndIpv6Endpoints) {
  const std::filesystem::path socket_dir = test::make_temp_dir("mocap-client-unix-");
  const std::string unix_endpoint = "unix:" + (socket_dir / "mocapd.sock").string();
  {
    const test::Daemon daemon(kMocapdPath, {"--listen", unix_endpoint, "--listen", "[::1]:0"});
    ASSERT_EQ(daemon.endpoints().size(), 3u);
    EXPECT_EQ(daemon.endpoints()[1], unix_endpoint);
    Client over_unix(parse_endpoint(unix_endpoint));
    EXPECT_FALSE(over_unix.list_clips().empty());
    const Endpoint v6 = parse_endpoint(daemon.endpoints()[2]);
    EXPECT_EQ(v6.host, "::1");
    Client over_v6(v6);
    EXPECT_EQ(over_v6.get_skeleton("demo").bones.size(), 31u);
  }
  std::filesystem::remove_all(socket_dir);
}

TEST_F(ClientLive, Stats) {
  const auto entries = client_->stats();
  EXPECT_FALSE(entries.empty());
}

}  // namespace
}  // namespace mocap::client
