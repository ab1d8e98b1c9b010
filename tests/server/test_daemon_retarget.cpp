// mocapd serving a retargeted clip (key `retarget`): GET_SKELETON returns the target skeleton,
// poses equal the in-process retarget (with `retarget_floor = true`, the floor-constrained one),
// CLIPS reports the retargeted loop, and a target that does not fit or a bad `retarget_floor`
// stops the start with an error located at the key.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "clip_store.hpp"
#include "config.hpp"
#include "config_test_support.hpp"
#include "daemon_harness.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/retarget.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::test {
namespace {

struct RetargetFiles {
  std::filesystem::path dir = make_temp_dir();
  motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
  motion::AsfSkeleton short_legs = motion::scale_leg_lengths(asf, 0.6, 0.6);
  motion::AmcMotion walk = motion::make_synthetic_motion(asf, motion::SynthKind::walk, 2.0, 120.0);
  RetargetFiles() {
    std::ofstream(dir / "synth.asf") << motion::write_asf(asf);
    std::ofstream(dir / "short.asf") << motion::write_asf(short_legs);
    std::ofstream(dir / "walk.amc") << motion::write_amc(walk, asf);
  }
  ~RetargetFiles() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
};

TEST(DaemonRetarget, ServesTheRetargetedMotionOnTheTargetSkeleton) {
  const RetargetFiles files;
  std::ofstream(files.dir / "mocapd.toml")
      << "[[clip]]\nname = \"walk\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n"
         "[[clip]]\nname = \"short\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n"
         "retarget = \"short.asf\"\n";
  // The same retarget in process, from the files as written (what mocapd reads).
  const motion::AsfSkeleton src = motion::read_asf_file(files.dir / "synth.asf");
  const motion::AsfSkeleton dst = motion::read_asf_file(files.dir / "short.asf");
  const motion::AmcMotion amc = motion::read_amc_file(files.dir / "walk.amc", src);
  const motion::RetargetResult expected = motion::retarget(src, amc, dst);
  const motion::Skeleton dst_skeleton(dst);
  const motion::RawClip raw(dst_skeleton, expected.motion, 120.0);

  DaemonProcess daemon(
      {"--listen", "127.0.0.1:0", "--config", (files.dir / "mocapd.toml").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  client.send(2, protocol::GetSkeleton{"short"});
  const auto reply = client.expect_reply(2);
  ASSERT_TRUE(std::holds_alternative<protocol::Skeleton>(reply.body));
  const auto& skeleton = std::get<protocol::Skeleton>(reply.body);
  ASSERT_EQ(skeleton.bones.size(), dst.bones.size());
  const auto femur = static_cast<std::size_t>(dst.find_bone("lfemur"));
  EXPECT_EQ(skeleton.bones[femur].length, dst.bones[femur].length);
  EXPECT_NEAR(skeleton.bones[femur].length, 0.6 * files.asf.bones[femur].length, 1e-9);

  // Raw dofs at frame times equal the retargeted frames; the plain clip still serves the source.
  protocol::Query query;
  query.mode = protocol::QueryMode::raw;
  query.kind = protocol::PoseKind::dof_values;
  query.times = {0.0, 0.5, 1.25};
  std::uint32_t id = 3;
  for (const char* name : {"short", "walk"}) {
    query.clip = name;
    client.send(id, query);
    const auto poses_reply = client.expect_reply(id++);
    ASSERT_TRUE(std::holds_alternative<protocol::Poses>(poses_reply.body)) << name;
    const auto& poses = std::get<protocol::Poses>(poses_reply.body);
    const motion::AmcMotion& motion = std::string(name) == "short" ? expected.motion : amc;
    ASSERT_EQ(poses.values.size(), query.times.size() * motion.channels_per_frame) << name;
    double worst = 0.0, moved = 0.0;
    for (std::size_t t = 0; t < query.times.size(); ++t) {
      const auto frame = static_cast<std::size_t>(query.times[t] * 120.0 + 0.5);
      for (std::size_t c = 0; c < motion.channels_per_frame; ++c) {
        const double served = poses.values[t * motion.channels_per_frame + c];
        worst = std::max(worst, std::abs(served - motion.frame(frame)[c]));
        moved = std::max(moved, std::abs(served - amc.frame(frame)[c]));
      }
    }
    EXPECT_LT(worst, 1e-4) << name;
    if (std::string(name) == "short") {
      EXPECT_GT(moved, 0.1) << "served the source motion";
    }
  }

  // CLIPS reports each clip's own loop: the retargeted clip's stride is its loop's (the
  // source's scaled by the root, test_retarget_loop.cpp), as the same clips built in process.
  const auto built =
      daemon::build_clip_set(daemon::load_config_file(files.dir / "mocapd.toml").clips);
  client.send(id, protocol::ListClips{});
  const auto clips_reply = client.expect_reply(id++);
  ASSERT_TRUE(std::holds_alternative<protocol::Clips>(clips_reply.body));
  const auto& clips = std::get<protocol::Clips>(clips_reply.body).clips;
  ASSERT_EQ(clips.size(), 2u);
  for (const protocol::ClipInfo& info : clips) {
    const auto clip = built->find(info.name);
    ASSERT_TRUE(clip && clip->loop) << info.name;
    const motion::LoopReport& report = clip->loop->report();
    EXPECT_TRUE(info.loop.has_loop) << info.name;
    EXPECT_EQ(info.loop.period_s, report.period_s) << info.name;
    EXPECT_EQ(info.loop.stride,
              (std::array<double, 3>{report.stride.x, report.stride.y, report.stride.z}))
        << info.name;
  }
  EXPECT_EQ(clips[0].loop.period_s, clips[1].loop.period_s);
  EXPECT_LT(std::abs(clips[1].loop.stride[2]), 0.8 * std::abs(clips[0].loop.stride[2]))
      << "the 60 % legs cover as much ground per cycle as the source";
}

// Raw dof values of `clip` at every frame time of a `frames`-frame clip, as mocapd serves them.
std::vector<double> served_raw_frames(Client& client, std::uint32_t id, const std::string& clip,
                                      std::size_t frames) {
  protocol::Query query;
  query.clip = clip;
  query.mode = protocol::QueryMode::raw;
  query.kind = protocol::PoseKind::dof_values;
  for (std::size_t f = 0; f < frames; ++f) query.times.push_back(static_cast<double>(f) / 120.0);
  client.send(id, query);
  const auto reply = client.expect_reply(id);
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(reply.body)) << clip;
  if (!std::holds_alternative<protocol::Poses>(reply.body)) return {};
  return std::get<protocol::Poses>(reply.body).values;
}

TEST(DaemonRetarget, FloorSettingServesTheFloorConstrainedRetarget) {
  const RetargetFiles files;
  std::ofstream(files.dir / "mocapd.toml")
      << "[[clip]]\nname = \"short\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n"
         "retarget = \"short.asf\"\n"
         "[[clip]]\nname = \"floor\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n"
         "retarget = \"short.asf\"\nretarget_floor = true\n";
  // The same retargets in process, from the files as written, as `mocap retarget [--floor]`.
  const motion::AsfSkeleton src = motion::read_asf_file(files.dir / "synth.asf");
  const motion::AsfSkeleton dst = motion::read_asf_file(files.dir / "short.asf");
  const motion::AmcMotion amc = motion::read_amc_file(files.dir / "walk.amc", src);
  motion::RetargetOptions floor_on;
  floor_on.floor_constraint = true;
  const motion::RetargetResult with_floor = motion::retarget(src, amc, dst, floor_on);
  const motion::RetargetResult without = motion::retarget(src, amc, dst);
  ASSERT_GT(with_floor.lifted_frames, 0u) << "the floor constraint changes nothing on this walk";

  DaemonProcess daemon(
      {"--listen", "127.0.0.1:0", "--config", (files.dir / "mocapd.toml").string()});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  const std::size_t frames = amc.frame_count;
  const std::vector<double> served_floor = served_raw_frames(client, 2, "floor", frames);
  const std::vector<double> served_default = served_raw_frames(client, 3, "short", frames);
  // At a frame time raw mode gives the frame itself: equal to the bit.
  EXPECT_EQ(served_floor, with_floor.motion.values);
  EXPECT_EQ(served_default, without.motion.values);
  ASSERT_EQ(served_floor.size(), served_default.size());
  double moved = 0.0;
  for (std::size_t i = 0; i < served_floor.size(); ++i)
    moved = std::max(moved, std::abs(served_floor[i] - served_default[i]));
  EXPECT_GT(moved, 0.1) << "retarget_floor = true served the motion without the floor";
}

TEST(DaemonRetarget, BadFloorSettingStopsTheStartAtTheKey) {
  // expect_startup_error puts three lines of [server] first: the clip starts on line 4.
  const std::string clip =
      "[[clip]]\nname = \"walk\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n";
  daemon::expect_startup_error("mocapd.toml", clip + "retarget_floor = true\n",
                               "8:18: clip[0].retarget_floor: needs `retarget`");
  daemon::expect_startup_error("mocapd.toml",
                               clip + "retarget = \"short.asf\"\nretarget_floor = \"on\"\n",
                               "9:18: clip[0].retarget_floor: expected a boolean, got string");
}

TEST(DaemonRetarget, BadTargetIsALocatedError) {
  const RetargetFiles files;
  motion::AsfSkeleton other = files.asf;
  other.bones[static_cast<std::size_t>(other.find_bone("ltibia"))].name = "lshin";
  std::ofstream(files.dir / "other.asf") << motion::write_asf(other);
  std::ofstream(files.dir / "mocapd.toml")
      << "[[clip]]\nname = \"walk\"\nskeleton = \"synth.asf\"\nmotion = \"walk.amc\"\n"
         "retarget = \"other.asf\"\n";
  try {
    (void)daemon::build_clip_set(daemon::load_config_file(files.dir / "mocapd.toml").clips);
    ADD_FAILURE() << "a target with other bone names was accepted";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("mocapd.toml:5:12: clip[0].retarget"), std::string::npos) << message;
    EXPECT_NE(message.find("lacks bone(s): ltibia"), std::string::npos) << message;
    EXPECT_NE(message.find("lshin"), std::string::npos) << message;
  }
  DaemonProcess daemon({"--config", (files.dir / "mocapd.toml").string()}, false);
  EXPECT_NE(daemon.wait_exit(), 0);
  for (const char* bad : {"\"\"", "3"}) {
    try {
      (void)daemon::parse_config(
          std::string("[[clip]]\nname = \"w\"\nskeleton = \"s.asf\"\nmotion = \"w.amc\"\n"
                      "retarget = ") +
              bad + "\n",
          "test.toml");
      ADD_FAILURE() << "accepted retarget = " << bad;
    } catch (const daemon::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("test.toml:5"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("clip[0].retarget"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mocap::test
