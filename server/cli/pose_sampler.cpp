#include "pose_sampler.hpp"

#include "command.hpp"
#include "pose_evaluator.hpp"

namespace mocap::cli {

namespace {

// Frames as recorded, blended between neighbours (RawClip).
class RawPoseSampler final : public PoseSampler {
 public:
  explicit RawPoseSampler(const LoadedClip& clip)
      : clip_(*clip.raw), evaluator_(*clip.skeleton.skeleton) {}
  double begin_time() const override { return 0.0; }
  double end_time() const override { return clip_.duration(); }
  std::span<const motion::WorldPose> sample(double time) override {
    return evaluator_.from_clip(clip_, time);
  }

 private:
  const motion::RawClip& clip_;
  PoseEvaluator evaluator_;
};

}  // namespace

const std::vector<SampleMode>& sample_modes() {
  static const std::vector<SampleMode> modes{
      {"raw", "AMC frames, interpolated between neighbouring frames",
       [](const LoadedClip& clip) -> std::unique_ptr<PoseSampler> {
         return std::make_unique<RawPoseSampler>(clip);
       }},
      {"fit", "B-spline fit of the joint channels (not available yet)", {}},
      {"loop", "seamless travelling loop (not available yet)", {}},
  };
  return modes;
}

std::vector<std::string> sample_mode_names() {
  std::vector<std::string> names;
  for (const SampleMode& mode : sample_modes()) names.push_back(mode.name);
  return names;
}

std::unique_ptr<PoseSampler> make_pose_sampler(const std::string& mode_name,
                                               const LoadedClip& clip) {
  for (const SampleMode& mode : sample_modes()) {
    if (mode.name != mode_name) continue;
    if (!mode.make) throw UsageError("--mode " + mode_name + " is not available yet");
    return mode.make(clip);
  }
  std::string known;
  for (const std::string& name : sample_mode_names()) known += (known.empty() ? "" : ", ") + name;
  throw UsageError("--mode: unknown mode '" + mode_name + "' (known: " + known + ")");
}

}  // namespace mocap::cli
