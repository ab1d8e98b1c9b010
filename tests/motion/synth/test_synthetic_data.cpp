// The synthetic skeleton and gaits: structure, determinism, limits, periodicity, file round trips.

#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion {
namespace {

const std::vector<std::string> kCmuBones{
    "root",      "lhipjoint", "lfemur", "ltibia",    "lfoot",     "ltoes",     "rhipjoint",
    "rfemur",    "rtibia",    "rfoot",  "rtoes",     "lowerback", "upperback", "thorax",
    "lowerneck", "upperneck", "head",   "lclavicle", "lhumerus",  "lradius",   "lwrist",
    "lhand",     "lfingers",  "lthumb", "rclavicle", "rhumerus",  "rradius",   "rwrist",
    "rhand",     "rfingers",  "rthumb"};

std::string parent_name(const AsfSkeleton& skeleton, const std::string& bone) {
  const int b = skeleton.find_bone(bone);
  EXPECT_GE(b, 0) << bone;
  const int parent = skeleton.bones[static_cast<std::size_t>(b)].parent;
  return parent < 0 ? "" : skeleton.bones[static_cast<std::size_t>(parent)].name;
}

TEST(SyntheticSkeleton, HasCmuBonesHierarchyAndUnits) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  ASSERT_EQ(skeleton.bones.size(), kCmuBones.size());
  for (std::size_t b = 0; b < kCmuBones.size(); ++b) {
    EXPECT_EQ(skeleton.bones[b].name, kCmuBones[b]);
    EXPECT_EQ(skeleton.bones[b].id, static_cast<int>(b));
  }
  EXPECT_EQ(skeleton.units.length, 0.45);
  EXPECT_EQ(skeleton.units.angle, AngleUnit::degrees);
  const std::vector<std::pair<std::string, std::string>> links{
      {"lhipjoint", "root"},     {"rhipjoint", "root"},   {"lowerback", "root"},
      {"lfemur", "lhipjoint"},   {"rtoes", "rfoot"},      {"thorax", "upperback"},
      {"head", "upperneck"},     {"lclavicle", "thorax"}, {"rclavicle", "thorax"},
      {"lhumerus", "lclavicle"}, {"lthumb", "lwrist"},    {"rfingers", "rhand"},
      {"rthumb", "rwrist"}};
  for (const auto& [child, parent] : links)
    EXPECT_EQ(parent_name(skeleton, child), parent) << child;
  EXPECT_EQ(skeleton.bones[0].dofs,
            (std::vector<Dof>{Dof::tx, Dof::ty, Dof::tz, Dof::rx, Dof::ry, Dof::rz}));
  EXPECT_TRUE(skeleton.bones[1].dofs.empty());  // hip joints are fixed, as in CMU
  for (std::size_t b = 1; b < skeleton.bones.size(); ++b) {
    const AsfBone& bone = skeleton.bones[b];
    EXPECT_NEAR(glm::length(bone.direction), 1.0, 1e-12) << bone.name;
    EXPECT_GT(bone.length, 0.0) << bone.name;
    EXPECT_EQ(bone.limits.size(), bone.dofs.size()) << bone.name;
    for (const DofLimit& limit : bone.limits) EXPECT_LT(limit.min, limit.max) << bone.name;
  }
  EXPECT_NO_THROW(Skeleton{skeleton});
}

TEST(SyntheticSkeleton, IsLeftRightSymmetric) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  for (const AsfBone& left : skeleton.bones) {
    if (left.name.size() < 2 || left.name[0] != 'l' || left.name.rfind("low", 0) == 0) continue;
    const int r = skeleton.find_bone("r" + left.name.substr(1));
    ASSERT_GE(r, 0) << left.name;
    const AsfBone& right = skeleton.bones[static_cast<std::size_t>(r)];
    EXPECT_EQ(right.direction.x, -left.direction.x) << left.name;
    EXPECT_EQ(right.direction.y, left.direction.y) << left.name;
    EXPECT_EQ(right.length, left.length) << left.name;
    EXPECT_EQ(right.dofs, left.dofs) << left.name;
  }
}

TEST(SyntheticSkeleton, SurvivesAsfWriteAndParse) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  const AsfSkeleton back = parse_asf(write_asf(skeleton), "synth.asf");
  ASSERT_EQ(back.bones.size(), skeleton.bones.size());
  EXPECT_EQ(back.name, skeleton.name);
  EXPECT_EQ(back.units.length, skeleton.units.length);
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    const AsfBone& x = skeleton.bones[b];
    const AsfBone& y = back.bones[b];
    EXPECT_EQ(y.name, x.name);
    EXPECT_EQ(y.parent, x.parent) << x.name;
    EXPECT_EQ(y.direction, x.direction) << x.name;
    EXPECT_EQ(y.length, x.length) << x.name;
    EXPECT_EQ(y.axis, x.axis) << x.name;
    EXPECT_EQ(y.dofs, x.dofs) << x.name;
    ASSERT_EQ(y.limits.size(), x.limits.size()) << x.name;
    for (std::size_t k = 0; k < x.limits.size(); ++k) {
      EXPECT_EQ(y.limits[k].min, x.limits[k].min) << x.name;
      EXPECT_EQ(y.limits[k].max, x.limits[k].max) << x.name;
    }
  }
}

class SyntheticMotion : public ::testing::TestWithParam<SynthKind> {};

TEST_P(SyntheticMotion, LayoutMatchesTheSkeleton) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(skeleton, GetParam(), 2.5, 120.0);
  const Skeleton runtime(skeleton);
  EXPECT_EQ(motion.frame_count, 300u);
  EXPECT_EQ(motion.first_frame_label, 1);
  EXPECT_EQ(motion.angle, AngleUnit::degrees);
  EXPECT_EQ(motion.channels_per_frame, runtime.channel_count());
  ASSERT_EQ(motion.channel_offset.size(), runtime.bone_count());
  for (std::size_t b = 0; b < runtime.bone_count(); ++b)
    EXPECT_EQ(motion.channel_offset[b], runtime.channel_offsets()[b]);
  EXPECT_EQ(motion.values.size(), motion.frame_count * motion.channels_per_frame);
  EXPECT_EQ(motion.file_bone_order.size(), 29u);  // hip joints have no dofs
}

TEST_P(SyntheticMotion, IsDeterministicFiniteAndWithinLimits) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(skeleton, GetParam(), 3.0, 120.0);
  const AmcMotion again = make_synthetic_motion(skeleton, GetParam(), 3.0, 120.0);
  EXPECT_EQ(motion.values, again.values);
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    const auto frame = motion.frame(f);
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
      const AsfBone& bone = skeleton.bones[b];
      for (std::size_t k = 0; k < bone.dofs.size(); ++k) {
        const double value = frame[motion.channel_offset[b] + k];
        ASSERT_TRUE(std::isfinite(value)) << bone.name << " frame " << f;
        if (bone.limits.empty()) continue;
        EXPECT_GE(value, bone.limits[k].min)
            << bone.name << ' ' << dof_name(bone.dofs[k]) << " frame " << f;
        EXPECT_LE(value, bone.limits[k].max)
            << bone.name << ' ' << dof_name(bone.dofs[k]) << " frame " << f;
      }
    }
  }
}

TEST_P(SyntheticMotion, RepeatsEveryStrideWhileTravellingForward) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  constexpr double kFps = 100.0;  // whole number of frames per stride for both kinds
  const auto stride =
      static_cast<std::size_t>(std::lround(synth_stride_seconds(GetParam()) * kFps));
  ASSERT_NEAR(static_cast<double>(stride), synth_stride_seconds(GetParam()) * kFps, 1e-9);
  const AmcMotion motion = make_synthetic_motion(skeleton, GetParam(), 3.0, kFps);
  constexpr std::size_t kTz = 2;  // root order TX TY TZ RX RY RZ
  double previous_z = -std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f + stride < motion.frame_count; ++f) {
    const auto a = motion.frame(f);
    const auto b = motion.frame(f + stride);
    for (std::size_t c = 0; c < motion.channels_per_frame; ++c) {
      if (c == kTz) continue;
      ASSERT_NEAR(a[c], b[c], 1e-9) << "channel " << c << " frame " << f;
    }
    EXPECT_GT(b[kTz], a[kTz] + 10.0) << "frame " << f;  // a stride is over half a metre
    EXPECT_GE(a[kTz], previous_z) << "frame " << f;     // never moves backwards
    previous_z = a[kTz];
  }
}

TEST_P(SyntheticMotion, SurvivesAmcWriteAndParse) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(skeleton, GetParam(), 1.0, 120.0);
  const AmcMotion back = parse_amc(write_amc(motion, skeleton), skeleton, {}, "synth.amc");
  EXPECT_EQ(back.frame_count, motion.frame_count);
  EXPECT_EQ(back.first_frame_label, 1);
  EXPECT_EQ(back.values, motion.values);
}

// Lowest of heel (0.5 under the ankle), ball and toe tip of one foot.
double foot_contact(std::span<const WorldPose> world, const Skeleton& skeleton, char side) {
  const auto tip_y = [&](const char* bone) {
    return world[static_cast<std::size_t>(skeleton.find_bone(std::string(1, side) + bone))].tip.y;
  };
  return std::min({tip_y("tibia") - 0.5, tip_y("foot"), tip_y("toes")});
}

TEST_P(SyntheticMotion, StandsOnTheGround) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton skeleton(asf);
  const AmcMotion motion = make_synthetic_motion(asf, GetParam(), 2.0, 120.0);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  std::size_t airborne = 0;
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    ASSERT_TRUE((DofsToLocalJob{&skeleton, motion.frame(f), AngleUnit::degrees, local}.Run()));
    ASSERT_TRUE((LocalToWorldJob{&skeleton, local, world}.Run()));
    const double lowest =
        std::min(foot_contact(world, skeleton, 'l'), foot_contact(world, skeleton, 'r'));
    EXPECT_GT(lowest, -0.5) << "foot through the floor at frame " << f;
    if (lowest > 0.1) ++airborne;
    if (GetParam() == SynthKind::walk) {
      EXPECT_LT(lowest, 0.5) << "both feet up at frame " << f;
    }
  }
  if (GetParam() == SynthKind::run) {
    EXPECT_GT(airborne, motion.frame_count / 6);  // a flight phase every step
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, SyntheticMotion, ::testing::Values(SynthKind::run, SynthKind::walk),
                         [](const ::testing::TestParamInfo<SynthKind>& kind) {
                           return std::string(synth_kind_name(kind.param));
                         });

TEST(SyntheticMotion, RejectsBadDurationsAndRates) {
  const AsfSkeleton skeleton = make_synthetic_skeleton();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const double seconds : {0.0, -1.0, nan})
    EXPECT_THROW(make_synthetic_motion(skeleton, SynthKind::run, seconds), std::invalid_argument);
  for (const double fps : {0.0, -120.0, nan, std::numeric_limits<double>::infinity()})
    EXPECT_THROW(make_synthetic_motion(skeleton, SynthKind::walk, 1.0, fps), std::invalid_argument);
  EXPECT_EQ(make_synthetic_motion(skeleton, SynthKind::walk, 0.001).frame_count, 1u);
}

TEST(SynthKindNames, RoundTrip) {
  for (const SynthKind kind : {SynthKind::run, SynthKind::walk})
    EXPECT_EQ(synth_kind_from_name(synth_kind_name(kind)), kind);
  EXPECT_FALSE(synth_kind_from_name("jog").has_value());
}

}  // namespace
}  // namespace mocap::motion
