// [[osc]] blocks of the mocapd config: keys, defaults, the reference config's block, located
// errors found while parsing, and those mocapd finds at startup once the clips are loaded
// (clip, bones, host lookup, an unreachable target), which stop it with exit status 2.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config.hpp"
#include "config_test_support.hpp"
#include "osc_config.hpp"

namespace mocap::daemon {
namespace {

// The block's error, or "(no error)"; without OSC in the build every block is refused.
std::string osc_error(const std::string& keys) { return error_of("[[osc]]\n" + keys); }

OscSettings osc_of(const std::string& keys) {
  const ServerConfig config = parse_config("[[osc]]\n" + keys, "test.toml");
  EXPECT_EQ(config.osc.size(), 1u);
  return config.osc.empty() ? OscSettings{} : config.osc.front();
}

class OscConfig : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!osc_built_in()) {
      // The one thing such a build must do: refuse the block, saying why.
      EXPECT_NE(osc_error("target = \"127.0.0.1:9000\"\n").find("built without OSC output"),
                std::string::npos);
      GTEST_SKIP() << "this build has no OSC output (MOCAP_WITH_OSC=OFF)";
    }
  }
};

TEST_F(OscConfig, DefaultsAndEveryKey) {
  const OscSettings defaults = osc_of("target = \"127.0.0.1:9000\"\n");
  EXPECT_EQ(defaults.target, "127.0.0.1:9000");
  EXPECT_EQ(defaults.protocol, "udp");
  EXPECT_EQ(defaults.clip, "");
  EXPECT_EQ(defaults.mode, "raw");
  EXPECT_EQ(defaults.rate_hz, 60.0);
  EXPECT_EQ(defaults.speed, 1.0);
  EXPECT_TRUE(defaults.repeat);
  EXPECT_EQ(defaults.start_time, 0.0);
  EXPECT_TRUE(defaults.bones.empty());
  EXPECT_EQ(defaults.kind, "world_transforms");
  EXPECT_EQ(defaults.prefix, "mocap");
  EXPECT_EQ(defaults.origin, "test.toml:1:1");
  EXPECT_EQ(defaults.clip_origin, "test.toml:1:1: osc[0].clip");

  const OscSettings every = osc_of(
      "target = \"[::1]:7000\"\nprotocol = \"tcp\"\nclip = \"run\"\nmode = \"loop\"\n"
      "rate_hz = 120\nspeed = 0.5\nrepeat = false\nstart_time = 1.5\n"
      "bones = [\"root\", \"lfemur\"]\nkind = \"dof_values\"\nprefix = \"show/dancer\"\n");
  EXPECT_EQ(every.target, "[::1]:7000");
  EXPECT_EQ(every.protocol, "tcp");
  EXPECT_EQ(every.clip, "run");
  EXPECT_EQ(every.clip_origin, "test.toml:4:8: osc[0].clip");
  EXPECT_EQ(every.mode, "loop");
  EXPECT_EQ(every.rate_hz, 120.0);
  EXPECT_EQ(every.speed, 0.5);
  EXPECT_FALSE(every.repeat);
  EXPECT_EQ(every.start_time, 1.5);
  EXPECT_EQ(every.bones, (std::vector<std::string>{"root", "lfemur"}));
  EXPECT_EQ(every.kind, "dof_values");
  EXPECT_EQ(every.prefix, "show/dancer");

  const ServerConfig two = parse_config(
      "[[osc]]\ntarget = \"127.0.0.1:1\"\n[[osc]]\ntarget = \"127.0.0.1:2\"\n", "test.toml");
  ASSERT_EQ(two.osc.size(), 2u);
  EXPECT_EQ(two.osc[1].target, "127.0.0.1:2");
  EXPECT_TRUE(parse_config("", "test.toml").osc.empty()) << "off unless configured";
}

TEST_F(OscConfig, BadTargetsAreLocated) {
  EXPECT_EQ(osc_error("rate_hz = 30\n"),
            "test.toml:1:1: osc[0].target: missing (every [[osc]] needs a target, e.g. "
            "\"127.0.0.1:9000\")");
  EXPECT_NE(osc_error("target = \"127.0.0.1:99999\"\n")
                .find("test.toml:2:10: osc[0].target: "
                      "\"127.0.0.1:99999\": "),
            std::string::npos);
  EXPECT_NE(osc_error("target = \"127.0.0.1:0\"\n").find("test.toml:2:10: osc[0].target: "),
            std::string::npos);
  EXPECT_NE(osc_error("target = \"localhost\"\n")
                .find("test.toml:2:10: osc[0].target: "
                      "\"localhost\": "),
            std::string::npos);
  EXPECT_NE(osc_error("target = \"unix:/tmp/osc.sock\"\n").find("not a Unix socket"),
            std::string::npos);
  EXPECT_EQ(osc_error("target = 9000\n"),
            "test.toml:2:10: osc[0].target: expected a string, got integer");
  EXPECT_EQ(osc_error("target = \"127.0.0.1:9000\"\nprotocol = \"sctp\"\n"),
            "test.toml:3:12: osc[0].protocol: must be one of udp, tcp; got \"sctp\"");
}

TEST_F(OscConfig, RangesChoicesAndUnknownKeysAreLocated) {
  const std::string target = "target = \"127.0.0.1:9000\"\n";
  EXPECT_EQ(osc_error(target + "rate_hz = 0\n"),
            "test.toml:3:11: osc[0].rate_hz: must be in 1..2000 Hz, got 0");
  EXPECT_EQ(osc_error(target + "rate_hz = 2000.5\n"),
            "test.toml:3:11: osc[0].rate_hz: must be in 1..2000 Hz, got 2000.5");
  EXPECT_EQ(osc_error(target + "rate_hz = \"fast\"\n"),
            "test.toml:3:11: osc[0].rate_hz: expected a number, got string");
  EXPECT_EQ(osc_error(target + "mode = \"spline\"\n"),
            "test.toml:3:8: osc[0].mode: must be one of raw, fit, loop; got \"spline\"");
  EXPECT_EQ(osc_error(target + "kind = \"world_tips\"\n"),
            "test.toml:3:8: osc[0].kind: must be one of world_transforms, dof_values; got "
            "\"world_tips\"");
  EXPECT_EQ(osc_error(target + "speed = 0\n"),
            "test.toml:3:9: osc[0].speed: must be in (0, 100], got 0");
  EXPECT_EQ(osc_error(target + "start_time = -1\n"),
            "test.toml:3:14: osc[0].start_time: must be >= 0, got -1");
  EXPECT_EQ(osc_error(target + "bones = [\"root\", \"root\"]\n"),
            "test.toml:3:18: osc[0].bones[1]: bone \"root\" listed twice");
  EXPECT_EQ(osc_error(target + "rate = 120\n"), "test.toml:3:8: osc[0].rate: unknown key");
  EXPECT_NE(osc_error(target + "prefix = \"/mocap\"\n")
                .find("test.toml:3:10: osc[0].prefix: \"/mocap\": part \"\" is empty"),
            std::string::npos);
  EXPECT_NE(osc_error(target + "prefix = \"my show\"\n").find("(space or control)"),
            std::string::npos);
  EXPECT_NE(osc_error(target + "prefix = \"a*\"\n").find("holds '*'"), std::string::npos);
  EXPECT_EQ(error_of("[osc]\ntarget = \"127.0.0.1:9000\"\n"),
            "test.toml:1:1: osc: expected an array of tables ([[osc]] sections)");
}

// The reference config documents [[osc]] as a commented-out block ("# key = value  # why"):
// uncommented it must parse and give every default (only `target` has none).
TEST_F(OscConfig, ReferenceListsEveryOscKeyAtItsDefault) {
  const std::string block = reference_block("osc");
  ASSERT_FALSE(block.empty());
  const ServerConfig parsed = parse_config(block, "reference [[osc]]");
  ASSERT_EQ(parsed.osc.size(), 1u);
  const OscSettings& reference = parsed.osc.front();
  const OscSettings defaults;
  EXPECT_EQ(reference.protocol, defaults.protocol);
  EXPECT_EQ(reference.clip, defaults.clip);
  EXPECT_EQ(reference.mode, defaults.mode);
  EXPECT_EQ(reference.rate_hz, defaults.rate_hz);
  EXPECT_EQ(reference.speed, defaults.speed);
  EXPECT_EQ(reference.repeat, defaults.repeat);
  EXPECT_EQ(reference.start_time, defaults.start_time);
  EXPECT_EQ(reference.bones, defaults.bones);
  EXPECT_EQ(reference.kind, defaults.kind);
  EXPECT_EQ(reference.prefix, defaults.prefix);
  for (const char* key : {"target", "protocol", "clip", "mode", "rate_hz", "speed", "repeat",
                          "start_time", "bones", "kind", "prefix"})
    EXPECT_NE(block.find(std::string("\n") + key + " = "), std::string::npos)
        << "the reference [[osc]] block lacks " << key;
}

// What mocapd says, and its exit status, for a config whose [[osc]] block is wrong in a way
// An [[osc]] block with these keys, wrong in a way only the loaded clips or the network show:
// mocapd refuses it.
void expect_startup_error(const std::string& osc_keys, const std::string& expected) {
  daemon::expect_startup_error("osc.toml", "[[osc]]\n" + osc_keys, expected);
}

TEST_F(OscConfig, StartupRefusesUnknownClipBoneHostAndUnreachableTarget) {
  // [[osc]] is on line 4 of the file, its keys from line 5 on.
  expect_startup_error("target = \"127.0.0.1:9000\"\nclip = \"run\"\n",
                       "6:8: osc[0].clip: no clip named \"run\" (served: \"demo\")");
  expect_startup_error("target = \"127.0.0.1:9000\"\nbones = [\"root\", \"tail\"]\n",
                       "6:9: osc[0].bones[1]: clip \"demo\" has no bone named \"tail\"");
  expect_startup_error(
      "target = \"127.0.0.1:9000\"\nkind = \"dof_values\"\n"
      "bones = [\"lhipjoint\"]\n",
      "7:9: osc[0].bones[0]: bone \"lhipjoint\" of clip \"demo\" has no dofs");
  expect_startup_error("target = \"no-such-host.invalid:9000\"\n",
                       "5:10: osc[0].target: cannot resolve host \"no-such-host.invalid\": ");
  // Linux refuses to connect a UDP socket to the broadcast address without SO_BROADCAST.
  expect_startup_error("target = \"255.255.255.255:9000\"\n",
                       "5:10: osc[0].target: bundles cannot be sent to \"255.255.255.255:9000\": ");
}

}  // namespace
}  // namespace mocap::daemon
