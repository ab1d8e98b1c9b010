// The rig command log's one line format (mocap/rig/command_log.hpp): every kind written and read
// back unchanged, names that would split a word or a line kept whole, and located errors for
// lines that do not follow it.

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/rig/command_log.hpp"

namespace mocap::rig::command_log {
namespace {

Line round_trip(const Line& line) {
  const std::string text = format(line);
  EXPECT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(text.find('\n'), text.size() - 1) << "one line: " << text;
  return parse(text);
}

void expect_same(const Line& a, const Line& b) {
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.words, b.words);
  EXPECT_EQ(a.count, b.count);
  EXPECT_EQ(std::isnan(a.t), std::isnan(b.t));
  if (!std::isnan(a.t)) {
    EXPECT_EQ(a.t, b.t);
  }
  EXPECT_EQ(a.number, b.number);
  ASSERT_EQ(a.values.size(), b.values.size());
  for (std::size_t i = 0; i < a.values.size(); ++i) {
    if (std::isnan(a.values[i])) {
      EXPECT_TRUE(std::isnan(b.values[i])) << i;
    } else {
      EXPECT_EQ(a.values[i], b.values[i]) << i;  // %.17g round-trips exactly
    }
  }
}

TEST(CommandLog, EveryKindRoundTrips) {
  EnvelopeOutput motion;
  motion.command = CommandKind::motion;
  motion.setpoints = {{1.0 / 3.0, -2.5e-7}, {29.999999999999996, 0.0}};
  const std::vector<std::optional<double>> arm_positions{0.1, std::nullopt, -7.25};
  const std::vector<double> pose_values{12.5, -0.1, 1e-300};
  const std::vector<Line> lines{
      rig_line("test-legs", 2, 200.0),
      channels_line({"lfemur.rx", "ltibia.rx"}),
      clip_line("run", "fit"),
      pose_line(0.125, 1.0 / 7.0, pose_values),
      tick_line(0.125, motion, 0.005),
      tick_line(0.13, EnvelopeOutput{}, 0.005),
      arm_line(0.0, arm_positions),
      event_line(Kind::envelope_disarm, 1.5),
      event_line(Kind::envelope_estop, 1.5),
      event_line(Kind::envelope_reset, 1.5),
      event_line(Kind::poses_stopped, 2.0),
      event_line(Kind::lost, 2.0),
      event_line(Kind::reconnected, 2.5),
      state_line(3.0, EnvelopeState::watchdog_stopping),
      client_lost_line(3.25, 17, "stop"),
  };
  for (const Line& line : lines) {
    SCOPED_TRACE(format(line));
    expect_same(line, round_trip(line));
  }
  EXPECT_EQ(format(lines[0]), "rig test-legs 2 200\n");
  EXPECT_EQ(format(lines[4]),
            "tick 0.125 motion 0.0050000000000000001 0.33333333333333331 "
            "-2.4999999999999999e-07 29.999999999999996 0\n");
  EXPECT_EQ(format(lines[6]), "envelope-arm 0 0.10000000000000001 nan -7.25\n");
  EXPECT_EQ(format(lines[14]), "client-lost 3.25 17 stop\n");
  EXPECT_EQ(tick_positions(parse(format(lines[4]))),
            (std::vector<double>{1.0 / 3.0, 29.999999999999996}));
}

TEST(CommandLog, NamesStayOneWordOnOneLine) {
  const Line clip = clip_line("my run\n%50 done", "raw");
  const std::string text = format(clip);
  EXPECT_EQ(text, "clip my%20run%0A%2550%20done raw\n");
  expect_same(clip, parse(text));
  const Line empty = channels_line({"", "a.rx"});
  EXPECT_EQ(format(empty), "channels %00 a.rx\n");
  expect_same(empty, parse(format(empty)));
}

TEST(CommandLog, MalformedLinesAreRefusedWithTheReason) {
  const auto error_of = [](const std::string& text) {
    try {
      parse(text);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    ADD_FAILURE() << "accepted: " << text;
    return std::string();
  };
  EXPECT_NE(error_of("").find("empty line"), std::string::npos);
  EXPECT_NE(error_of("teleport 1.0").find("unknown line kind 'teleport'"), std::string::npos);
  EXPECT_NE(error_of("tick 0.5 motion").find("tick line lacks its number"), std::string::npos);
  EXPECT_NE(error_of("tick 0.5 motion 0.005 1.0").find("position, velocity pairs"),
            std::string::npos);
  EXPECT_NE(error_of("pose 0.5 0.25 1.0 x").find("pose line: 'x' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of("state 1.0").find("state line lacks its name"), std::string::npos);
  EXPECT_NE(error_of("lost 1.0 2.0").find("trailing words"), std::string::npos);
  EXPECT_NE(error_of("clip a%2").find("bad %XX escape"), std::string::npos);
  EXPECT_NE(error_of("client-lost 1.0 -3 stop").find("'-3' is not a count"), std::string::npos);
  EXPECT_THROW(event_line(Kind::tick, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::rig::command_log
