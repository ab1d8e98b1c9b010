// The decoded runtime form of a FittedClip that FittedWorldJob reads (fitted_clip.hpp,
// FastForm): float32 control points per lane, rotation lanes grouped by 4 bones sharing an
// axis sequence. Built once per clip from the quantized channels; docs/splines.md.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <vector>

#include "axis_quaternion.hpp"
#include "mocap/motion/fitted_clip.hpp"

namespace mocap::motion {

struct FittedClip::FastMember {
  std::size_t plan = 0;
  std::vector<std::size_t> rotation_channels;
  std::vector<std::uint8_t> axes;
  std::size_t group = 0;
  std::size_t slot_of[3] = {};  // group slot of each rotation channel
};

void FittedClip::build_fast_form() {
  fast_ = FastForm{};
  if (skeleton_.bone_count() > kFastMaxBones) return;
  std::vector<FastMember> members;
  if (!collect_rotated_bones(members)) return;
  group_rotated_bones(members);
  std::vector<std::int32_t> lane_channel = assign_lanes(members);
  if (lane_channel.size() > kFastMaxLanes) return;
  // Breadth first: bones of one depth do not depend on each other, so their chains overlap.
  std::vector<std::size_t> depth(skeleton_.bone_count(), 0);
  for (const FastBone& bone : fast_.bones) depth[bone.bone] = depth[bone.parent] + 1;
  std::stable_sort(
      fast_.bones.begin(), fast_.bones.end(),
      [&](const FastBone& a, const FastBone& b) { return depth[a.bone] < depth[b.bone]; });
  decode_lanes(lane_channel);
  fast_.usable = true;
}

bool FittedClip::collect_rotated_bones(std::vector<FastMember>& members) {
  const std::span<const Dof> dofs = skeleton_.channel_dofs();
  for (std::size_t p = 0; p < plan_.size(); ++p) {
    if (plan_[p].root) {
      fast_.root_plan = p;
      continue;
    }
    FastMember m;
    m.plan = p;
    for (std::size_t k = 0; k < plan_[p].channel_count; ++k) {
      const std::size_t c = plan_[p].channel_offset + k;
      if (!is_angle(dofs[c])) continue;
      m.rotation_channels.push_back(c);
      m.axes.push_back(static_cast<std::uint8_t>(detail::dof_axis(dofs[c])));
    }
    if (m.axes.size() > 3) return false;
    if (!m.axes.empty()) members.push_back(std::move(m));
  }
  return true;
}

// Bones with more axes first, so shorter sequences can fill their groups' free bone slots.
void FittedClip::group_rotated_bones(std::vector<FastMember>& members) {
  std::stable_sort(members.begin(), members.end(), [](const FastMember& a, const FastMember& b) {
    return a.axes.size() > b.axes.size();
  });
  std::vector<std::size_t> group_size;
  for (FastMember& m : members) {
    bool placed = false;
    for (std::size_t g = 0; g < fast_.groups.size() && !placed; ++g) {
      const FastGroup& group = fast_.groups[g];
      if (group_size[g] == 4) continue;
      std::size_t k = 0;  // m.axes as a subsequence of the group's axes
      std::size_t slot_of[3] = {};
      for (std::size_t s = 0; s < group.slots && k < m.axes.size(); ++s)
        if (group.axis[s] == m.axes[k]) slot_of[k++] = s;
      if (k != m.axes.size()) continue;
      m.group = g;
      std::copy(std::begin(slot_of), std::end(slot_of), std::begin(m.slot_of));
      ++group_size[g];
      placed = true;
    }
    if (placed) continue;
    FastGroup group;
    group.slots = static_cast<std::uint32_t>(m.axes.size());
    for (std::size_t s = 0; s < m.axes.size(); ++s) {
      group.axis[s] = m.axes[s];
      m.slot_of[s] = s;
    }
    std::fill(std::begin(group.bone), std::end(group.bone), kFastMaxBones);
    m.group = fast_.groups.size();
    fast_.groups.push_back(group);
    group_size.push_back(1);
  }
}

// Lanes: the groups' slots, then one lane per translation or length channel; the channel of
// every lane (-1: an identity slot). Fills the groups' bones and matrices and fast_.bones.
std::vector<std::int32_t> FittedClip::assign_lanes(const std::vector<FastMember>& members) {
  const std::span<const Dof> dofs = skeleton_.channel_dofs();
  std::size_t lanes = 0;
  for (FastGroup& group : fast_.groups) {
    group.first_lane = static_cast<std::uint32_t>(lanes);
    lanes += 4 * group.slots;
  }
  std::vector<std::int32_t> lane_channel(lanes, -1);
  std::vector<std::size_t> group_size(fast_.groups.size(), 0);
  for (const FastMember& m : members) {
    FastGroup& group = fast_.groups[m.group];
    const std::size_t i = group_size[m.group]++;
    const BonePlan& plan = plan_[m.plan];
    group.bone[i] = static_cast<std::uint32_t>(plan.bone);
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row)
        group.matrix[col * 3 + row][i] = static_cast<float>(plan.axis[col][row]);
    for (std::size_t k = 0; k < m.rotation_channels.size(); ++k)
      lane_channel[group.first_lane + 4 * m.slot_of[k] + i] =
          static_cast<std::int32_t>(m.rotation_channels[k]);
  }
  for (const BonePlan& plan : plan_) {
    if (plan.root) continue;
    FastBone bone;
    bone.bone = static_cast<std::uint32_t>(plan.bone);
    bone.parent = static_cast<std::uint32_t>(plan.parent);
    const BoneConstants& constants = skeleton_.bone(plan.bone);
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row)
        bone.axis[col][row] = static_cast<float>(plan.axis[col][row]);
    for (int i = 0; i < 3; ++i) bone.direction[i] = static_cast<float>(constants.direction[i]);
    bone.length = static_cast<float>(constants.length);
    for (std::size_t k = 0; k < plan.channel_count; ++k) {
      const std::size_t c = plan.channel_offset + k;
      const Dof dof = dofs[c];
      if (is_angle(dof)) {
        bone.has_rotation = true;
        continue;
      }
      const auto lane = static_cast<std::int32_t>(lane_channel.size());
      lane_channel.push_back(static_cast<std::int32_t>(c));
      if (dof == Dof::l) {
        bone.length_lane = lane;
      } else {
        bone.translation_lane[detail::dof_axis(dof)] = lane;
        bone.has_translation = true;
      }
    }
    fast_.bones.push_back(bone);
  }
  return lane_channel;
}

// Per lane (padded to a multiple of 4) its span rate and ends, and its control points decoded
// to float; padding lanes read the 4 zeros at points[0..3].
void FittedClip::decode_lanes(std::vector<std::int32_t>& lane_channel) {
  const std::size_t padded = (lane_channel.size() + 3) & ~std::size_t{3};
  lane_channel.resize(padded, -1);
  fast_.spans_per_second.assign(padded, 0.0);
  fast_.end.assign(padded, 0.0);
  fast_.last_span.assign(padded, 0.0);
  fast_.first_point.assign(padded, 0);
  std::size_t point_count = 4;
  for (const std::int32_t c : lane_channel)
    if (c >= 0) point_count += channels_.channel(static_cast<std::size_t>(c)).control_points;
  fast_.points.reserve(point_count);
  fast_.points.assign(4, 0.0f);  // what padding lanes read: value 0, an identity rotation
  for (std::size_t l = 0; l < padded; ++l) {
    if (lane_channel[l] < 0) continue;
    const auto c = static_cast<std::size_t>(lane_channel[l]);
    const std::uint32_t n = channels_.channel(c).control_points;
    fast_.spans_per_second[l] = static_cast<double>(n - 3) / channels_.duration();
    fast_.end[l] = static_cast<double>(n - 3);
    fast_.last_span[l] = static_cast<double>(n - 4);
    fast_.first_point[l] = static_cast<std::int32_t>(fast_.points.size());
    for (std::uint32_t i = 0; i < n; ++i)
      fast_.points.push_back(static_cast<float>(
          affine_[c].offset + affine_[c].scale * static_cast<double>(channels_.code(c, i))));
  }
}

std::size_t FittedClip::decoded_bytes() const noexcept {
  const FastForm& f = fast_;
  return (f.spans_per_second.capacity() + f.end.capacity() + f.last_span.capacity()) *
             sizeof(double) +
         f.points.capacity() * sizeof(float) + f.first_point.capacity() * sizeof(std::int32_t) +
         f.groups.capacity() * sizeof(FastGroup) + f.bones.capacity() * sizeof(FastBone);
}

}  // namespace mocap::motion
