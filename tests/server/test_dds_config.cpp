// [[dds]] blocks of the mocapd config: keys, defaults, the reference config's block, located
// errors found while parsing, and those mocapd finds at startup once the clips are loaded
// (clip, loop, interface, frames, topics shared by two blocks), which stop it with exit
// status 2.

#include <gtest/gtest.h>

#include <string>

#include "config.hpp"
#include "config_test_support.hpp"
#include "dds_config.hpp"

namespace mocap::daemon {
namespace {

std::string dds_error(const std::string& keys) { return error_of("[[dds]]\n" + keys); }

DdsSettings dds_of(const std::string& keys) {
  const ServerConfig config = parse_config("[[dds]]\n" + keys, "test.toml");
  EXPECT_EQ(config.dds.size(), 1u);
  return config.dds.empty() ? DdsSettings{} : config.dds.front();
}

class DdsConfig : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!dds_built_in()) {
      // The one thing such a build must do: refuse the block, saying why.
      EXPECT_NE(dds_error("").find("built without DDS output (CMake option MOCAP_WITH_DDS"),
                std::string::npos);
      GTEST_SKIP() << "this build has no DDS output (MOCAP_WITH_DDS=OFF)";
    }
  }
};

TEST_F(DdsConfig, DefaultsAndEveryKey) {
  const DdsSettings defaults = dds_of("");
  EXPECT_EQ(defaults.clip, "");
  EXPECT_EQ(defaults.mode, "raw");
  EXPECT_EQ(defaults.rate_hz, 60.0);
  EXPECT_EQ(defaults.speed, 1.0);
  EXPECT_TRUE(defaults.repeat);
  EXPECT_EQ(defaults.start_time, 0.0);
  EXPECT_EQ(defaults.domain_id, 0u);
  EXPECT_EQ(defaults.ros_namespace, "");
  EXPECT_EQ(defaults.world_frame, "world");
  EXPECT_EQ(defaults.frame_id, "");
  EXPECT_EQ(defaults.frame_prefix, "");
  EXPECT_EQ(defaults.tf, "bones");
  EXPECT_EQ(defaults.interface, "");
  EXPECT_EQ(defaults.origin, "test.toml:1:1");
  EXPECT_EQ(defaults.clip_origin, "test.toml:1:1: dds[0].clip");
  EXPECT_EQ(defaults.interface_origin, "test.toml:1:1: dds[0].interface");

  const DdsSettings every = dds_of(
      "clip = \"run\"\nmode = \"loop\"\nrate_hz = 1000\nspeed = 0.5\nrepeat = false\n"
      "start_time = 1.5\ndomain_id = 232\nnamespace = \"lab/dancer_1\"\nworld_frame = \"map\"\n"
      "frame_id = \"base\"\nframe_prefix = \"d1/\"\ntf = \"root\"\ninterface = \"lo\"\n");
  EXPECT_EQ(every.clip, "run");
  EXPECT_EQ(every.mode, "loop");
  EXPECT_EQ(every.rate_hz, 1000.0);
  EXPECT_EQ(every.speed, 0.5);
  EXPECT_FALSE(every.repeat);
  EXPECT_EQ(every.start_time, 1.5);
  EXPECT_EQ(every.domain_id, 232u);
  EXPECT_EQ(every.ros_namespace, "lab/dancer_1");
  EXPECT_EQ(every.world_frame, "map");
  EXPECT_EQ(every.frame_id, "base");
  EXPECT_EQ(every.frame_prefix, "d1/");
  EXPECT_EQ(every.tf, "root");
  EXPECT_EQ(every.interface, "lo");
  EXPECT_EQ(every.clip_origin, "test.toml:2:8: dds[0].clip");
  EXPECT_EQ(every.interface_origin, "test.toml:14:13: dds[0].interface");

  const ServerConfig two = parse_config("[[dds]]\n[[dds]]\ndomain_id = 3\n", "test.toml");
  ASSERT_EQ(two.dds.size(), 2u);
  EXPECT_EQ(two.dds[1].domain_id, 3u);
  EXPECT_EQ(two.dds[1].origin, "test.toml:2:1");
}

TEST_F(DdsConfig, RangesChoicesAndUnknownKeysAreLocated) {
  EXPECT_EQ(dds_error("rate_hz = 0\n"),
            "test.toml:2:11: dds[0].rate_hz: must be in (0, 1000] Hz, got 0");
  EXPECT_EQ(dds_error("rate_hz = -5\n"),
            "test.toml:2:11: dds[0].rate_hz: must be in (0, 1000] Hz, got -5");
  EXPECT_EQ(dds_error("rate_hz = 1000.5\n"),
            "test.toml:2:11: dds[0].rate_hz: must be in (0, 1000] Hz, got 1000.5");
  EXPECT_EQ(dds_error("domain_id = 233\n"),
            "test.toml:2:13: dds[0].domain_id: must be in 0..232, got 233");
  EXPECT_EQ(dds_error("domain_id = -1\n"),
            "test.toml:2:13: dds[0].domain_id: must be in 0..232, got -1");
  EXPECT_NE(
      dds_error("domain_id = 1.5\n").find("test.toml:2:13: dds[0].domain_id: expected an integer"),
      std::string::npos);
  EXPECT_NE(dds_error("mode = \"walk\"\n").find("test.toml:2:8: dds[0].mode: "), std::string::npos);
  EXPECT_NE(dds_error("tf = \"all\"\n").find("test.toml:2:6: dds[0].tf: "), std::string::npos);
  EXPECT_EQ(dds_error("speed = 0\n"), "test.toml:2:9: dds[0].speed: must be in (0, 100], got 0");
  EXPECT_EQ(dds_error("start_time = -1\n"),
            "test.toml:2:14: dds[0].start_time: must be >= 0, got -1");
  EXPECT_EQ(dds_error("repeat = 1\n"),
            "test.toml:2:10: dds[0].repeat: expected a boolean, got integer");
  EXPECT_EQ(dds_error("rate = 120\n"), "test.toml:2:8: dds[0].rate: unknown key");
  EXPECT_NE(dds_error("namespace = \"/robot\"\n")
                .find("test.toml:2:13: dds[0].namespace: \"/robot\" has an empty part"),
            std::string::npos);
  EXPECT_NE(dds_error("namespace = \"1robot\"\n").find("does not start with a letter or '_'"),
            std::string::npos);
  EXPECT_NE(dds_error("namespace = \"my robot\"\n").find("a byte outside [A-Za-z0-9_]"),
            std::string::npos);
  EXPECT_EQ(dds_error("world_frame = \"\"\n"),
            "test.toml:2:15: dds[0].world_frame: must not be empty");
  EXPECT_NE(dds_error("world_frame = \"/world\"\n")
                .find("test.toml:2:15: dds[0].world_frame: \"/world\": tf2 frame ids do not start"),
            std::string::npos);
  EXPECT_NE(dds_error("frame_prefix = \"a b/\"\n").find("(space or control)"), std::string::npos);
  EXPECT_EQ(error_of("[dds]\n"),
            "test.toml:1:1: dds: expected an array of tables ([[dds]] sections)");
  std::string seventeen;
  for (int i = 0; i < 17; ++i) seventeen += "[[dds]]\n";
  EXPECT_EQ(error_of(seventeen), "test.toml:17:1: dds[16]: at most 16 [[dds]] blocks are served");
}

// The reference config documents [[dds]] as a commented-out block ("# key = value  # why"):
// uncommented it must parse and give every default.
TEST_F(DdsConfig, ReferenceListsEveryDdsKeyAtItsDefault) {
  const std::string block = reference_block("dds");
  ASSERT_FALSE(block.empty());
  const ServerConfig parsed = parse_config(block, "reference [[dds]]");
  ASSERT_EQ(parsed.dds.size(), 1u);
  const DdsSettings& reference = parsed.dds.front();
  const DdsSettings defaults;
  EXPECT_EQ(reference.clip, defaults.clip);
  EXPECT_EQ(reference.mode, defaults.mode);
  EXPECT_EQ(reference.rate_hz, defaults.rate_hz);
  EXPECT_EQ(reference.speed, defaults.speed);
  EXPECT_EQ(reference.repeat, defaults.repeat);
  EXPECT_EQ(reference.start_time, defaults.start_time);
  EXPECT_EQ(reference.domain_id, defaults.domain_id);
  EXPECT_EQ(reference.ros_namespace, defaults.ros_namespace);
  EXPECT_EQ(reference.world_frame, defaults.world_frame);
  EXPECT_EQ(reference.frame_id, defaults.frame_id);
  EXPECT_EQ(reference.frame_prefix, defaults.frame_prefix);
  EXPECT_EQ(reference.tf, defaults.tf);
  EXPECT_EQ(reference.interface, defaults.interface);
  for (const char* key :
       {"clip", "mode", "rate_hz", "speed", "repeat", "start_time", "domain_id", "namespace",
        "world_frame", "frame_id", "frame_prefix", "tf", "interface"})
    EXPECT_NE(block.find(std::string("\n") + key + " = "), std::string::npos)
        << "the reference [[dds]] block lacks " << key;
}

// mocapd's output and exit status for a config with these [[dds]] blocks, wrong in a way only
// [[dds]] blocks wrong in a way only the loaded clips or the host show: mocapd refuses them.
void expect_startup_error(const std::string& dds_blocks, const std::string& expected) {
  daemon::expect_startup_error("dds.toml", dds_blocks, expected);
}

TEST_F(DdsConfig, StartupRefusesUnknownClipInterfaceFrameAndSharedTopic) {
  // [[dds]] is on line 4 of the file, its keys from line 5 on.
  expect_startup_error("[[dds]]\nclip = \"run\"\n",
                       "5:8: dds[0].clip: no clip named \"run\" (served: \"demo\")");
  expect_startup_error("[[dds]]\ninterface = \"nosuchif0\"\n",
                       "5:13: dds[0].interface: this host has no network interface \"nosuchif0\"");
  expect_startup_error("[[dds]]\nworld_frame = \"lfemur\"\n",
                       "5:15: dds[0].world_frame: \"lfemur\" is also the frame of bone \"lfemur\"");
  expect_startup_error(
      "[[dds]]\n[[dds]]\nrate_hz = 30\n",
      "5:1: dds[1].namespace: dds[0] already publishes rt/joint_states on domain 0");
  expect_startup_error("[[dds]]\ninterface = \"lo\"\n[[dds]]\nnamespace = \"b\"\n",
                       "6:1: dds[1].interface: \"\" differs from the interface \"lo\"");
}

}  // namespace
}  // namespace mocap::daemon
