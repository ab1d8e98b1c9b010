#pragma once
// Clips used by the fitted/looped clip tests: the synthetic run and shared CMU clips.

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"
#include "shared_data.hpp"

namespace mocap::motion::test {

struct LoadedClip {
  AsfSkeleton asf;
  AmcMotion motion;
};

inline LoadedClip load_shared_clip(const std::string& asf_path, const std::string& amc_path) {
  LoadedClip loaded;
  loaded.asf = read_asf_file(::mocap::test::shared_mocap(asf_path));
  loaded.motion = read_amc_file(::mocap::test::shared_mocap(amc_path), loaded.asf);
  return loaded;
}

inline LoadedClip synthetic_clip(SynthKind kind, double seconds) {
  LoadedClip loaded;
  loaded.asf = make_synthetic_skeleton();
  loaded.motion = make_synthetic_motion(loaded.asf, kind, seconds);
  return loaded;
}

// Largest world distance between two poses over the root origin and every bone tip.
inline double max_joint_distance(std::span<const WorldPose> a, std::span<const WorldPose> b) {
  double worst = glm::distance(a[0].origin, b[0].origin);
  for (std::size_t i = 0; i < a.size(); ++i)
    worst = std::max(worst, glm::distance(a[i].tip, b[i].tip));
  return worst;
}

}  // namespace mocap::motion::test
