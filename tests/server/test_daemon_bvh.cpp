// mocapd serving BVH clips: `--clip NAME=FILE.bvh` and `[[clip]] motion = "FILE.bvh"` load the
// file's skeleton, motion and frame rate; poses are the BVH's joints, computed here by hand;
// `fps`, `@fps` and a `skeleton` key next to a BVH are refused, and a broken BVH stops the
// start with its file:line.

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <string>
#include <variant>

#include "clip_store.hpp"
#include "config.hpp"
#include "config_test_support.hpp"
#include "daemon_harness.hpp"

namespace mocap::test {
namespace {

// Root "Hips" at (1, 2, 3) at rest, one leg of 10 and a foot of 5 straight down. Frame 1 moves
// the root to (10, 20, 30) and turns it 90 degrees about z; frame 2 turns the leg instead.
// Frame Time 0.25: 4 fps, so frame i is at exactly i / 4 s.
constexpr const char* kLegBvh =
    "HIERARCHY\r\n"
    "ROOT Hips\r\n"
    "{\r\n"
    "\tOFFSET 1 2 3\r\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n"
    "\tJOINT Leg\r\n"
    "\t{\r\n"
    "\t\tOFFSET 0 -10 0\r\n"
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\r\n"
    "\t\tEnd Site\r\n"
    "\t\t{\r\n"
    "\t\t\tOFFSET 0 -5 0\r\n"
    "\t\t}\r\n"
    "\t}\r\n"
    "}\r\n"
    "MOTION\r\n"
    "Frames: 3\r\n"
    "Frame Time: 0.25\r\n"
    "1 2 3 0 0 0 0 0 0\r\n"
    "10 20 30 90 0 0 0 0 0\r\n"
    "10 20 30 0 0 0 90 0 0\r\n";

struct BvhFiles {
  std::filesystem::path dir = make_temp_dir();
  BvhFiles() { std::ofstream(dir / "leg.bvh", std::ios::binary) << kLegBvh; }
  ~BvhFiles() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
};

using Point = std::array<double, 3>;

// The Leg joint and its End Site per frame, by hand: Rz(90) takes (x, y, z) to (-y, x, z).
constexpr std::array<Point, 3> kLegJoint{{{1, -8, 3}, {20, 20, 30}, {10, 10, 30}}};
constexpr std::array<Point, 3> kFoot{{{1, -13, 3}, {25, 20, 30}, {15, 10, 30}}};

int bone_named(const protocol::Skeleton& skeleton, const std::string& name) {
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b)
    if (skeleton.bones[b].name == name) return static_cast<int>(b);
  return -1;
}

TEST(DaemonBvh, ServesTheJointsOfABvhFileAtItsFrameRate) {
  const BvhFiles files;
  DaemonProcess daemon(
      {"--listen", "127.0.0.1:0", "--clip", "leg=" + (files.dir / "leg.bvh").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();

  client.send(2, protocol::ListClips{});
  const auto list = client.expect_reply(2);
  ASSERT_TRUE(std::holds_alternative<protocol::Clips>(list.body));
  const auto& clips = std::get<protocol::Clips>(list.body).clips;
  ASSERT_EQ(clips.size(), 1u);
  EXPECT_EQ(clips[0].fps, 4.0);
  EXPECT_EQ(clips[0].frame_count, 3u);

  client.send(3, protocol::GetSkeleton{"leg"});
  const auto skeleton_reply = client.expect_reply(3);
  ASSERT_TRUE(std::holds_alternative<protocol::Skeleton>(skeleton_reply.body));
  const auto& skeleton = std::get<protocol::Skeleton>(skeleton_reply.body);
  const int leg = bone_named(skeleton, "Leg");
  ASSERT_GE(leg, 0) << "no bone Leg";
  EXPECT_EQ(skeleton.bones[0].name, "Hips");

  // world_transforms: origin of the Leg bone = the Leg joint; world_tips: its End Site.
  protocol::Query query;
  query.clip = "leg";
  query.mode = protocol::QueryMode::raw;
  query.times = {0.0, 0.25, 0.5};
  std::uint32_t id = 4;
  for (const auto kind : {protocol::PoseKind::world_transforms, protocol::PoseKind::world_tips}) {
    query.kind = kind;
    client.send(id, query);
    const auto reply = client.expect_reply(id++);
    ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body));
    const auto& poses = std::get<protocol::Poses>(reply.body);
    const bool transforms = kind == protocol::PoseKind::world_transforms;
    const std::size_t per_bone = transforms ? 7 : 3;
    const std::size_t per_pose = per_bone * skeleton.bones.size();
    ASSERT_EQ(poses.values.size(), 3 * per_pose);
    for (std::size_t f = 0; f < 3; ++f) {
      const Point& expected = transforms ? kLegJoint[f] : kFoot[f];
      const std::size_t at =
          f * per_pose + static_cast<std::size_t>(leg) * per_bone + (transforms ? 4 : 0);
      for (std::size_t axis = 0; axis < 3; ++axis)
        EXPECT_NEAR(poses.values[at + axis], expected[axis], 1e-12)
            << (transforms ? "joint" : "end site") << " frame " << f << " axis " << axis;
    }
  }
}

TEST(DaemonBvh, ABrokenBvhStopsTheStartWithItsLine) {
  const BvhFiles files;
  std::string broken = kLegBvh;
  broken.replace(broken.find("10 20 30 90 0 0 0 0 0"), 21, "10 20 30 90 0 0 0 0");
  std::ofstream(files.dir / "broken.bvh", std::ios::binary) << broken;
  // Frame 1 (line 20) is one value short.
  const daemon::ClipSpec spec =
      daemon::parse_clip_flag("leg=" + (files.dir / "broken.bvh").string());
  try {
    (void)daemon::build_clip_set({spec});
    ADD_FAILURE() << "a BVH frame with a missing value was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("broken.bvh:20:"), std::string::npos) << e.what();
  }
  DaemonProcess daemon({"--clip", "leg=" + (files.dir / "broken.bvh").string()}, false);
  EXPECT_EQ(daemon.wait_exit(), 1);
}

TEST(DaemonBvh, AReloadWithABrokenBvhKeepsServingTheOldClip) {
  const BvhFiles files;
  std::ofstream(files.dir / "mocapd.toml") << "[[clip]]\nname = \"leg\"\nmotion = \"leg.bvh\"\n";
  DaemonProcess daemon(
      {"--listen", "127.0.0.1:0", "--config", (files.dir / "mocapd.toml").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  // The hierarchy declares 9 channels; the rewritten file gives the leg a 4th one the frames lack.
  std::string broken = kLegBvh;
  broken.replace(broken.find("CHANNELS 3 Zrotation Xrotation Yrotation"), 40,
                 "CHANNELS 4 Zrotation Xrotation Yrotation Xposition");
  std::ofstream(files.dir / "leg.bvh", std::ios::binary) << broken;
  client.send(2, protocol::Reload{});
  const auto refused = client.expect_reply(2, std::chrono::seconds(10));
  ASSERT_TRUE(std::holds_alternative<protocol::Error>(refused.body));
  const std::string text = std::get<protocol::Error>(refused.body).text;
  EXPECT_NE(text.find("leg.bvh:19:"), std::string::npos) << text;
  EXPECT_NE(text.find("still serving the previous 1 clip(s)"), std::string::npos) << text;
  protocol::Query query;
  query.clip = "leg";
  query.mode = protocol::QueryMode::raw;
  query.kind = protocol::PoseKind::world_tips;
  query.times = {0.25};
  client.send(3, query);
  const auto reply = client.expect_reply(3);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(reply.body));
  const auto& values = std::get<protocol::Poses>(reply.body).values;
  ASSERT_FALSE(values.empty());
  EXPECT_NEAR(values[0], 10.0, 1e-12);  // the root of frame 1, as first served
}

}  // namespace
}  // namespace mocap::test

namespace mocap::daemon {
namespace {

TEST(BvhClipConfig, AFlagAndATableNameOneBvhFile) {
  const ClipSpec flag = parse_clip_flag("walk=data/a:b@c.bvh>short.asf");
  EXPECT_EQ(flag.motion, std::filesystem::path("data/a:b@c.bvh"));
  EXPECT_TRUE(flag.skeleton.empty());
  EXPECT_EQ(flag.retarget, std::filesystem::path("short.asf"));
  EXPECT_EQ(parse_clip_flag("walk=W.BVH").motion, std::filesystem::path("W.BVH"));
  const ServerConfig config =
      parse_config("[[clip]]\nname = \"walk\"\nmotion = \"walk.bvh\"\n", "test.toml", "/cfg");
  ASSERT_EQ(config.clips.size(), 1u);
  EXPECT_EQ(config.clips[0].motion, std::filesystem::path("/cfg/walk.bvh"));
  EXPECT_TRUE(config.clips[0].skeleton.empty());
}

TEST(BvhClipConfig, RefusesARateOrASkeletonNextToABvhFile) {
  try {
    parse_clip_flag("walk=walk.bvh@60");
    ADD_FAILURE() << "@fps accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("carries its frame rate"), std::string::npos) << e.what();
  }
  EXPECT_EQ(error_of("[[clip]]\nname = \"w\"\nmotion = \"w.bvh\"\nfps = 30.0\n"),
            "test.toml:4:7: clip[0].fps: a BVH motion carries its frame rate (Frame Time): remove "
            "this key");
  EXPECT_EQ(error_of("[[clip]]\nname = \"w\"\nskeleton = \"w.asf\"\nmotion = \"w.bvh\"\n"),
            "test.toml:3:12: clip[0].skeleton: a BVH motion carries its skeleton: remove this key");
  EXPECT_NE(
      error_of("[[clip]]\nname = \"w\"\nmotion = \"w.amc\"\n").find("clip[0].skeleton: missing"),
      std::string::npos);
}

}  // namespace
}  // namespace mocap::daemon
