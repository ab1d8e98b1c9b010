#pragma once
// A seamless, travelling loop built from one cycle window A..B of a clip by build_loop_clip
// (loop_builder.hpp, offline); this header is what playing it needs.
//
// Every curve is a periodic cubic B-spline over the window's period T = (B - A) / fps, so the
// loop is C2 across every seam by construction; the cycle is closed by cross-fading the
// recorded motion around B into that around A (loop_seam.hpp), or, when the clip has too
// few frames around the window, by spreading the A/B mismatch (spread_seam_mismatch).
//
// Root: its world rotation is split into heading (yaw about world +Y) times a horizontal-axis
// swing. Heading accumulates: psi(t) = psi_A + yaw_per_cycle * t / T + periodic(t). Swing and
// height are periodic. The horizontal position, as the complex number w = z + i x, is
//   w(t) = w_A + e^{i psi_A} (c + e^{i yaw_per_cycle t / T} u(t)),  c = s / (1 - e^{i yaw})
// with u periodic and s the window's stride in the heading frame at A: each cycle starts where
// the last ended, turned by the cycle's net yaw (a turning cycle walks a circle about c). For
// a net yaw below 1e-6 rad the straight form w_A + e^{i psi_A} (s t / T + u(t)) is used.
// The net yaw is the recorded path's turn per cycle for a travelling motion, the heading's for
// one in place (not psi_B - psi_A: the pelvis drifts while a run goes straight).
// t = 0 is the start of the cycle, the seam pose (the cross-fade of frames B and A, so not
// exactly frame A); t may be any finite time (cycle k = floor(t / T)). See docs/looping.md.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <glm/ext/quaternion_double.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/periodic_bspline.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/seam_blend_span.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct LoopWindow;    // loop_search.hpp (offline)
struct LoopSettings;  // loop_builder.hpp (offline)

// A world-space jump across the seam of the loop (max over the root and every bone tip),
// next to the same measure between consecutive frames of the raw clip (median over frames)
// and across the naive loop that cuts frame B back to frame A (A's pose moved onto B's root
// placement). With p_j the joints at seam + j frames (dt apart): position |p1 - p0|,
// velocity |(p1 - p0) - (p0 - p-1)| / dt, acceleration
// |(p2 - 2 p1 + p0) - (p0 - 2 p-1 + p-2)| / dt^2. The loop is measured at the seam between
// cycles 3 and 4.
struct SeamJump {
  double loop = 0.0;
  double raw_median = 0.0;
  double naive_cut = 0.0;
};

// A cycle closed through a synthesised transition (loop_transition.hpp) instead of a recorded
// window: what was kept, how long the transition is, where it starts in the cycle, and how
// still the pivot foot stayed.
struct LoopTransitionReport {
  bool synthesized = false;
  std::size_t kept_first = 0;  // clip frames played as recorded
  std::size_t kept_last = 0;
  double seconds = 0.0;      // transition length
  double start_s = 0.0;      // cycle time where it starts
  double pivot_slide = 0.0;  // length units: largest 3D distance of the planted foot's pin from
                             // the point it is held at
  bool stepped = false;      // the other foot stepped (its stances differ)
  double step_length = 0.0;  // length units
  bool long_transition = false;
};

struct LoopReport {
  std::size_t start_frame = 0;
  std::size_t end_frame = 0;
  double period_s = 0.0;
  glm::dvec3 stride{0.0};  // world root displacement over the first cycle (dy = 0)
  // Net yaw per cycle: the path's turn for a travelling motion, the mean heading change for
  // one in place (path_yaw_weight between); seam_heading_yaw_deg is heading(B) - heading(A),
  // whose difference from it the seam cross-fade absorbs. See docs/looping.md.
  double yaw_per_cycle_deg = 0.0;
  double seam_heading_yaw_deg = 0.0;
  double path_yaw_weight = 0.0;
  double score = 0.0;     // of the window (loop_search.hpp)
  SeamJump position;      // length units
  SeamJump velocity;      // length units / s
  SeamJump acceleration;  // length units / s^2
  std::size_t control_points = 0;
  bool turning = false;  // the circular form of the root path is in use
  // The seam: cross-faded over [-before, after] seconds around it, or (seam_crossfade false,
  // too few frames around the window) the mismatch spread over the cycle.
  bool seam_crossfade = false;
  double seam_blend_before_s = 0.0;
  double seam_blend_after_s = 0.0;
  // The clip's action (loop_action.hpp), when the window was chosen knowing it: frames
  // [action_first, action_last] of the clip. `warning`: a problem, what the loop could not do
  // as asked (an explicit window misses the action, a transition had to be synthesised...);
  // `note`: no problem, how the window was found (the action fills a cyclic clip). Empty when
  // there is nothing to say; callers log the warning as a warning and the note at info.
  bool has_action = false;
  std::size_t action_first = 0;
  std::size_t action_last = 0;
  std::string warning{};
  std::string note{};
  LoopTransitionReport transition{};
  // Largest of the three seam jumps over the clip's median change of the same measure: at most
  // 1, the seam changes like an ordinary frame of the recording.
  double seam_ratio = 0.0;
};

// Root placement of the loop at one time (or, as returned by root_rate, the time derivative
// of each field, per second).
struct LoopRootMotion {
  glm::dvec3 position{0.0};  // world root origin
  double heading = 0.0;      // radians about +Y, accumulated over cycles
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
};

class LoopClip {
 public:
  // Curve order: root height, heading residual, swing x, swing z, the two components of u,
  // then one curve per non-root skeleton channel (in channel order).
  static constexpr std::size_t kRootCurves = 6;

  const Skeleton& skeleton() const noexcept { return skeleton_; }
  AngleUnit angle_unit() const noexcept { return angle_unit_; }
  double period() const noexcept { return period_; }
  std::size_t bone_count() const noexcept { return skeleton_.bone_count(); }
  const LoopReport& report() const noexcept { return report_; }
  std::span<const PeriodicCubicBSpline> curves() const noexcept { return curves_; }
  // Curve of a non-root channel, or nullptr for root channels.
  const PeriodicCubicBSpline* channel_curve(std::size_t channel) const noexcept;

  LoopRootMotion root_motion(double time) const noexcept;
  // d/dt of root_motion(time), field by field, from the curves' derivatives.
  LoopRootMotion root_rate(double time) const noexcept;
  SeamBlendSpan seam_blend() const noexcept { return blend_; }  // in frames

 private:
  friend LoopClip build_loop_clip(const Skeleton&, const RawClip&, const LoopWindow&,
                                  const LoopSettings&);
  LoopClip(const Skeleton& skeleton, AngleUnit angle_unit);

  Skeleton skeleton_;
  AngleUnit angle_unit_;
  double period_ = 0.0;
  std::vector<PeriodicCubicBSpline> curves_;
  std::vector<int> channel_curve_;  // per skeleton channel; -1 for the root's
  glm::dvec3 start_position_{0.0};  // world root origin at frame A (y unused)
  double start_heading_ = 0.0;
  double yaw_per_cycle_ = 0.0;
  bool turning_ = false;
  double stride_re_ = 0.0;  // s, heading frame at A (straight form)
  double stride_im_ = 0.0;
  double centre_re_ = 0.0;  // c (circular form)
  double centre_im_ = 0.0;
  SeamBlendSpan blend_;
  glm::dvec3 root_angles_at_start_{0.0};  // root rx, ry, rz at frame A (radians, unwrapped)
  LoopReport report_;
  friend struct LoopDofSampleJob;
};

// Local pose of every bone at `time` seconds (any finite time, many cycles on). Same
// LocalPose as RawSampleJob, so LocalToWorldJob makes world poses. Allocation-free.
struct LoopSampleJob {
  const LoopClip* clip = nullptr;
  double time = 0.0;
  std::span<LocalPose> output;       // clip->bone_count()
  std::span<LocalPoseRate> rates{};  // optional: d output / dt, empty or clip->bone_count()

  bool Validate() const;
  bool Run() const;
};

// Channel values (Skeleton::channel_dofs layout, angles in the clip's unit, as in an AMC
// frame) at `time`: non-root channels from their curves; the root's translation from the
// accumulated root path and its rotation channels from the accumulated root rotation,
// decomposed in the root's axis order with the angle about Y kept continuous with the
// accumulated heading (so ry keeps growing on a turning loop). DofsToLocalJob of the values
// gives LoopSampleJob's pose. Allocation-free. The rates of the root's rotation channels are
// the Euler angle rates of its angular velocity (not finite where the middle angle is +-90
// degrees, the decomposition's singularity).
struct LoopDofSampleJob {
  const LoopClip* clip = nullptr;
  double time = 0.0;
  std::span<double> output;   // clip->skeleton().channel_count()
  std::span<double> rates{};  // optional: d output / dt (units per second), empty or as output

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::motion
