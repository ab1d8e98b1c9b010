#include "mocap/motion/multilevel_loop.hpp"
#include "mocap/motion/loop_builder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "channel_pose.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "world_joint_error.hpp"

namespace mocap::motion {

MultilevelPeriodicSpline::MultilevelPeriodicSpline(std::vector<PeriodicCubicBSpline> levels)
    : levels_(std::move(levels)) {
  if (levels_.empty()) throw std::invalid_argument("levels must not be empty");
  for (std::size_t k = 1; k < levels_.size(); ++k)
    if (levels_[k].period() != levels_[0].period() || levels_[k].t0() != levels_[0].t0())
      throw std::invalid_argument("levels[" + std::to_string(k) +
                                  "] has another period or t0 than level 0");
}

double MultilevelPeriodicSpline::value(double t) const noexcept {
  double sum = 0.0;
  for (const PeriodicCubicBSpline& level : levels_) sum += level.value(t);
  return sum;
}

double MultilevelPeriodicSpline::value(double t,
                                       std::span<const double> level_weights) const noexcept {
  double sum = 0.0;
  const std::size_t n = std::min(levels_.size(), level_weights.size());
  for (std::size_t k = 0; k < n; ++k)
    if (level_weights[k] != 0.0) sum += level_weights[k] * levels_[k].value(t);
  return sum;
}

std::size_t MultilevelPeriodicSpline::control_point_count() const noexcept {
  std::size_t n = 0;
  for (const PeriodicCubicBSpline& level : levels_) n += level.control_point_count();
  return n;
}

std::size_t MultilevelLoop::control_point_count() const noexcept {
  std::size_t n = 0;
  for (const MultilevelPeriodicSpline& c : channels_) n += c.control_point_count();
  return n;
}

namespace {

void check_settings(const MultilevelLoopSettings& s) {
  if (!(std::isfinite(s.angle_tolerance) && s.angle_tolerance > 0.0))
    throw std::invalid_argument(
        "build_multilevel_loop: settings.angle_tolerance must be finite "
        "and > 0, got " +
        std::to_string(s.angle_tolerance));
  if (!(std::isfinite(s.length_tolerance) && s.length_tolerance > 0.0))
    throw std::invalid_argument(
        "build_multilevel_loop: settings.length_tolerance must be finite "
        "and > 0, got " +
        std::to_string(s.length_tolerance));
  if (s.base_control_points < PeriodicCubicBSpline::kMinControlPoints)
    throw std::invalid_argument(
        "build_multilevel_loop: settings.base_control_points must be "
        ">= 4, got " +
        std::to_string(s.base_control_points));
  if (s.max_levels < 1)
    throw std::invalid_argument("build_multilevel_loop: settings.max_levels must be >= 1, got 0");
  if (!(s.seam_width > 0.0 && s.seam_width <= 0.5))
    throw std::invalid_argument(
        "build_multilevel_loop: settings.seam_width must be in (0, 0.5], "
        "got " +
        std::to_string(s.seam_width));
  if (s.slope_window == 1 || s.slope_window == 2)
    throw std::invalid_argument(
        "build_multilevel_loop: settings.slope_window must be 0 or >= 3, "
        "got " +
        std::to_string(s.slope_window));
}

// Slope (per sample) at x = 0 of the least-squares parabola a + b x + c x^2 through the
// first (or, mirrored, the last) `window` samples, x counting forward in time.
double end_slope(std::span<const double> y, bool at_end, std::size_t window) {
  double s[5] = {0, 0, 0, 0, 0}, r[3] = {0, 0, 0};
  for (std::size_t i = 0; i < window; ++i) {
    const double x = at_end ? -static_cast<double>(i) : static_cast<double>(i);
    const double v = at_end ? y[y.size() - 1 - i] : y[i];
    double p = 1.0;
    for (int k = 0; k < 5; ++k, p *= x) {
      s[k] += p;
      if (k < 3) r[k] += p * v;
    }
  }
  // Normal equations [s0 s1 s2; s1 s2 s3; s2 s3 s4] [a b c] = r, by Cramer's rule.
  const auto det3 = [](double a, double b, double c, double d, double e, double f, double g,
                       double h, double i) {
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  };
  const double det = det3(s[0], s[1], s[2], s[1], s[2], s[3], s[2], s[3], s[4]);
  return det3(s[0], r[0], s[2], s[1], r[1], s[3], s[2], r[2], s[4]) / det;
}

// Makes an inclusive window close in value and slope with corrections confined to
// `width` samples on either side of the seam (half the mismatch each side), so the change has
// the bandwidth of the coarse levels and leaves the middle of the cycle alone.
std::vector<double> close_seam_locally(std::span<const double> y, std::size_t width,
                                       std::size_t slope_window) {
  const double d0 = y.back() - y.front();
  // Curvature is not matched: estimated from a few noisy samples it would push large bumps
  // into the cycle, and the periodic fit is C2 anyway.
  const double d1 = slope_window >= 3
                        ? end_slope(y, true, slope_window) - end_slope(y, false, slope_window)
                        : 0.0;
  // Quintic bumps on u in [0, 1], all flat (value, slope, curvature 0) at u = 1:
  // V: V(0) = 1, V'(0) = V''(0) = 0;  G: G'(0) = 1, G(0) = G''(0) = 0.
  const auto value_bump = [](double u) {
    return 1.0 - u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
  };
  const auto slope_bump = [](double u) {
    const double v = 1.0 - u;
    return v * v * v * (4.0 - 7.0 * v + 3.0 * v * v);
  };
  std::vector<double> out(y.begin(), y.end());
  const double w = static_cast<double>(width);
  const std::size_t last = y.size() - 1;
  for (std::size_t i = 0; i <= width && i <= last; ++i) {
    const double u = static_cast<double>(i) / w;
    const double slope = 0.5 * d1 * w * slope_bump(u);
    out[i] += 0.5 * d0 * value_bump(u) + slope;
    out[last - i] += -0.5 * d0 * value_bump(u) + slope;
  }
  return out;
}

// Hierarchical periodic fit of `target` (inclusive window, last sample = first phase).
MultilevelPeriodicSpline fit_levels(std::span<const double> target, double dt, double period,
                                    double drift_rate, double tolerance,
                                    const MultilevelLoopSettings& s, double& max_error) {
  const std::size_t phases = target.size() - 1;  // distinct sample phases
  std::vector<double> residual(target.begin(), target.end());
  std::vector<PeriodicCubicBSpline> levels;
  for (std::size_t k = 0; k < s.max_levels; ++k) {
    // No level with a control point per sample phase: it would interpolate the sample noise
    // on both sides of the seam and make the seam as rough as the noise.
    const std::size_t n = s.base_control_points << k;
    if (n >= phases || k >= 40) break;
    PeriodicCubicBSpline level = fit_periodic({0.0, dt, residual}, period, n, s.fit);
    if (levels.empty() && drift_rate != 0.0)
      level = PeriodicCubicBSpline(level.t0(), period,
                                   {level.control_points().begin(), level.control_points().end()},
                                   drift_rate);
    const double drift = levels.empty() ? drift_rate : 0.0;
    max_error = 0.0;
    for (std::size_t i = 0; i < residual.size(); ++i) {
      const double t = dt * static_cast<double>(i);
      residual[i] -= level.value(t) - drift * t;
      max_error = std::max(max_error, std::abs(residual[i]));
    }
    levels.push_back(std::move(level));
    if (max_error <= tolerance || n == phases) break;
  }
  return MultilevelPeriodicSpline(std::move(levels));
}

}  // namespace

MultilevelLoop build_multilevel_loop(const Skeleton& skeleton, const RawClip& clip,
                                     const LoopWindow& window,
                                     const MultilevelLoopSettings& settings) {
  check_settings(settings);
  if (clip.channel_count() != skeleton.channel_count() ||
      clip.bone_count() != skeleton.bone_count())
    throw std::invalid_argument("build_multilevel_loop: the clip does not match the skeleton (" +
                                std::to_string(clip.channel_count()) + " vs " +
                                std::to_string(skeleton.channel_count()) + " channels)");
  const std::size_t a = window.start_frame, b = window.end_frame;
  if (b >= clip.frame_count() || a >= b)
    throw std::invalid_argument("build_multilevel_loop: window " + std::to_string(a) + ".." +
                                std::to_string(b) + " is not inside frames 0.." +
                                std::to_string(clip.frame_count() - 1) + " in increasing order");
  if (b - a < 11)
    throw std::invalid_argument("build_multilevel_loop: window " + std::to_string(a) + ".." +
                                std::to_string(b) + " has " + std::to_string(b - a + 1) +
                                " frames; the seam spreading needs at least 12");

  if (settings.base_control_points >= b - a)
    throw std::invalid_argument("build_multilevel_loop: settings.base_control_points " +
                                std::to_string(settings.base_control_points) +
                                " needs a window of more than that many frames (got " +
                                std::to_string(b - a + 1) + ")");
  if (2 * settings.slope_window > b - a + 1)
    throw std::invalid_argument("build_multilevel_loop: settings.slope_window " +
                                std::to_string(settings.slope_window) + " is more than half of " +
                                std::to_string(b - a + 1) + " window frames");
  const AngleUnit unit = clip.angle_unit();
  const double dt = 1.0 / clip.fps();
  const double period = static_cast<double>(b - a) * dt;
  const double angle_tol = from_radians(settings.angle_tolerance * std::numbers::pi / 180.0, unit);
  MultilevelLoop loop(skeleton, unit);
  loop.period_ = period;
  loop.start_frame_ = a;
  loop.end_frame_ = b;
  const BoneConstants& root = skeleton.bone(0);
  for (std::size_t c = 0; c < skeleton.channel_count(); ++c) {
    std::vector<double> y(b - a + 1);
    for (std::size_t f = a; f <= b; ++f) y[f - a] = clip.frame_channels(f)[c];
    const Dof dof = skeleton.channel_dofs()[c];
    const bool angle = is_angle(dof);
    if (angle) unwrap_angles_in_place(y, full_turn(unit));
    const bool travels = c >= root.channel_offset && c < root.channel_offset + root.channel_count &&
                         (dof == Dof::tx || dof == Dof::tz);
    double rate = 0.0;
    if (travels) {
      rate = (y.back() - y.front()) / period;
      for (std::size_t i = 0; i < y.size(); ++i) y[i] -= rate * dt * static_cast<double>(i);
    }
    // Detrended for travelling channels: level 0 adds the drift back.
    const auto width = std::max<std::size_t>(
        3, static_cast<std::size_t>(std::floor(settings.seam_width * static_cast<double>(b - a))));
    const std::vector<double> target = close_seam_locally(y, width, settings.slope_window);
    double error = 0.0;
    loop.channels_.push_back(fit_levels(
        target, dt, period, rate, angle ? angle_tol : settings.length_tolerance, settings, error));
    loop.channel_errors_.push_back(error);
  }
  return loop;
}

bool MultilevelLoopSampleJob::Validate() const {
  return loop != nullptr && std::isfinite(time) && output.size() == loop->bone_count();
}

bool MultilevelLoopSampleJob::Run() const {
  if (!Validate()) return false;
  const std::span<const MultilevelPeriodicSpline> channels = loop->channels();
  detail::local_poses_from_channels(
      loop->skeleton(), loop->angle_unit(),
      [&](std::size_t c) {
        return level_weights.empty() ? channels[c].value(time)
                                     : channels[c].value(time, level_weights);
      },
      output, /*skip_root=*/false);
  return true;
}

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Largest over joints of |sum_j w_j p_j| for five consecutive joint sets p_-2..p_2.
double combination(const std::vector<glm::dvec3>* p, const double (&w)[5], std::size_t joints) {
  double worst = 0.0;
  for (std::size_t j = 0; j < joints; ++j) {
    glm::dvec3 sum(0.0);
    for (int k = 0; k < 5; ++k) sum += w[k] * p[k][j];
    worst = std::max(worst, glm::length(sum));
  }
  return worst;
}

constexpr double kPositionWeights[5] = {0, 0, -1, 1, 0};
constexpr double kVelocityWeights[5] = {0, 1, -2, 1, 0};
constexpr double kAccelerationWeights[5] = {-1, 2, 0, -2, 1};

}  // namespace

LoopQuality measure_loop_quality(const Skeleton& skeleton, const RawClip& clip,
                                 std::size_t start_frame, std::size_t end_frame, double period,
                                 const LoopPoseFn& pose) {
  if (end_frame >= clip.frame_count() || start_frame + 4 > end_frame)
    throw std::invalid_argument("measure_loop_quality: window " + std::to_string(start_frame) +
                                ".." + std::to_string(end_frame) + " is not inside the clip");
  const double dt = 1.0 / clip.fps();
  const std::size_t joints = skeleton.bone_count() + 1;
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  auto loop_joints = [&](double t, std::vector<glm::dvec3>& out) {
    out.resize(joints);
    pose(t, local);
    LocalToWorldJob{&skeleton, local, world}.Run();
    detail::world_joints(world, out);
  };
  LoopQuality q;
  std::vector<glm::dvec3> p[5];
  const double seam = 3.0 * period;
  for (int k = 0; k < 5; ++k) loop_joints(seam + (k - 2) * dt, p[k]);
  q.seam_position = combination(p, kPositionWeights, joints);
  q.seam_velocity = combination(p, kVelocityWeights, joints) / dt;
  q.seam_acceleration = combination(p, kAccelerationWeights, joints) / (dt * dt);

  const std::vector<glm::dvec3> raw = detail::raw_clip_joints(skeleton, clip);
  std::vector<double> pos, vel, acc;
  for (std::size_t f = start_frame + 2; f + 2 <= end_frame; ++f) {
    for (int k = 0; k < 5; ++k) {
      const std::size_t frame = f + static_cast<std::size_t>(k) - 2;
      p[k].assign(raw.begin() + static_cast<std::ptrdiff_t>(frame * joints),
                  raw.begin() + static_cast<std::ptrdiff_t>((frame + 1) * joints));
    }
    pos.push_back(combination(p, kPositionWeights, joints));
    vel.push_back(combination(p, kVelocityWeights, joints) / dt);
    acc.push_back(combination(p, kAccelerationWeights, joints) / (dt * dt));
  }
  q.raw_position = median(pos);
  q.raw_velocity = median(vel);
  q.raw_acceleration = median(acc);

  double sum = 0.0;
  std::vector<glm::dvec3> at;
  for (std::size_t f = start_frame; f <= end_frame; ++f) {
    loop_joints(static_cast<double>(f - start_frame) * dt, at);
    for (std::size_t j = 0; j < joints; ++j) {
      const double d = glm::distance(at[j], raw[f * joints + j]);
      q.max_error = std::max(q.max_error, d);
      sum += d * d;
    }
  }
  q.rms_error = std::sqrt(sum / static_cast<double>((end_frame - start_frame + 1) * joints));
  return q;
}

}  // namespace mocap::motion
