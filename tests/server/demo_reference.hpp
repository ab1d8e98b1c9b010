#pragma once
// mocapd's embedded demo clip (the synthetic run, 4 strides, 120 fps) built here independently
// of the daemon, for checking its answers.

#include <gtest/gtest.h>

#include <vector>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::test {

struct DemoReference {
  motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
  motion::AmcMotion amc = motion::make_synthetic_motion(
      asf, motion::SynthKind::run, 4.0 * motion::synth_stride_seconds(motion::SynthKind::run),
      120.0);
  motion::Skeleton skeleton{asf};
  motion::RawClip clip{skeleton, amc, 120.0};

  // Raw forward kinematics at clip time `time`.
  std::vector<motion::WorldPose> world_at(double time) const {
    std::vector<motion::LocalPose> local(skeleton.bone_count());
    std::vector<motion::WorldPose> world(skeleton.bone_count());
    EXPECT_TRUE((motion::RawSampleJob{&clip, time, local}.Run()));
    EXPECT_TRUE((motion::LocalToWorldJob{&skeleton, local, world}.Run()));
    return world;
  }
};

}  // namespace mocap::test
