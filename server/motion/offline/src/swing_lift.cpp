#include "swing_lift.hpp"

#include <algorithm>
#include <cmath>
#include <span>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

namespace mocap::motion::detail {

namespace {

// At most this many smoothing sweeps of the lift's changes (keep_steps).
constexpr int kMaxSmoothingSweeps = 400;

struct FootPose {
  glm::dvec3 ankle{0.0}, ball{0.0}, toe{0.0};
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
};

FootPose foot_pose(std::span<const WorldPose> w, const LegBones& leg) {
  const WorldPose& foot = w[static_cast<std::size_t>(leg.foot)];
  return {foot.origin, foot.tip, w[static_cast<std::size_t>(leg.toes)].tip, foot.rotation};
}

// A need-preserving smoothing of one signal: the running maximum over +-w frames, then a
// Gaussian average truncated to +-w (every frame averaged over is at least the original).
std::vector<double> smooth_need(const std::vector<double>& need, double window_frames) {
  const auto w = static_cast<std::ptrdiff_t>(std::ceil(std::max(window_frames, 0.0)));
  const auto n = static_cast<std::ptrdiff_t>(need.size());
  std::vector<double> peak(need.size()), out(need.size());
  for (std::ptrdiff_t f = 0; f < n; ++f) {
    double m = 0.0;
    for (std::ptrdiff_t g = std::max<std::ptrdiff_t>(0, f - w); g <= std::min(n - 1, f + w); ++g)
      m = std::max(m, need[static_cast<std::size_t>(g)]);
    peak[static_cast<std::size_t>(f)] = m;
  }
  const double sigma = std::max(0.5 * static_cast<double>(w), 1e-9);
  for (std::ptrdiff_t f = 0; f < n; ++f) {
    double sum = 0.0, weights = 0.0;
    for (std::ptrdiff_t g = std::max<std::ptrdiff_t>(0, f - w); g <= std::min(n - 1, f + w); ++g) {
      const double d = static_cast<double>(g - f) / sigma;
      const double weight = std::exp(-0.5 * d * d);
      sum += weight * peak[static_cast<std::size_t>(g)];
      weights += weight;
    }
    out[static_cast<std::size_t>(f)] = sum / weights;
  }
  return out;
}

}  // namespace

// Shortfall of a foot below its asked heights (ankle, ball, toe), 0 when met.
double shortfall(const FootPose& foot, const std::array<double, 3>& asked) {
  return std::max({asked[0] - foot.ankle.y, asked[1] - foot.ball.y, asked[2] - foot.toe.y, 0.0});
}

// Largest frame-to-frame change of `channels` over the clip, `before` + `change`.
double largest_step(const std::vector<double>& before, const std::vector<double>& change,
                    std::size_t frames, std::size_t width,
                    const std::vector<std::size_t>& channels) {
  double largest = 0.0;
  for (std::size_t f = 1; f < frames; ++f)
    for (const std::size_t c : channels)
      largest =
          std::max(largest, std::abs(before[f * width + c] + change[f * width + c] -
                                     before[(f - 1) * width + c] - change[(f - 1) * width + c]));
  return largest;
}

// Smoothness before the floor: while the lifted motion steps further in a frame than
// `max_step`, the changes the lift made are smoothed ([1 2 1] / 4 over swing frames, planted
// frames held at no change), which gives back some height where the lift needed a jump.
void keep_steps(AmcMotion& motion, const std::vector<double>& before,
                const std::vector<int>& planted, double max_step) {
  const std::size_t frames = motion.frame_count;
  const std::size_t width = motion.channels_per_frame;
  std::vector<double> change(motion.values.size());
  std::vector<std::size_t> channels;
  for (std::size_t i = 0; i < change.size(); ++i) change[i] = motion.values[i] - before[i];
  for (std::size_t c = 0; c < width; ++c)
    for (std::size_t f = 0; f < frames; ++f)
      if (change[f * width + c] != 0.0) {
        channels.push_back(c);
        break;
      }
  const double allowed = std::max(
      max_step,
      largest_step(before, std::vector<double>(change.size(), 0.0), frames, width, channels));
  std::vector<double> next = change;
  for (int sweep = 0; sweep < kMaxSmoothingSweeps; ++sweep) {
    if (largest_step(before, change, frames, width, channels) <= allowed) break;
    for (std::size_t f = 0; f < frames; ++f) {
      if (planted[f] >= 0) continue;
      for (const std::size_t c : channels) {
        const double left = f > 0 ? change[(f - 1) * width + c] : change[f * width + c];
        const double right = f + 1 < frames ? change[(f + 1) * width + c] : change[f * width + c];
        next[f * width + c] = 0.25 * left + 0.5 * change[f * width + c] + 0.25 * right;
      }
    }
    change.swap(next);
  }
  for (std::size_t i = 0; i < change.size(); ++i) motion.values[i] = before[i] + change[i];
}

SwingLiftReport lift_swing_foot(LegIk& ik, AmcMotion& motion, const AmcMotion& naive,
                                const std::vector<int>& planted,
                                const std::array<std::vector<glm::dvec3>, 3>& source_points,
                                const SwingLiftOptions& options) {
  const std::size_t frames = motion.frame_count;
  const LegBones& leg = ik.bones();
  const auto row_of = [&](std::size_t f) {
    return std::span<double>(motion.values.data() + f * motion.channels_per_frame,
                             motion.channels_per_frame);
  };
  std::vector<std::array<double, 3>> asked(frames);
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t p = 0; p < 3; ++p)
      asked[f][p] = options.floor +
                    std::clamp(source_points[p][f].y - options.floor, 0.0, options.clearance_band);
  SwingLiftReport report;
  const std::vector<double> before = motion.values;
  std::vector<char> lifted(frames, 0);
  // First the foot pitches toe-up about the ankle (its own dofs: the cheapest way up for a
  // full-size foot on a short leg): the toe rises by the smoothed shortfall of the foot.
  std::vector<double> raise(frames, 0.0);
  for (std::size_t f = 0; f < frames; ++f)
    if (planted[f] < 0) raise[f] = shortfall(foot_pose(ik.world(row_of(f)), leg), asked[f]);
  const std::vector<double> smooth_raise = smooth_need(raise, options.window_frames);
  for (std::size_t f = 0; f < frames; ++f) {
    if (planted[f] >= 0 || smooth_raise[f] <= 0.0) continue;
    const FootPose foot = foot_pose(ik.world(row_of(f)), leg);
    ik.lift_point(row_of(f), naive.frame(f), ContactPoint::toe, foot.toe.y + smooth_raise[f],
                  LegIk::LiftDofs::foot);
    lifted[f] = 1;
    report.max_pitch =
        std::max(report.max_pitch,
                 std::acos(std::clamp(
                     glm::dot(glm::normalize(foot.toe - foot.ankle),
                              glm::normalize(foot_pose(ik.world(row_of(f)), leg).toe - foot.ankle)),
                     -1.0, 1.0)));
  }
  // Then what the pitch (or the foot's limits) left short: the ankle rises, by the leg.
  std::vector<double> lift(frames, 0.0);
  for (std::size_t f = 0; f < frames; ++f)
    if (planted[f] < 0) lift[f] = shortfall(foot_pose(ik.world(row_of(f)), leg), asked[f]);
  const std::vector<double> smooth_lift = smooth_need(lift, options.window_frames);
  for (std::size_t f = 0; f < frames; ++f) {
    if (planted[f] >= 0 || smooth_lift[f] <= 0.0) continue;
    const FootPose foot = foot_pose(ik.world(row_of(f)), leg);
    // The lowest point of the foot up by the missing height, by hip and knee.
    const bool toe_lower = foot.toe.y < foot.ball.y;
    ik.lift_point(row_of(f), naive.frame(f), toe_lower ? ContactPoint::toe : ContactPoint::ball,
                  (toe_lower ? foot.toe.y : foot.ball.y) + smooth_lift[f], LegIk::LiftDofs::leg);
    lifted[f] = 1;
    report.max_lift = std::max(report.max_lift, smooth_lift[f]);
  }
  if (options.max_step > 0.0) keep_steps(motion, before, planted, options.max_step);
  report.lifted_frames = static_cast<std::size_t>(std::count(lifted.begin(), lifted.end(), 1));
  return report;
}

}  // namespace mocap::motion::detail
