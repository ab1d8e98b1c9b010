#pragma once
// Measuring a LoopClip against the raw frames it was built from: world-space deviation over
// the first cycle next to the bound docs/looping.md gives for it.

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include <glm/geometric.hpp>

#include "../fitclip/fitclip_test_support.hpp"
#include "mocap/motion/loop_builder.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion::test {

// Turns a motion whose root order is TX TY TZ RX RY RZ (the synthetic run) at a constant rate
// about the vertical: the heading (RY) grows by `degrees_per_second` and each frame's step
// of the horizontal path is turned by the heading added at that point, so the path bends with
// the body as in a real turning run.
inline void add_constant_turn(AmcMotion& motion, double degrees_per_second, double fps) {
  constexpr std::size_t tx = 0, tz = 2, ry = 4;
  const std::size_t width = motion.channels_per_frame;
  double previous_x = motion.values[tx];
  double previous_z = motion.values[tz];
  for (std::size_t f = 1; f < motion.frame_count; ++f) {
    double* frame = &motion.values[f * width];
    const double* before = &motion.values[(f - 1) * width];  // already turned
    const double step_x = frame[tx] - previous_x;
    const double step_z = frame[tz] - previous_z;
    previous_x = frame[tx];
    previous_z = frame[tz];
    const double turn =
        degrees_per_second * (static_cast<double>(f) - 0.5) / fps * std::numbers::pi / 180.0;
    frame[tx] = before[tx] + step_x * std::cos(turn) + step_z * std::sin(turn);
    frame[tz] = before[tz] - step_x * std::sin(turn) + step_z * std::cos(turn);
    frame[ry] += degrees_per_second * static_cast<double>(f) / fps;
  }
}

inline constexpr double kRunFps = 125.0;  // the synthetic run's stride is 90 frames at 125 fps

// The synthetic run, turning at `degrees_per_second` about the vertical (0: straight), looped.
struct LoopedRun {
  LoadedClip loaded;
  Skeleton skeleton;
  RawClip raw;
  LoopClip loop;
  explicit LoopedRun(double degrees_per_second)
      : loaded(make(degrees_per_second)),
        skeleton(loaded.asf),
        raw(skeleton, loaded.motion, kRunFps),
        loop(build_loop_clip(skeleton, raw, 10, 100)) {}
  static LoadedClip make(double degrees_per_second) {
    LoadedClip out;
    out.asf = make_synthetic_skeleton();
    out.motion = make_synthetic_motion(out.asf, SynthKind::run, 3.0, kRunFps);
    if (degrees_per_second != 0.0) add_constant_turn(out.motion, degrees_per_second, kRunFps);
    return out;
  }
};

// The root origin then every bone tip.
inline std::vector<glm::dvec3> joints_of(std::span<const WorldPose> world) {
  std::vector<glm::dvec3> joints{world[0].origin};
  for (const WorldPose& pose : world) joints.push_back(pose.tip);
  return joints;
}

inline std::vector<glm::dvec3> raw_joints(const Skeleton& skeleton, const RawClip& clip,
                                          std::size_t frame) {
  std::vector<WorldPose> world(skeleton.bone_count());
  LocalToWorldJob{&skeleton, clip.frame_pose(frame), world}.Run();
  return joints_of(world);
}

inline std::vector<glm::dvec3> loop_joints_at(const LoopClip& loop, double time) {
  std::vector<LocalPose> local(loop.bone_count());
  std::vector<WorldPose> world(loop.bone_count());
  LoopSampleJob{&loop, time, local}.Run();
  LocalToWorldJob{&loop.skeleton(), local, world}.Run();
  return joints_of(world);
}

// First-order bound on what the per-channel fit tolerances can move each joint at `frame`:
// every rotation channel of an ancestor moves the joint by at most tolerance x its distance
// from that bone's origin; the root adds three rotations (heading, two swing angles) about
// the root and its translation error.
inline std::vector<double> fit_error_bound(const Skeleton& skeleton, const RawClip& clip,
                                           std::size_t frame, const LoopSettings& settings) {
  std::vector<WorldPose> world(skeleton.bone_count());
  LocalToWorldJob{&skeleton, clip.frame_pose(frame), world}.Run();
  const double angle = settings.angle_tolerance * std::numbers::pi / 180.0;
  const double length = settings.length_tolerance;
  const std::vector<glm::dvec3> joints = joints_of(world);
  std::vector<double> bound(joints.size());
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const glm::dvec3 p = joints[j];
    double sum = std::sqrt(3.0) * length + 3.0 * angle * glm::distance(p, world[0].origin);
    for (int b = j == 0 ? -1 : static_cast<int>(j - 1); b > 0; b = skeleton.bone(b).parent) {
      const BoneConstants& bone = skeleton.bone(static_cast<std::size_t>(b));
      for (std::size_t k = 0; k < bone.channel_count; ++k) {
        const Dof dof = skeleton.channel_dofs()[bone.channel_offset + k];
        const bool rotation = dof == Dof::rx || dof == Dof::ry || dof == Dof::rz;
        sum +=
            rotation ? angle * glm::distance(p, world[static_cast<std::size_t>(b)].origin) : length;
      }
    }
    bound[j] = sum;
  }
  return bound;
}

struct CycleDeviation {
  double worst = 0.0;           // max over the cycle and joints of |loop - raw|
  double worst_excess = 0.0;    // max of |loop - raw| / bound (<= 1 holds the bound)
  double worst_blend = 0.0;     // max deviation inside the seam blend
  double worst_outside = 0.0;   // max deviation outside it (fit error only)
  double worst_mismatch = 0.0;  // max |m_j(k)| over the blend
};

// Deviation of the loop's first cycle from raw frames A..B in world space, against
//   bound_j(i) = factor * weight(i) * |m_j(k)| + fit_j,
// m_j(k) the world mismatch of joint j between frame B + k and frame A + k carried onto B's
// root placement (the cycle's rigid step), weight and k as in loop_seam.hpp.
inline CycleDeviation measure_cycle_deviation(const Skeleton& skeleton, const RawClip& clip,
                                              const LoopClip& loop, const LoopSettings& settings,
                                              double factor) {
  using Complex = std::complex<double>;
  const LoopReport& report = loop.report();
  const std::size_t a = report.start_frame;
  const std::size_t b = report.end_frame;
  const std::size_t n = b - a;
  const SeamBlendSpan span = loop.seam_blend();
  const double dt = 1.0 / clip.fps();
  // Rigid step A -> B on the ground plane (w = z + i x) and its turn.
  const LocalPose& root_a = clip.frame_pose(a)[0];
  const LocalPose& root_b = clip.frame_pose(b)[0];
  const Complex wa(root_a.translation.z, root_a.translation.x);
  const Complex wb(root_b.translation.z, root_b.translation.x);
  const Complex turn = std::polar(1.0, report.yaw_per_cycle_deg * std::numbers::pi / 180.0);
  const auto carried = [&](const glm::dvec3& p) {
    const Complex w = wb + turn * (Complex(p.z, p.x) - wa);
    return glm::dvec3(w.imag(), p.y, w.real());
  };
  CycleDeviation out;
  for (std::size_t i = 0; i <= n; ++i) {
    const std::vector<glm::dvec3> raw = raw_joints(skeleton, clip, a + i);
    const std::vector<glm::dvec3> looped = loop_joints_at(loop, static_cast<double>(i) * dt);
    const std::vector<double> fit = fit_error_bound(skeleton, clip, a + i, settings);
    const double weight = seam_blend_deviation_weight(i, n, span);
    std::vector<glm::dvec3> b_side, a_side;
    if (weight > 0.0) {
      const long k = seam_blend_offset(i, n, span);
      b_side = raw_joints(skeleton, clip, static_cast<std::size_t>(static_cast<long>(b) + k));
      a_side = raw_joints(skeleton, clip, static_cast<std::size_t>(static_cast<long>(a) + k));
    }
    for (std::size_t j = 0; j < raw.size(); ++j) {
      const double deviation = glm::distance(raw[j], looped[j]);
      double mismatch = 0.0;
      if (weight > 0.0) mismatch = glm::distance(b_side[j], carried(a_side[j]));
      const double bound = factor * weight * mismatch + fit[j];
      out.worst = std::max(out.worst, deviation);
      out.worst_excess = std::max(out.worst_excess, deviation / bound);
      out.worst_mismatch = std::max(out.worst_mismatch, mismatch);
      (weight > 0.0 ? out.worst_blend : out.worst_outside) =
          std::max(weight > 0.0 ? out.worst_blend : out.worst_outside, deviation);
    }
  }
  return out;
}

}  // namespace mocap::motion::test
