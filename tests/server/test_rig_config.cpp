// The [rig] section of the mocapd config: the deadman and command-log keys, their ranges, and
// the reference config's [rig] block, which must list every key at its default.

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "config.hpp"
#include "config_test_support.hpp"

namespace mocap::daemon {
namespace {

RigSettings rig_of(const std::string& keys) {
  const ServerConfig config = parse_config("[rig]\nfile = \"r.toml\"\n" + keys, "test.toml");
  EXPECT_TRUE(config.rig.has_value());
  return config.rig.value_or(RigSettings{});
}

TEST(RigConfig, DeadmanAndCommandLogKeys) {
  const RigSettings defaults = rig_of("");
  EXPECT_EQ(defaults.on_client_lost, "stop");
  EXPECT_EQ(defaults.command_log_flush_ms, 100);
  for (const std::string policy : {"stop", "hold", "continue"})
    EXPECT_EQ(rig_of("on_client_lost = \"" + policy + "\"\n").on_client_lost, policy);
  EXPECT_EQ(rig_of("command_log_flush_ms = 1\n").command_log_flush_ms, 1);
  EXPECT_EQ(rig_of("command_log_flush_ms = 10000\n").command_log_flush_ms, 10000);

  EXPECT_EQ(error_of("[rig]\nfile = \"r.toml\"\non_client_lost = \"panic\"\n"),
            "test.toml:3:18: rig.on_client_lost: must be one of stop, hold, continue; got "
            "\"panic\"");
  EXPECT_EQ(error_of("[rig]\nfile = \"r.toml\"\ncommand_log_flush_ms = 0\n"),
            "test.toml:3:24: rig.command_log_flush_ms: must be in 1..10000, got 0");
  EXPECT_EQ(error_of("[rig]\nfile = \"r.toml\"\ncommand_log_flush_ms = 10001\n"),
            "test.toml:3:24: rig.command_log_flush_ms: must be in 1..10000, got 10001");
}

// The reference config documents [rig] as a commented-out block ("# key = value  # why"):
// uncommented, it must parse and give every default (only `file` has none).
TEST(RigConfig, ReferenceListsEveryRigKeyAtItsDefault) {
  std::istringstream in(reference_config_text());
  std::string block;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "# [rig]") {
      inside = true;
      block = "[rig]\n";
      continue;
    }
    if (!inside) continue;
    if (!line.starts_with("# ")) break;
    block += line.substr(2) + "\n";
  }
  ASSERT_TRUE(inside) << "no \"# [rig]\" block";
  const RigSettings reference = parse_config(block, "reference [rig]").rig.value();
  const RigSettings defaults;
  EXPECT_EQ(reference.interface, defaults.interface);
  EXPECT_EQ(reference.backend, defaults.backend);
  EXPECT_EQ(reference.clip, defaults.clip);
  EXPECT_EQ(reference.mode, defaults.mode);
  EXPECT_EQ(reference.speed, defaults.speed);
  EXPECT_EQ(reference.loop, defaults.loop);
  EXPECT_EQ(reference.start_time, defaults.start_time);
  EXPECT_EQ(reference.armed_on_start, defaults.armed_on_start);
  EXPECT_EQ(reference.play_on_start, defaults.play_on_start);
  EXPECT_EQ(reference.estop_signal, defaults.estop_signal);
  EXPECT_EQ(reference.command_log, defaults.command_log);
  EXPECT_EQ(reference.command_log_flush_ms, defaults.command_log_flush_ms);
  EXPECT_EQ(reference.realtime_priority, defaults.realtime_priority);
  EXPECT_EQ(reference.on_client_lost, defaults.on_client_lost);
  for (const char* key : {"interface", "backend", "clip", "mode", "speed", "loop", "start_time",
                          "armed_on_start", "play_on_start", "estop_signal", "command_log",
                          "command_log_flush_ms", "realtime_priority", "on_client_lost"})
    EXPECT_NE(block.find(std::string("\n") + key + " = "), std::string::npos)
        << "the reference [rig] block lacks " << key;
}

}  // namespace
}  // namespace mocap::daemon
