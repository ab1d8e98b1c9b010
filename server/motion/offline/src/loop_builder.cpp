#include "mocap/motion/loop_builder.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "channel_pose.hpp"
#include "heading_frame.hpp"
#include "loop_measure.hpp"
#include "loop_yaw.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/loop_seam.hpp"
#include "mocap/motion/periodic_fit.hpp"

namespace mocap::motion {
namespace {

using Complex = std::complex<double>;

// Below this net yaw per cycle the circle's centre is too far away to be worth using.
constexpr double kStraightBelowRadians = 1e-6;
constexpr std::size_t kSeamCycle = 3;  // loop seam jumps are measured between cycles 3 and 4

// Horizontal plane as complex numbers w = z + i x, so that a yaw by theta about +Y is the
// multiplication by e^{i theta}.
Complex horizontal(const glm::dvec3& p) noexcept { return {p.z, p.x}; }

void check_settings(const LoopSettings& settings) {
  if (!std::isfinite(settings.angle_tolerance) || settings.angle_tolerance <= 0.0)
    throw std::invalid_argument("loop clip: angle_tolerance must be finite and > 0 degrees, got " +
                                std::to_string(settings.angle_tolerance));
  if (!std::isfinite(settings.length_tolerance) || settings.length_tolerance <= 0.0)
    throw std::invalid_argument("loop clip: length_tolerance must be finite and > 0, got " +
                                std::to_string(settings.length_tolerance));
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

using Jumps = detail::Changes;

Jumps seam_jumps(const std::vector<glm::dvec3> (&p)[5], double dt) {
  return detail::joint_changes(p, dt);
}

using detail::world_joints;

}  // namespace

namespace {

// The root over the window and its blend margins, sample i at frame `first + i`: the heading
// (unwrapped), the swing quaternion's x and z, the height and the horizontal position.
struct RootSamples {
  std::vector<double> heading, swing_x, swing_z, height;
  std::vector<Complex> position;
};

RootSamples sample_root(const RawClip& clip, std::size_t first, std::size_t samples) {
  RootSamples root{std::vector<double>(samples), std::vector<double>(samples),
                   std::vector<double>(samples), std::vector<double>(samples),
                   std::vector<Complex>(samples)};
  for (std::size_t i = 0; i < samples; ++i) {
    const LocalPose& pose = clip.frame_pose(first + i)[0];
    const detail::HeadingSplit split = detail::split_heading(pose.rotation);
    root.heading[i] = split.heading;
    root.swing_x[i] = split.swing_x;
    root.swing_z[i] = split.swing_z;
    root.height[i] = pose.translation.y;
    root.position[i] = horizontal(pose.translation);
  }
  unwrap_angles_in_place(root.heading, 2.0 * std::numbers::pi);
  return root;
}

// World joints of every frame of the clip, and the root's unwrapped world heading per frame.
struct ClipJoints {
  std::vector<std::vector<glm::dvec3>> joints;
  std::vector<double> heading;
};

ClipJoints clip_joints(const Skeleton& skeleton, const RawClip& clip) {
  const std::size_t frames = clip.frame_count();
  ClipJoints out{std::vector<std::vector<glm::dvec3>>(frames), std::vector<double>(frames)};
  std::vector<WorldPose> world(skeleton.bone_count());
  for (std::size_t f = 0; f < frames; ++f) {
    world_joints(skeleton, clip.frame_pose(f), world, out.joints[f]);
    out.heading[f] = detail::split_heading(world[0].rotation).heading;
  }
  unwrap_angles_in_place(out.heading, 2.0 * std::numbers::pi);
  return out;
}

// An angle channel that flips by nearly half a turn in one frame (a wrist near its Euler
// singularity) can unwrap into a whole turn over the cycle although every pose repeats: the
// value at B is that at A plus k turns. The same rotations with the k turns taken off again at
// the cycle's largest step (where the unwrap added them) make the channel periodic.
void undo_whole_turns(std::vector<double>& channel, std::size_t ia, std::size_t ib, double turn) {
  const double turns = std::round((channel[ib] - channel[ia]) / turn);
  if (turns == 0.0 || std::abs(channel[ib] - channel[ia] - turns * turn) > turn / 8.0) return;
  std::size_t largest = ia;
  for (std::size_t i = ia; i < ib; ++i)
    if (std::abs(channel[i + 1] - channel[i]) > std::abs(channel[largest + 1] - channel[largest]))
      largest = i;
  for (std::size_t i = largest + 1; i < channel.size(); ++i) channel[i] -= turns * turn;
}

// Closes one channel's cycle (cross-fade around the seam, or spread the mismatch where too
// little recorded motion surrounds it) and fits it periodically.
struct CycleFitter {
  bool crossfade;
  std::size_t n;  // frames per cycle
  SeamBlendSpan blend;
  double dt;
  double period;

  PeriodicCubicBSpline operator()(std::span<const double> values, double tolerance) const {
    const std::vector<double> closed =
        crossfade ? crossfade_seam(values, n, blend) : spread_seam_mismatch(values);
    return fit_periodic_to_tolerance(UniformSamples{0.0, dt, closed}, period, tolerance, false)
        .spline;
  }
};

// The samples a window's cycle is fitted from: the window and the blend margins around it.
// Sample i is frame `first + i`, so frame A is sample `used.before` and frame B sample
// `used.before + n`.
struct CycleSamples {
  std::size_t a, b, n;
  bool crossfade;  // false: too little recorded motion around the seam, the mismatch is spread
  SeamBlendSpan used;
  std::size_t first, samples;
};

CycleSamples plan_cycle_samples(const RawClip& clip, std::size_t a, std::size_t b,
                                const LoopSearchOptions& search) {
  const std::size_t n = b - a;
  const double wanted_frames = std::round(search.seam_blend_seconds * clip.fps());
  const SeamBlendSpan blend =
      choose_seam_blend(a, b, clip.frame_count(), static_cast<std::size_t>(wanted_frames));
  // Too little recorded motion around the seam to cross-fade over: close the window by
  // spreading the end mismatch instead (values and end slopes).
  const bool crossfade = blend.width() >= kMinSeamBlendFrames;
  const SeamBlendSpan used = crossfade ? blend : SeamBlendSpan{};
  return {a, b, n, crossfade, used, a - used.before, n + 1 + used.width()};
}

// Where the window's cycle starts and how it repeats: heading, yaw and stride per cycle.
struct CycleGeometry {
  std::size_t a, b, ia, ib, n;
  double psi0;
  double yaw;
  bool turning;
  Complex unturn, stride, centre;
  double path_yaw_weight;  // detail::CycleYaw::path_weight
};

CycleGeometry cycle_geometry(const ClipJoints& joints, const RootSamples& root,
                             const CycleSamples& span) {
  std::vector<glm::dvec3> roots(joints.joints.size());
  for (std::size_t f = 0; f < roots.size(); ++f) roots[f] = joints.joints[f][0];
  const detail::CycleYaw cycle_yaw = detail::estimate_cycle_yaw(
      roots, joints.heading, detail::body_size(joints.joints), span.a, span.b);
  CycleGeometry cycle{span.a,
                      span.b,
                      span.used.before,
                      span.used.before + span.n,
                      span.n,
                      root.heading[span.used.before],
                      cycle_yaw.yaw,
                      std::abs(cycle_yaw.yaw) >= kStraightBelowRadians,
                      {},
                      {},
                      {},
                      cycle_yaw.path_weight};
  cycle.unturn = std::polar(1.0, -cycle.psi0);
  cycle.stride = cycle.unturn * (root.position[cycle.ib] - root.position[cycle.ia]);
  cycle.centre = cycle.turning ? cycle.stride / (1.0 - std::polar(1.0, cycle.yaw)) : Complex();
  return cycle;
}

// The root's curves (LoopClip::kRootCurves, in their order), appended to `curves`. The
// periodic parts are defined at every sample time t (negative before A, past T after B): for a
// cyclic motion q(t + T) = q(t), which is what the seam blend compares.
void fit_root_curves(const RootSamples& root, const CycleGeometry& cycle, const CycleSamples& span,
                     const CycleFitter& fit_cycle, const LoopSettings& settings,
                     std::vector<PeriodicCubicBSpline>& curves) {
  const std::size_t samples = span.samples;
  std::vector<double> heading_residual(samples), u_re(samples), u_im(samples);
  for (std::size_t i = 0; i < samples; ++i) {
    const double cycles =
        (static_cast<double>(i) - static_cast<double>(cycle.ia)) / static_cast<double>(cycle.n);
    heading_residual[i] = root.heading[i] - cycle.psi0 - cycle.yaw * cycles;
    const Complex d = cycle.unturn * (root.position[i] - root.position[cycle.ia]);
    const Complex u = cycle.turning ? std::polar(1.0, -cycle.yaw * cycles) * (d - cycle.centre)
                                    : d - cycle.stride * cycles;
    u_re[i] = u.real();
    u_im[i] = u.imag();
  }
  const double angle_tolerance_rad = settings.angle_tolerance * std::numbers::pi / 180.0;
  // A quaternion component moves by half the angle.
  const double swing_tolerance = 0.5 * angle_tolerance_rad;
  curves.push_back(fit_cycle(root.height, settings.length_tolerance));
  curves.push_back(fit_cycle(heading_residual, angle_tolerance_rad));
  curves.push_back(fit_cycle(root.swing_x, swing_tolerance));
  curves.push_back(fit_cycle(root.swing_z, swing_tolerance));
  curves.push_back(fit_cycle(u_re, settings.length_tolerance));
  curves.push_back(fit_cycle(u_im, settings.length_tolerance));
}

// Root rotation channels at A (radians, rx ry rz), for LoopDofSampleJob's choice of angle
// branches.
glm::dvec3 root_angles_at(const Skeleton& skeleton, const RawClip& clip, std::size_t a) {
  glm::dvec3 angles{0.0};
  const BoneConstants& root_bone = skeleton.bone(0);
  for (std::size_t k = 0; k < root_bone.channel_count; ++k) {
    const Dof dof = skeleton.channel_dofs()[root_bone.channel_offset + k];
    if (is_angle(dof))
      angles[static_cast<int>(dof) - static_cast<int>(Dof::rx)] +=
          to_radians(clip.frame_channels(a)[root_bone.channel_offset + k], clip.angle_unit());
  }
  return angles;
}

// Every non-root channel: its own periodic curve, appended to `curves`; `channel_curve` gets
// each channel's curve index (-1 for the root's channels).
void fit_channel_curves(const Skeleton& skeleton, const RawClip& clip, const CycleSamples& span,
                        const CycleGeometry& cycle, const CycleFitter& fit_cycle,
                        const LoopSettings& settings, std::vector<PeriodicCubicBSpline>& curves,
                        std::vector<int>& channel_curve) {
  const AngleUnit unit = clip.angle_unit();
  const BoneConstants& root_bone = skeleton.bone(0);
  channel_curve.assign(skeleton.channel_count(), -1);
  const double channel_angle_tolerance =
      from_radians(settings.angle_tolerance * std::numbers::pi / 180.0, unit);
  std::vector<double> channel(span.samples);
  for (std::size_t c = 0; c < skeleton.channel_count(); ++c) {
    if (c >= root_bone.channel_offset && c < root_bone.channel_offset + root_bone.channel_count)
      continue;
    for (std::size_t i = 0; i < span.samples; ++i)
      channel[i] = clip.frame_channels(span.first + i)[c];
    const bool angle = is_angle(skeleton.channel_dofs()[c]);
    if (angle) {
      unwrap_angles_in_place(channel, full_turn(unit));
      undo_whole_turns(channel, cycle.ia, cycle.ib, full_turn(unit));
    }
    channel_curve[c] = static_cast<int>(curves.size());
    curves.push_back(
        fit_cycle(channel, angle ? channel_angle_tolerance : settings.length_tolerance));
  }
}

// Seam jumps: the loop's at a seam, the raw clip's typical frame-to-frame change, and the naive
// cut's (..., B-1, B, then A+1, A+2 placed where B's root is).
void measure_seam_jumps(const Skeleton& skeleton, const LoopClip& loop, const ClipJoints& clip,
                        const RootSamples& root, const CycleGeometry& cycle, double dt,
                        LoopReport& report) {
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  std::vector<glm::dvec3> p[5];
  const double seam = static_cast<double>(kSeamCycle) * loop.period();
  for (int j = -2; j <= 2; ++j) {
    LoopSampleJob{&loop, seam + j * dt, local}.Run();
    world_joints(skeleton, local, world, p[j + 2]);
  }
  const Jumps at_loop_seam = seam_jumps(p, dt);

  const std::vector<std::vector<glm::dvec3>>& raw = clip.joints;
  std::vector<double> positions, velocities, accelerations;
  for (std::size_t f = 2; f + 2 < raw.size(); ++f) {
    const std::vector<glm::dvec3> window_around[5] = {raw[f - 2], raw[f - 1], raw[f], raw[f + 1],
                                                      raw[f + 2]};
    const Jumps jumps = seam_jumps(window_around, dt);
    positions.push_back(jumps.position);
    velocities.push_back(jumps.velocity);
    accelerations.push_back(jumps.acceleration);
  }

  const Complex turn_a_to_b = std::polar(1.0, cycle.yaw);
  auto moved = [&](const std::vector<glm::dvec3>& joints) {
    std::vector<glm::dvec3> out(joints.size());
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const Complex w =
          root.position[cycle.ib] + turn_a_to_b * (horizontal(joints[j]) - root.position[cycle.ia]);
      out[j] = glm::dvec3(w.imag(), joints[j].y, w.real());
    }
    return out;
  };
  const std::size_t a = cycle.a, b = cycle.b;
  const std::vector<glm::dvec3> naive[5] = {raw[b - 2], raw[b - 1], raw[b], moved(raw[a + 1]),
                                            moved(raw[a + 2])};
  const Jumps at_naive_cut = seam_jumps(naive, dt);

  report.position = {at_loop_seam.position, median(positions), at_naive_cut.position};
  report.velocity = {at_loop_seam.velocity, median(velocities), at_naive_cut.velocity};
  report.acceleration = {at_loop_seam.acceleration, median(accelerations),
                         at_naive_cut.acceleration};
}

// The loop's report: the window, its geometry and seam, what the window says about the action
// and a synthesised transition, and the seam jumps measured on the built loop.
LoopReport loop_report(const Skeleton& skeleton, const LoopClip& loop, const LoopWindow& window,
                       double score, const CycleSamples& span, const CycleGeometry& cycle,
                       const RootSamples& root, const ClipJoints& joints, double dt) {
  LoopReport report;
  report.start_frame = span.a;
  report.end_frame = span.b;
  report.period_s = loop.period();
  report.yaw_per_cycle_deg = cycle.yaw * 180.0 / std::numbers::pi;
  report.seam_heading_yaw_deg = (root.heading[cycle.ib] - cycle.psi0) * 180.0 / std::numbers::pi;
  report.path_yaw_weight = cycle.path_yaw_weight;
  report.score = score;
  report.turning = cycle.turning;
  report.seam_blend_before_s = static_cast<double>(span.used.before) * dt;
  report.seam_blend_after_s = static_cast<double>(span.used.after) * dt;
  report.seam_crossfade = span.crossfade;
  report.has_action = window.has_action;
  report.action_first = window.action_first;
  report.action_last = window.action_last;
  report.warning = window.warning;
  report.note = window.note;
  for (const PeriodicCubicBSpline& curve : loop.curves())
    report.control_points += curve.control_point_count();
  report.stride = loop.root_motion(loop.period()).position - loop.root_motion(0.0).position;
  measure_seam_jumps(skeleton, loop, joints, root, cycle, dt, report);
  report.transition = window.transition;
  if (window.median_position > 0.0) {
    report.position.raw_median = window.median_position;
    report.velocity.raw_median = window.median_velocity;
    report.acceleration.raw_median = window.median_acceleration;
  }
  if (window.transition.synthesized) {
    report.start_frame = window.transition.kept_first;
    report.end_frame = window.transition.kept_last;
  }
  const auto ratio = [](const SeamJump& jump) {
    return jump.raw_median > 0.0 ? jump.loop / jump.raw_median : 0.0;
  };
  report.seam_ratio =
      std::max({ratio(report.position), ratio(report.velocity), ratio(report.acceleration)});
  return report;
}

}  // namespace

LoopClip build_loop_clip(const Skeleton& skeleton, const RawClip& clip, const LoopWindow& window,
                         const LoopSettings& settings) {
  check_settings(settings);
  const LoopWindow scored =
      score_loop_window(skeleton, clip, window.start_frame, window.end_frame, settings.search);
  const double dt = 1.0 / clip.fps();
  const CycleSamples span =
      plan_cycle_samples(clip, scored.start_frame, scored.end_frame, settings.search);
  const double period = static_cast<double>(span.n) * dt;
  const RootSamples root = sample_root(clip, span.first, span.samples);
  // World joints of every frame: the yaw estimate, the clip's median changes and the naive cut.
  const ClipJoints joints = clip_joints(skeleton, clip);
  const CycleGeometry cycle = cycle_geometry(joints, root, span);

  LoopClip loop(skeleton, clip.angle_unit());
  loop.period_ = period;
  loop.start_position_ = clip.frame_pose(span.a)[0].translation;
  loop.start_heading_ = cycle.psi0;
  loop.yaw_per_cycle_ = cycle.yaw;
  loop.turning_ = cycle.turning;
  loop.stride_re_ = cycle.stride.real();
  loop.stride_im_ = cycle.stride.imag();
  loop.centre_re_ = cycle.centre.real();
  loop.centre_im_ = cycle.centre.imag();
  const CycleFitter fit_cycle{span.crossfade, span.n, span.used, dt, period};
  fit_root_curves(root, cycle, span, fit_cycle, settings, loop.curves_);
  loop.root_angles_at_start_ = root_angles_at(skeleton, clip, span.a);
  fit_channel_curves(skeleton, clip, span, cycle, fit_cycle, settings, loop.curves_,
                     loop.channel_curve_);
  loop.blend_ = span.used;
  loop.report_ = loop_report(skeleton, loop, window, scored.score, span, cycle, root, joints, dt);
  return loop;
}

LoopClip build_loop_clip(const Skeleton& skeleton, const RawClip& clip, std::size_t start_frame,
                         std::size_t end_frame, const LoopSettings& settings) {
  return build_loop_clip(skeleton, clip, LoopWindow{start_frame, end_frame, 0.0}, settings);
}

LoopClip build_loop_clip(const Skeleton& skeleton, const RawClip& clip,
                         const LoopSettings& settings) {
  return build_loop_clip(skeleton, clip, find_loop_window(skeleton, clip, settings.search),
                         settings);
}

}  // namespace mocap::motion
