// mocapd serving a retargeted clip (key `retarget`): GET_SKELETON returns the target skeleton,
// poses equal the in-process retarget, and a target that does not fit stops the start with an
// error located at the key.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "clip_store.hpp"
#include "config.hpp"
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
