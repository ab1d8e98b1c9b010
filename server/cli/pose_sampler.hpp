#pragma once
// Sampling modes of `mocap sample --mode`: each turns a loaded clip into world poses at
// arbitrary times. Adding a mode is one entry in sample_modes() (pose_sampler.cpp).

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "clip_loading.hpp"
#include "mocap/motion/pose.hpp"

namespace mocap::cli {

class PoseSampler {
 public:
  virtual ~PoseSampler() = default;
  // Times the mode can be asked for; [begin, end] (end may be +infinity for looping modes).
  virtual double begin_time() const = 0;
  virtual double end_time() const = 0;
  // World pose at `time` (within [begin_time, end_time]); valid until the next call.
  virtual std::span<const motion::WorldPose> sample(double time) = 0;
};

struct SampleMode {
  std::string name;
  std::string description;
  // Empty for a mode that is planned but not implemented yet.
  std::function<std::unique_ptr<PoseSampler>(const LoadedClip&)> make;
};

const std::vector<SampleMode>& sample_modes();
std::vector<std::string> sample_mode_names();

// The sampler of `mode_name` for `clip`; UsageError for unknown or unavailable modes.
std::unique_ptr<PoseSampler> make_pose_sampler(const std::string& mode_name,
                                               const LoadedClip& clip);

}  // namespace mocap::cli
