// Every ASF error case: message content and exact line/column.

#include <string>

#include <gtest/gtest.h>

#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"
#include "parse_test_support.hpp"

namespace mocap::motion {
namespace {

using test::expect_asf_error_at;
using test::expect_parse_error;
using test::kMiniAsf;
using test::position_of;
using test::replace_once;

TEST(AsfErrors, EmptyFile) {
  expect_parse_error([] { parse_asf(""); }, 0, 0, {"empty file"});
  expect_parse_error([] { parse_asf("# only a comment\r\n\n   \n"); }, 0, 0, {"empty file"});
}

TEST(AsfErrors, BoneMissingFromHierarchy) {
  const std::string text = replace_once(kMiniAsf, "    femur foot\n", "");
  const test::TextPosition at = position_of(text, "foot");
  expect_parse_error([&] { parse_asf(text); }, at.line, at.column,
                     {"'foot'", "missing from the :hierarchy"});
}

TEST(AsfErrors, CycleInHierarchy) {
  const std::string text = replace_once(kMiniAsf, "femur foot\n", "femur foot hip\n");
  expect_asf_error_at(text, "hip\n  end", {"cycle", "'hip'", "ancestor", "'femur'"});
  const std::string self = replace_once(kMiniAsf, "femur foot\n", "femur foot\n    foot foot\n");
  expect_asf_error_at(self, "foot\n  end", {"cycle"});
  const std::string to_root = replace_once(kMiniAsf, "femur foot\n", "femur foot root\n");
  expect_asf_error_at(to_root, "root\n  end", {"cycle", "'root'"});
}

TEST(AsfErrors, ParentNamedBeforeItIsPlaced) {
  const std::string text = replace_once(kMiniAsf, "    root hip\n    hip femur\n",
                                        "    root hip\n    femur foot\n    hip femur\n");
  expect_asf_error_at(text, "femur foot", {"'femur'", "named before it is placed"});
}

TEST(AsfErrors, BoneGivenTwoParents) {
  const std::string text = replace_once(kMiniAsf, "femur foot\n", "femur foot\n    hip foot\n");
  expect_asf_error_at(text, "foot\n  end", {"'foot'", "already has parent", "'femur'"});
}

TEST(AsfErrors, UnknownBoneInHierarchy) {
  const std::string text = replace_once(kMiniAsf, "femur foot\n", "femur foot tibia\n");
  expect_asf_error_at(text, "tibia", {"unknown bone 'tibia'"});
}

TEST(AsfErrors, NonNumericValue) {
  const std::string text = replace_once(kMiniAsf, "length 7.5", "length 7,5");
  expect_asf_error_at(text, "7,5", {"non-numeric", "'7,5'", "bone length"});
  const std::string axis = replace_once(kMiniAsf, "axis 0 0 20 XYZ", "axis 0 zero 20 XYZ");
  expect_asf_error_at(axis, "zero", {"non-numeric", "axis angle y"});
}

TEST(AsfErrors, NanAndInfAreRejectedInNumericFields) {
  expect_asf_error_at(replace_once(kMiniAsf, "direction 0 0 1", "direction 0 nan 1"), "nan",
                      {"non-finite", "'nan'"});
  expect_asf_error_at(replace_once(kMiniAsf, "length 1.5", "length inf"), "inf", {"non-finite"});
  expect_asf_error_at(replace_once(kMiniAsf, "position 0 0 0", "position 0 0 -inf"), "-inf",
                      {"non-finite"});
  expect_asf_error_at(replace_once(kMiniAsf, "length 0.45", "length 1e999"), "1e999",
                      {"out of double range"});
}

TEST(AsfErrors, NanLimitIsRejectedButInfiniteLimitsAreFine) {
  EXPECT_NO_THROW(parse_asf(replace_once(kMiniAsf, "(-70.0 20.0)", "(-inf inf)")));
  expect_asf_error_at(replace_once(kMiniAsf, "(-70.0 20.0)", "(-70.0 nan)"), "nan",
                      {"NaN", "upper limit"});
  expect_asf_error_at(replace_once(kMiniAsf, "(-70.0 20.0)", "(x 20.0)"), "x 20",
                      {"non-numeric", "'x'", "lower limit"});
}

TEST(AsfErrors, DuplicateBoneName) {
  const std::string text = replace_once(kMiniAsf, "name foot", "name femur");
  expect_asf_error_at(text, "femur", {"duplicate bone name 'femur'", "line 26"}, 1);
  expect_asf_error_at(replace_once(kMiniAsf, "name hip", "name root"), "root\n     direction",
                      {"duplicate bone name 'root'"});
}

TEST(AsfErrors, UnknownDofName) {
  const std::string text = replace_once(kMiniAsf, "dof rz rx", "dof rz rw");
  expect_asf_error_at(text, "rw", {"unknown dof name 'rw'"});
  expect_asf_error_at(replace_once(kMiniAsf, "order TX TY", "order TX QQ"), "QQ",
                      {"unknown dof name 'QQ'"});
  expect_asf_error_at(replace_once(kMiniAsf, "dof rz rx", "dof rz rz"), "rz\n    limits (-45",
                      {"listed twice"});
}

TEST(AsfErrors, MissingRequiredBoneKey) {
  const std::string text = replace_once(kMiniAsf, "     length 1.5\n", "");
  const test::TextPosition at = position_of(text, "end", 2);
  expect_parse_error([&] { parse_asf(text); }, at.line, at.column,
                     {"no 'length' line", "from line 35"});
  const std::string no_name = replace_once(kMiniAsf, "     name hip\n", "");
  expect_asf_error_at(no_name, "end", {"no 'name' line"});
}

TEST(AsfErrors, MissingRequiredRootKeyAndSections) {
  const std::string no_orientation = replace_once(kMiniAsf, "   orientation 0 0 0\n", "");
  const test::TextPosition root = position_of(no_orientation, ":root");
  expect_parse_error([&] { parse_asf(no_orientation); }, root.line, 1, {"no 'orientation'"});

  std::string no_root(kMiniAsf.substr(0, kMiniAsf.find(":root")));
  expect_parse_error([&] { parse_asf(no_root); }, 0, 0, {"missing required :root"});

  const std::string no_hierarchy(kMiniAsf.substr(0, kMiniAsf.find(":hierarchy")));
  expect_parse_error([&] { parse_asf(no_hierarchy); }, 0, 0, {"missing required :hierarchy"});
}

TEST(AsfErrors, LimitCountMustMatchDofCount) {
  const std::string too_few = replace_once(kMiniAsf, "           (-60.0 70.0)\n", "");
  const test::TextPosition end = position_of(too_few, "end", 1);
  expect_parse_error([&] { parse_asf(too_few); }, end.line, 1,
                     {"'femur'", "gives 2 pair(s)", "3 dof(s)"});
  const std::string too_many = replace_once(kMiniAsf, "(-70.0 20.0)", "(-70.0 20.0) (1 2)");
  expect_asf_error_at(too_many, "(1 2)", {"too many limit pairs", "'foot'"});
  const std::string unclosed_pair = replace_once(kMiniAsf, "(-45.0 90.0)", "(-45.0 90.0");
  const test::TextPosition pair = position_of(unclosed_pair, "(-45.0 90.0\n");
  expect_parse_error([&] { parse_asf(unclosed_pair); }, pair.line, pair.column + 11,
                     {"expected ')'"});
  expect_asf_error_at(replace_once(kMiniAsf, "dof rz rx\n", ""), "limits (-45",
                      {"before the bone's 'dof'"});
}

TEST(AsfErrors, WrongValueCountOnALine) {
  const std::string short_direction = replace_once(kMiniAsf, "direction 0 0 1", "direction 0 0");
  const test::TextPosition at = position_of(short_direction, "direction 0 0\n");
  expect_parse_error([&] { parse_asf(short_direction); }, at.line,
                     at.column + static_cast<int>(std::string_view("direction 0 0").size()),
                     {"expected direction z"});
  expect_asf_error_at(replace_once(kMiniAsf, "length 1.5", "length 1.5 2.5"), "2.5",
                      {"unexpected '2.5' after length"});
}

TEST(AsfErrors, UnknownKeysAndStructure) {
  expect_asf_error_at(replace_once(kMiniAsf, "length 7.5", "lenght 7.5"), "lenght",
                      {"unknown bonedata key 'lenght'"});
  expect_asf_error_at(replace_once(kMiniAsf, "angle deg", "angle grad"), "grad",
                      {"expected angle unit"});
  expect_asf_error_at(replace_once(kMiniAsf, "axis -90 0 0 XYZ", "axis -90 0 0 XXY"), "XXY",
                      {"bad axis order 'XXY'"});
  expect_asf_error_at(replace_once(kMiniAsf, ":version 1.10", "stray 1.10"), "stray",
                      {"expected a ':' section keyword"});
  const std::string unclosed =
      replace_once(kMiniAsf, "           (-70.0 20.0)\n  end\n", "           (-70.0 20.0)\n");
  expect_asf_error_at(unclosed, ":hierarchy", {"not closed by 'end'", "line 35"});
  expect_asf_error_at(replace_once(kMiniAsf, ":root\n", ":root\n:root\n"), ":root",
                      {"duplicate :root"}, 1);
}

TEST(AsfErrors, BoneNamesThatCouldNotBeReadBack) {
  expect_asf_error_at(replace_once(kMiniAsf, "name hip", "name :hip"), ":hip", {"bad bone name"});
  expect_asf_error_at(replace_once(kMiniAsf, "name hip", "name end"), "end\n     direction",
                      {"bad bone name 'end'"});
}

TEST(AsfErrors, TruncatedFile) {
  const std::string cut(kMiniAsf.substr(0, kMiniAsf.find("     length 1.5")));
  const int last_line = position_of(cut, "direction 0 0 1").line;
  expect_parse_error([&] { parse_asf(cut); }, last_line, 0, {"file ends inside the bone block"});
  const std::string no_end = replace_once(kMiniAsf, "    femur foot\n  end\n", "    femur foot\n");
  expect_parse_error([&] { parse_asf(no_end); }, position_of(no_end, "femur foot").line, 0,
                     {"inside the :hierarchy", "missing 'end'"});
}

TEST(AsfErrors, MessagesNameTheFile) {
  try {
    parse_asf("junk", "skeletons/bad.asf");
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.where().file, "skeletons/bad.asf");
    EXPECT_EQ(std::string(error.what()).rfind("skeletons/bad.asf:1:1: ", 0), 0u) << error.what();
  }
}

}  // namespace
}  // namespace mocap::motion
