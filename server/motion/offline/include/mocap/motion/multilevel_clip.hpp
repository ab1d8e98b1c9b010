#pragma once
// A clip whose every channel is a multilevel B-spline (multilevel_bspline.hpp), refined level by
// level until FK of the multilevel pose is within a world-space tolerance of FK of the raw
// pose at every frame, for the root and every bone tip (the bound fit_clip uses).
//
// Level 0 has one span per `coarse_span_seconds` of clip (at least one), so level k has spans
// of coarse_span_seconds / 2^k in every clip: a level is the same frequency band everywhere,
// which is what makes band editing and transplanting between clips meaningful. Each round,
// frames over the tolerance blame channels by lever-arm-weighted residual (as
// blame_weighted_residuals does); every blamed channel gets one more level. A channel whose
// next level would outnumber its samples gets an exact interpolating last level instead.
// Sampling with level weights gives band-limited motion. See docs/multilevel.md.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/frame_grid.hpp"
#include "mocap/motion/multilevel_bspline.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct MultilevelClipSettings {
  double tolerance = 0.01;           // world distance bound, ASF length units; > 0
  double coarse_span_seconds = 1.0;  // level-0 knot spacing (approximately); > 0
  std::size_t max_levels = 16;       // per channel, before the exact fallback; >= 1
  FitOptions fit{};
};

struct MultilevelChannelReport {
  std::size_t levels = 0;
  std::size_t control_points = 0;
  double max_error = 0.0;     // max |fit - unwrapped sample|, channel units
  bool interpolated = false;  // last level is the exact interpolant
};

struct MultilevelFitReport {
  double tolerance = 0.0;
  std::size_t frame_count = 0;
  std::size_t coarse_control_points = 0;  // level 0 of every channel
  std::vector<MultilevelChannelReport> channels;
  std::vector<std::size_t> bone_levels;  // per bone: max levels over its channels (0: no dofs)
  double max_tip_error = 0.0;
  double rms_tip_error = 0.0;
  std::size_t control_points = 0;
  std::size_t rounds = 0;
};

class MultilevelClip : public FrameGrid {
 public:
  // Throws std::invalid_argument when the channels do not match the skeleton, a channel has no
  // levels, fps is not finite and > 0, or frame_count < 2.
  MultilevelClip(Skeleton skeleton, AngleUnit angle_unit, double fps, std::size_t frame_count,
                 std::vector<MultilevelBSpline> channels, MultilevelFitReport report);

  std::size_t channel_count() const noexcept { return channels_.size(); }
  std::span<const MultilevelBSpline> channels() const noexcept { return channels_; }
  const MultilevelFitReport& report() const noexcept { return report_; }
  std::size_t max_level_count() const noexcept;  // over channels

  // A copy with channel `c` replaced (same domain required): the base of every band edit.
  MultilevelClip with_channel(std::size_t c, MultilevelBSpline channel) const;

 private:
  std::vector<MultilevelBSpline> channels_;
  MultilevelFitReport report_;
};

// Throws std::invalid_argument naming the bad setting, for a clip with fewer than 2 frames or
// one that does not match the skeleton.
MultilevelClip fit_multilevel_clip(const Skeleton& skeleton, const RawClip& clip,
                                   const MultilevelClipSettings& settings = {});

// Channel index of `bone_name`'s dof `dof`, or throws std::invalid_argument naming both.
std::size_t find_channel(const Skeleton& skeleton, const std::string& bone_name, Dof dof);

// Clip-level band edits (see multilevel_bspline.hpp for the 1-D ones).
MultilevelClip offset_low_band(const MultilevelClip& clip, std::size_t channel, double offset);
MultilevelClip scale_low_band(const MultilevelClip& clip, std::size_t channel, std::size_t split,
                              double factor, double pivot = 0.0);
// Every channel: levels [0, split) of `low`, levels [split, ...) of `high` time-normalised onto
// low's duration. Needs the same channel layout (count and dofs); `low` provides skeleton,
// fps and frames.
MultilevelClip transplant_high_bands(const MultilevelClip& low, const MultilevelClip& high,
                                     std::size_t split);

// Local pose of every bone at `time` seconds (clamped to [0, duration]). level_weights empty:
// all levels; otherwise sum_k w_k level_k per channel (missing weights are 0). Allocation-free.
struct MultilevelSampleJob {
  const MultilevelClip* clip = nullptr;
  double time = 0.0;
  std::span<const double> level_weights;
  std::span<LocalPose> output;  // clip->bone_count()

  bool Validate() const;
  bool Run() const;
};

// Channel values at `time`, AMC layout and units (angles unwrapped), same weighting.
struct MultilevelDofSampleJob {
  const MultilevelClip* clip = nullptr;
  double time = 0.0;
  std::span<const double> level_weights;
  std::span<double> output;  // clip->channel_count()

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::motion
