#include "clip_store.hpp"

#include <stdexcept>

#include <fmt/format.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::daemon {

LoadedClip::LoadedClip(std::string clip_name, motion::AsfSkeleton asf_skeleton,
                       const motion::AmcMotion& motion, double fps)
    : name(std::move(clip_name)),
      asf(std::move(asf_skeleton)),
      skeleton(asf),
      raw(skeleton, motion, fps) {}

ClipSet::ClipSet(std::vector<std::shared_ptr<const LoadedClip>> clips) : clips_(std::move(clips)) {}

std::shared_ptr<const LoadedClip> ClipSet::find(std::string_view name) const noexcept {
  for (const auto& clip : clips_)
    if (clip->name == name) return clip;
  return nullptr;
}

std::shared_ptr<const LoadedClip> make_demo_clip() {
  motion::AsfSkeleton skeleton = motion::make_synthetic_skeleton();
  const double seconds = 4.0 * motion::synth_stride_seconds(motion::SynthKind::run);
  const motion::AmcMotion motion =
      motion::make_synthetic_motion(skeleton, motion::SynthKind::run, seconds, 120.0);
  return std::make_shared<const LoadedClip>(std::string(kDemoClipName), std::move(skeleton), motion,
                                            120.0);
}

std::shared_ptr<const ClipSet> build_clip_set(const std::vector<ClipSpec>& specs) {
  std::vector<std::shared_ptr<const LoadedClip>> clips;
  if (specs.empty()) clips.push_back(make_demo_clip());
  for (const ClipSpec& spec : specs) {
    try {
      motion::AsfSkeleton asf = motion::read_asf_file(spec.skeleton);
      const motion::AmcMotion amc = motion::read_amc_file(spec.motion, asf);
      clips.push_back(std::make_shared<const LoadedClip>(spec.name, std::move(asf), amc, spec.fps));
    } catch (const std::exception& e) {
      throw std::runtime_error(
          fmt::format("clip \"{}\" (declared at {}): {}", spec.name, spec.origin, e.what()));
    }
  }
  return std::make_shared<const ClipSet>(std::move(clips));
}

}  // namespace mocap::daemon
