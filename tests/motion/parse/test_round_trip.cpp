// parse -> write -> parse reproduces identical data (bit-identical doubles), in memory.

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "parse_test_support.hpp"

namespace mocap::motion {
namespace {

using test::kMiniAmc;
using test::kMiniAsf;
using test::replace_once;

TEST(AsfRoundTrip, MiniSkeleton) {
  const AsfSkeleton first = parse_asf(kMiniAsf);
  const AsfSkeleton second = parse_asf(write_asf(first));
  test::expect_same_skeleton(first, second);
}

TEST(AsfRoundTrip, AwkwardNumbersUnitsAndOrders) {
  std::string text = replace_once(kMiniAsf, "direction 0 0 1",
                                  "direction 0.1 -4.48953e-011 1.4353700000000001e-026");
  text = replace_once(text, "(-45.0 90.0)", "(-inf inf)");
  text = replace_once(text, "angle deg", "angle rad");
  text = replace_once(text, "order TX TY TZ RX RY RZ", "order RZ RY RX TZ");
  text = replace_once(text, "axis XYZ", "axis YZX");
  text = replace_once(text, "axis 0 0 20 XYZ", "axis 1e-300 -0 20 ZYX");
  text = replace_once(text, "dof rz rx", "dof l rz");
  const AsfSkeleton first = parse_asf(text);
  const AsfSkeleton second = parse_asf(write_asf(first));
  test::expect_same_skeleton(first, second);
  EXPECT_TRUE(std::signbit(second.bones[2].axis.y));
  EXPECT_EQ(second.bones[3].limits[0].min, -std::numeric_limits<double>::infinity());
}

TEST(AsfRoundTrip, WriterUsesShortestNumbers) {
  const std::string text = write_asf(parse_asf(kMiniAsf));
  EXPECT_NE(text.find("length 0.45\n"), std::string::npos) << text;
  EXPECT_NE(text.find("limits (-160 20)\n"), std::string::npos) << text;
  EXPECT_NE(text.find("order TX TY TZ RX RY RZ\n"), std::string::npos) << text;
}

TEST(AsfRoundTrip, WriterRejectsUnwritableSkeletons) {
  AsfSkeleton skeleton = parse_asf(kMiniAsf);
  AsfSkeleton bad_name = skeleton;
  bad_name.bones[2].name = "left femur";
  EXPECT_THROW(write_asf(bad_name), std::invalid_argument);
  AsfSkeleton cycle = skeleton;
  cycle.bones[1].parent = 3;  // hip -> foot -> femur -> hip
  EXPECT_THROW(write_asf(cycle), std::invalid_argument);
  AsfSkeleton nan_length = skeleton;
  nan_length.bones[2].length = std::nan("");
  EXPECT_THROW(write_asf(nan_length), std::invalid_argument);
  AsfSkeleton no_root;
  EXPECT_THROW(write_asf(no_root), std::invalid_argument);
}

TEST(AmcRoundTrip, MiniMotion) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  const AmcMotion first = parse_amc(kMiniAmc, skeleton);
  const AmcMotion second = parse_amc(write_amc(first, skeleton), skeleton);
  test::expect_same_motion(first, second);
}

TEST(AmcRoundTrip, Forced3DofRadiansAwkwardNumbersAndLabels) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  std::string text = replace_once(kMiniAmc, ":DEGREES", ":FORCE-ALL-JOINTS-BE-3DOF\n:RADIANS");
  text = replace_once(text, "\n1\n", "\n17\n");
  text = replace_once(text, "\n2\n", "\n18\n");
  text = replace_once(text, "foot 40 50", "foot 0.30000000000000004 -1.65488e-014 0");
  text = replace_once(text, "foot 41 51", "foot -0 1e-320 0");
  text = replace_once(text, "femur 10 20 30", "femur 123456789.125 2.2250738585072014e-308 -7");
  const AmcMotion first = parse_amc(text, skeleton);
  const std::string written = write_amc(first, skeleton);
  const AmcMotion second = parse_amc(written, skeleton);
  test::expect_same_motion(first, second);
  EXPECT_NE(written.find("\n17\n"), std::string::npos);
  EXPECT_NE(written.find(":FORCE-ALL-JOINTS-BE-3DOF"), std::string::npos);
}

TEST(AmcRoundTrip, MultiLineHeaderComment) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  const std::string text = replace_once(kMiniAmc, "#!OML:ASF mini.asf\n", "#one\n#\n# three\n");
  const AmcMotion first = parse_amc(text, skeleton);
  EXPECT_EQ(first.header_comment, "one\n\n three");
  test::expect_same_motion(first, parse_amc(write_amc(first, skeleton), skeleton));
}

TEST(AmcRoundTrip, WriterRejectsInconsistentMotions) {
  const AsfSkeleton skeleton = parse_asf(kMiniAsf);
  const AmcMotion motion = parse_amc(kMiniAmc, skeleton);
  AmcMotion short_values = motion;
  short_values.values.pop_back();
  EXPECT_THROW(write_amc(short_values, skeleton), std::invalid_argument);
  AmcMotion nan_value = motion;
  nan_value.values[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(write_amc(nan_value, skeleton), std::invalid_argument);
  AmcMotion bad_order = motion;
  bad_order.file_bone_order.push_back(99);
  EXPECT_THROW(write_amc(bad_order, skeleton), std::invalid_argument);
  AmcMotion bad_offsets = motion;
  bad_offsets.channel_offset[3] = 8;
  EXPECT_THROW(write_amc(bad_offsets, skeleton), std::invalid_argument);
}

}  // namespace
}  // namespace mocap::motion
