// ASF reader rules on in-memory texts.

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"
#include "parse_test_support.hpp"

namespace mocap::motion {
namespace {

using test::kMiniAsf;
using test::replace_once;

std::string to_crlf(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

TEST(AsfParse, ReadsHeaderSections) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  EXPECT_EQ(skeleton.version, "1.10");
  EXPECT_EQ(skeleton.name, "mini");
  EXPECT_EQ(skeleton.units.mass, 1.0);
  EXPECT_EQ(skeleton.units.length, 0.45);
  EXPECT_EQ(skeleton.units.angle, AngleUnit::degrees);
  EXPECT_EQ(skeleton.documentation, "first doc line\nsecond doc line");
}

TEST(AsfParse, RootIsBoneZeroWithOrderAndAxis) {
  const std::string text =
      replace_once(replace_once(kMiniAsf, "order TX TY TZ RX RY RZ", "order RZ tx TY RX TZ ry"),
                   "axis XYZ\n   position 0 0 0\n   orientation 0 0 0",
                   "axis zyx\n   position 1 2 3\n   orientation 10 20 30");
  const AsfSkeleton skeleton = parse_asf(text);
  const AsfBone& root = skeleton.bones.at(0);
  EXPECT_EQ(root.name, "root");
  EXPECT_EQ(root.id, 0);
  EXPECT_EQ(root.parent, -1);
  EXPECT_EQ(root.dofs, (std::vector<Dof>{Dof::rz, Dof::tx, Dof::ty, Dof::rx, Dof::tz, Dof::ry}));
  EXPECT_EQ(root.axis_order, (AxisOrder{'Z', 'Y', 'X'}));
  EXPECT_EQ(root.length, 0.0);
  EXPECT_EQ(skeleton.root.position, glm::dvec3(1, 2, 3));
  EXPECT_EQ(skeleton.root.orientation, glm::dvec3(10, 20, 30));
}

TEST(AsfParse, BonesFollowInFileOrderWithAllFields) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  ASSERT_EQ(skeleton.bones.size(), 4u);
  const AsfBone& hip = skeleton.bones[1];
  EXPECT_EQ(hip.name, "hip");
  EXPECT_EQ(hip.id, 1);
  EXPECT_TRUE(hip.dofs.empty());
  EXPECT_TRUE(hip.limits.empty());
  const AsfBone& femur = skeleton.bones[2];
  EXPECT_EQ(femur.name, "femur");
  EXPECT_EQ(femur.direction, glm::dvec3(0, -1, 0));
  EXPECT_EQ(femur.length, 7.5);
  EXPECT_EQ(femur.axis, glm::dvec3(0, 0, 20));
  EXPECT_EQ(femur.axis_order, kAxisOrderXYZ);
  EXPECT_EQ(femur.dofs, (std::vector<Dof>{Dof::rx, Dof::ry, Dof::rz}));
  ASSERT_EQ(femur.limits.size(), 3u);
  EXPECT_EQ(femur.limits[0].min, -160.0);
  EXPECT_EQ(femur.limits[0].max, 20.0);
  EXPECT_EQ(femur.limits[2].min, -60.0);
  EXPECT_EQ(femur.limits[2].max, 70.0);
  const AsfBone& foot = skeleton.bones[3];
  EXPECT_EQ(foot.dofs, (std::vector<Dof>{Dof::rz, Dof::rx}));
  EXPECT_EQ(foot.axis, glm::dvec3(-90, 0, 0));
  EXPECT_EQ(skeleton.find_bone("foot"), 3);
  EXPECT_EQ(skeleton.find_bone("nope"), -1);
}

TEST(AsfParse, ParentsComeFromHierarchy) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  EXPECT_EQ(skeleton.bones[1].parent, 0);
  EXPECT_EQ(skeleton.bones[2].parent, 1);
  EXPECT_EQ(skeleton.bones[3].parent, 2);
  const auto children = skeleton.children();
  EXPECT_EQ(children[0], std::vector<int>{1});
  EXPECT_EQ(children[2], std::vector<int>{3});
  EXPECT_TRUE(children[3].empty());
}

TEST(AsfParse, HierarchyMayGiveOneParentSeveralLinesAndChildren) {
  const std::string text = replace_once(kMiniAsf, "    root hip\n    hip femur\n    femur foot\n",
                                        "    root hip foot\n    hip\n    hip femur\n");
  const AsfSkeleton skeleton = parse_asf(text);
  EXPECT_EQ(skeleton.bones[1].parent, 0);
  EXPECT_EQ(skeleton.bones[2].parent, 1);
  EXPECT_EQ(skeleton.bones[3].parent, 0);
}

TEST(AsfParse, CrlfTrailingSpacesAndNoFinalNewlineGiveTheSameSkeleton) {
  std::string text = replace_once(kMiniAsf, "length 7.5", "length 7.5   \t");
  text = to_crlf(text);
  text.erase(text.size() - 2);  // no final CRLF
  const AsfSkeleton plain = parse_asf(kMiniAsf);
  const AsfSkeleton crlf = parse_asf(text);
  test::expect_same_skeleton(plain, crlf);
}

TEST(AsfParse, Latin1BytesInCommentsAndInlineComments) {
  std::string text = "# Universit\xe4t Bonn \xfc\xdf\n";
  text += replace_once(kMiniAsf, "length 7.5", "length 7.5 # thigh, gem\xe4\xdf handout");
  const AsfSkeleton skeleton = parse_asf(text);
  EXPECT_EQ(skeleton.bones[2].length, 7.5);
}

TEST(AsfParse, ExponentFormsAndSigns) {
  const std::string text =
      replace_once(kMiniAsf, "direction 0 0 1", "direction 1.9e-015 -4.48953E-011 +1.43537e+00");
  const AsfSkeleton skeleton = parse_asf(text);
  EXPECT_EQ(skeleton.bones[3].direction.x, 1.9e-15);
  EXPECT_EQ(skeleton.bones[3].direction.y, -4.48953e-11);
  EXPECT_EQ(skeleton.bones[3].direction.z, 1.43537);
}

TEST(AsfParse, SkipsUnknownSections) {
  const std::string text = replace_once(kMiniAsf, ":units",
                                        ":namespace WALK\n  anything goes here 1 2 3\n"
                                        ":custom-thing\n  (weird) stuff\n:units");
  const AsfSkeleton skeleton = parse_asf(text);
  EXPECT_EQ(skeleton.bones.size(), 4u);
  EXPECT_EQ(skeleton.units.length, 0.45);
}

TEST(AsfParse, AnyDofSubsetAndOrderIncludingTranslationAndLength) {
  const std::string text =
      replace_once(kMiniAsf, "dof rz rx\n    limits (-45.0 90.0)\n           (-70.0 20.0)",
                   "dof l tz RY tx\n    limits (0 1) (-inf inf)\n  (-1e3 1e3)\n    ( -2   2 )");
  const AsfSkeleton skeleton = parse_asf(text);
  const AsfBone& foot = skeleton.bones[3];
  EXPECT_EQ(foot.dofs, (std::vector<Dof>{Dof::l, Dof::tz, Dof::ry, Dof::tx}));
  ASSERT_EQ(foot.limits.size(), 4u);
  EXPECT_EQ(foot.limits[1].min, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(foot.limits[1].max, std::numeric_limits<double>::infinity());
  EXPECT_EQ(foot.limits[2].min, -1000.0);
  EXPECT_EQ(foot.limits[3].max, 2.0);
}

TEST(AsfParse, BoneAxisOrderOtherThanXyz) {
  const std::string text = replace_once(kMiniAsf, "axis -90 0 0 XYZ", "axis -90 0 0 ZXY");
  EXPECT_EQ(parse_asf(text).bones[3].axis_order, (AxisOrder{'Z', 'X', 'Y'}));
}

TEST(AsfParse, RadianAngleUnit) {
  const std::string text = replace_once(kMiniAsf, "angle deg", "angle rad");
  EXPECT_EQ(parse_asf(text).units.angle, AngleUnit::radians);
}

TEST(AsfParse, BoneIdIsOptional) {
  const std::string text = replace_once(kMiniAsf, "     id 3\n", "");
  const AsfSkeleton skeleton = parse_asf(text);
  EXPECT_EQ(skeleton.bones[3].id, 3);
}

TEST(AsfParse, BonesMayBeListedInHierarchyInAnotherOrderThanBonedata) {
  // foot defined before femur; the hierarchy still places femur first.
  std::string text(kMiniAsf);
  const std::size_t femur = text.find("  begin\n     id 2");
  const std::size_t foot = text.find("  begin\n     id 3");
  const std::size_t end = text.find(":hierarchy");
  const std::string femur_block = text.substr(femur, foot - femur);
  const std::string foot_block = text.substr(foot, end - foot);
  text.replace(femur, end - femur, foot_block + femur_block);
  const AsfSkeleton skeleton = parse_asf(text);
  EXPECT_EQ(skeleton.bones[2].name, "foot");
  EXPECT_EQ(skeleton.bones[2].parent, 3);
  EXPECT_EQ(skeleton.bones[3].parent, 1);
}

TEST(AsfParse, DofNamesRoundTrip) {
  for (const Dof dof : {Dof::rx, Dof::ry, Dof::rz, Dof::tx, Dof::ty, Dof::tz, Dof::l}) {
    EXPECT_EQ(dof_from_name(dof_name(dof)), dof);
  }
  EXPECT_EQ(dof_from_name("TZ"), Dof::tz);
  EXPECT_EQ(dof_from_name("rw"), std::nullopt);
}

TEST(AsfParse, ReadFileNamesTheMissingFile) {
  try {
    read_asf_file("/nonexistent/dir/skeleton.asf");
    FAIL() << "expected ParseError";
  } catch (const ParseError& error) {
    EXPECT_EQ(error.where().file, "/nonexistent/dir/skeleton.asf");
    EXPECT_NE(error.message().find("cannot open"), std::string::npos) << error.what();
  }
}

TEST(ParseErrorFormat, OmitsZeroParts) {
  EXPECT_EQ(format_location({"a.asf", 3, 7}), "a.asf:3:7");
  EXPECT_EQ(format_location({"a.asf", 3, 0}), "a.asf:3");
  EXPECT_EQ(format_location({"a.asf", 0, 0}), "a.asf");
  const ParseError error({"x.amc", 2, 5}, "boom");
  EXPECT_STREQ(error.what(), "x.amc:2:5: boom");
  EXPECT_EQ(error.message(), "boom");
}

}  // namespace
}  // namespace mocap::motion
