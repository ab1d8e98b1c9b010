// Every AMC error case: message content and exact line/column.

#include <string>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "parse_test_support.hpp"

namespace mocap::motion {
namespace {

using test::expect_parse_error;
using test::kMiniAmc;
using test::kMiniAsf;
using test::position_of;
using test::replace_once;

class AmcErrors : public ::testing::Test {
 protected:
  void expect_error_at(const std::string& text, std::string_view needle,
                       std::initializer_list<std::string_view> fragments, int occurrence = 0) {
    test::expect_amc_error_at(text, skeleton_, needle, fragments, occurrence);
  }
  void expect_error(const std::string& text, int line, int column,
                    std::initializer_list<std::string_view> fragments) {
    expect_parse_error([&] { parse_amc(text, skeleton_); }, line, column, fragments);
  }

  AsfSkeleton skeleton_ = parse_asf(kMiniAsf);
};

TEST_F(AmcErrors, EmptyFileAndNoFrames) {
  expect_error("", 0, 0, {"empty file"});
  expect_error("\r\n  \n", 0, 0, {"empty file"});
  expect_error("#only a header\n:FULLY-SPECIFIED\n:DEGREES\n", 3, 0, {"no frames"});
}

TEST_F(AmcErrors, TruncatedFrameAtEndOfFile) {
  const std::string text(kMiniAmc.substr(0, kMiniAmc.find("femur 11")));
  expect_error(text, 10, 0, {"truncated frame 2 (line 8)", "2 of 3 animated bones", "femur"});
  // A cut inside a bone line is a value count error at the end of that line.
  const std::string mid_line(kMiniAmc.substr(0, kMiniAmc.find(" 31")));
  expect_error(mid_line, 11, static_cast<int>(std::string_view("femur 11 21").size()) + 1,
               {"'femur' expects 3 value(s)", "found 2"});
}

TEST_F(AmcErrors, BoneMissingInsideTheFile) {
  const std::string text = replace_once(kMiniAmc, "foot 40 50\n", "");
  expect_error_at(text, "2\n", {"frame 1 (line 4) is missing bone(s) foot"});
}

TEST_F(AmcErrors, UnknownBone) {
  expect_error_at(replace_once(kMiniAmc, "femur 11", "tibia 11"), "tibia",
                  {"unknown bone 'tibia'"});
}

TEST_F(AmcErrors, NonNumericValue) {
  expect_error_at(replace_once(kMiniAmc, "root 1 2 3", "root 1 two 3"), "two",
                  {"non-numeric value 'two'", "value 2 of bone 'root'"});
  expect_error_at(replace_once(kMiniAmc, "foot 41 51", "foot 41 5l"), "5l", {"non-numeric"});
  expect_error_at(replace_once(kMiniAmc, "foot 41 51", "foot 41 0x10"), "0x10", {"non-numeric"});
}

TEST_F(AmcErrors, NanAndInfValues) {
  expect_error_at(replace_once(kMiniAmc, "femur 10 20 30", "femur 10 nan 30"), "nan",
                  {"non-finite value 'nan'"});
  expect_error_at(replace_once(kMiniAmc, "femur 10 20 30", "femur 10 20 -inf"), "-inf",
                  {"non-finite"});
  expect_error_at(replace_once(kMiniAmc, "femur 10 20 30", "femur 10 20 1e400"), "1e400",
                  {"out of double range"});
}

TEST_F(AmcErrors, WrongValueCount) {
  const std::string too_few = replace_once(kMiniAmc, "femur 10 20 30", "femur 10 20");
  const test::TextPosition at = position_of(too_few, "femur 10 20");
  expect_error(too_few, at.line, at.column + 11,
               {"'femur' expects 3 value(s)", "dofs rx ry rz", "found 2"});
  expect_error_at(replace_once(kMiniAmc, "foot 40 50", "foot 40 50 60 70"), "60",
                  {"'foot' expects 2 value(s)", "found 4"});
}

TEST_F(AmcErrors, WrongValueCountInForced3DofMode) {
  const std::string text =
      replace_once(kMiniAmc, ":DEGREES", ":FORCE-ALL-JOINTS-BE-3DOF\n:DEGREES");
  const test::TextPosition at = position_of(text, "foot 40 50");
  expect_error(text, at.line, at.column + 10, {"expects 3 value(s)", "FORCE-ALL-JOINTS-BE-3DOF"});
}

TEST_F(AmcErrors, FrameLabelsMustIncreaseByOne) {
  expect_error_at(replace_once(kMiniAmc, "\n2\n", "\n3\n"), "3\nfoot",
                  {"frame number 3 out of sequence", "expected 2"});
  expect_error_at(replace_once(kMiniAmc, "\n2\n", "\n1\n"), "1\nfoot", {"expected 2"});
  expect_error_at(replace_once(kMiniAmc, "\n2\n", "\n2.0\n"), "2.0",
                  {"expected an integer frame number"});
}

TEST_F(AmcErrors, BoneDataBeforeFirstFrameNumber) {
  expect_error_at(replace_once(kMiniAmc, "\n1\n", "\n"), "root 1",
                  {"expected a frame number", "'root'"});
}

TEST_F(AmcErrors, BoneListedTwiceInAFrame) {
  expect_error_at(replace_once(kMiniAmc, "foot 40 50\n", "foot 40 50\nfemur 1 2 3\n"),
                  "femur 1 2 3", {"'femur' appears twice in frame 1", "line 6"});
}

TEST_F(AmcErrors, BoneWithoutDofsMayAppearOnlyWithoutValues) {
  EXPECT_NO_THROW(
      parse_amc(replace_once(kMiniAmc, "foot 40 50\n", "foot 40 50\nhip\n"), skeleton_));
  expect_error_at(replace_once(kMiniAmc, "foot 40 50\n", "foot 40 50\nhip 0 0 0\n"), "0 0 0\n2",
                  {"'hip' expects 0 value(s) (no dofs", "found 3"});
}

TEST_F(AmcErrors, BadHeaderKeywordArgument) {
  expect_error_at(replace_once(kMiniAmc, ":DEGREES", ":DEGREES please"), "please",
                  {"unexpected 'please'"});
}

TEST_F(AmcErrors, ReadFileNamesTheMissingFile) {
  try {
    read_amc_file("/nonexistent/clip.amc", skeleton_);
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.where().file, "/nonexistent/clip.amc");
  }
}

}  // namespace
}  // namespace mocap::motion
