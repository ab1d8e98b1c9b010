#include "mocap/motion/loop_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "heading_frame.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {
namespace {

// The seam spreading estimates end slopes from 6 samples and needs twice that many.
constexpr std::size_t kMinWindowFrames = 12;

void check_options(const LoopSearchOptions& options) {
  if (!std::isfinite(options.min_cycle_seconds) || options.min_cycle_seconds <= 0.0)
    throw std::invalid_argument("loop search: min_cycle_seconds must be finite and > 0, got " +
                                std::to_string(options.min_cycle_seconds));
  if (!std::isfinite(options.max_cycle_seconds) || options.max_cycle_seconds < 0.0)
    throw std::invalid_argument("loop search: max_cycle_seconds must be finite and >= 0, got " +
                                std::to_string(options.max_cycle_seconds));
  if (!std::isfinite(options.velocity_weight) || options.velocity_weight < 0.0)
    throw std::invalid_argument("loop search: velocity_weight must be finite and >= 0, got " +
                                std::to_string(options.velocity_weight));
  if (!std::isfinite(options.max_score) || options.max_score <= 0.0)
    throw std::invalid_argument("loop search: max_score must be finite and > 0, got " +
                                std::to_string(options.max_score));
}

void check_clip(const Skeleton& skeleton, const RawClip& clip) {
  if (clip.bone_count() != skeleton.bone_count() ||
      clip.channel_count() != skeleton.channel_count())
    throw std::invalid_argument("loop search: the clip does not match the skeleton (" +
                                std::to_string(clip.bone_count()) + " vs " +
                                std::to_string(skeleton.bone_count()) + " bones)");
}

std::size_t min_window_frames(const RawClip& clip, const LoopSearchOptions& options) {
  const double frames = std::ceil(options.min_cycle_seconds * clip.fps() - 1e-9);
  return std::max(kMinWindowFrames, static_cast<std::size_t>(std::max(frames, 1.0)));
}

// Per frame: joint positions then velocities in the heading frame, 6 numbers per joint.
class PoseFeatures {
 public:
  PoseFeatures(const Skeleton& skeleton, const RawClip& clip, double velocity_weight)
      : joints_(skeleton.bone_count() + 1), frames_(clip.frame_count()) {
    std::vector<glm::dvec3> positions(frames_ * joints_);
    std::vector<WorldPose> world(skeleton.bone_count());
    for (std::size_t f = 0; f < frames_; ++f) {
      LocalToWorldJob{&skeleton, clip.frame_pose(f), world}.Run();
      const glm::dvec3 root = world[0].origin;
      const double heading = detail::split_heading(world[0].rotation).heading;
      const glm::dquat unturn(std::cos(-0.5 * heading), 0.0, std::sin(-0.5 * heading), 0.0);
      auto relative = [&](const glm::dvec3& point) {
        return unturn * glm::dvec3(point.x - root.x, point.y, point.z - root.z);
      };
      positions[f * joints_] = relative(root);
      for (std::size_t b = 0; b < world.size(); ++b)
        positions[f * joints_ + b + 1] = relative(world[b].tip);
    }
    values_.resize(frames_ * joints_ * 6);
    const double fps = clip.fps();
    for (std::size_t f = 0; f < frames_; ++f) {
      const std::size_t before = f == 0 ? 0 : f - 1;
      const std::size_t after = f + 1 == frames_ ? f : f + 1;
      const double rate = fps / static_cast<double>(after - before);
      for (std::size_t j = 0; j < joints_; ++j) {
        const glm::dvec3 p = positions[f * joints_ + j];
        const glm::dvec3 v =
            (positions[after * joints_ + j] - positions[before * joints_ + j]) * rate;
        double* out = &values_[(f * joints_ + j) * 6];
        for (int k = 0; k < 3; ++k) {
          out[k] = p[k];
          out[3 + k] = velocity_weight * v[k];
        }
      }
    }
  }

  double score(std::size_t a, std::size_t b) const noexcept {
    const std::size_t width = joints_ * 6;
    const double* x = &values_[a * width];
    const double* y = &values_[b * width];
    double sum = 0.0;
    for (std::size_t i = 0; i < width; ++i) {
      const double d = x[i] - y[i];
      sum += d * d;
    }
    return std::sqrt(sum / static_cast<double>(joints_));
  }

 private:
  std::size_t joints_;
  std::size_t frames_;
  std::vector<double> values_;
};

}  // namespace

LoopWindow score_loop_window(const Skeleton& skeleton, const RawClip& clip, std::size_t start_frame,
                             std::size_t end_frame, const LoopSearchOptions& options) {
  check_options(options);
  check_clip(skeleton, clip);
  const std::string window =
      "loop window " + std::to_string(start_frame) + ":" + std::to_string(end_frame);
  if (end_frame >= clip.frame_count() || start_frame >= clip.frame_count())
    throw std::invalid_argument(window + " lies outside the clip (frames 0.." +
                                std::to_string(clip.frame_count() - 1) + ")");
  if (end_frame <= start_frame)
    throw std::invalid_argument(window + ": the end frame must come after the start frame");
  const std::size_t minimum = min_window_frames(clip, options);
  if (end_frame - start_frame < minimum)
    throw std::invalid_argument(window + " is " + std::to_string(end_frame - start_frame) +
                                " frames long; the minimum is " + std::to_string(minimum) +
                                " frames (" + std::to_string(options.min_cycle_seconds) + " s at " +
                                std::to_string(clip.fps()) + " fps, at least " +
                                std::to_string(kMinWindowFrames) + ")");
  const PoseFeatures features(skeleton, clip, options.velocity_weight);
  return {start_frame, end_frame, features.score(start_frame, end_frame)};
}

LoopWindow find_loop_window(const Skeleton& skeleton, const RawClip& clip,
                            const LoopSearchOptions& options) {
  check_options(options);
  check_clip(skeleton, clip);
  const std::size_t frames = clip.frame_count();
  const std::size_t minimum = min_window_frames(clip, options);
  if (frames <= minimum)
    throw std::invalid_argument("loop search: the clip has " + std::to_string(frames) +
                                " frames (" + std::to_string(clip.duration()) +
                                " s), too short for a cycle of at least " +
                                std::to_string(minimum) + " frames");
  std::size_t maximum = frames - 1;
  if (options.max_cycle_seconds > 0.0)
    maximum = std::min(
        maximum, static_cast<std::size_t>(std::floor(options.max_cycle_seconds * clip.fps())));
  if (maximum < minimum)
    throw std::invalid_argument("loop search: max_cycle_seconds " +
                                std::to_string(options.max_cycle_seconds) +
                                " is shorter than the minimum cycle");

  const PoseFeatures features(skeleton, clip, options.velocity_weight);
  LoopWindow best{0, 0, std::numeric_limits<double>::infinity()};
  for (std::size_t a = 0; a + minimum < frames; ++a) {
    const std::size_t last = std::min(frames - 1, a + maximum);
    for (std::size_t b = a + minimum; b <= last; ++b) {
      const double score = features.score(a, b);
      if (score < best.score) best = {a, b, score};
    }
  }
  if (!(best.score <= options.max_score))
    throw std::runtime_error(
        "loop search: nothing loopable; the best window " + std::to_string(best.start_frame) + ":" +
        std::to_string(best.end_frame) + " scores " + std::to_string(best.score) + " > max_score " +
        std::to_string(options.max_score));
  return best;
}

}  // namespace mocap::motion
