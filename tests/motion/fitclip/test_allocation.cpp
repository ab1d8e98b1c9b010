// Run() of the fitted and looped samplers must not allocate: counted through a replaced
// global operator new (tests/support/allocation_counter.hpp).

#include <gtest/gtest.h>

#include "allocation_counter.hpp"

#include "fitclip_test_support.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/loop_builder.hpp"

namespace mocap::motion::test {
namespace {

TEST(FitClipAllocation, CounterSeesAllocations) {
  const std::size_t before = mocap::test::allocation_count();
  auto* vector = new std::vector<int>(100);
  const std::size_t after = mocap::test::allocation_count();
  delete vector;
  EXPECT_GE(after - before, 2u);
}

TEST(FitClipAllocation, SamplersRunWithoutAllocating) {
  const LoadedClip loaded = synthetic_clip(SynthKind::run, 2.0);
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const FittedClip fitted = fit_clip(skeleton, raw, FitSettings{0.01, 120.0});
  const LoopClip loop = build_loop_clip(skeleton, raw, 10, 96);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  std::vector<double> channels(skeleton.channel_count());

  const std::size_t before = mocap::test::allocation_count();
  bool all_ran = true;
  for (int step = 0; step < 200; ++step) {
    const double time = step * 0.0137;
    all_ran &= FittedSampleJob{&fitted, time, local}.Run();
    all_ran &= LocalToWorldJob{&skeleton, local, world}.Run();
    all_ran &= FittedDofSampleJob{&fitted, time, channels}.Run();
    all_ran &= FittedWorldJob{&fitted, time, world}.Run();
    all_ran &= LoopSampleJob{&loop, time * 50.0, local}.Run();
    all_ran &= LocalToWorldJob{&skeleton, local, world}.Run();
    all_ran &= !FittedSampleJob{&fitted, std::nan(""), local}.Run();  // failing Run too
    all_ran &= !LoopSampleJob{&loop, std::nan(""), local}.Run();
  }
  const std::size_t allocations = mocap::test::allocation_count() - before;
  EXPECT_TRUE(all_ran);
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace mocap::motion::test
