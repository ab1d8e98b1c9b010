// Run() of every job must not allocate: counted through a replaced global operator new.

#include <gtest/gtest.h>

#include "allocation_counter.hpp"

#include "fk_test_helpers.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {
namespace {

TEST(Allocation, CounterSeesAllocations) {
  const std::size_t before = mocap::test::allocation_count();
  auto* vector = new std::vector<int>(100);
  const std::size_t after = mocap::test::allocation_count();
  delete vector;
  EXPECT_GE(after - before, 2u);
}

TEST(Allocation, JobsRunWithoutAllocating) {
  AsfSkeleton asf = make_skeleton();
  const int upper =
      add_bone(asf, "upper", 0, {1, 0, 0}, 1.0, {0, 0, 30}, {Dof::rx, Dof::ry, Dof::rz});
  add_bone(asf, "lower", upper, {0, 1, 0}, 1.0, {}, {Dof::rz, Dof::tx, Dof::l});
  const Skeleton skeleton(asf);
  const AmcMotion motion = make_motion(asf, {{0, 1, 2, 3, 4, 5, 10, 20, 30, 40, 0.1, 0.2},
                                             {1, 2, 3, 4, 5, 6, 20, 30, 40, 50, 0.2, 0.3},
                                             {2, 3, 4, 5, 6, 7, 30, 40, 50, 60, 0.3, 0.4}});
  const RawClip clip(skeleton, motion);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  std::vector<double> channels(skeleton.channel_count());
  std::vector<double> channel_rates(skeleton.channel_count());
  std::vector<LocalPoseRate> local_rates(skeleton.bone_count());
  std::vector<WorldPoseRate> world_rates(skeleton.bone_count());

  const std::size_t before = mocap::test::allocation_count();
  bool all_ran = true;
  for (int step = 0; step < 100; ++step) {
    const double time = step * 0.0003 - 0.001;
    all_ran &= DofsToLocalJob{&skeleton, motion.frame(static_cast<std::size_t>(step) % 3),
                              AngleUnit::degrees, local}
                   .Run();
    all_ran &= LocalToWorldJob{&skeleton, local, world}.Run();
    all_ran &= RawSampleJob{&clip, time, local}.Run();
    all_ran &= LocalToWorldJob{&skeleton, local, world}.Run();
    all_ran &= RawDofSampleJob{&clip, time, channels}.Run();
    all_ran &= RawSampleJob{&clip, time, local, local_rates}.Run();
    all_ran &= LocalToWorldJob{&skeleton, local, world, true, local_rates, world_rates}.Run();
    all_ran &= RawDofSampleJob{&clip, time, channels, channel_rates}.Run();
    all_ran &= !RawSampleJob{&clip, std::nan(""), local}.Run();  // failing Run too
  }
  const std::size_t allocations = mocap::test::allocation_count() - before;
  EXPECT_TRUE(all_ran);
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace mocap::motion::test
