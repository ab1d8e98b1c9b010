#include "mocap/motion/raw_clip.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include <glm/mat3x3.hpp>

#include "cpu_clones.hpp"
#include "lanes.hpp"
#include "mocap/motion/angles.hpp"

namespace mocap::motion {
namespace {

[[noreturn]] void fail(const std::string& message) {
  throw std::invalid_argument("RawClip: " + message);
}

void check_layout(const Skeleton& skeleton, const AmcMotion& motion) {
  if (motion.channels_per_frame != skeleton.channel_count())
    fail("motion has " + std::to_string(motion.channels_per_frame) +
         " channels per frame but the skeleton has " + std::to_string(skeleton.channel_count()));
  const std::span<const std::size_t> offsets = skeleton.channel_offsets();
  if (!std::equal(offsets.begin(), offsets.end(), motion.channel_offset.begin(),
                  motion.channel_offset.end()))
    fail("motion channel offsets do not match the skeleton's bones and dofs");
  if (motion.frame_count == 0) fail("motion has no frames");
  if (motion.values.size() != motion.frame_count * motion.channels_per_frame)
    fail("motion has " + std::to_string(motion.values.size()) + " values, expected " +
         std::to_string(motion.frame_count) + " frames x " +
         std::to_string(motion.channels_per_frame) + " channels");
}

// Local spelling so that error messages do not depend on the parser's dof_name().
const char* channel_label(Dof dof) {
  switch (dof) {
    case Dof::rx:
      return "rx";
    case Dof::ry:
      return "ry";
    case Dof::rz:
      return "rz";
    case Dof::tx:
      return "tx";
    case Dof::ty:
      return "ty";
    case Dof::tz:
      return "tz";
    case Dof::l:
      return "l";
  }
  return "?";
}

// Finite and within kMaxMagnitude, so that no pose derived from the values overflows.
void check_values(const Skeleton& skeleton, const AmcMotion& motion) {
  for (std::size_t index = 0; index < motion.values.size(); ++index) {
    if (std::abs(motion.values[index]) <= kMaxMagnitude) continue;  // false for NaN
    const std::size_t frame = index / motion.channels_per_frame;
    const std::size_t channel = index % motion.channels_per_frame;
    std::size_t bone = 0;
    while (bone + 1 < skeleton.bone_count() && skeleton.channel_offsets()[bone + 1] <= channel)
      ++bone;
    fail("frame " + std::to_string(frame) + " (0-based), bone '" + skeleton.bone_name(bone) + "' " +
         channel_label(skeleton.channel_dofs()[channel]) +
         (std::isfinite(motion.values[index])
              ? " is beyond +-" + std::to_string(static_cast<long long>(kMaxMagnitude)) +
                    ", the largest magnitude accepted"
              : std::string(" is not finite")));
  }
}

bool is_finite(const LocalPose& pose) {
  return std::isfinite(pose.rotation.w) && std::isfinite(pose.rotation.x) &&
         std::isfinite(pose.rotation.y) && std::isfinite(pose.rotation.z) &&
         std::isfinite(pose.translation.x) && std::isfinite(pose.translation.y) &&
         std::isfinite(pose.translation.z) && std::isfinite(pose.added_length);
}

// sin x and cos x of four lanes by their Taylor series, Horner in x^2 from the highest kept
// term: sin x = x + x^3 P(x^2), cos x = 1 + x^2 Q(x^2). How many terms a slot needs follows
// from the largest |x| it ever sees (kSeriesTiers); each tier truncates below 3e-18.
inline constexpr double kSinTerms[] = {
    -1.0 / 6.0,        1.0 / 120.0,        -1.0 / 5040.0,         1.0 / 362880.0,
    -1.0 / 39916800.0, 1.0 / 6227020800.0, -1.0 / 1307674368000.0};
inline constexpr double kCosTerms[] = {-0.5,
                                       1.0 / 24.0,
                                       -1.0 / 720.0,
                                       1.0 / 40320.0,
                                       -1.0 / 3628800.0,
                                       1.0 / 479001600.0,
                                       -1.0 / 87178291200.0,
                                       1.0 / 20922789888000.0};

template <int kSinCount, int kCosCount>
[[gnu::always_inline]] inline void sin_cos_series(detail::Lanes4 x, detail::Lanes4& sin_x,
                                                  detail::Lanes4& cos_x) noexcept {
  const detail::Lanes4 x2 = x * x;
  detail::Lanes4 p = detail::broadcast(kSinTerms[kSinCount - 1]);
  for (int k = kSinCount - 2; k >= 0; --k) p = p * x2 + kSinTerms[k];
  sin_x = x + x * x2 * p;
  detail::Lanes4 q = detail::broadcast(kCosTerms[kCosCount - 1]);
  for (int k = kCosCount - 2; k >= 0; --k) q = q * x2 + kCosTerms[k];
  cos_x = 1.0 + x2 * q;
}

// Largest |x| of each tier; beyond the last, std::sin and std::cos lane by lane.
inline constexpr double kSeriesTiers[] = {1.0 / 64.0, 1.0 / 16.0, 1.0 / 4.0, 0.5};

// sin and cos of x, |x| within tier `tier`'s bound (the last tier checks and falls back).
[[gnu::always_inline]] inline void sin_cos_of_change(std::uint8_t tier, detail::Lanes4 x,
                                                     detail::Lanes4& sin_x,
                                                     detail::Lanes4& cos_x) noexcept {
  switch (tier) {
    case 0:
      return sin_cos_series<3, 3>(x, sin_x, cos_x);
    case 1:
      return sin_cos_series<4, 4>(x, sin_x, cos_x);
    case 2:
      return sin_cos_series<5, 6>(x, sin_x, cos_x);
    default:
      break;
  }
  sin_cos_series<7, 8>(x, sin_x, cos_x);
  const detail::LaneMask4 wide = (x > kSeriesTiers[3]) | (x < -kSeriesTiers[3]);
  if (wide[0] | wide[1] | wide[2] | wide[3])
    for (int i = 0; i < 4; ++i)
      if (wide[i]) {
        sin_x[i] = std::sin(x[i]);
        cos_x[i] = std::cos(x[i]);
      }
}

// Four quaternions side by side (lane i of each is bone i's component).
struct Quats4 {
  detail::Lanes4 x, y, z, w;
};

// q <- (c + s e_axis) q for four bones at once (e_axis q: w' = -q[axis], and the vector part
// w e_axis + e_axis x v). Always inlined: four-lane values never cross a real call.
[[gnu::always_inline]] inline Quats4 times_axis_factor(int axis, detail::Lanes4 s, detail::Lanes4 c,
                                                       const Quats4& q) noexcept {
  switch (axis) {
    case 0:
      return {c * q.x + s * q.w, c * q.y - s * q.z, c * q.z + s * q.y, c * q.w - s * q.x};
    case 1:
      return {c * q.x + s * q.z, c * q.y + s * q.w, c * q.z - s * q.x, c * q.w - s * q.y};
    default:
      return {c * q.x - s * q.y, c * q.y + s * q.x, c * q.z + s * q.w, c * q.w - s * q.z};
  }
}

// Where one slot of a group reads its frame values (RawClip::lanes_) and what it composes into.
struct GroupLanes {
  const double* sines;
  const double* cosines;
  const double* half_deltas;
  detail::Lanes4 u;
  detail::Lanes4 fps;
};

// Slot `lane` (its first lane) of a group applied to q and its rate: the four lanes' factors at u,
// sin and cos of each half angle by the angle-sum formulas from the frame's values and the
// series for the change. The product rule gives the rate: d(F q) = F' q + F q' with
// F' = h (-sin + cos e_axis), h the half-angle rate. kFirst: q is still the identity, so the
// product is the factor itself. With a constant `axis` the axis switches fold away.
template <bool kRates, bool kFirst>
[[gnu::always_inline]] inline void apply_slot(int axis, std::uint8_t tier, std::size_t lane,
                                              const GroupLanes& in, Quats4& q,
                                              Quats4& q_rate) noexcept {
  using namespace detail;
  const Lanes4 half_delta = load4(in.half_deltas + lane);
  Lanes4 sin_x, cos_x;
  sin_cos_of_change(tier, half_delta * in.u, sin_x, cos_x);
  const Lanes4 sin0 = load4(in.sines + lane);
  const Lanes4 cos0 = load4(in.cosines + lane);
  const Lanes4 s = sin0 * cos_x + cos0 * sin_x;
  const Lanes4 c = cos0 * cos_x - sin0 * sin_x;
  if constexpr (kFirst) {
    const Quats4 identity{Lanes4{}, Lanes4{}, Lanes4{}, broadcast(1.0)};
    q = times_axis_factor(axis, s, c, identity);
    if constexpr (kRates) {
      const Lanes4 h = half_delta * in.fps;
      q_rate = times_axis_factor(axis, c * h, Lanes4{} - s * h, identity);
    }
    return;
  }
  if constexpr (kRates) {
    const Lanes4 h = half_delta * in.fps;
    const Quats4 from_factor = times_axis_factor(axis, c * h, Lanes4{} - s * h, q);
    const Quats4 from_rate = times_axis_factor(axis, s, c, q_rate);
    q_rate = {from_factor.x + from_rate.x, from_factor.y + from_rate.y, from_factor.z + from_rate.z,
              from_factor.w + from_rate.w};
  }
  q = times_axis_factor(axis, s, c, q);
}

// Lane i of the four inputs as one x y z w quaternion per bone.
[[gnu::always_inline]] inline void transpose4(const Quats4& q, detail::Lanes4 (&out)[4]) noexcept {
  const detail::Lanes4 xy_low = __builtin_shufflevector(q.x, q.y, 0, 4, 1, 5);
  const detail::Lanes4 xy_high = __builtin_shufflevector(q.x, q.y, 2, 6, 3, 7);
  const detail::Lanes4 zw_low = __builtin_shufflevector(q.z, q.w, 0, 4, 1, 5);
  const detail::Lanes4 zw_high = __builtin_shufflevector(q.z, q.w, 2, 6, 3, 7);
  out[0] = __builtin_shufflevector(xy_low, zw_low, 0, 1, 4, 5);
  out[1] = __builtin_shufflevector(xy_low, zw_low, 2, 3, 6, 7);
  out[2] = __builtin_shufflevector(xy_high, zw_high, 0, 1, 4, 5);
  out[3] = __builtin_shufflevector(xy_high, zw_high, 2, 3, 6, 7);
}

// L q L^-1 for four bones: each vector part turned by its lane's matrix, w kept.
[[gnu::always_inline]] inline Quats4 conjugated(const double (&m)[9][4], const Quats4& q) noexcept {
  using detail::load4;
  return {load4(m[0]) * q.x + load4(m[3]) * q.y + load4(m[6]) * q.z,
          load4(m[1]) * q.x + load4(m[4]) * q.y + load4(m[7]) * q.z,
          load4(m[2]) * q.x + load4(m[5]) * q.y + load4(m[8]) * q.z, q.w};
}

// L t for one bone's translation lanes (lane 3 kept).
[[gnu::always_inline]] inline detail::Lanes4 turned(const double (&columns)[3][4],
                                                    detail::Lanes4 t) noexcept {
  using namespace detail;
  return splat<0>(t) * load4(columns[0]) + splat<1>(t) * load4(columns[1]) +
         splat<2>(t) * load4(columns[2]) + t * Lanes4{0.0, 0.0, 0.0, 1.0};
}

}  // namespace

RawClip::RawClip(const Skeleton& skeleton, const AmcMotion& motion, double fps)
    : fps_(fps),
      frame_count_(motion.frame_count),
      bone_count_(skeleton.bone_count()),
      angle_unit_(motion.angle),
      channel_dofs_(skeleton.channel_dofs().begin(), skeleton.channel_dofs().end()),
      channels_(motion.values) {
  if (!std::isfinite(fps) || fps <= 0.0)
    fail("fps must be finite and > 0, got " + std::to_string(fps));
  check_layout(skeleton, motion);
  check_values(skeleton, motion);

  poses_.resize(frame_count_ * bone_count_);
  for (std::size_t frame = 0; frame < frame_count_; ++frame) {
    const DofsToLocalJob job{
        &skeleton, motion.frame(frame), angle_unit_,
        std::span<LocalPose>(poses_).subspan(frame * bone_count_, bone_count_)};
    if (!job.Run()) fail("could not evaluate frame " + std::to_string(frame));
    for (std::size_t bone = 0; bone < bone_count_; ++bone)
      if (!is_finite(poses_[frame * bone_count_ + bone]))
        fail("frame " + std::to_string(frame) + " (0-based), bone '" + skeleton.bone_name(bone) +
             "': its local pose is not finite");
  }
  deltas_.resize((frame_count_ - 1) * channel_count());
  for (std::size_t frame = 0; frame + 1 < frame_count_; ++frame)
    for (std::size_t c = 0; c < channel_count(); ++c) {
      const double from = channels_[frame * channel_count() + c];
      const double to = channels_[(frame + 1) * channel_count() + c];
      deltas_[frame * channel_count() + c] =
          is_angle(channel_dofs_[c]) ? shortest_angle_difference(from, to, angle_unit_) : to - from;
    }
  build_plan(skeleton);
  lanes_.assign(frame_count_ * 3 * lane_count_, 0.0);
  for (std::size_t frame = 0; frame < frame_count_; ++frame) build_lanes(frame);
  choose_series_tiers();
  make_rotations_continuous();
}

namespace {

void to_lanes(double (&to)[4], const glm::dvec3& v) noexcept {
  to[0] = v.x;
  to[1] = v.y;
  to[2] = v.z;
  to[3] = 0.0;
}

}  // namespace

struct RawClip::RotatedBone {
  std::size_t bone = 0;
  std::vector<std::size_t> channels;  // rotation channels, dof order
  std::vector<std::uint8_t> axes;
};

void RawClip::build_plan(const Skeleton& skeleton) {
  sign_lane_.assign(bone_count_, -1);
  plan_root_rotation(skeleton);
  std::vector<RotatedBone> rotated = plan_bones(skeleton);
  group_rotations(skeleton, rotated);
}

// The root: one group, slot s = axis_order[s], every rotation channel adding to its axis.
void RawClip::plan_root_rotation(const Skeleton& skeleton) {
  const BoneConstants& root_bone = skeleton.bones()[0];
  RotationGroup root_group;
  root_group.root = true;
  root_group.slots = 3;
  root_group.size = 1;
  for (const char letter : skeleton.root().axis_order)
    group_axes_.push_back(static_cast<std::uint8_t>(axis_index(letter)));
  groups_.push_back(root_group);
  for (std::size_t k = 0; k < root_bone.channel_count; ++k) {
    const std::size_t channel = root_bone.channel_offset + k;
    if (!is_angle(channel_dofs_[channel])) continue;
    const int axis = static_cast<int>(channel_dofs_[channel]) - static_cast<int>(Dof::rx);
    std::uint32_t slot = 0;
    while (group_axes_[slot] != axis) ++slot;  // axis_order names each axis once
    lane_sources_.push_back({4 * slot, static_cast<std::uint32_t>(channel)});
  }
  sign_lane_[0] = 0;
  const glm::dquat& orientation = skeleton.root().orientation;
  root_orientation_[0] = orientation.x;
  root_orientation_[1] = orientation.y;
  root_orientation_[2] = orientation.z;
  root_orientation_[3] = orientation.w;
}

// Per bone in evaluation order: its translation (moving or fixed) and linear channels; the
// non-root bones with rotation dofs are returned for grouping.
std::vector<RawClip::RotatedBone> RawClip::plan_bones(const Skeleton& skeleton) {
  const std::span<const BoneConstants> bones = skeleton.bones();
  std::vector<RotatedBone> rotated;
  std::vector<bool> has_length(bone_count_, false);
  for (const int bone_index : skeleton.evaluation_order()) {
    const auto index = static_cast<std::size_t>(bone_index);
    const BoneConstants& bone = bones[index];
    BonePlan plan;
    plan.bone = static_cast<std::uint32_t>(index);
    plan.root = bone.parent < 0;
    plan.first_linear = static_cast<std::uint32_t>(linear_.size());
    RotatedBone member{index, {}, {}};
    if (plan.root) {
      to_lanes(plan.base, skeleton.root().position);
    } else {
      plan.parent = static_cast<std::uint32_t>(bone.parent);
      const BoneConstants& parent = bones[plan.parent];
      const glm::dmat3 axis = glm::mat3_cast(bone.axis);
      for (int column = 0; column < 3; ++column) to_lanes(plan.axis_columns[column], axis[column]);
      to_lanes(plan.base, parent.direction * parent.length);
      to_lanes(plan.parent_direction, parent.direction);
    }
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const std::size_t channel = bone.channel_offset + k;
      const Dof dof = channel_dofs_[channel];
      if (is_angle(dof)) {
        member.channels.push_back(channel);
        member.axes.push_back(
            static_cast<std::uint8_t>(static_cast<int>(dof) - static_cast<int>(Dof::rx)));
      } else {
        const int lane = dof == Dof::l ? 3 : static_cast<int>(dof) - static_cast<int>(Dof::tx);
        if (dof == Dof::l) has_length[index] = true;
        linear_.push_back({static_cast<std::uint32_t>(channel), static_cast<std::uint32_t>(lane)});
      }
    }
    plan.linear_count = static_cast<std::uint32_t>(linear_.size()) - plan.first_linear;
    if (plan.root || plan.linear_count > 0 || has_length[plan.parent]) {
      plan_.push_back(plan);
    } else {
      FixedTranslation fixed;
      std::copy(std::begin(plan.base), std::end(plan.base), std::begin(fixed.lanes));
      fixed.bone = plan.bone;
      fixed_translations_.push_back(fixed);
    }
    if (plan.root) continue;
    if (member.axes.empty())
      unrotated_bones_.push_back(plan.bone);
    else
      rotated.push_back(std::move(member));
  }
  return rotated;
}

// Bones with more axes first, so that shorter sequences fill the free lanes of their groups
// (a bone's axes must be a subsequence of the group's); then every group's lanes, matrices and
// lane sources.
void RawClip::group_rotations(const Skeleton& skeleton, std::vector<RotatedBone>& members) {
  std::stable_sort(members.begin(), members.end(), [](const RotatedBone& a, const RotatedBone& b) {
    return a.axes.size() > b.axes.size();
  });
  std::vector<std::vector<std::uint32_t>> slot_of(members.size());
  std::vector<std::size_t> group_of(members.size());
  for (std::size_t m = 0; m < members.size(); ++m) {
    const RotatedBone& member = members[m];
    std::size_t chosen = groups_.size();
    for (std::size_t g = 1; g < groups_.size() && chosen == groups_.size(); ++g) {
      const RotationGroup& group = groups_[g];
      if (group.size == 4) continue;
      std::vector<std::uint32_t> slots;
      for (std::uint32_t s = 0; s < group.slots && slots.size() < member.axes.size(); ++s)
        if (group_axes_[group.first_axis + s] == member.axes[slots.size()]) slots.push_back(s);
      if (slots.size() != member.axes.size()) continue;
      chosen = g;
      slot_of[m] = std::move(slots);
    }
    if (chosen == groups_.size()) {
      RotationGroup group;
      group.first_axis = static_cast<std::uint32_t>(group_axes_.size());
      group.slots = static_cast<std::uint32_t>(member.axes.size());
      group_axes_.insert(group_axes_.end(), member.axes.begin(), member.axes.end());
      groups_.push_back(group);
      for (std::uint32_t s = 0; s < group.slots; ++s) slot_of[m].push_back(s);
    }
    group_of[m] = chosen;
    groups_[chosen].bone[groups_[chosen].size++] = static_cast<std::uint32_t>(member.bone);
  }
  std::uint32_t lane = 0;
  for (RotationGroup& group : groups_) {
    group.first_lane = lane;
    lane += 4 * group.slots;
    std::string letters;
    for (std::uint32_t s = 0; s < group.slots; ++s)
      letters += "xyz"[group_axes_[group.first_axis + s]];
    group.sequence = letters == "x"     ? AxisSequence::x
                     : letters == "y"   ? AxisSequence::y
                     : letters == "z"   ? AxisSequence::z
                     : letters == "xz"  ? AxisSequence::xz
                     : letters == "yz"  ? AxisSequence::yz
                     : letters == "xyz" ? AxisSequence::xyz
                                        : AxisSequence::other;
    for (std::uint32_t i = group.size; i < 4; ++i) group.bone[i] = group.bone[0];
  }
  for (LaneSource& source : lane_sources_) source.lane += groups_[0].first_lane;
  const std::span<const BoneConstants> bones = skeleton.bones();
  for (std::size_t m = 0; m < members.size(); ++m) {
    RotationGroup& group = groups_[group_of[m]];
    std::uint32_t i = 0;
    while (group.bone[i] != members[m].bone) ++i;
    const glm::dmat3 axis = glm::mat3_cast(bones[members[m].bone].axis);
    for (int column = 0; column < 3; ++column)
      for (int row = 0; row < 3; ++row) group.matrix[column * 3 + row][i] = axis[column][row];
    for (std::size_t k = 0; k < members[m].channels.size(); ++k)
      lane_sources_.push_back({group.first_lane + 4 * slot_of[m][k] + i,
                               static_cast<std::uint32_t>(members[m].channels[k])});
    sign_lane_[members[m].bone] = group.first_lane + i;
  }
  // Per lane, the channels in channel order, as DofsToLocalJob adds them up.
  std::stable_sort(lane_sources_.begin(), lane_sources_.end(),
                   [](const LaneSource& a, const LaneSource& b) { return a.channel < b.channel; });
  lane_count_ = lane;
}

// The lane angles of one frame as DofsToLocalJob forms them (radians; a root lane sums its
// axis' channels in channel order, from 0), their half-angle sin and cos (identity lanes: 0 and
// 1), and half their change to the next frame.
void RawClip::build_lanes(std::size_t frame) {
  double* sines = lanes_.data() + frame * 3 * lane_count_;
  double* cosines = sines + lane_count_;
  double* half_deltas = cosines + lane_count_;
  const double* values = channels_.data() + frame * channel_count();
  const double* deltas =
      frame + 1 < frame_count_ ? deltas_.data() + frame * channel_count() : nullptr;
  std::vector<double> angles(lane_count_, 0.0);
  for (const LaneSource& source : lane_sources_) {
    angles[source.lane] += to_radians(values[source.channel], angle_unit_);
    if (deltas != nullptr)
      half_deltas[source.lane] += 0.5 * to_radians(deltas[source.channel], angle_unit_);
  }
  for (std::size_t lane = 0; lane < lane_count_; ++lane) {
    const double half = 0.5 * angles[lane];  // axis_rotation's arithmetic
    sines[lane] = std::sin(half);
    cosines[lane] = std::cos(half);
  }
}

// Per group slot, the shortest series exact for the largest half-angle change any of its lanes
// makes between two frames (|x| <= |half delta| for u in [0, 1]).
void RawClip::choose_series_tiers() {
  group_tiers_.assign(group_axes_.size(), 3);
  for (const RotationGroup& group : groups_)
    for (std::uint32_t slot = 0; slot < group.slots; ++slot) {
      double largest = 0.0;
      for (std::size_t frame = 0; frame + 1 < frame_count_; ++frame) {
        const double* half_deltas = lanes_.data() + (frame * 3 + 2) * lane_count_;
        for (std::uint32_t i = 0; i < 4; ++i)
          largest = std::max(largest, std::abs(half_deltas[group.first_lane + 4 * slot + i]));
      }
      std::uint8_t tier = 0;
      while (tier < 3 && largest > kSeriesTiers[tier]) ++tier;
      group_tiers_[group.first_axis + slot] = tier;
    }
}

// Negates frame f's rotations (and the bone's first-slot lane) wherever the segment from frame
// f - 1 arrives at the opposite sign, so that every local rotation is continuous in time.
void RawClip::make_rotations_continuous() {
  std::vector<LocalPose> arrival(bone_count_);
  for (std::size_t frame = 1; frame < frame_count_; ++frame) {
    sample_segment(frame - 1, 1.0, arrival, {});
    double* sines = lanes_.data() + frame * 3 * lane_count_;
    double* cosines = sines + lane_count_;
    for (std::size_t bone = 0; bone < bone_count_; ++bone) {
      glm::dquat& rotation = poses_[frame * bone_count_ + bone].rotation;
      if (glm::dot(arrival[bone].rotation, rotation) >= 0.0) continue;
      rotation = -rotation;
      if (const std::int64_t lane = sign_lane_[bone]; lane >= 0) {
        sines[lane] = -sines[lane];
        cosines[lane] = -cosines[lane];
      }
    }
  }
}

std::span<const LocalPose> RawClip::frame_pose(std::size_t frame) const {
  if (frame >= frame_count_) throw std::out_of_range("RawClip::frame_pose: frame out of range");
  return std::span<const LocalPose>(poses_).subspan(frame * bone_count_, bone_count_);
}

std::span<const double> RawClip::frame_channels(std::size_t frame) const {
  if (frame >= frame_count_) throw std::out_of_range("RawClip::frame_channels: frame out of range");
  return std::span<const double>(channels_).subspan(frame * channel_count(), channel_count());
}

std::span<const double> RawClip::segment_deltas(std::size_t frame) const {
  if (frame + 1 >= frame_count_)
    throw std::out_of_range("RawClip::segment_deltas: no segment starts at that frame");
  return std::span<const double>(deltas_).subspan(frame * channel_count(), channel_count());
}

RawClip::Position RawClip::locate(double time) const noexcept {
  const std::size_t last = frame_count_ - 1;
  const double clamped = std::clamp(time, 0.0, duration());
  const double position = clamped * fps_;
  const auto frame = static_cast<std::size_t>(position);  // floor: position >= 0
  if (frame >= last) return {last, 0.0};
  // clamped * fps may round just below a whole frame; frame times are defined as i / fps.
  if (frame_time(frame + 1) == clamped) return {frame + 1, 0.0};
  if (frame_time(frame) == clamped) return {frame, 0.0};
  return {frame, position - static_cast<double>(frame)};
}

// Rotations four bones at a time (RotationGroup): each slot's half angle at u by the
// angle-sum formulas from the frame's sin and cos and the series for the change, the product of
// the slots' factors, then L q L^-1 (the root: orientation * q). Then per bone, parents first,
// the translation and added length from the linear channels. Rates follow the same steps by
// the product rule: d(F q) = F' q + F q', F' = (half-angle rate) * (-sin + cos e_axis).
template <bool kRates>
[[gnu::always_inline]] inline void RawClip::sample_segment_lanes(
    std::size_t segment, double u, std::span<LocalPose> output,
    std::span<LocalPoseRate> rates) const noexcept {
  using namespace detail;
  (void)rates;  // unused without kRates
  static_assert(sizeof(glm::dquat) == 4 * sizeof(double));
  static_assert(offsetof(LocalPose, added_length) == offsetof(LocalPose, translation) + 24);
  static_assert(offsetof(LocalPoseRate, added_length) == offsetof(LocalPoseRate, translation) + 24);
  const double* sines = lanes_.data() + segment * 3 * lane_count_;
  const double* cosines = sines + lane_count_;
  const double* half_deltas = cosines + lane_count_;
  const GroupLanes in{sines, cosines, half_deltas, broadcast(u), broadcast(fps_)};
  for (const RotationGroup& group : groups_) {
    const std::uint8_t* axes = group_axes_.data() + group.first_axis;
    const std::uint8_t* tiers = group_tiers_.data() + group.first_axis;
    const std::size_t lane = group.first_lane;
    Quats4 q, q_rate;
    // The usual axis sequences with their axes as constants; any other one slot by slot.
    switch (group.sequence) {
      case AxisSequence::x:
      case AxisSequence::y:
      case AxisSequence::z:
        apply_slot<kRates, true>(static_cast<int>(group.sequence) - 1, tiers[0], lane, in, q,
                                 q_rate);
        break;
      case AxisSequence::xz:
        apply_slot<kRates, true>(0, tiers[0], lane, in, q, q_rate);
        apply_slot<kRates, false>(2, tiers[1], lane + 4, in, q, q_rate);
        break;
      case AxisSequence::yz:
        apply_slot<kRates, true>(1, tiers[0], lane, in, q, q_rate);
        apply_slot<kRates, false>(2, tiers[1], lane + 4, in, q, q_rate);
        break;
      case AxisSequence::xyz:
        apply_slot<kRates, true>(0, tiers[0], lane, in, q, q_rate);
        apply_slot<kRates, false>(1, tiers[1], lane + 4, in, q, q_rate);
        apply_slot<kRates, false>(2, tiers[2], lane + 8, in, q, q_rate);
        break;
      default:
        apply_slot<kRates, true>(axes[0], tiers[0], lane, in, q, q_rate);
        for (std::uint32_t slot = 1; slot < group.slots; ++slot)
          apply_slot<kRates, false>(axes[slot], tiers[slot], lane + 4 * slot, in, q, q_rate);
        break;
    }
    Lanes4 rotation[4], rotation_rate[4];
    if (group.root) {
      const Lanes4 orientation = load4(root_orientation_);
      transpose4(q, rotation);
      rotation[0] = quat_multiply(orientation, rotation[0]);
      if constexpr (kRates) {
        transpose4(q_rate, rotation_rate);
        rotation_rate[0] = quat_multiply(orientation, rotation_rate[0]);
      }
      store_quat(output[0].rotation, rotation[0]);
      if constexpr (kRates) store_quat(rates[0].rotation, rotation_rate[0]);
      continue;
    }
    transpose4(conjugated(group.matrix, q), rotation);
    if constexpr (kRates) transpose4(conjugated(group.matrix, q_rate), rotation_rate);
    // Last lane first: free lanes name bone[0], which lane 0 then writes for real.
    for (int i = 3; i >= 0; --i) {
      store_quat(output[group.bone[i]].rotation, rotation[i]);
      if constexpr (kRates) store_quat(rates[group.bone[i]].rotation, rotation_rate[i]);
    }
  }
  for (const std::uint32_t bone : unrotated_bones_) {
    output[bone].rotation = glm::dquat(1.0, 0.0, 0.0, 0.0);
    if constexpr (kRates) rates[bone].rotation = glm::dquat(0.0, 0.0, 0.0, 0.0);
  }

  for (const FixedTranslation& fixed : fixed_translations_) {
    store4(&output[fixed.bone].translation.x, load4(fixed.lanes));
    if constexpr (kRates) store4(&rates[fixed.bone].translation.x, Lanes4{});
  }
  const double* from = channels_.data() + segment * channel_count();
  const double* delta = deltas_.data() + segment * channel_count();
  for (const BonePlan& plan : plan_) {
    double linear[4] = {0.0, 0.0, 0.0, 0.0};  // x y z, added length
    double linear_rate[4] = {0.0, 0.0, 0.0, 0.0};
    for (std::uint32_t i = 0; i < plan.linear_count; ++i) {
      const LinearChannel& channel = linear_[plan.first_linear + i];
      const double change = delta[channel.channel];
      linear[channel.lane] += from[channel.channel] + change * u;
      if constexpr (kRates) linear_rate[channel.lane] += change * fps_;
    }
    Lanes4 translation = load4(linear);
    if (plan.root) {
      translation += load4(plan.base);
    } else {
      Lanes4 offset =
          load4(plan.base) + load4(plan.parent_direction) * output[plan.parent].added_length;
      offset += turned(plan.axis_columns, translation);  // lane 3: the added length
      translation = offset;
    }
    store4(&output[plan.bone].translation.x, translation);
    if constexpr (kRates) {
      Lanes4 translation_rate = load4(linear_rate);
      if (!plan.root)
        translation_rate = load4(plan.parent_direction) * rates[plan.parent].added_length +
                           turned(plan.axis_columns, translation_rate);
      store4(&rates[plan.bone].translation.x, translation_rate);
    }
  }
}

MOCAP_CPU_CLONES void RawClip::sample_segment(std::size_t segment, double u,
                                              std::span<LocalPose> output,
                                              std::span<LocalPoseRate> rates) const noexcept {
  if (rates.empty())
    sample_segment_lanes<false>(segment, u, output, rates);
  else
    sample_segment_lanes<true>(segment, u, output, rates);
}

bool RawSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->bone_count() &&
         (rates.empty() || rates.size() == output.size());
}

bool RawSampleJob::Run() const {
  if (!Validate()) return false;
  const RawClip::Position at = clip->locate(time);
  if (at.blend != 0.0) {
    clip->sample_segment(at.frame, at.blend, output, rates);
    return true;
  }
  // On a frame: its pose exactly; the rates of the segment that starts there, or for the last
  // frame the one that ends there.
  if (!rates.empty()) {
    if (clip->frame_count() < 2)
      std::fill(rates.begin(), rates.end(), LocalPoseRate{});
    else if (at.frame + 1 < clip->frame_count())
      clip->sample_segment(at.frame, 0.0, output, rates);
    else
      clip->sample_segment(at.frame - 1, 1.0, output, rates);
  }
  const std::span<const LocalPose> pose = clip->frame_pose(at.frame);
  std::copy(pose.begin(), pose.end(), output.begin());
  return true;
}

bool RawDofSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) && output.size() == clip->channel_count() &&
         (rates.empty() || rates.size() == output.size());
}

bool RawDofSampleJob::Run() const {
  if (!Validate()) return false;
  const RawClip::Position at = clip->locate(time);
  const std::span<const double> from = clip->frame_channels(at.frame);
  if (at.blend == 0.0) {
    std::copy(from.begin(), from.end(), output.begin());
    if (rates.empty()) return true;
    if (clip->frame_count() < 2) {
      std::fill(rates.begin(), rates.end(), 0.0);
      return true;
    }
    // The segment that starts on this frame, or for the last frame the one that ends there.
    const std::span<const double> deltas =
        clip->segment_deltas(at.frame + 1 < clip->frame_count() ? at.frame : at.frame - 1);
    for (std::size_t channel = 0; channel < rates.size(); ++channel)
      rates[channel] = deltas[channel] * clip->fps();
    return true;
  }
  const std::span<const double> to = clip->frame_channels(at.frame + 1);
  const std::span<const double> deltas = clip->segment_deltas(at.frame);
  const std::span<const Dof> dofs = clip->channel_dofs();
  const double u = at.blend;
  for (std::size_t channel = 0; channel < output.size(); ++channel) {
    const double change = deltas[channel];
    // interpolate_angle's form for angles (written relative to the nearer frame), the plain
    // blend for the rest.
    output[channel] = is_angle(dofs[channel]) && u >= 0.5 ? to[channel] - (1.0 - u) * change
                                                          : from[channel] + change * u;
  }
  if (!rates.empty())
    for (std::size_t channel = 0; channel < rates.size(); ++channel)
      rates[channel] = deltas[channel] * clip->fps();
  return true;
}

}  // namespace mocap::motion
