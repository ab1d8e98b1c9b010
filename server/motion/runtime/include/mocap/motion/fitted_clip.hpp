#pragma once
// A clip stored as one quantized uniform cubic B-spline per channel (quantized_channels.hpp):
// the compact runtime form built offline by fit_clip (clip_fitter.hpp) with a world-space
// error bound that holds for exactly this quantized form.
//
// Channels keep the AMC layout and units; angle channels are unwrapped (consecutive frames
// differ by less than half a turn), so a sampled angle may lie outside the file's range while
// meaning the same rotation. Time is clamped to [0, duration] like RawClip.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/frame_grid.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/quantized_channels.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct ChannelFitReport {
  std::size_t control_points = 0;
  unsigned bits = 0;       // per quantized control point (0: constant channel)
  double max_error = 0.0;  // max over frames of |quantized fit - unwrapped sample|, channel units
  bool interpolated = false;  // needed a control point per sample (the most a channel gets)
};

// What a fit achieved. "Tip" errors are world distances, ASF length units, between FK of the
// fitted channels and FK of the raw frame, over every bone tip and the root, at every frame.
struct FitReport {
  double tolerance = 0.0;
  std::size_t frame_count = 0;
  std::size_t channel_count = 0;
  std::vector<ChannelFitReport> channels;
  double max_tip_error = 0.0;
  double rms_tip_error = 0.0;
  std::size_t control_points = 0;  // over all channels
  std::size_t raw_values = 0;      // frame_count * channel_count
  // Storage: the size of encode_fitted_clip (fitted_clip_format.hpp), i.e. header, channel
  // descriptors and packed codes; everything but the skeleton. Raw: float32 per value
  // (frames x channels x 4).
  std::size_t bytes = 0;
  std::size_t raw_bytes = 0;
  std::size_t refine_rounds = 0;  // world-error measurements during the fit
};

class FittedClip : public FrameGrid {
 public:
  // Throws std::invalid_argument when the channels do not match the skeleton's channels or
  // span a different duration, fps is not finite and > 0, or frame_count < 2. Normally built
  // by fit_clip or decode_fitted_clip.
  FittedClip(Skeleton skeleton, AngleUnit angle_unit, double fps, std::size_t frame_count,
             QuantizedChannels channels, FitReport report);

  std::size_t channel_count() const noexcept { return channels_.channel_count(); }
  const QuantizedChannels& channels() const noexcept { return channels_; }
  const FitReport& report() const noexcept { return report_; }
  // Heap bytes of the decoded form FittedWorldJob reads (besides the packed codes).
  std::size_t decoded_bytes() const noexcept;

  // Per-bone constants of the sampler, in evaluation order (built from the skeleton).
  struct BonePlan {
    glm::dmat3 axis{1.0};              // rotates the vector part: axis * q * axis_inverse
    glm::dvec3 translation_base{0.0};  // parent direction * parent length
    glm::dvec3 parent_direction{0.0};  // scaled by the parent's added length, if any
    std::size_t bone = 0;
    std::size_t parent = 0;  // unused for the root
    std::size_t channel_offset = 0;
    std::size_t channel_count = 0;
    bool root = false;
    bool has_translation = false;  // tx/ty/tz dofs (rotated by the axis)
  };

 private:
  QuantizedChannels channels_;
  FitReport report_;
  std::vector<BonePlan> plan_;
  // Per channel: value = offset + scale * blend, angles in half radians (what the sampler needs).
  struct ChannelAffine {
    double offset = 0.0;
    double scale = 0.0;
  };
  std::vector<ChannelAffine> affine_;

  // The decoded runtime form FittedWorldJob reads (fitted_world.cpp): every non-root channel as
  // float32 control points already in sampler units, laid out as SIMD lanes, and per-bone float
  // constants. Root channels stay on the quantized form, evaluated in double.
  //
  // Rotation lanes come in groups of up to 4 bones sharing an axis sequence (a bone with fewer
  // axes takes identity slots): slot k of a group is 4 consecutive lanes, one per bone, so the
  // spline values land as SoA vectors that compose 4 local rotations at once.
  struct FastGroup {
    std::uint32_t first_lane = 0;
    std::uint32_t slots = 0;     // 1..3 axes, applied in order
    std::uint8_t axis[3] = {};   // 0 x, 1 y, 2 z
    std::uint32_t bone[4] = {};  // kFastMaxBones for an empty bone slot
    float matrix[9][4] = {};     // axis matrix entry (col * 3 + row) per bone
  };
  struct FastBone {
    float direction[4] = {};  // w = 0
    float axis[3][4] = {};    // columns of the axis matrix, w = 0 (translation dofs)
    float length = 0.0f;
    std::uint32_t bone = 0;
    std::uint32_t parent = 0;
    std::int32_t translation_lane[3] = {-1, -1, -1};
    std::int32_t length_lane = -1;
    bool has_translation = false;
    bool has_rotation = false;  // else the local rotation is the identity
  };
  struct FastForm {
    bool usable = false;  // false past kFastMaxBones / kFastMaxLanes or > 3 rotation dofs
    std::size_t root_plan = 0;
    // Per lane, padded to a multiple of 4 (padding lanes read the 4 zeros at points[0..3]).
    std::vector<double> spans_per_second, end, last_span;
    std::vector<std::int32_t> first_point;
    std::vector<float> points;
    std::vector<FastGroup> groups;
    std::vector<FastBone> bones;  // evaluation order, root excluded
  };
  // build_fast_form's steps: the rotated bones (false: a bone with more than 3 rotation dofs),
  // packed into groups; the lanes of groups and linear channels; their float control points.
  struct FastMember;
  void build_fast_form();
  bool collect_rotated_bones(std::vector<FastMember>& members);
  void group_rotated_bones(std::vector<FastMember>& members);
  std::vector<std::int32_t> assign_lanes(const std::vector<FastMember>& members);
  void decode_lanes(std::vector<std::int32_t>& lane_channel);
  FastForm fast_;

  friend struct FittedSampleJob;
  friend struct FittedWorldJob;
};

// Local pose of every bone at `time` seconds: the same LocalPose RawSampleJob gives, so
// LocalToWorldJob (with clip->skeleton()) makes world poses. Allocation-free.
struct FittedSampleJob {
  const FittedClip* clip = nullptr;
  double time = 0.0;            // finite; clamped to [0, duration]
  std::span<LocalPose> output;  // clip->bone_count()
  // Optional: the time derivative of `output` (the splines' derivatives through the same
  // equations; one-sided at 0 and duration, where the splines end).
  std::span<LocalPoseRate> rates{};  // empty or clip->bone_count()

  bool Validate() const;
  bool Run() const;
};

// World pose of every bone at `time` seconds, straight from the decoded float form: SIMD spline
// lanes, 4-wide float sin/cos, float quaternion composition relative to the root (the root in
// double). Matches FittedSampleJob + LocalToWorldJob to ~1e-5 units (tested to 1e-4);
// allocation-free. Validate() is false for skeletons over kFastMaxBones bones or
// kFastMaxLanes non-root channels (use FittedSampleJob + LocalToWorldJob there).
inline constexpr std::size_t kFastMaxBones = 128;
inline constexpr std::size_t kFastMaxLanes = 1024;
struct FittedWorldJob {
  const FittedClip* clip = nullptr;
  double time = 0.0;            // finite; clamped to [0, duration]
  std::span<WorldPose> output;  // clip->bone_count()

  bool Validate() const;
  bool Run() const;
};

// Channel values at `time` seconds, AMC layout and units (angles unwrapped). Allocation-free.
struct FittedDofSampleJob {
  const FittedClip* clip = nullptr;
  double time = 0.0;          // finite; clamped to [0, duration]
  std::span<double> output;   // clip->channel_count()
  std::span<double> rates{};  // optional: d output / dt (units per second), empty or as output

  bool Validate() const;
  bool Run() const;
};

}  // namespace mocap::motion
