#include "clip_building.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/loop_search.hpp"

namespace mocap::cli {

namespace {

std::optional<std::size_t> parse_frame(std::string_view text) {
  std::size_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, error] = std::from_chars(text.data(), end, value);
  if (text.empty() || error != std::errc() || ptr != end) return std::nullopt;
  return value;
}

// Longest sum of bone lengths from the root to any bone tip: the largest lever arm an angle
// channel can have.
double longest_chain(const motion::Skeleton& skeleton) {
  std::vector<double> reach(skeleton.bone_count(), 0.0);
  double longest = 0.0;
  for (const int b : skeleton.evaluation_order()) {
    const auto bone = static_cast<std::size_t>(b);
    const int parent = skeleton.bone(bone).parent;
    reach[bone] =
        skeleton.bone(bone).length + (parent < 0 ? 0.0 : reach[static_cast<std::size_t>(parent)]);
    longest = std::max(longest, reach[bone]);
  }
  return longest;
}

}  // namespace

LoopRequest parse_loop_request(std::string_view text) {
  if (text == "auto") return LoopRequest{};
  const std::size_t colon = text.find(':');
  if (colon != std::string_view::npos) {
    const auto start = parse_frame(text.substr(0, colon));
    const auto end = parse_frame(text.substr(colon + 1));
    if (start && end) return LoopRequest{false, *start, *end};
  }
  throw UsageError(
      "--loop: expected 'auto' or a window A:B of 0-based frames (e.g. 42:130), got '" +
      std::string(text) + "'");
}

motion::FittedClip fit_loaded_clip(const LoadedClip& clip, double tolerance,
                                   const motion::ProgressCallback& progress) {
  try {
    return motion::fit_clip(*clip.skeleton.skeleton, *clip.raw,
                            motion::FitSettings{.tolerance = tolerance, .fps = clip.raw->fps()},
                            progress);
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.motion_source + ": cannot fit: " + e.what());
  }
}

motion::LoopSettings loop_settings(const motion::Skeleton& skeleton,
                                   std::optional<double> tolerance) {
  motion::LoopSettings settings;
  if (!tolerance) return settings;
  if (!std::isfinite(*tolerance) || *tolerance <= 0.0)
    throw UsageError("--tolerance must be a finite distance > 0 (ASF length units), got " +
                     format_double(*tolerance));
  settings.length_tolerance = *tolerance;
  const double chain = longest_chain(skeleton);
  if (chain > 0.0) settings.angle_tolerance = *tolerance / chain * 180.0 / std::numbers::pi;
  return settings;
}

motion::LoopClip build_loaded_loop(const LoadedClip& clip, const LoopRequest& request,
                                   const motion::LoopSettings& settings,
                                   const motion::ProgressCallback& progress) {
  const motion::Skeleton& skeleton = *clip.skeleton.skeleton;
  try {
    // The automatic build_loop_clip overload is exactly this search, then the build.
    const motion::LoopWindow window =
        request.automatic ? motion::find_loop_window(skeleton, *clip.raw, settings.search, progress)
                          : motion::LoopWindow{request.start_frame, request.end_frame, 0.0, false};
    if (progress) progress({"loop: building the loop", 0, 0, 0});
    return motion::build_loop_clip(skeleton, *clip.raw, window, settings);
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.motion_source + ": cannot loop: " + e.what());
  } catch (const std::runtime_error& e) {
    // find_loop_window: even the best window scores above max_score.
    throw UsageError(clip.motion_source + ": cannot loop: " + e.what());
  }
}

}  // namespace mocap::cli
