#include "clip_building.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "command.hpp"
#include "json_writer.hpp"
#include "mocap/motion/clip_builder.hpp"
#include "mocap/motion/loop_builder.hpp"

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

motion::LoopChoice LoopRequest::choice() const noexcept {
  if (!automatic)
    return {.kind = motion::LoopChoice::Kind::window,
            .start_frame = start_frame,
            .end_frame = end_frame};
  return {.kind = any_window ? motion::LoopChoice::Kind::automatic_any
                             : motion::LoopChoice::Kind::automatic};
}

LoopRequest parse_loop_request(std::string_view text) {
  if (text == "auto") return LoopRequest{};
  if (text == "auto-any") return LoopRequest{.automatic = true, .any_window = true};
  const std::size_t colon = text.find(':');
  if (colon != std::string_view::npos) {
    const auto start = parse_frame(text.substr(0, colon));
    const auto end = parse_frame(text.substr(colon + 1));
    if (start && end)
      return LoopRequest{.automatic = false, .start_frame = *start, .end_frame = *end};
  }
  throw UsageError(
      "--loop: expected 'auto', 'auto-any' or a window A:B of 0-based frames (e.g. 42:130), got '" +
      std::string(text) + "'");
}

void add_fit(motion::Clip& clip, double tolerance, const motion::ProgressCallback& progress) {
  try {
    motion::ClipBuilder::add_fit(clip, motion::FitChoice{.tolerance = tolerance}, progress);
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.origin.motion_file + ": cannot fit: " + e.what());
  }
}

motion::FittedClip fit_loaded_clip(const motion::Clip& clip, double tolerance,
                                   const motion::ProgressCallback& progress) {
  motion::Clip fitted = clip;
  add_fit(fitted, tolerance, progress);
  return std::move(*fitted.fitted);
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

void add_loop(motion::Clip& clip, const LoopRequest& request, const motion::LoopSettings& settings,
              const motion::ProgressCallback& progress, const motion::Clip* retargeted_from) {
  motion::LoopBuild build;
  build.settings = settings;
  build.required = true;
  build.choice = request.choice();
  try {
    if (retargeted_from)
      motion::ClipBuilder::add_retargeted_loop(clip, *retargeted_from, build, progress);
    else
      motion::ClipBuilder::add_loop(clip, build, progress);
  } catch (const std::invalid_argument& e) {
    throw UsageError(clip.origin.motion_file + ": cannot loop: " + e.what());
  } catch (const std::runtime_error& e) {
    // find_loop_window: even the best window scores above max_score.
    throw UsageError(clip.origin.motion_file + ": cannot loop: " + e.what());
  }
}

void print_loop_warning(const std::string& motion_file, const motion::LoopReport& report) {
  if (!report.warning.empty())
    std::cerr << "warning: " << motion_file << ": " << report.warning << '\n';
}

motion::LoopClip build_loaded_loop(const motion::Clip& clip, const LoopRequest& request,
                                   const motion::LoopSettings& settings,
                                   const motion::ProgressCallback& progress) {
  motion::Clip looped = clip;
  add_loop(looped, request, settings, progress);
  return std::move(*looped.loop);
}

}  // namespace mocap::cli
