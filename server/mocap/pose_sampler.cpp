#include "pose_sampler.hpp"

#include <limits>
#include <stdexcept>
#include <vector>

#include "clip_building.hpp"
#include "command.hpp"
#include "pose_evaluator.hpp"

namespace mocap::cli {

namespace {

// Runs a dof sample job (RawDofSampleJob, FittedDofSampleJob, LoopDofSampleJob) into `out`.
template <typename Job, typename Clip>
std::span<const double> run_dof_job(const Clip& clip, double time, std::vector<double>& out) {
  const Job job{.clip = &clip, .time = time, .output = out};
  if (!job.Run()) throw std::runtime_error("channel sample job rejected its inputs");
  return out;
}

// Frames as recorded, blended between neighbours (RawClip).
class RawPoseSampler final : public PoseSampler {
 public:
  explicit RawPoseSampler(const LoadedClip& clip)
      : clip_(*clip.raw), evaluator_(*clip.skeleton.skeleton), channels_(clip_.channel_count()) {}
  double begin_time() const override { return 0.0; }
  double end_time() const override { return clip_.duration(); }
  std::span<const motion::WorldPose> sample(double time) override {
    return evaluator_.from_clip(clip_, time);
  }
  std::span<const double> channels(double time) override {
    return run_dof_job<motion::RawDofSampleJob>(clip_, time, channels_);
  }

 private:
  const motion::RawClip& clip_;
  PoseEvaluator evaluator_;
  std::vector<double> channels_;
};

// World poses from the local poses a sample job of a fitted or looped clip writes.
class JobPoseEvaluator {
 public:
  explicit JobPoseEvaluator(const motion::Skeleton& skeleton)
      : skeleton_(&skeleton), local_(skeleton.bone_count()), world_(skeleton.bone_count()) {}
  // Not copyable: a copy would point at the original's skeleton.
  JobPoseEvaluator(const JobPoseEvaluator&) = delete;
  JobPoseEvaluator& operator=(const JobPoseEvaluator&) = delete;

  // `Job` is FittedSampleJob or LoopSampleJob.
  template <typename Job, typename Clip>
  std::span<const motion::WorldPose> run(const Clip& clip, double time) {
    const Job job{.clip = &clip, .time = time, .output = local_};
    if (!job.Run()) throw std::runtime_error("sample job rejected its inputs");
    const motion::LocalToWorldJob fk{.skeleton = skeleton_, .input = local_, .output = world_};
    if (!fk.Run()) throw std::runtime_error("LocalToWorldJob rejected its inputs");
    return world_;
  }

 private:
  const motion::Skeleton* skeleton_;
  std::vector<motion::LocalPose> local_;
  std::vector<motion::WorldPose> world_;
};

// One cubic B-spline per channel, fitted within a world-space tolerance (FittedClip). World
// poses come from FittedWorldJob (float lanes, within 1e-4 of the double FittedSampleJob +
// LocalToWorldJob reference), as mocapd serves fit-mode world kinds; the reference path only
// for a skeleton FittedWorldJob refuses. Members in this order: the evaluator points into
// fitted_'s own skeleton.
class FittedPoseSampler final : public PoseSampler {
 public:
  explicit FittedPoseSampler(motion::FittedClip fitted)
      : fitted_(std::move(fitted)),
        evaluator_(fitted_.skeleton()),
        channels_(fitted_.skeleton().channel_count()),
        world_(fitted_.skeleton().bone_count()),
        fast_(motion::FittedWorldJob{.clip = &fitted_, .time = 0.0, .output = world_}.Validate()) {}
  double begin_time() const override { return 0.0; }
  double end_time() const override { return fitted_.duration(); }
  std::span<const motion::WorldPose> sample(double time) override {
    if (!fast_) return evaluator_.run<motion::FittedSampleJob>(fitted_, time);
    if (!motion::FittedWorldJob{.clip = &fitted_, .time = time, .output = world_}.Run())
      throw std::runtime_error("FittedWorldJob rejected its inputs");
    return world_;
  }
  std::span<const double> channels(double time) override {
    return run_dof_job<motion::FittedDofSampleJob>(fitted_, time, channels_);
  }

 private:
  motion::FittedClip fitted_;
  JobPoseEvaluator evaluator_;
  std::vector<double> channels_;
  std::vector<motion::WorldPose> world_;
  bool fast_;
};

// A seamless travelling loop: t = 0 is the start of the cycle, any later time is valid.
class LoopPoseSampler final : public PoseSampler {
 public:
  explicit LoopPoseSampler(motion::LoopClip loop)
      : loop_(std::move(loop)),
        evaluator_(loop_.skeleton()),
        channels_(loop_.skeleton().channel_count()) {}
  double begin_time() const override { return 0.0; }
  double end_time() const override { return std::numeric_limits<double>::infinity(); }
  std::span<const motion::WorldPose> sample(double time) override {
    return evaluator_.run<motion::LoopSampleJob>(loop_, time);
  }
  // The root's channels accumulate: translation along the path, ry with the heading.
  std::span<const double> channels(double time) override {
    return run_dof_job<motion::LoopDofSampleJob>(loop_, time, channels_);
  }

 private:
  motion::LoopClip loop_;
  JobPoseEvaluator evaluator_;
  std::vector<double> channels_;
};

std::unique_ptr<PoseSampler> make_raw(const LoadedClip& clip, const SampleSettings& settings) {
  if (settings.tolerance) throw UsageError("--tolerance applies to --mode fit and loop only");
  if (!settings.loop.empty()) throw UsageError("--loop applies to --mode loop only");
  return std::make_unique<RawPoseSampler>(clip);
}

std::unique_ptr<PoseSampler> make_fitted(const LoadedClip& clip, const SampleSettings& settings) {
  if (!settings.tolerance)
    throw UsageError("--mode fit needs --tolerance U (world distance, ASF length units)");
  if (!settings.loop.empty()) throw UsageError("--loop applies to --mode loop only");
  return std::make_unique<FittedPoseSampler>(fit_loaded_clip(clip, *settings.tolerance));
}

std::unique_ptr<PoseSampler> make_loop(const LoadedClip& clip, const SampleSettings& settings) {
  if (settings.loop.empty()) throw UsageError("--mode loop needs --loop A:B or --loop auto");
  const LoopRequest request = parse_loop_request(settings.loop);
  return std::make_unique<LoopPoseSampler>(
      build_loaded_loop(clip, request, loop_settings(*clip.skeleton.skeleton, settings.tolerance)));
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

std::unique_ptr<PoseSampler> make_pose_sampler(const std::string& mode_name, const LoadedClip& clip,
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
