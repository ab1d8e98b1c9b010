#pragma once
// Seamless cycles from multilevel periodic B-splines: every channel of a window A..B is a sum
// of periodic uniform cubic B-splines over the period T, level k with base * 2^k control
// points. The seam mismatch of the window (value and slope at B against A) is closed first by
// two smooth bumps, a quarter cycle wide, on either side of the seam: curves with the bandwidth
// of level 0, so the coarse levels absorb them, while the fine levels fit the residual detail,
// which the correction leaves as it was. Every level is periodic, so the sum is C2 across
// every seam by construction.
//
// Root horizontal translation (root tx, tz) travels: its level 0 carries the drift
// (y_B - y_A) / T, so each cycle starts where the last ended. Unlike LoopClip the heading does
// not accumulate (root rotations are periodic channels), so this form suits cycles that do not
// turn (net yaw per cycle is spread like any other mismatch). See docs/multilevel.md.

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/loop_search.hpp"
#include "mocap/motion/periodic_bspline.hpp"
#include "mocap/motion/periodic_fit.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

// Sum of periodic levels over one period (level 0 may carry a drift).
class MultilevelPeriodicSpline {
 public:
  MultilevelPeriodicSpline() = default;
  explicit MultilevelPeriodicSpline(std::vector<PeriodicCubicBSpline> levels);

  std::size_t level_count() const noexcept { return levels_.size(); }
  std::span<const PeriodicCubicBSpline> levels() const noexcept { return levels_; }
  double value(double t) const noexcept;
  double value(double t, std::span<const double> level_weights) const noexcept;  // missing = 0
  std::size_t control_point_count() const noexcept;

 private:
  std::vector<PeriodicCubicBSpline> levels_;
};

struct MultilevelLoopSettings {
  double angle_tolerance = 0.05;        // per-channel, degrees (radians clips: converted)
  double length_tolerance = 0.002;      // per-channel, ASF units
  std::size_t base_control_points = 4;  // level 0 per cycle; >= 4
  std::size_t max_levels = 10;          // >= 1
  // The seam mismatch (value and slope at B against A) is closed by smooth bumps over this
  // fraction of the period on each side of the seam, half the mismatch each side; the
  // default matches level 0's knot spacing (a quarter cycle), so the bumps are coarse-band.
  double seam_width = 0.25;      // (0, 0.5]
  std::size_t slope_window = 6;  // samples per end-slope parabola; 0: match values only

  FitOptions fit{};
};

class MultilevelLoop {
 public:
  const Skeleton& skeleton() const noexcept { return skeleton_; }
  AngleUnit angle_unit() const noexcept { return angle_unit_; }
  double period() const noexcept { return period_; }
  std::size_t start_frame() const noexcept { return start_frame_; }
  std::size_t end_frame() const noexcept { return end_frame_; }
  std::size_t bone_count() const noexcept { return skeleton_.bone_count(); }
  std::size_t channel_count() const noexcept { return channels_.size(); }
  std::span<const MultilevelPeriodicSpline> channels() const noexcept { return channels_; }
  std::size_t control_point_count() const noexcept;
  // Largest |loop - seam-corrected sample| per channel (channel units). Levels stop at the
  // tolerance or below one control point per sample phase (never interpolating the noise), so
  // a noisy channel may end above its tolerance; this says by how much.
  std::span<const double> channel_errors() const noexcept { return channel_errors_; }

 private:
  friend MultilevelLoop build_multilevel_loop(const Skeleton&, const RawClip&, const LoopWindow&,
                                              const MultilevelLoopSettings&);
  MultilevelLoop(const Skeleton& skeleton, AngleUnit unit)
      : skeleton_(skeleton), angle_unit_(unit) {}

  Skeleton skeleton_;
  AngleUnit angle_unit_;
  double period_ = 0.0;
  std::size_t start_frame_ = 0;
  std::size_t end_frame_ = 0;
  std::vector<MultilevelPeriodicSpline> channels_;
  std::vector<double> channel_errors_;
};

// Throws std::invalid_argument for a window outside the clip, reversed or under 12 frames, a
// clip that does not match the skeleton, or bad settings (each named).
MultilevelLoop build_multilevel_loop(const Skeleton& skeleton, const RawClip& clip,
                                     const LoopWindow& window,
                                     const MultilevelLoopSettings& settings = {});

// Local pose at `time` seconds (0 = frame A, any finite time, many cycles on); optional level
// weights as for MultilevelSampleJob. Allocation-free.
struct MultilevelLoopSampleJob {
  const MultilevelLoop* loop = nullptr;
  double time = 0.0;
  std::span<const double> level_weights;
  std::span<LocalPose> output;  // loop->bone_count()

  bool Validate() const;
  bool Run() const;
};

// Seam and fidelity of any loop given as a pose function of loop time (0 = frame A). Seam
// jumps are world-space (root and every bone tip), measured at the seam between cycles 3 and
// 4 with p_j the joints at seam + j dt: position |p1 - p0|, velocity |(p1 - p0) - (p0 - p-1)|
// / dt, acceleration |(p2 - 2 p1 + p0) - (p0 - 2 p-1 + p-2)| / dt^2 (LoopReport's measures).
// raw_* are the medians of the same measures between consecutive raw frames of the window.
// Fidelity: loop at (f - A) dt against raw frame f for f in A..B.
struct LoopQuality {
  double seam_position = 0.0, seam_velocity = 0.0, seam_acceleration = 0.0;
  double raw_position = 0.0, raw_velocity = 0.0, raw_acceleration = 0.0;
  double max_error = 0.0;  // fidelity, length units
  double rms_error = 0.0;
};
using LoopPoseFn = std::function<void(double time, std::span<LocalPose> output)>;
LoopQuality measure_loop_quality(const Skeleton& skeleton, const RawClip& clip,
                                 std::size_t start_frame, std::size_t end_frame, double period,
                                 const LoopPoseFn& pose);

}  // namespace mocap::motion
