// Which bones are the legs: the CMU names when present, otherwise the skeleton's shape (BVH
// files name their joints as they like).

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "mocap/motion/foot_contacts.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion::test {
namespace {

// The synthetic skeleton with every bone renamed "b<index>", so no CMU name is left.
AsfSkeleton renamed(AsfSkeleton asf) {
  for (std::size_t b = 1; b < asf.bones.size(); ++b) asf.bones[b].name = "b" + std::to_string(b);
  return asf;
}

std::size_t index(const AsfSkeleton& asf, const std::string& name) {
  return static_cast<std::size_t>(asf.find_bone(name));
}

TEST(LegBoneNames, CmuNamesWhenTheSkeletonHasThem) {
  const auto legs = leg_bone_names(make_synthetic_skeleton());
  EXPECT_EQ(legs[0].femur, "lfemur");
  EXPECT_EQ(legs[1].toes, "rtoes");
}

TEST(LegBoneNames, FoundFromTheShapeWithOtherNames) {
  const AsfSkeleton original = make_synthetic_skeleton();
  const AsfSkeleton asf = renamed(original);
  const auto legs = leg_bone_names(asf);
  // Same bones as the CMU names pick, by index: left is the leg along +x.
  const auto cmu = cmu_leg_bone_names();
  for (std::size_t side = 0; side < 2; ++side) {
    EXPECT_EQ(legs[side].femur, asf.bones[index(original, cmu[side].femur)].name) << side;
    EXPECT_EQ(legs[side].tibia, asf.bones[index(original, cmu[side].tibia)].name) << side;
    EXPECT_EQ(legs[side].foot, asf.bones[index(original, cmu[side].foot)].name) << side;
    EXPECT_EQ(legs[side].toes, asf.bones[index(original, cmu[side].toes)].name) << side;
  }
}

TEST(LegBoneNames, RefusesASkeletonWithoutTwoLegs) {
  AsfSkeleton asf = renamed(make_synthetic_skeleton());
  // Cut everything after the right shin (its foot, toes, the spine and arms): the right chain is
  // root, rhipjoint, rfemur, rtibia, which has no fourth bone below the root.
  const int rtibia = make_synthetic_skeleton().find_bone("rtibia");
  asf.bones.resize(static_cast<std::size_t>(rtibia) + 1);
  try {
    (void)leg_bone_names(asf);
    FAIL() << "found two legs on a one-legged skeleton";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cannot find two legs"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mocap::motion::test
