#include "mocap/motion/loop_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "heading_frame.hpp"
#include "loop_measure.hpp"
#include "loop_yaw.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/loop_seam.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {
namespace {

// The seam spreading estimates end slopes from 6 samples and needs twice that many.
constexpr std::size_t kMinWindowFrames = 12;
// How many of the best-scoring windows the calm-seam test looks at.
constexpr std::size_t kCalmCandidates = 4000;
constexpr double kCalmTiers[] = {0.6, 0.7, 0.8, 0.9, 1.0};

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
  if (!std::isfinite(options.calm_seam_fraction) || options.calm_seam_fraction < 0.0)
    throw std::invalid_argument("loop search: calm_seam_fraction must be finite and >= 0, got " +
                                std::to_string(options.calm_seam_fraction));
  if (!std::isfinite(options.seam_blend_seconds) || options.seam_blend_seconds < 0.0)
    throw std::invalid_argument("loop search: seam_blend_seconds must be finite and >= 0, got " +
                                std::to_string(options.seam_blend_seconds));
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

double median_of(std::vector<double> values) {
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// Predicts the seam of the loop build_loop_clip makes from a window: the world joints of
// the cross-fade (loop_seam.hpp) at the seam, from the raw frames, checked against the
// clip's median frame-to-frame changes.
class SeamPredictor {
 public:
  SeamPredictor(const Skeleton& skeleton, const RawClip& clip, const LoopSearchOptions& options)
      // Frames A - 2 .. B + 2 must exist for the 5-frame measures; ratio() checks the span.
      : frames_(clip.frame_count()),
        dt_(1.0 / clip.fps()),
        wanted_(static_cast<std::size_t>(std::round(options.seam_blend_seconds * clip.fps()))),
        joints_(frames_),
        heading_(frames_) {
    std::vector<WorldPose> world(skeleton.bone_count());
    for (std::size_t f = 0; f < frames_; ++f) {
      detail::world_joints(skeleton, clip.frame_pose(f), world, joints_[f]);
      heading_[f] = detail::split_heading(world[0].rotation).heading;
    }
    unwrap_angles_in_place(heading_, 2.0 * std::numbers::pi);
    roots_.resize(frames_);
    for (std::size_t f = 0; f < frames_; ++f) roots_[f] = joints_[f][0];
    body_size_ = detail::body_size(joints_);
    std::vector<double> p, v, a;
    for (std::size_t f = 2; f + 2 < frames_; ++f) {
      const detail::Changes c = detail::joint_changes(&joints_[f - 2], dt_);
      p.push_back(c.position);
      v.push_back(c.velocity);
      a.push_back(c.acceleration);
    }
    if (!p.empty()) {
      median_.position = median_of(p);
      median_.velocity = median_of(v);
      median_.acceleration = median_of(a);
    }
  }

  // Largest ratio of the predicted seam change to the clip's median (infinite when the
  // window leaves no room for the cross-fade).
  double ratio(std::size_t a, std::size_t b) {
    const SeamBlendSpan span = choose_seam_blend(a, b, frames_, wanted_);
    if (span.width() < kMinSeamBlendFrames || span.before < 2 || span.after < 2)
      return std::numeric_limits<double>::infinity();
    // Frame A's placement moved onto frame B's: the cycle's rigid step.
    const glm::dvec3 root_a = joints_[a][0];
    const glm::dvec3 root_b = joints_[b][0];
    const double yaw = detail::estimate_cycle_yaw(roots_, heading_, body_size_, a, b).yaw;
    const double c = std::cos(yaw);
    const double s = std::sin(yaw);
    for (int k = -2; k <= 2; ++k) {
      const double beta = seam_blend_beta(k, span);
      const std::vector<glm::dvec3>& from_b =
          joints_[static_cast<std::size_t>(static_cast<long>(b) + k)];
      const std::vector<glm::dvec3>& from_a =
          joints_[static_cast<std::size_t>(static_cast<long>(a) + k)];
      std::vector<glm::dvec3>& out = blended_[k + 2];
      out.resize(from_b.size());
      for (std::size_t j = 0; j < from_b.size(); ++j) {
        const glm::dvec3 r = from_a[j] - root_a;  // yaw about +Y of (x, z)
        const glm::dvec3 carried(root_b.x + c * r.x + s * r.z, from_a[j].y,
                                 root_b.z - s * r.x + c * r.z);
        out[j] = (1.0 - beta) * from_b[j] + beta * carried;
      }
    }
    const detail::Changes seam = detail::joint_changes(blended_, dt_);
    return std::max({seam.position / median_.position, seam.velocity / median_.velocity,
                     seam.acceleration / median_.acceleration});
  }

 private:
  std::size_t frames_;
  double dt_;
  std::size_t wanted_;
  std::vector<std::vector<glm::dvec3>> joints_;
  std::vector<double> heading_;
  std::vector<glm::dvec3> roots_;
  double body_size_ = 0.0;
  detail::Changes median_;
  std::vector<glm::dvec3> blended_[5];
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
                            const LoopSearchOptions& options, const ProgressCallback& progress) {
  return find_loop_window(skeleton, clip, options, progress, {});
}

LoopWindow find_loop_window(const Skeleton& skeleton, const RawClip& clip,
                            const LoopSearchOptions& options, const ProgressCallback& progress,
                            const LoopWindowFilter& accept) {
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
  // The best windows by score (a bounded max-heap), then the first of them in score order
  // whose predicted seam is calm.
  const auto worse = [](const LoopWindow& x, const LoopWindow& y) { return x.score < y.score; };
  std::vector<LoopWindow> candidates;
  LoopWindow best{0, 0, std::numeric_limits<double>::infinity()};
  for (std::size_t a = 0; a + minimum < frames; ++a) {
    const std::size_t last = std::min(frames - 1, a + maximum);
    for (std::size_t b = a + minimum; b <= last; ++b) {
      if (accept && !accept(a, b)) continue;
      const double score = features.score(a, b);
      if (score < best.score) best = {a, b, score};
      if (options.calm_seam_fraction <= 0.0 || score > options.max_score) continue;
      if (candidates.size() < kCalmCandidates) {
        candidates.push_back({a, b, score});
        std::push_heap(candidates.begin(), candidates.end(), worse);
      } else if (score < candidates.front().score) {
        std::pop_heap(candidates.begin(), candidates.end(), worse);
        candidates.back() = {a, b, score};
        std::push_heap(candidates.begin(), candidates.end(), worse);
      }
    }
    if (progress) progress({"loop search: scoring windows", 0, a + 1, frames - minimum});
  }
  if (!candidates.empty()) {
    std::sort_heap(candidates.begin(), candidates.end(), worse);
    SeamPredictor predictor(skeleton, clip, options);
    std::vector<double> ratios;
    for (const LoopWindow& candidate : candidates) {
      ratios.push_back(predictor.ratio(candidate.start_frame, candidate.end_frame));
      if (progress) progress({"loop search: checking seams", 0, ratios.size(), candidates.size()});
    }
    // The fit adds a little to the predicted seam: prefer the best score with a wide margin,
    // then accept narrower ones up to calm_seam_fraction.
    for (const double tier : kCalmTiers) {
      const double limit = std::min(tier, options.calm_seam_fraction);
      for (std::size_t i = 0; i < candidates.size(); ++i)
        if (ratios[i] <= limit) {
          candidates[i].calm_seam = true;
          return candidates[i];
        }
      if (limit >= options.calm_seam_fraction) break;
    }
  }
  if (!std::isfinite(best.score))
    throw std::runtime_error("loop search: nothing loopable; no window of " +
                             std::to_string(minimum) + " to " + std::to_string(maximum) +
                             " frames is accepted");
  if (!(best.score <= options.max_score))
    throw std::runtime_error(
        "loop search: nothing loopable; the best window " + std::to_string(best.start_frame) + ":" +
        std::to_string(best.end_frame) + " scores " + std::to_string(best.score) + " > max_score " +
        std::to_string(options.max_score));
  return best;
}

}  // namespace mocap::motion
