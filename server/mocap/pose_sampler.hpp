#pragma once
// Sampling modes of `mocap sample --mode` (and `mocap play`): each turns a loaded clip into world
// poses at arbitrary times. raw, fit and loop copy the clip, add the form they need and evaluate
// it with motion::ClipSampler, as mocapd does. Adding a mode is one entry in
// sample_modes() (pose_sampler.cpp).

#include <functional>
#include <memory>
#include <optional>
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
  // Channel values at `time` (Skeleton::channel_dofs layout, AMC units), the dof_values pose
  // kind; valid until the next call. UsageError for modes without a channel sampler.
  virtual std::span<const double> channels(double time);
};

// Options some modes need: fit (tolerance, required) and loop (window, optional tolerance).
struct SampleSettings {
  std::optional<double> tolerance;  // --tolerance: world distance, ASF length units
  std::string loop;                 // --loop A:B | auto; empty when not given
  // The clip before --retarget, when the sampled clip is retargeted: its loop keeps that clip's
  // cycle, as mocapd's does (ClipBuilder::add_retargeted_loop).
  const motion::Clip* retargeted_from = nullptr;
};

struct SampleMode {
  std::string name;
  std::string description;
  // Throws UsageError for settings the mode cannot use or lacks.
  std::function<std::unique_ptr<PoseSampler>(const motion::Clip&, const SampleSettings&)> make;
};

const std::vector<SampleMode>& sample_modes();
std::vector<std::string> sample_mode_names();

// The sampler of `mode_name` for `clip`; UsageError for unknown modes.
std::unique_ptr<PoseSampler> make_pose_sampler(const std::string& mode_name,
                                               const motion::Clip& clip,
                                               const SampleSettings& settings = {});

}  // namespace mocap::cli
