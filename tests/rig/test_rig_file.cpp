#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "mocap/rig/channel_mapping.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/rig_validation.hpp"
#include "rig_test_helpers.hpp"

namespace mocap::rig {
namespace {

const char* kMinimal = R"([rig]
name = "mini"
update_rate_hz = 100.0
watchdog_periods = 5
watchdog_action = "home"

[transports.sim]
kind = "sim"

[[actuators]]
name = "joint"
source = "lfemur.rx"
transport = "sim"
address = 0
protocol = "sim"
units = "deg"
min_position = -10.0
max_position = 10.0
max_velocity = 50.0
max_acceleration = 500.0
home_position = 0.0
)";

// Replaces the first occurrence of `from` in the minimal rig.
std::string minimal_with(const std::string& from, const std::string& to) {
  std::string text = kMinimal;
  auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

RigFileError parse_error(const std::string& text) {
  try {
    parse_rig(text, "test.toml");
  } catch (const RigFileError& error) {
    return error;
  }
  ADD_FAILURE() << "expected a RigFileError for:\n" << text;
  return RigFileError("", 0, 0, "", "");
}

TEST(RigFile, ParsesMinimalRig) {
  RigConfig rig = parse_rig(kMinimal, "mini.toml");
  EXPECT_EQ(rig.name, "mini");
  EXPECT_DOUBLE_EQ(rig.update_rate_hz, 100.0);
  EXPECT_EQ(rig.watchdog_periods, 5);
  EXPECT_EQ(rig.watchdog_action, WatchdogAction::home);
  EXPECT_DOUBLE_EQ(rig.watchdog_timeout_s(), 0.05);
  ASSERT_EQ(rig.actuators.size(), 1u);
  const ActuatorConfig& joint = rig.actuators[0];
  EXPECT_EQ(joint.name, "joint");
  ASSERT_EQ(joint.source.size(), 1u);
  EXPECT_EQ(joint.source[0].channel, "lfemur.rx");
  EXPECT_DOUBLE_EQ(joint.source[0].weight, 1.0);
  EXPECT_EQ(joint.protocol, Protocol::sim);
  EXPECT_DOUBLE_EQ(joint.scale, 1.0);
  EXPECT_FALSE(joint.invert);
}

TEST(RigFile, ParsesEveryProtocolAndLinearCombination) {
  RigConfig rig = parse_rig(test::all_protocols_rig_toml(), "all.toml");
  ASSERT_EQ(rig.actuators.size(), 6u);
  const ActuatorConfig& mit = rig.actuators[1];
  EXPECT_EQ(mit.protocol, Protocol::mit);
  ASSERT_EQ(mit.source.size(), 2u);
  EXPECT_TRUE(mit.invert);
  EXPECT_EQ(rig.mit_model_of(mit).velocity_max, 50.0);
  EXPECT_EQ(rig.transport_of(rig.actuators[3]).hid_layout.byte_order, ByteOrder::big);
  EXPECT_EQ(rig.transport_of(rig.actuators[4]).product_id, 0x0089);
  EXPECT_EQ(rig.transport_of(rig.actuators[2]).cia402.rpdo_cob_id_base, 0x200);
}

TEST(RigFile, ShippedExampleRigsAllLoad) {
  const std::filesystem::path dir = MOCAP_RIG_CONFIG_DIR;
  for (const char* name : {"odrive-can.toml", "mit-can.toml", "canopen-cia402.toml",
                           "hid-servo-board.toml", "maestro-usb.toml", "sim.toml"}) {
    SCOPED_TRACE(name);
    RigConfig rig = load_rig_file(dir / name);
    EXPECT_FALSE(rig.actuators.empty());
    EXPECT_NO_THROW(validate_rig(rig));
  }
}

TEST(RigFile, ErrorsNameFileLineColumnAndKey) {
  RigFileError error = parse_error(minimal_with("max_position = 10.0", "max_position = -20.0"));
  EXPECT_EQ(error.file(), "test.toml");
  EXPECT_EQ(error.line(), 18);
  EXPECT_EQ(error.column(), 16);
  EXPECT_EQ(error.key(), "actuators[0].max_position");
  EXPECT_NE(std::string(error.what()).find("test.toml:18:16: 'actuators[0].max_position'"),
            std::string::npos)
      << error.what();
}

TEST(RigFile, RejectsBadValues) {
  struct Case {
    const char* from;
    const char* to;
    const char* key;
    const char* message_part;
  };
  const Case cases[] = {
      {"home_position = 0.0", "home_position = 11.0", "actuators[0].home_position", "within"},
      {"update_rate_hz = 100.0", "update_rate_hz = -1.0", "rig.update_rate_hz", "> 0"},
      {"max_velocity = 50.0", "max_velocity = 0", "actuators[0].max_velocity", "> 0"},
      {"max_acceleration = 500.0", "max_acceleration = nan", "actuators[0].max_acceleration",
       "finite"},
      {"min_position = -10.0", "min_position = -inf", "actuators[0].min_position", "finite"},
      {"protocol = \"sim\"", "protocol = \"ethercat\"", "actuators[0].protocol", "unknown value"},
      {"units = \"deg\"", "units = \"furlongs\"", "actuators[0].units", "unknown value"},
      {"watchdog_action = \"home\"", "watchdog_action = \"panic\"", "rig.watchdog_action",
       "unknown value"},
      {"watchdog_periods = 5", "watchdog_periods = 0", "rig.watchdog_periods", "must be in"},
      {"transport = \"sim\"", "transport = \"nowhere\"", "actuators[0].transport",
       "unknown transport"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.to);
    RigFileError error = parse_error(minimal_with(c.from, c.to));
    EXPECT_EQ(error.key(), c.key);
    EXPECT_NE(error.message().find(c.message_part), std::string::npos) << error.what();
    EXPECT_GT(error.line(), 0) << error.what();
  }
}

// Rates and periods outside the documented ranges (docs/rig-safety.md, "Rates and periods") are
// refused, located at their key: 1e-300 Hz made the rig thread sleep forever and the sim servo
// loop forever, 1e9 Hz burnt a core.
TEST(RigFile, RejectsRatesAndPeriodsOutsideTheirRanges) {
  struct Case {
    const char* from;
    const char* to;
    const char* key;
    const char* message_part;
    int line;
  };
  const Case cases[] = {
      {"update_rate_hz = 100.0", "update_rate_hz = 1e-300", "rig.update_rate_hz",
       "must be in [10, 2000] Hz", 3},
      {"update_rate_hz = 100.0", "update_rate_hz = 1e9", "rig.update_rate_hz",
       "must be in [10, 2000] Hz", 3},
      {"update_rate_hz = 100.0", "update_rate_hz = 9.99", "rig.update_rate_hz", "got 9.99", 3},
      {"update_rate_hz = 100.0", "update_rate_hz = 2000.5", "rig.update_rate_hz", "got 2000.5", 3},
      // 1001 periods at 100 Hz: a 10.01 s watchdog.
      {"watchdog_periods = 5", "watchdog_periods = 1001", "rig.watchdog_periods",
       "must be at most 10 s", 4},
      {"home_position = 0.0", "home_position = 0.0\nsim = { time_constant_s = 10.5 }",
       "actuators[0].sim.time_constant_s", "must be in [0, 10] s", 22},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.to);
    RigFileError error = parse_error(minimal_with(c.from, c.to));
    EXPECT_EQ(error.key(), c.key);
    EXPECT_NE(error.message().find(c.message_part), std::string::npos) << error.what();
    EXPECT_EQ(error.line(), c.line) << error.what();
  }
  // The bounds themselves are accepted.
  EXPECT_NO_THROW(parse_rig(minimal_with("update_rate_hz = 100.0", "update_rate_hz = 10"), "a"));
  EXPECT_NO_THROW(
      parse_rig(minimal_with("update_rate_hz = 100.0", "update_rate_hz = 2000.0"), "b"));
  EXPECT_NO_THROW(parse_rig(minimal_with("watchdog_periods = 5", "watchdog_periods = 1000"), "c"));

  // A config built in code gets the same checks.
  RigConfig rig = parse_rig(kMinimal, "mini.toml");
  for (const double rate : {0.0, 1e-300, 9.0, 2001.0, 1e9, double{NAN}, double{INFINITY}}) {
    SCOPED_TRACE(rate);
    rig.update_rate_hz = rate;
    const auto problem = find_rig_problem(rig);
    ASSERT_TRUE(problem.has_value());
    EXPECT_EQ(problem->key, "rig.update_rate_hz");
    EXPECT_THROW(validate_rig(rig), std::invalid_argument);
  }
  rig.update_rate_hz = 100.0;
  rig.actuators[0].sim.time_constant_s = NAN;
  EXPECT_EQ(find_rig_problem(rig).value_or(RigProblem{}).key, "sim.time_constant_s");
}

TEST(RigFile, RejectsMissingAndUnknownKeys) {
  RigFileError missing = parse_error(minimal_with("home_position = 0.0\n", ""));
  EXPECT_EQ(missing.key(), "actuators[0].home_position");
  EXPECT_NE(missing.message().find("missing"), std::string::npos);

  RigFileError typo =
      parse_error(minimal_with("home_position", "hmoe_position = 0.0\nhome_position"));
  EXPECT_EQ(typo.key(), "actuators[0].hmoe_position");
  EXPECT_NE(typo.message().find("unknown key"), std::string::npos);
  EXPECT_EQ(typo.line(), 21);
}

TEST(RigFile, RejectsDuplicateNamesAndAddresses) {
  std::string text = kMinimal;
  std::string second = text.substr(text.find("[[actuators]]"));
  RigFileError duplicate = parse_error(text + "\n" + second);
  EXPECT_EQ(duplicate.key(), "actuators[1].name");
  EXPECT_NE(duplicate.message().find("duplicate"), std::string::npos);
  EXPECT_EQ(duplicate.line(), 24);

  std::string renamed = second;
  renamed.replace(renamed.find("\"joint\""), 7, "\"other\"");
  RigFileError address = parse_error(text + "\n" + renamed);
  EXPECT_EQ(address.key(), "actuators[1].address");
}

TEST(RigFile, ReportsTomlSyntaxErrorsWithLocation) {
  RigFileError error = parse_error(minimal_with("name = \"joint\"", "name = \"joint"));
  EXPECT_EQ(error.line(), 11);  // the unterminated string runs into the next line
  EXPECT_GT(error.column(), 0);
}

TEST(RigFile, ChecksProtocolSpecificRules) {
  std::string text = test::all_protocols_rig_toml();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string copy = text;
    copy.replace(copy.find(from), from.size(), to);
    return copy;
  };
  EXPECT_EQ(parse_error(with("address = 5", "address = 64")).key(), "actuators[0].address");
  EXPECT_EQ(parse_error(with("units = \"counts\"\nscale = 100.0", "units = \"deg\"\nscale = 100.0"))
                .key(),
            "actuators[2].units");
  EXPECT_EQ(parse_error(with("mit_kp = 50.0", "mit_kp = 900.0")).key(), "actuators[1].mit_kp");
  EXPECT_EQ(parse_error(with("max_position = 29.9", "max_position = 900.0")).key(),
            "actuators[1].max_position");
  EXPECT_EQ(parse_error(with("address = 4", "address = 6")).key(), "actuators[4].address");
  EXPECT_EQ(parse_error(with("protocol = \"hid\"", "protocol = \"odrive\"")).key(),
            "actuators[3].transport");
  EXPECT_EQ(parse_error(with("transport = \"board\"", "transport = \"sim\"")).key(),
            "actuators[3].transport");  // an HID board needs its report layout
  EXPECT_EQ(parse_error(with("product_id = 0x0089", "product_id = 0x1234")).key(),
            "transports.maestro.product_id");
}

TEST(ChannelMapping, LinearCombinationOfChannels) {
  RigConfig rig = parse_rig(test::all_protocols_rig_toml(), "all.toml");
  const std::vector<std::string> layout{"c.rz", "b.ry", "a.rx"};
  ChannelMapping mapping(rig, layout);
  std::vector<double> sources = mapping.combine(std::vector<double>{3.0, 20.0, 10.0});
  ASSERT_EQ(sources.size(), 6u);
  EXPECT_DOUBLE_EQ(sources[0], 10.0);                     // a.rx
  EXPECT_DOUBLE_EQ(sources[1], 0.5 * 10.0 + 0.5 * 20.0);  // 0.5 a.rx + 0.5 b.ry
  EXPECT_DOUBLE_EQ(sources[2], 20.0);
  EXPECT_DOUBLE_EQ(sources[3], 3.0);
  EXPECT_DOUBLE_EQ(source_to_actuator(rig.actuators[3], 3.0), 100.0 + 30.0);
  EXPECT_DOUBLE_EQ(source_to_actuator(rig.actuators[1], 15.0), -15.0);  // inverted
  EXPECT_THROW(mapping.combine(std::vector<double>{1.0}), std::invalid_argument);
}

TEST(ChannelMapping, MissingChannelNamesActuatorAndChannel) {
  RigConfig rig = parse_rig(test::all_protocols_rig_toml(), "all.toml");
  const std::vector<std::string> layout{"a.rx", "c.rz"};
  try {
    ChannelMapping mapping(rig, layout);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("mit_axis"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("b.ry"), std::string::npos);
  }
}

TEST(RigFile, MissingFileIsAClearError) {
  EXPECT_THROW(load_rig_file("/nonexistent/rig.toml"), RigFileError);
}

}  // namespace
}  // namespace mocap::rig

namespace mocap::rig {
namespace {

TEST(RigFile, SpecialFilesAreRefusedWithoutBlocking) {
  // A FIFO as the rig file used to block startup in open(), waiting for a writer forever.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mocap-rig-fifo-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path fifo = dir / "rig.toml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::filesystem::path& path : {fifo, dir}) {
    try {
      load_rig_file(path);
      ADD_FAILURE() << path << " was read";
    } catch (const RigFileError& e) {
      EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mocap::rig
