#include "pose_sampler.hpp"

#include <optional>
#include <stdexcept>
#include <vector>

#include "clip_building.hpp"
#include "command.hpp"
#include "mocap/motion/clip_sampler.hpp"

namespace mocap::cli {

namespace {

// The clip's evaluation in one mode through motion::ClipSampler: world poses (frames and tips)
// and, on first request, channel values. The fit mode's world poses come from FittedWorldJob
// (float lanes, within 1e-4 of the double reference), as mocapd serves fit-mode world kinds;
// the reference path only for a skeleton FittedWorldJob refuses. Members in this order: the
// samplers point into clip_.
class ClipModeSampler final : public PoseSampler {
 public:
  ClipModeSampler(motion::Clip clip, motion::SampleMode mode)
      : clip_(std::move(clip)),
        mode_(mode),
        world_sampler_(clip_, mode_, motion::SampleKind::world_tips, false),
        world_(clip_.skeleton.bone_count()) {}
  // Loop mode: t = 0 starts the cycle; the tool takes any later time.
  double begin_time() const override { return 0.0; }
  double end_time() const override { return world_sampler_.end_time(); }
  std::span<const motion::WorldPose> sample(double time) override {
    world_sampler_.sample(time, {.world = world_});
    return world_;
  }
  // Loop mode: the root's channels accumulate (translation along the path, ry with the
  // heading).
  std::span<const double> channels(double time) override {
    if (!channel_sampler_) {
      channel_sampler_.emplace(clip_, mode_, motion::SampleKind::dof_values, false);
      channels_.resize(clip_.skeleton.channel_count());
    }
    channel_sampler_->sample(time, {.channels = channels_});
    return channels_;
  }

 private:
  motion::Clip clip_;
  motion::SampleMode mode_;
  motion::ClipSampler world_sampler_;
  std::vector<motion::WorldPose> world_;
  std::optional<motion::ClipSampler> channel_sampler_;
  std::vector<double> channels_;
};

std::unique_ptr<PoseSampler> make_raw(const motion::Clip& clip, const SampleSettings& settings) {
  if (settings.tolerance) throw UsageError("--tolerance applies to --mode fit and loop only");
  if (!settings.loop.empty()) throw UsageError("--loop applies to --mode loop only");
  return std::make_unique<ClipModeSampler>(clip, motion::SampleMode::raw);
}

std::unique_ptr<PoseSampler> make_fitted(const motion::Clip& clip, const SampleSettings& settings) {
  if (!settings.tolerance)
    throw UsageError("--mode fit needs --tolerance U (world distance, ASF length units)");
  if (!settings.loop.empty()) throw UsageError("--loop applies to --mode loop only");
  motion::Clip fitted = clip;
  add_fit(fitted, *settings.tolerance);
  return std::make_unique<ClipModeSampler>(std::move(fitted), motion::SampleMode::fit);
}

std::unique_ptr<PoseSampler> make_loop(const motion::Clip& clip, const SampleSettings& settings) {
  if (settings.loop.empty())
    throw UsageError("--mode loop needs --loop A:B, --loop auto or --loop auto-any");
  const LoopRequest request = parse_loop_request(settings.loop);
  motion::Clip looped = clip;
  add_loop(looped, request, loop_settings(looped.skeleton, settings.tolerance), {},
           settings.retargeted_from);
  print_loop_warning(looped.origin.motion_file, looped.loop->report());
  return std::make_unique<ClipModeSampler>(std::move(looped), motion::SampleMode::loop);
}

}  // namespace

std::span<const double> PoseSampler::channels(double /*time*/) {
  throw UsageError("--kind dof_values is not available here (raw, fit and loop modes have it)");
}

const std::vector<SampleMode>& sample_modes() {
  static const std::vector<SampleMode> modes{
      {"raw",
       "AMC frames; between frames each channel moves linearly (angles the short way) and the "
       "pose is their forward kinematics, as mocapd serves raw mode",
       make_raw},
      {"fit", "B-spline fit of the joint channels within --tolerance U (world distance)",
       make_fitted},
      {"loop",
       "seamless travelling loop of the cycle --loop A:B|auto; t = 0 starts the cycle, any "
       "t >= 0 is valid",
       make_loop},
  };
  return modes;
}

std::vector<std::string> sample_mode_names() {
  std::vector<std::string> names;
  for (const SampleMode& mode : sample_modes()) names.push_back(mode.name);
  return names;
}

std::unique_ptr<PoseSampler> make_pose_sampler(const std::string& mode_name,
                                               const motion::Clip& clip,
                                               const SampleSettings& settings) {
  for (const SampleMode& mode : sample_modes()) {
    if (mode.name != mode_name) continue;
    return mode.make(clip, settings);
  }
  std::string known;
  for (const std::string& name : sample_mode_names()) known += (known.empty() ? "" : ", ") + name;
  throw UsageError("--mode: unknown mode '" + mode_name + "' (known: " + known + ")");
}

}  // namespace mocap::cli
