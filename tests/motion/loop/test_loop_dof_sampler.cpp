// LoopDofSampleJob: AMC channel values of the loop that DofsToLocalJob turns back into
// LoopSampleJob's pose, with the root's yaw channel accumulating; allocation-free.

#include <cmath>
#include <vector>
#include "mocap/motion/loop_builder.hpp"

#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "loop_test_support.hpp"

namespace mocap::motion::test {
namespace {

TEST(LoopDofSampleJob, ChannelsRebuildTheLoopPose) {
  const LoopedRun run(20.0);
  std::vector<double> channels(run.skeleton.channel_count());
  std::vector<LocalPose> from_dofs(run.skeleton.bone_count());
  std::vector<LocalPose> direct(run.skeleton.bone_count());
  for (const double time : {0.0, 0.31, 0.72, 5.0, 123.4}) {
    ASSERT_TRUE((LoopDofSampleJob{&run.loop, time, channels}.Run()));
    ASSERT_TRUE((DofsToLocalJob{&run.skeleton, channels, run.loop.angle_unit(), from_dofs}.Run()));
    ASSERT_TRUE((LoopSampleJob{&run.loop, time, direct}.Run()));
    for (std::size_t b = 0; b < direct.size(); ++b) {
      EXPECT_NEAR(std::abs(glm::dot(from_dofs[b].rotation, direct[b].rotation)), 1.0, 1e-12)
          << "bone " << b << " at " << time;
      EXPECT_LT(glm::distance(from_dofs[b].translation, direct[b].translation), 1e-9) << b;
    }
  }
}

TEST(LoopDofSampleJob, YawChannelAccumulatesOverCycles) {
  const LoopedRun run(20.0);
  const double period = run.loop.period();
  const double yaw = run.loop.report().yaw_per_cycle_deg;
  ASSERT_GT(yaw, 10.0);
  std::vector<double> at_start(run.skeleton.channel_count());
  std::vector<double> later(run.skeleton.channel_count());
  ASSERT_TRUE((LoopDofSampleJob{&run.loop, 0.0, at_start}.Run()));
  for (const int k : {1, 10, 40}) {  // 40 cycles turn more than a full circle
    ASSERT_TRUE((LoopDofSampleJob{&run.loop, k * period, later}.Run()));
    // ry carries the heading; with the root order XYZ, heading and tilt do not commute, so
    // only to within the few degrees of tilt the run has.
    EXPECT_NEAR(later[4] - at_start[4], k * yaw, 3.0) << k;
    for (std::size_t c = 6; c < later.size(); ++c) EXPECT_NEAR(later[c], at_start[c], 1e-9) << c;
  }
  // Continuous: no branch jumps between samples 1/125 s apart over 40 cycles.
  std::vector<double> previous = at_start;
  double largest_step = 0.0;
  for (double t = 1.0 / kRunFps; t < 40.0 * period; t += 1.0 / kRunFps) {
    ASSERT_TRUE((LoopDofSampleJob{&run.loop, t, later}.Run()));
    // ry only: rx and rz of the order XYZ swap through the gimbal at +-90 degrees of yaw.
    largest_step = std::max(largest_step, std::abs(later[4] - previous[4]));
    previous = later;
  }
  // Stateless, so near the gimbal (ry at +-90 degrees) the job may switch between the two
  // equivalent solutions, which differ there by twice the distance to the gimbal; never by
  // a half or a whole turn.
  EXPECT_LT(largest_step, 20.0);  // degrees per frame
}

TEST(LoopDofSampleJob, RejectsBadJobsAndDoesNotAllocate) {
  const LoopedRun run(0.0);
  std::vector<double> channels(run.skeleton.channel_count());
  std::vector<double> short_output(run.skeleton.channel_count() - 1);
  EXPECT_FALSE((LoopDofSampleJob{nullptr, 0.0, channels}.Run()));
  EXPECT_FALSE((LoopDofSampleJob{&run.loop, std::nan(""), channels}.Run()));
  EXPECT_FALSE((LoopDofSampleJob{&run.loop, 0.0, short_output}.Run()));
  const std::size_t before = mocap::test::allocation_count();
  bool all_ran = true;
  for (int step = 0; step < 200; ++step)
    all_ran &= LoopDofSampleJob{&run.loop, step * 0.37, channels}.Run();
  EXPECT_EQ(mocap::test::allocation_count() - before, 0u);
  EXPECT_TRUE(all_ran);
}

}  // namespace
}  // namespace mocap::motion::test
