#include "clip_choice.hpp"

#include <array>
#include <stdexcept>

namespace mocap::viewer {

ClipChoice choose_clip(const std::vector<ClipSummary>& clips, const std::string& requested,
                       std::optional<SampleMode> mode, const std::string& flag) {
  if (clips.empty()) throw std::runtime_error("the server lists no clips");
  const ClipSummary* chosen = &clips.front();
  if (!requested.empty()) {
    chosen = nullptr;
    std::string known;
    for (const ClipSummary& clip : clips) {
      if (clip.name == requested) chosen = &clip;
      known += (known.empty() ? "" : ", ") + clip.name;
    }
    if (!chosen)
      throw std::runtime_error(flag + " \"" + requested +
                               "\": the server has no such clip (it has " + known + ")");
  }
  const SampleMode picked = mode.value_or(chosen->has_loop ? SampleMode::loop : SampleMode::fit);
  if (picked == SampleMode::loop && !chosen->has_loop)
    throw std::runtime_error("--mode loop: clip \"" + chosen->name + "\" has no seamless loop");
  return {*chosen, picked};
}

PoseFrame first_pose_with_fallback(PoseSource& source, ClipChoice& choice, bool mode_explicit,
                                   double time) {
  const std::array<double, 1> times{time};
  try {
    return source.poses(choice.clip.name, choice.mode, times).at(0);
  } catch (const std::runtime_error&) {
    if (mode_explicit || choice.mode == SampleMode::raw) throw;
  }
  choice.mode = SampleMode::raw;
  return source.poses(choice.clip.name, choice.mode, times).at(0);
}

}  // namespace mocap::viewer
