// AMC reader rules on in-memory texts.

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "parse_test_support.hpp"

namespace mocap::motion {
namespace {

using test::kMiniAmc;
using test::kMiniAsf;
using test::replace_once;

class AmcParse : public ::testing::Test {
 protected:
  AsfSkeleton skeleton_ = parse_asf(kMiniAsf);
};

TEST_F(AmcParse, ReadsHeaderAndLayout) {
  const AmcMotion motion = parse_amc(kMiniAmc, skeleton_);
  EXPECT_EQ(motion.header_comment, "!OML:ASF mini.asf");
  EXPECT_TRUE(motion.fully_specified);
  EXPECT_FALSE(motion.force_all_joints_3dof);
  EXPECT_EQ(motion.angle, AngleUnit::degrees);
  EXPECT_EQ(motion.first_frame_label, 1);
  EXPECT_EQ(motion.frame_count, 2u);
  EXPECT_EQ(motion.channels_per_frame, 11u);
  EXPECT_EQ(motion.channel_offset, (std::vector<std::size_t>{0, 6, 6, 9}));
  EXPECT_EQ(motion.file_bone_order, (std::vector<int>{0, 2, 3}));
  ASSERT_EQ(motion.values.size(), 22u);
}

TEST_F(AmcParse, ValuesAreNormalisedToSkeletonOrder) {
  const AmcMotion motion = parse_amc(kMiniAmc, skeleton_);
  const std::vector<double> frame0(motion.frame(0).begin(), motion.frame(0).end());
  const std::vector<double> frame1(motion.frame(1).begin(), motion.frame(1).end());
  // Frame 2 lists foot, root, femur; storage is still root, femur, foot (dof order rz rx).
  EXPECT_EQ(frame0, (std::vector<double>{1, 2, 3, 4, 5, 6, 10, 20, 30, 40, 50}));
  EXPECT_EQ(frame1, (std::vector<double>{1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 11, 21, 31, 41, 51}));
}

TEST_F(AmcParse, FrameLabelsMayStartAtAnyNumber) {
  std::string text = replace_once(kMiniAmc, "\n1\n", "\n700\n");
  text = replace_once(text, "\n2\n", "\n701\n");
  const AmcMotion motion = parse_amc(text, skeleton_);
  EXPECT_EQ(motion.first_frame_label, 700);
  EXPECT_EQ(motion.frame_count, 2u);
  std::string negative = replace_once(kMiniAmc, "\n1\n", "\n-1\n");
  negative = replace_once(negative, "\n2\n", "\n0\n");
  EXPECT_EQ(parse_amc(negative, skeleton_).first_frame_label, -1);
}

TEST_F(AmcParse, HeaderCommentsOfAnyKind) {
  const std::string two =
      replace_once(kMiniAmc, "#!OML:ASF mini.asf\n", "# DUMMY AMC for testing\n#second line  \n");
  EXPECT_EQ(parse_amc(two, skeleton_).header_comment, " DUMMY AMC for testing\nsecond line");
  const std::string none = replace_once(kMiniAmc, "#!OML:ASF mini.asf\n", "");
  EXPECT_EQ(parse_amc(none, skeleton_).header_comment, "");
  // Comments after the keywords are skipped, not part of the header.
  const std::string later = replace_once(kMiniAmc, ":DEGREES\n", ":DEGREES\n# later\n");
  EXPECT_EQ(parse_amc(later, skeleton_).header_comment, "!OML:ASF mini.asf");
}

TEST_F(AmcParse, KeywordsAreOptionalAndRadiansAreRecognised) {
  const std::string radians = replace_once(kMiniAmc, ":DEGREES", ":RADIANS");
  EXPECT_EQ(parse_amc(radians, skeleton_).angle, AngleUnit::radians);
  const std::string bare = replace_once(kMiniAmc, ":FULLY-SPECIFIED\n", "");
  EXPECT_FALSE(parse_amc(bare, skeleton_).fully_specified);
}

TEST_F(AmcParse, ForceAllJointsBe3DofPadsEveryBoneToThreeValues) {
  const std::string text = R"(:FULLY-SPECIFIED
:FORCE-ALL-JOINTS-BE-3DOF
:DEGREES
1
root 1 2 3 4 5 6
foot 40 50 0
femur 10 20 30
2
root 1.5 2.5 3.5 4.5 5.5 6.5
femur 11 21 31
foot 41 51 0
)";
  const AmcMotion forced = parse_amc(text, skeleton_);
  const AmcMotion plain = parse_amc(kMiniAmc, skeleton_);
  EXPECT_TRUE(forced.force_all_joints_3dof);
  EXPECT_EQ(forced.values, plain.values);
  EXPECT_EQ(forced.file_bone_order, (std::vector<int>{0, 3, 2}));
}

TEST_F(AmcParse, CrlfExponentsAndNoFinalNewline) {
  std::string text;
  for (const char c : std::string(kMiniAmc)) {
    if (c == '\n') text += '\r';
    text += c;
  }
  text = replace_once(text, "foot 40 50", "foot 4e1 5.0E+001  ");
  text.erase(text.size() - 2);
  const AmcMotion motion = parse_amc(text, skeleton_);
  EXPECT_EQ(motion.frame_count, 2u);
  EXPECT_EQ(motion.frame(0)[9], 40.0);
  EXPECT_EQ(motion.frame(0)[10], 50.0);
  EXPECT_EQ(motion.frame(1)[8], 31.0);
}

TEST_F(AmcParse, SingleFrameWithoutFinalNewline) {
  const std::string text = "#x\n:DEGREES\n1\nroot 0 0 0 0 0 0\nfemur 0 0 0\nfoot 0 -0";
  const AmcMotion motion = parse_amc(text, skeleton_);
  EXPECT_EQ(motion.frame_count, 1u);
  EXPECT_TRUE(std::signbit(motion.values[10]));
}

TEST_F(AmcParse, MissingBoneBecomesZeroWithWarningWhenAsked) {
  const std::string text = replace_once(kMiniAmc, "femur 10 20 30\n", "");
  std::vector<std::string> warnings;
  AmcReadOptions options;
  options.missing_bones = MissingBonePolicy::zero_with_warning;
  options.warnings = &warnings;
  const AmcMotion motion = parse_amc(text, skeleton_, options, "clip.amc");
  EXPECT_EQ(motion.frame(0)[6], 0.0);
  EXPECT_EQ(motion.frame(0)[8], 0.0);
  EXPECT_EQ(motion.frame(0)[9], 40.0);
  // The bone joins the file order so that a written copy lists it.
  EXPECT_EQ(motion.file_bone_order, (std::vector<int>{0, 3, 2}));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("clip.amc:7:"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("femur"), std::string::npos) << warnings[0];
}

TEST_F(AmcParse, TruncatedLastFrameBecomesZeroWithWarningWhenAsked) {
  const std::string text(kMiniAmc.substr(0, kMiniAmc.find("femur 11")));
  std::vector<std::string> warnings;
  const AmcMotion motion =
      parse_amc(text, skeleton_, {MissingBonePolicy::zero_with_warning, &warnings});
  EXPECT_EQ(motion.frame_count, 2u);
  EXPECT_EQ(motion.frame(1)[7], 0.0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("frame 2"), std::string::npos) << warnings[0];
}

TEST_F(AmcParse, BonesWithoutDofsNeedNotAppear) {
  // hip has no dofs: it is absent from the text above and the layout gives it 0 channels.
  const AmcMotion motion = parse_amc(kMiniAmc, skeleton_);
  EXPECT_EQ(motion.channel_offset[1], motion.channel_offset[2]);
}

TEST_F(AmcParse, UnknownKeywordIsIgnoredWithWarning) {
  std::vector<std::string> warnings;
  const std::string text = replace_once(kMiniAmc, ":DEGREES\n", ":DEGREES\n:SAMPLES-PER-SECOND\n");
  AmcReadOptions options;
  options.warnings = &warnings;
  EXPECT_EQ(parse_amc(text, skeleton_, options).frame_count, 2u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find(":SAMPLES-PER-SECOND"), std::string::npos);
}

}  // namespace
}  // namespace mocap::motion
