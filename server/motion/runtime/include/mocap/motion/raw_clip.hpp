#pragma once
// A motion clip played back from its AMC frames, sampled at any time.
//
// Frame i is at t = i / fps. Between frames every channel moves linearly (angles the shortest
// way round, RawDofSampleJob), and every other quantity is that pose through the Acclaim
// equations: RawSampleJob's local poses are DofsToLocalJob of RawDofSampleJob's channels, to
// rounding. Rates (time derivatives) are the slopes of the segment between two frames; at a
// frame time, of the segment that starts there (the last frame: the one that ends there).
// Times outside [0, duration] are clamped. A one-frame clip has duration 0 and gives its frame at
// every time. Everything the samplers need is precomputed at construction.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

class RawClip {
 public:
  static constexpr double kDefaultFps = 120.0;  // no AMC file carries a rate; CMU/HDM05 use 120

  // Throws std::invalid_argument when the motion does not match the skeleton's channel layout,
  // has no frames, values that are not finite or beyond kMaxMagnitude (naming frame and
  // channel) or a frame whose local pose is not finite, or fps is not positive.
  RawClip(const Skeleton& skeleton, const AmcMotion& motion, double fps = kDefaultFps);
  static RawClip build(const Skeleton& skeleton, const AmcMotion& motion,
                       double fps = kDefaultFps) {
    return RawClip(skeleton, motion, fps);
  }

  double fps() const noexcept { return fps_; }
  std::size_t frame_count() const noexcept { return frame_count_; }
  double frame_time(std::size_t frame) const noexcept { return static_cast<double>(frame) / fps_; }
  double duration() const noexcept { return frame_time(frame_count_ - 1); }
  std::size_t bone_count() const noexcept { return bone_count_; }
  std::size_t channel_count() const noexcept { return channel_dofs_.size(); }
  AngleUnit angle_unit() const noexcept { return angle_unit_; }
  std::span<const Dof> channel_dofs() const noexcept { return channel_dofs_; }

  // Local pose of a frame as DofsToLocalJob computes it, except that each rotation may be
  // negated (the same rotation) so that local rotations are continuous in time: a frame's
  // rotation is the one the segment from the previous frame arrives at.
  std::span<const LocalPose> frame_pose(std::size_t frame) const;
  std::span<const double> frame_channels(std::size_t frame) const;  // as in the AMC
  // Change of each channel from frame `frame` to frame + 1 (frame + 1 < frame_count()): angles
  // the shortest way round (shortest_angle_difference), other channels the plain difference.
  std::span<const double> segment_deltas(std::size_t frame) const;

  // Where a time falls: frame `frame` blended towards frame + 1 by `blend` in [0, 1). Clamps to
  // [0, duration]; a time equal to frame_time(i) gives exactly {i, 0}.
  struct Position {
    std::size_t frame = 0;
    double blend = 0.0;
  };
  Position locate(double time) const noexcept;

 private:
  friend struct RawSampleJob;
  // Local poses at u in [0, 1] along the segment from frame `segment` to segment + 1, and with
  // a non-empty `rates` their time derivatives. Allocation-free; RawSampleJob's kernel.
  void sample_segment(std::size_t segment, double u, std::span<LocalPose> output,
                      std::span<LocalPoseRate> rates) const noexcept;
  template <bool kRates>
  void sample_segment_lanes(std::size_t segment, double u, std::span<LocalPose> output,
                            std::span<LocalPoseRate> rates) const noexcept;
  // build_plan's steps: the root's group; every bone's translation plan, returning the bones
  // with rotation dofs; those bones packed into groups of up to four, and their lanes.
  struct RotatedBone;
  void build_plan(const Skeleton& skeleton);
  void plan_root_rotation(const Skeleton& skeleton);
  std::vector<RotatedBone> plan_bones(const Skeleton& skeleton);
  void group_rotations(const Skeleton& skeleton, std::vector<RotatedBone>& rotated);
  void build_lanes(std::size_t frame);
  void choose_series_tiers();
  void make_rotations_continuous();

  // Up to four bones whose rotation dofs fit one axis sequence, composed side by side: lane i of
  // slot s (lane first_lane + 4 s + i) is bone[i]'s factor for axis axes[s], identity where the
  // bone has no dof for that slot. The root is a group of its own (its axis sums in axis_order,
  // then the orientation), so every rotation takes the same four-bones-at-once steps.
  enum class AxisSequence : std::uint8_t {
    other,
    x,
    y,
    z,
    xz,
    yz,
    xyz
  };  // the sampler's fast cases
  struct RotationGroup {
    AxisSequence sequence = AxisSequence::other;
    std::uint32_t first_lane = 0;
    std::uint32_t first_axis = 0;  // into group_axes_
    std::uint32_t slots = 0;
    std::uint32_t size = 0;      // bones in the group
    std::uint32_t bone[4] = {};  // free lanes repeat bone[0] (written first, then overwritten)
    double matrix[9][4] = {};    // each lane's L, entry col * 3 + row (unused for the root)
    bool root = false;
  };
  // The translation and added length of a bone whose translation moves (the root, a bone with
  // translation or length dofs, or whose parent has length dofs), in evaluation order: a
  // child's origin moves with its parent's added length. Arrays of 4 are lanes x y z, lane 3
  // zero.
  struct BonePlan {
    double axis_columns[3][4] = {};   // L by column, for translation dofs
    double base[4] = {};              // root: position; else the parent's direction * length
    double parent_direction[4] = {};  // times the parent's added length
    std::uint32_t bone = 0;
    std::uint32_t parent = 0;  // unused for the root
    std::uint32_t first_linear = 0;
    std::uint32_t linear_count = 0;
    bool root = false;
  };
  // Every other bone: translation (the parent's direction * length) and added length 0.
  struct FixedTranslation {
    double lanes[4] = {};
    std::uint32_t bone = 0;
  };
  struct LinearChannel {
    std::uint32_t channel = 0;
    std::uint32_t lane = 0;  // 0-2: translation x, y, z; 3: added length
  };
  struct LaneSource {  // a rotation channel and the lane whose angle it adds to
    std::uint32_t lane = 0;
    std::uint32_t channel = 0;
  };

  double fps_;
  std::size_t frame_count_ = 0;
  std::size_t bone_count_ = 0;
  AngleUnit angle_unit_ = AngleUnit::degrees;
  std::vector<Dof> channel_dofs_;
  std::vector<double> channels_;  // frame-major, AMC values
  std::vector<double> deltas_;    // frame-major, frame_count - 1 rows: segment_deltas
  std::vector<LocalPose> poses_;  // frame-major
  std::vector<RotationGroup> groups_;
  std::vector<std::uint8_t> group_axes_;   // 0 x, 1 y, 2 z
  std::vector<std::uint8_t> group_tiers_;  // per group slot, as group_axes_: series length
  std::vector<BonePlan> plan_;
  std::vector<FixedTranslation> fixed_translations_;
  std::vector<std::uint32_t> unrotated_bones_;  // no rotation dofs: the identity rotation
  std::vector<LinearChannel> linear_;
  std::vector<LaneSource> lane_sources_;  // in channel order
  std::vector<std::int64_t> sign_lane_;   // per bone: its lane in its group's first slot, or -1
  double root_orientation_[4] = {};       // x y z w
  // Per frame, three arrays of lane_count_ doubles: sin and cos of each lane's half angle
  // (radians; negated in a bone's first-slot lane where frame_pose negates its rotation) and
  // half the lane's change to the next frame.
  std::size_t lane_count_ = 0;
  std::vector<double> lanes_;
};

// Local pose of every bone at `time` seconds: DofsToLocalJob of RawDofSampleJob's channels
// (a time on a frame copies frame_pose exactly).
struct RawSampleJob {
  const RawClip* clip = nullptr;
  double time = 0.0;            // finite; clamped to [0, duration]
  std::span<LocalPose> output;  // clip->bone_count()
  // Optional: d output / dt at the clamped time, the slope of the segment the file comment
  // names; zero for a one-frame clip.
  std::span<LocalPoseRate> rates{};  // empty or clip->bone_count()

  bool Validate() const;
  bool Run() const;
};

// Channel values at `time` seconds, in the AMC's layout and units. Angle channels turn the
// shortest way round between frames (interpolate_angle); other channels blend linearly.
struct RawDofSampleJob {
  const RawClip* clip = nullptr;
  double time = 0.0;         // finite; clamped to [0, duration]
  std::span<double> output;  // clip->channel_count()
  // Optional: d output / dt (units per second), segment_deltas * fps of the segment the file
  // comment names; zero for a one-frame clip.
  std::span<double> rates{};  // empty or clip->channel_count()

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::motion
