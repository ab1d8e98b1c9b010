#pragma once
// Evaluation of a motion::Clip (clip.hpp) in one mode and one kind of result, at any time, into
// caller-owned buffers. The one sampler mocapd's pose service, the `mocap` tool, the viewer
// and the benchmarks use.
//
// Modes: raw (the AMC frames, RawClip), fit (the splines, FittedClip), loop (LoopClip). Times
// are clamped to [0, duration] in raw and fit mode; loop mode takes any finite time (any number
// of cycles either way). Rates are the exact time derivatives the motion jobs write alongside
// the values (raw: the slope of the segment between two frames; fit and loop: the splines'
// derivatives), through forward kinematics by the chain rule.
//
// Fit-mode world kinds without rates come from FittedWorldJob (float lanes, within 1e-4 of the
// double FittedSampleJob + LocalToWorldJob reference) unless the skeleton is one it refuses;
// everything else from the double jobs.

#include <cstdint>
#include <span>
#include <vector>

#include "mocap/motion/clip.hpp"
#include "mocap/motion/pose.hpp"

namespace mocap::motion {

enum class SampleMode : std::uint8_t { raw, fit, loop };

enum class SampleKind : std::uint8_t {
  dof_values,        // channel values, Skeleton::channel_dofs layout, AMC units
  local_rotations,   // LocalPose of every bone
  world_transforms,  // WorldPose rotation and origin (tip left as it was)
  world_tips,        // WorldPose rotation, origin and tip
};

const char* sample_mode_name(SampleMode mode) noexcept;  // "raw", "fit", "loop"

// Where a sample goes: the spans of the sampler's kind, sized as the clip's skeleton (channel
// count or bone count); the rate spans only when the sampler has rates. Others stay empty.
struct ClipSampleOutput {
  std::span<double> channels{};
  std::span<double> channel_rates{};
  std::span<LocalPose> local{};
  std::span<LocalPoseRate> local_rates{};
  std::span<WorldPose> world{};
  std::span<WorldPoseRate> world_rates{};
};

class ClipSampler {
 public:
  // std::invalid_argument when the clip lacks the mode's form (fit without a fitted form, loop
  // without a loop). The clip must outlive the sampler. Scratch is allocated here, never while
  // sampling.
  ClipSampler(const Clip& clip, SampleMode mode, SampleKind kind, bool rates);

  const Clip& clip() const noexcept { return *clip_; }
  SampleMode mode() const noexcept { return mode_; }
  SampleKind kind() const noexcept { return kind_; }
  bool rates() const noexcept { return rates_; }
  // Whether world kinds come from FittedWorldJob (see the file comment).
  bool uses_fast_world() const noexcept { return fast_world_; }

  double begin_time() const noexcept;  // 0; -infinity in loop mode
  double end_time() const noexcept;    // the raw duration; +infinity in loop mode
  double clamp_time(double time) const noexcept;

  // Samples at clamp_time(time) (finite), writes `out`, returns the time sampled. Throws
  // std::invalid_argument when `out` does not have the spans the kind and rates need.
  double sample(double time, const ClipSampleOutput& out);

 private:
  void check_output(const ClipSampleOutput& out) const;
  void sample_channels(double time, std::span<double> out, std::span<double> rates) const;
  void sample_local(double time, std::span<LocalPose> out, std::span<LocalPoseRate> rates) const;
  void sample_world(double time, const ClipSampleOutput& out);

  const Clip* clip_;
  SampleMode mode_;
  SampleKind kind_;
  bool rates_;
  bool fast_world_ = false;
  // World kinds through LocalToWorldJob: the local poses (and rates) in between.
  std::vector<LocalPose> local_;
  std::vector<LocalPoseRate> local_rates_;
};

// Whether ClipSampler(clip, mode, kind, rates) uses FittedWorldJob.
bool uses_fast_world(const Clip& clip, SampleMode mode, SampleKind kind, bool rates);

}  // namespace mocap::motion
