#include "mocap/motion/loop_transition.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <glm/ext/quaternion_common.hpp>
#include <glm/geometric.hpp>

#include "heading_frame.hpp"
#include "loop_measure.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/foot_contacts.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/rotation.hpp"
#include "mocap/motion/two_bone_ik.hpp"

namespace mocap::motion {
namespace {

using Channels = std::vector<double>;

glm::dquat yaw_rotation(double yaw) noexcept {
  return {std::cos(0.5 * yaw), 0.0, std::sin(0.5 * yaw), 0.0};
}

double smootherstep(double u) noexcept {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

double horizontal_distance(const glm::dvec3& a, const glm::dvec3& b) noexcept {
  return std::hypot(a.x - b.x, a.z - b.z);
}

// The cycle's rigid step on the ground: a yaw about +Y, then a horizontal shift.
struct GroundStep {
  double yaw = 0.0;
  glm::dvec3 shift{0.0};

  glm::dvec3 apply(const glm::dvec3& p) const noexcept { return yaw_rotation(yaw) * p + shift; }
  GroundStep inverse() const noexcept { return {-yaw, -(yaw_rotation(-yaw) * shift)}; }
};

// Channel values <-> poses of one skeleton.
class FramePoser {
 public:
  FramePoser(const Skeleton& skeleton, AngleUnit unit)
      : skeleton_(&skeleton),
        unit_(unit),
        local_(skeleton.bone_count()),
        world_(skeleton.bone_count()) {}

  std::span<const LocalPose> local(const Channels& channels) {
    DofsToLocalJob{skeleton_, channels, unit_, local_}.Run();
    return local_;
  }
  std::span<const WorldPose> world(const Channels& channels) {
    local(channels);
    LocalToWorldJob{skeleton_, local_, world_}.Run();
    return world_;
  }

  // Root channels for a root at `position` turned by `rotation` (world), starting from the
  // values in `channels` so the angles stay on their branch.
  void set_root(Channels& channels, const glm::dvec3& position, const glm::dquat& rotation) const {
    const BoneConstants& bone = skeleton_->bone(0);
    const RootConstants& root = skeleton_->root();
    std::array<int, 3> axes{};
    std::array<double, 3> radians{};
    std::array<std::size_t, 3> slot{};  // channel of each axis_order letter
    std::size_t found = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      axes[i] = axis_index(root.axis_order[i]);
      for (std::size_t k = 0; k < bone.channel_count; ++k) {
        const Dof dof = skeleton_->channel_dofs()[bone.channel_offset + k];
        if (is_angle(dof) && static_cast<int>(dof) - static_cast<int>(Dof::rx) == axes[i]) {
          slot[found] = bone.channel_offset + k;
          radians[found] = to_radians(channels[slot[found]], unit_);
          axes[found] = axes[i];
          ++found;
          break;
        }
      }
    }
    const glm::dquat inner = glm::conjugate(root.orientation) * rotation;
    fit_dof_angles(glm::dquat(1.0, 0.0, 0.0, 0.0), std::span<const int>(axes.data(), found), inner,
                   std::span<double>(radians.data(), found));
    for (std::size_t i = 0; i < found; ++i) channels[slot[i]] = from_radians(radians[i], unit_);
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const Dof dof = skeleton_->channel_dofs()[bone.channel_offset + k];
      if (dof == Dof::tx) channels[bone.channel_offset + k] = position.x - root.position.x;
      if (dof == Dof::ty) channels[bone.channel_offset + k] = position.y - root.position.y;
      if (dof == Dof::tz) channels[bone.channel_offset + k] = position.z - root.position.z;
    }
  }

  // Rotation channels of bone b for the local rotation `rotation`, from the values in
  // `channels`.
  void set_bone_rotation(Channels& channels, std::size_t b, const glm::dquat& rotation) const {
    const BoneConstants& bone = skeleton_->bone(b);
    std::vector<int> axes;
    std::vector<double> radians;
    std::vector<std::size_t> slots;
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const Dof dof = skeleton_->channel_dofs()[bone.channel_offset + k];
      if (!is_angle(dof)) continue;
      axes.push_back(static_cast<int>(dof) - static_cast<int>(Dof::rx));
      slots.push_back(bone.channel_offset + k);
      radians.push_back(to_radians(channels[bone.channel_offset + k], unit_));
    }
    if (axes.empty()) return;
    fit_dof_angles(bone.axis, axes, rotation, radians);
    for (std::size_t i = 0; i < slots.size(); ++i)
      channels[slots[i]] = from_radians(radians[i], unit_);
  }

  // The frame moved by `step` (root position and heading; the rest is local).
  Channels moved(const Channels& channels, const GroundStep& step) {
    const LocalPose root = local(channels)[0];
    Channels out = channels;
    set_root(out, step.apply(root.translation), yaw_rotation(step.yaw) * root.rotation);
    return out;
  }

 private:
  const Skeleton* skeleton_;
  AngleUnit unit_;
  std::vector<LocalPose> local_;
  std::vector<WorldPose> world_;
};

// Poses of the heading frame (root horizontal position and heading removed), for alignment.
std::vector<glm::dvec3> heading_frame_joints(std::span<const WorldPose> world) {
  const glm::dvec3 root = world[0].origin;
  const glm::dquat unturn = yaw_rotation(-detail::split_heading(world[0].rotation).heading);
  std::vector<glm::dvec3> out;
  out.reserve(world.size());
  for (const WorldPose& bone : world)
    out.push_back(unturn * glm::dvec3(bone.tip.x - root.x, bone.tip.y, bone.tip.z - root.z));
  return out;
}

// Dynamic time warping of two sequences of m + 1 poses each, the path resampled to m + 1
// evenly spaced points: pair k is (i_k, j_k), fractional indices, from (0, 0) to (m, m).
std::vector<std::pair<double, double>> aligned_pairs(
    const std::vector<std::vector<glm::dvec3>>& p, const std::vector<std::vector<glm::dvec3>>& q) {
  const std::size_t n = p.size();
  const auto distance = [&](std::size_t i, std::size_t j) {
    double sum = 0.0;
    for (std::size_t b = 0; b < p[i].size(); ++b) {
      const glm::dvec3 d = p[i][b] - q[j][b];
      sum += glm::dot(d, d);
    }
    return std::sqrt(sum / static_cast<double>(p[i].size()));
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(n * n, inf);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      double best = i == 0 && j == 0 ? 0.0 : inf;
      if (i > 0) best = std::min(best, cost[(i - 1) * n + j]);
      if (j > 0) best = std::min(best, cost[i * n + j - 1]);
      if (i > 0 && j > 0) best = std::min(best, cost[(i - 1) * n + j - 1]);
      cost[i * n + j] = best + distance(i, j);
    }
  std::vector<std::pair<std::size_t, std::size_t>> path{{n - 1, n - 1}};
  while (path.back().first > 0 || path.back().second > 0) {
    const auto [i, j] = path.back();
    std::pair<std::size_t, std::size_t> next{i > 0 ? i - 1 : 0, j > 0 ? j - 1 : 0};
    double best = cost[next.first * n + next.second];
    if (i > 0 && cost[(i - 1) * n + j] < best) {
      next = {i - 1, j};
      best = cost[(i - 1) * n + j];
    }
    if (j > 0 && cost[i * n + j - 1] < best) next = {i, j - 1};
    path.push_back(next);
  }
  std::reverse(path.begin(), path.end());
  std::vector<std::pair<double, double>> out(n);
  const double last = static_cast<double>(path.size() - 1);
  for (std::size_t k = 0; k < n; ++k) {
    const double at = n == 1 ? 0.0 : last * static_cast<double>(k) / static_cast<double>(n - 1);
    const auto lo = static_cast<std::size_t>(std::floor(at));
    const std::size_t hi = std::min(path.size() - 1, lo + 1);
    const double f = at - static_cast<double>(lo);
    out[k] = {
        (1.0 - f) * static_cast<double>(path[lo].first) + f * static_cast<double>(path[hi].first),
        (1.0 - f) * static_cast<double>(path[lo].second) +
            f * static_cast<double>(path[hi].second)};
  }
  return out;
}

// Quaternion blend of two frames' channels: every bone's local rotation by slerp (mapped back
// to its dofs from the blended values), the root by heading, swing, height and position, the
// other dofs linearly.
Channels blend_frames(FramePoser& poser, const Skeleton& skeleton, const Channels& a,
                      const Channels& b, double w) {
  Channels out(a.size());
  for (std::size_t c = 0; c < a.size(); ++c) out[c] = (1.0 - w) * a[c] + w * b[c];
  const std::vector<LocalPose> la(poser.local(a).begin(), poser.local(a).end());
  const std::vector<LocalPose> lb(poser.local(b).begin(), poser.local(b).end());
  for (std::size_t bone = 1; bone < skeleton.bone_count(); ++bone)
    poser.set_bone_rotation(out, bone, slerp_shortest(la[bone].rotation, lb[bone].rotation, w));
  const detail::HeadingSplit ha = detail::split_heading(la[0].rotation);
  const detail::HeadingSplit hb = detail::split_heading(lb[0].rotation);
  const double turn = shortest_angle_difference(ha.heading, hb.heading, AngleUnit::radians);
  const glm::dquat swing = slerp_shortest(detail::join_heading(0.0, ha.swing_x, ha.swing_z),
                                          detail::join_heading(0.0, hb.swing_x, hb.swing_z), w);
  poser.set_root(out, (1.0 - w) * la[0].translation + w * lb[0].translation,
                 yaw_rotation(ha.heading + w * turn) * swing);
  return out;
}

// Frame at fractional index `at` of a stream of frames (quaternion blend of its neighbours).
Channels stream_frame(FramePoser& poser, const Skeleton& skeleton,
                      const std::vector<Channels>& stream, double at) {
  const auto lo = static_cast<std::size_t>(std::floor(at));
  const std::size_t hi = std::min(stream.size() - 1, lo + 1);
  const double f = at - static_cast<double>(lo);
  if (f < 1e-12 || lo == hi) return stream[lo];
  return blend_frames(poser, skeleton, stream[lo], stream[hi], f);
}

struct Feet {
  std::array<LegBones, 2> legs;
  double leg_length = 0.0;
  FootContactResult contacts;
  std::array<FootTrack, 2> tracks;

  std::optional<FootContact> contact_at(int foot, std::size_t frame) const {
    for (const FootContact& c : contacts.contacts)
      if (c.foot == foot && c.first_frame <= frame && frame <= c.last_frame) return c;
    return std::nullopt;
  }
};

// Pinned point of a foot in a world pose, and the foot's heading (toe direction).
glm::dvec3 foot_point(std::span<const WorldPose> world, const LegBones& leg, ContactPoint point) {
  return point == ContactPoint::ball ? world[static_cast<std::size_t>(leg.foot)].tip
                                     : world[static_cast<std::size_t>(leg.toes)].tip;
}
double foot_heading(std::span<const WorldPose> world, const LegBones& leg) {
  const glm::dvec3 d = world[static_cast<std::size_t>(leg.toes)].tip -
                       world[static_cast<std::size_t>(leg.foot)].origin;
  return std::atan2(d.x, d.z);  // yaw about +Y from +Z, as yaw_rotation turns +Z
}

// Whether a foot stands still at a frame: detected as a contact, or both its points slower
// horizontally than a contact's entry speed (a stance whose feet stand higher than the clip's
// ground, as 10_02's before its kick, is still a stance).
bool foot_still(const Feet& feet, int foot, std::size_t frame, double fps) {
  if (feet.contact_at(foot, frame)) return true;
  const FootTrack& track = feet.tracks[static_cast<std::size_t>(foot)];
  const std::size_t frames = track.ball.size();
  const std::size_t before = frame == 0 ? 0 : frame - 1;
  const std::size_t after = std::min(frames - 1, frame + 1);
  if (after == before) return false;
  const double rate = fps / static_cast<double>(after - before);
  const double limit = FootContactOptions{}.speed_enter * feet.leg_length;
  return horizontal_distance(track.ball[after], track.ball[before]) * rate < limit &&
         horizontal_distance(track.toe[after], track.toe[before]) * rate < limit;
}

// How much a recorded frame changes (LoopReport's seam measures over the clip's medians):
// the cycle's seam sits at its first frame, so that frame should change like an ordinary one.
class FrameCalm {
 public:
  FrameCalm(const Skeleton& skeleton, const RawClip& clip) : dt_(1.0 / clip.fps()) {
    std::vector<WorldPose> world(skeleton.bone_count());
    joints_.resize(clip.frame_count());
    for (std::size_t f = 0; f < clip.frame_count(); ++f)
      detail::world_joints(skeleton, clip.frame_pose(f), world, joints_[f]);
    std::vector<double> p, v, a;
    for (std::size_t f = 2; f + 2 < joints_.size(); ++f) {
      const detail::Changes c = detail::joint_changes(&joints_[f - 2], dt_);
      p.push_back(c.position);
      v.push_back(c.velocity);
      a.push_back(c.acceleration);
    }
    const auto median = [](std::vector<double> values) {
      if (values.empty()) return 1.0;
      std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2),
                       values.end());
      return std::max(values[values.size() / 2], 1e-12);
    };
    median_ = {median(p), median(v), median(a)};
  }
  const detail::Changes& median() const noexcept { return median_; }
  double ratio(std::size_t f) const {
    if (f < 2 || f + 2 >= joints_.size()) return std::numeric_limits<double>::infinity();
    const detail::Changes c = detail::joint_changes(&joints_[f - 2], dt_);
    return std::max({c.position / median_.position, c.velocity / median_.velocity,
                     c.acceleration / median_.acceleration});
  }

 private:
  double dt_;
  std::vector<std::vector<glm::dvec3>> joints_;
  detail::Changes median_;
};

// Kept frames and the pivot: the cycle starts at the calmest frame of the half second up to
// keep_stance_seconds before the action (or of the stance before it, when shorter) where the
// foot stands still, and ends at the first frame from keep_stance_seconds after the action
// where it stands still; of the two feet, the one with the calmer start. The seam sits at the
// start and the transition leaves the recording at the end, so where those frames change more
// than the clip's median (a busy or short stance), the still frames inside the keep margin
// (up to the frame before the action, from the frame after it) and the half second after the
// end are candidates too, the calmest taken.
struct Ends {
  std::size_t first = 0, last = 0;
  int pivot = -1;
};

struct CalmFrame {
  std::size_t frame = 0;
  double ratio = std::numeric_limits<double>::infinity();
};

// The calmest frame of [first, last] where `foot` stands still, if any.
std::optional<CalmFrame> calmest_still(const Feet& feet, const FrameCalm& calm, int foot,
                                       std::size_t first, std::size_t last, double fps) {
  std::optional<CalmFrame> best;
  for (std::size_t f = first; f <= last; ++f) {
    if (!foot_still(feet, foot, f, fps)) continue;
    const double ratio = calm.ratio(f);
    if (!best || ratio < best->ratio) best = CalmFrame{f, ratio};
  }
  return best;
}

Ends choose_ends(const Feet& feet, const FrameCalm& calm, const LoopAction& action,
                 std::size_t frames, double fps, const LoopTransitionOptions& options) {
  const auto keep = static_cast<std::size_t>(std::round(options.keep_stance_seconds * fps));
  const auto range = static_cast<std::size_t>(std::round(0.5 * fps));
  const std::size_t hi = action.first_frame > keep ? action.first_frame - keep : action.first_frame;
  const std::size_t lo = hi > range ? hi - range : 0;
  const std::size_t after = std::min(frames - 1, action.last_frame + keep);
  Ends best;
  double best_ratio = std::numeric_limits<double>::infinity();
  for (int foot = 0; foot < 2; ++foot) {
    std::optional<CalmFrame> last;
    for (std::size_t f = after; f < frames && !last; ++f)
      if (foot_still(feet, foot, f, fps)) last = CalmFrame{f, calm.ratio(f)};
    for (std::size_t f = after; f-- > action.last_frame && !last;)
      if (foot_still(feet, foot, f, fps)) last = CalmFrame{f, calm.ratio(f)};
    if (!last) continue;
    if (last->ratio > 1.0 && action.last_frame + 1 < frames) {
      const std::optional<CalmFrame> calmer = calmest_still(
          feet, calm, foot, action.last_frame + 1, std::min(frames - 1, after + range), fps);
      if (calmer && calmer->ratio < last->ratio) last = calmer;
    }
    std::optional<CalmFrame> first = calmest_still(feet, calm, foot, lo, hi, fps);
    if ((!first || first->ratio > 1.0) && hi + 1 < action.first_frame) {
      const std::optional<CalmFrame> calmer =
          calmest_still(feet, calm, foot, hi + 1, action.first_frame - 1, fps);
      if (calmer && (!first || calmer->ratio < first->ratio)) first = calmer;
    }
    if (!first) continue;
    if (best.pivot < 0 || first->ratio < best_ratio) {
      best_ratio = first->ratio;
      best = {first->frame, last->frame, foot};
    }
  }
  if (best.pivot < 0)
    throw std::runtime_error(
        "loop transition: no foot stands still both before the action (frames " +
        std::to_string(lo) + ".." +
        std::to_string(action.first_frame > 0 ? action.first_frame - 1 : 0) +
        ") and after it (frames " + std::to_string(action.last_frame + 1) + ".." +
        std::to_string(frames - 1) + "): nothing to keep planted through a transition");
  return best;
}

// The pivot stands on the floor in both stances, so a difference in its recorded height
// between them is the recording's (10_02's stance before the kick stands 1 unit higher than
// the one after it), not a lift: both stances are brought to one height of the pivot's pin
// (`before`, `after`: vertical shifts of the two stances, see settle_stances), and the kept
// frames go from the one shift to the other where the pivot is in the air: over its longest
// swing in the kept frames (frames ramp_first..ramp_last, standing still at both), or, when
// it never leaves the floor, over the action (where the recording moves most). A pivot
// planted at either end is then moved by a constant, never lifted or sunk while it stands.
struct StanceSettle {
  double before = 0.0, after = 0.0;
  std::size_t ramp_first = 0, ramp_last = 0;

  // How far kept frame f is from the shift before to the one after: 0 up to ramp_first, 1
  // from ramp_last, the quintic smoothstep between (no velocity or acceleration added where
  // the ramp starts and ends).
  double fraction(std::size_t f) const noexcept {
    if (f <= ramp_first) return 0.0;
    if (f >= ramp_last) return 1.0;
    return smootherstep(static_cast<double>(f - ramp_first) /
                        static_cast<double>(ramp_last - ramp_first));
  }
  double at(std::size_t f) const noexcept { return before + (after - before) * fraction(f); }
};

// Frames first..last of the pivot's longest swing in the kept frames (standing still at both),
// or the action's when it stands still at every one.
std::pair<std::size_t, std::size_t> pivot_swing(const Feet& feet, int pivot, const Ends& ends,
                                                const LoopAction& action, double fps) {
  std::pair<std::size_t, std::size_t> best{std::max(ends.first, action.first_frame),
                                           std::min(ends.last, action.last_frame)};
  std::size_t best_length = 0;
  std::size_t still = ends.first;  // the last frame standing still so far
  for (std::size_t f = ends.first + 1; f <= ends.last; ++f) {
    if (!foot_still(feet, pivot, f, fps)) continue;
    if (f - still > 1 && f - still > best_length) {
      best_length = f - still;
      best = {still, f};
    }
    still = f;
  }
  return best;
}

GroundStep lift_by(double height) noexcept { return {0.0, glm::dvec3(0.0, height, 0.0)}; }

// The two streams of the transition, m + 1 frames each: the recording running on after the
// kept end, and the recording leading into the kept start (moved by G), each held at the
// clip's ends; and their alignment: the warp where both streams matter, real time at both
// ends (where the transition leaves one recording and joins the other, so their velocities
// carry on), weight sin^2(pi k/m).
struct AlignedStreams {
  std::vector<Channels> runs_on, leads_in;
  std::vector<std::pair<double, double>> pairs;
};

Channels frame_of(const RawClip& clip, std::size_t f) {
  const std::span<const double> values = clip.frame_channels(f);
  return Channels(values.begin(), values.end());
}

AlignedStreams aligned_streams(FramePoser& poser, const RawClip& clip, const Ends& ends,
                               const GroundStep& step, const StanceSettle& settle, std::size_t m) {
  const GroundStep runs_on_move = lift_by(settle.after);
  const GroundStep leads_in_move{step.yaw, step.shift + glm::dvec3(0.0, settle.before, 0.0)};
  AlignedStreams out{std::vector<Channels>(m + 1), std::vector<Channels>(m + 1), {}};
  std::vector<std::vector<glm::dvec3>> runs_on_joints(m + 1), leads_in_joints(m + 1);
  for (std::size_t k = 0; k <= m; ++k) {
    out.runs_on[k] =
        poser.moved(frame_of(clip, std::min(clip.frame_count() - 1, ends.last + k)), runs_on_move);
    const long into = static_cast<long>(ends.first) - static_cast<long>(m) + static_cast<long>(k);
    out.leads_in[k] =
        poser.moved(frame_of(clip, static_cast<std::size_t>(std::max(0L, into))), leads_in_move);
    runs_on_joints[k] = heading_frame_joints(poser.world(out.runs_on[k]));
    leads_in_joints[k] = heading_frame_joints(poser.world(out.leads_in[k]));
  }
  out.pairs = aligned_pairs(runs_on_joints, leads_in_joints);
  for (std::size_t k = 0; k <= m; ++k) {
    const double b =
        std::pow(std::sin(std::numbers::pi * static_cast<double>(k) / static_cast<double>(m)), 2);
    const auto real_time = static_cast<double>(k);
    out.pairs[k] = {(1.0 - b) * real_time + b * out.pairs[k].first,
                    (1.0 - b) * real_time + b * out.pairs[k].second};
  }
  return out;
}

// The cycle: kept frames (settled onto the pivot's floor), then the transition up to (not
// including) its last frame, which is the next cycle's first; three cycles moved by G^-1, 1,
// G, and the closing frame.
AmcMotion three_cycles(FramePoser& poser, const RawClip& clip, const AmcMotion& layout,
                       const Ends& ends, const StanceSettle& settle,
                       const std::vector<Channels>& transition, const GroundStep& step) {
  std::vector<Channels> cycle;
  for (std::size_t f = ends.first; f <= ends.last; ++f)
    cycle.push_back(poser.moved(frame_of(clip, f), lift_by(settle.at(f))));
  for (std::size_t k = 1; k + 1 < transition.size(); ++k) cycle.push_back(transition[k]);
  AmcMotion out = layout;
  out.values.clear();
  out.frame_count = 3 * cycle.size() + 1;
  const auto append = [&](const Channels& values) {
    out.values.insert(out.values.end(), values.begin(), values.end());
  };
  for (const Channels& values : cycle) append(poser.moved(values, step.inverse()));
  for (const Channels& values : cycle) append(values);
  for (const Channels& values : cycle) append(poser.moved(values, step));
  append(poser.moved(cycle.front(), GroundStep{2.0 * step.yaw, step.apply(step.shift)}));
  return out;
}

// The clip's frames as an AmcMotion: the layout the three cycles are written in.
AmcMotion motion_of(const Skeleton& skeleton, const RawClip& clip) {
  AmcMotion source;
  source.angle = clip.angle_unit();
  source.frame_count = clip.frame_count();
  source.channels_per_frame = skeleton.channel_count();
  source.channel_offset.assign(skeleton.channel_offsets().begin(),
                               skeleton.channel_offsets().end());
  for (std::size_t f = 0; f < clip.frame_count(); ++f) {
    const std::span<const double> values = clip.frame_channels(f);
    source.values.insert(source.values.end(), values.begin(), values.end());
  }
  return source;
}

Feet find_feet(const AsfSkeleton& asf, const Skeleton& skeleton, const AmcMotion& source,
               double fps) {
  Feet feet;
  feet.legs = find_leg_bones(skeleton, leg_bone_names(asf));
  feet.leg_length = mean_leg_length(skeleton, feet.legs);
  feet.tracks = track_feet(skeleton, source, feet.legs);
  feet.contacts = detect_foot_contacts(feet.tracks, fps, feet.leg_length);
  return feet;
}

// How the feet get from the stance after the action back to the stance before it: the pivot
// stays planted at its pin (the cycle's step G carries the stance before onto the one after),
// the other foot moves from where it stands after the action to where it stood before (moved
// by G), stepping when that is far enough; and the transition's length in frames.
struct StanceChange {
  int pivot = 0, other = 1;
  ContactPoint pin = ContactPoint::ball;
  glm::dvec3 pin_before{0.0}, pin_after{0.0};
  glm::dvec3 pin_point{0.0};  // where the pivot's pin is held through the transition
  StanceSettle settle;
  GroundStep step;
  glm::dvec3 other_from{0.0}, other_to{0.0};
  double travel = 0.0;  // of the other foot, horizontal
  bool stepping = false;
  std::size_t m = 0;  // transition frames
};

// The two stances at one pivot height: the one standing higher is lowered onto the other
// (the floor is where the foot stands lowest), as far as no foot point of the frames it moves
// (the kept frames by their share of the shift, and the m frames either side that the
// transition's streams play) goes under the clip's lowest foot point; the rest of the
// difference raises the lower stance.
StanceSettle settle_stances(const Feet& feet, const Ends& ends, const LoopAction& action, int pivot,
                            double height_before, double height_after, std::size_t m, double fps) {
  StanceSettle out;
  std::tie(out.ramp_first, out.ramp_last) = pivot_swing(feet, pivot, ends, action, fps);
  const std::size_t frames = feet.tracks[0].ball.size();
  std::vector<double> lowest(frames, std::numeric_limits<double>::infinity());
  for (const FootTrack& track : feet.tracks)
    for (std::size_t f = 0; f < frames; ++f)
      lowest[f] = std::min({lowest[f], track.ball[f].y, track.toe[f].y});
  const double ground = *std::min_element(lowest.begin(), lowest.end());
  const double difference = height_before - height_after;
  const bool lower_before = difference > 0.0;
  double drop = std::abs(difference);
  const std::size_t first = ends.first > m ? ends.first - m : 0;
  const std::size_t last = std::min(frames - 1, ends.last + m);
  for (std::size_t f = first; f <= last; ++f) {
    const double share = f < ends.first  ? (lower_before ? 1.0 : 0.0)
                         : f > ends.last ? (lower_before ? 0.0 : 1.0)
                         : lower_before  ? 1.0 - out.fraction(f)
                                         : out.fraction(f);
    if (share > 0.0) drop = std::min(drop, (lowest[f] - ground) / share);
  }
  const double raise = std::abs(difference) - drop;
  out.before = lower_before ? -drop : raise;
  out.after = lower_before ? raise : -drop;
  return out;
}

StanceChange stance_change(FramePoser& poser, const RawClip& clip, const Feet& feet,
                           const Ends& ends, const LoopAction& action,
                           const LoopTransitionOptions& options) {
  StanceChange out;
  out.pivot = ends.pivot;
  out.other = 1 - ends.pivot;
  const FootTrack& pivot_track = feet.tracks[static_cast<std::size_t>(out.pivot)];
  out.pin = pivot_track.ball[ends.last].y <= pivot_track.toe[ends.last].y ? ContactPoint::ball
                                                                          : ContactPoint::toe;
  const std::vector<WorldPose> before(poser.world(frame_of(clip, ends.first)).begin(),
                                      poser.world(frame_of(clip, ends.first)).end());
  const std::vector<WorldPose> after(poser.world(frame_of(clip, ends.last)).begin(),
                                     poser.world(frame_of(clip, ends.last)).end());
  const LegBones& pivot_leg = feet.legs[static_cast<std::size_t>(out.pivot)];
  const LegBones& other_leg = feet.legs[static_cast<std::size_t>(out.other)];

  // G: the pivot foot's pin and heading before the action onto those after it.
  out.step.yaw = shortest_angle_difference(foot_heading(before, pivot_leg),
                                           foot_heading(after, pivot_leg), AngleUnit::radians);
  out.pin_before = foot_point(before, pivot_leg, out.pin);
  out.pin_after = foot_point(after, pivot_leg, out.pin);
  out.step.shift = out.pin_after - yaw_rotation(out.step.yaw) * out.pin_before;
  out.step.shift.y = 0.0;

  // The other foot: from where it stands after the action to where it stood before (moved).
  out.other_from = foot_point(after, other_leg, ContactPoint::ball);
  out.other_to = out.step.apply(foot_point(before, other_leg, ContactPoint::ball));
  out.travel = horizontal_distance(out.other_from, out.other_to);
  out.stepping = out.travel > options.step_below * feet.leg_length;
  const double seconds =
      std::min(options.max_seconds,
               options.min_seconds + options.seconds_per_leg_length * out.travel / feet.leg_length);
  out.m = static_cast<std::size_t>(std::max(2.0, std::round(seconds * clip.fps())));

  out.settle = settle_stances(feet, ends, action, out.pivot, out.pin_before.y, out.pin_after.y,
                              out.m, clip.fps());
  out.pin_point = out.pin_after;
  out.pin_point.y += out.settle.after;
  out.other_from.y += out.settle.after;
  out.other_to.y += out.settle.before;
  return out;
}

// The transition's frames k = 0..m (the blend of the two aligned streams, the feet held by
// IK) and the largest distance (3D) of the pivot's pin from where it is held over them.
struct TransitionFrames {
  std::vector<Channels> frames;
  double pivot_slide = 0.0;
};

TransitionFrames blend_transition(FramePoser& poser, const AsfSkeleton& asf,
                                  const Skeleton& skeleton, const RawClip& clip, const Feet& feet,
                                  const Ends& ends, const StanceChange& change,
                                  const LoopTransitionOptions& options) {
  const std::size_t m = change.m;
  const AlignedStreams streams = aligned_streams(poser, clip, ends, change.step, change.settle, m);
  const LegBones& pivot_leg = feet.legs[static_cast<std::size_t>(change.pivot)];
  const LegBones& other_leg = feet.legs[static_cast<std::size_t>(change.other)];
  // No soft zone and no reach margin: the transition's pins are where the recorded feet stand,
  // reachable by the recorded legs, and a stance on straight legs must stay straight where it
  // joins the recording (a knee kept bent would jump back there).
  LegIkOptions ik;
  ik.softness = 0.0;
  ik.reach_margin = 0.0;
  LegIk pivot_ik(asf, skeleton, pivot_leg, clip.angle_unit(), ik);
  LegIk other_ik(asf, skeleton, other_leg, clip.angle_unit(), ik);
  const double lift = options.step_height * feet.leg_length;
  TransitionFrames out{std::vector<Channels>(m + 1), 0.0};
  for (std::size_t k = 0; k <= m; ++k) {
    const double u = static_cast<double>(k) / static_cast<double>(m);
    const Channels from = stream_frame(poser, skeleton, streams.runs_on, streams.pairs[k].first);
    const Channels to = stream_frame(poser, skeleton, streams.leads_in, streams.pairs[k].second);
    const double w = smootherstep(u);
    Channels blended = blend_frames(poser, skeleton, from, to, w);
    if (k > 0 && k < m) {
      // How the other foot moves in each stream, so that its pin follows the recording where
      // the transition leaves it and where it joins it (its velocity carries on); the pivot
      // stands still at both ends and is held.
      const std::span<const WorldPose> from_world = poser.world(from);
      const glm::dvec3 other_from_moved =
          foot_point(from_world, other_leg, ContactPoint::ball) - change.other_from;
      const std::span<const WorldPose> to_world = poser.world(to);
      const glm::dvec3 other_to_moved =
          foot_point(to_world, other_leg, ContactPoint::ball) - change.other_to;
      const std::span<const WorldPose> world = poser.world(blended);
      const glm::dquat pivot_rotation = world[static_cast<std::size_t>(pivot_leg.foot)].rotation;
      const glm::dquat other_rotation = world[static_cast<std::size_t>(other_leg.foot)].rotation;
      const Channels source_channels = blended;
      pivot_ik.solve(blended, source_channels, change.pin, change.pin_point, pivot_rotation);
      // The step itself in the middle 60 % of the transition, planted before and after.
      const double s = smootherstep((u - 0.2) / 0.6);
      glm::dvec3 other_target = (1.0 - s) * (change.other_from + other_from_moved) +
                                s * (change.other_to + other_to_moved);
      if (change.stepping) other_target.y += lift * std::sin(std::numbers::pi * s);
      other_ik.solve(blended, source_channels, ContactPoint::ball, other_target, other_rotation);
    }
    const std::span<const WorldPose> world = poser.world(blended);
    out.pivot_slide = std::max(
        out.pivot_slide, glm::distance(foot_point(world, pivot_leg, change.pin), change.pin_point));
    out.frames[k] = std::move(blended);
  }
  return out;
}

}  // namespace

LoopTransition synthesize_loop_transition(const AsfSkeleton& asf, const Skeleton& skeleton,
                                          const RawClip& clip, const LoopAction& action,
                                          const LoopTransitionOptions& options) {
  if (clip.bone_count() != skeleton.bone_count() ||
      clip.channel_count() != skeleton.channel_count())
    throw std::invalid_argument("loop transition: the clip does not match the skeleton");
  const AmcMotion source = motion_of(skeleton, clip);
  const Feet feet = find_feet(asf, skeleton, source, clip.fps());
  const Ends ends =
      choose_ends(feet, FrameCalm(skeleton, clip), action, clip.frame_count(), clip.fps(), options);
  FramePoser poser(skeleton, clip.angle_unit());
  const StanceChange change = stance_change(poser, clip, feet, ends, action, options);
  const TransitionFrames transition =
      blend_transition(poser, asf, skeleton, clip, feet, ends, change, options);

  LoopTransition out;
  out.motion =
      three_cycles(poser, clip, source, ends, change.settle, transition.frames, change.step);
  out.cycle_frames = (ends.last - ends.first) + change.m;
  out.kept_first = ends.first;
  out.kept_last = ends.last;
  out.transition_frames = change.m;
  out.pivot_foot = change.pivot;
  out.stepped = change.stepping;
  out.step_length = change.travel;
  out.yaw_per_cycle = change.step.yaw;
  out.pivot_slide = transition.pivot_slide;
  return out;
}

LoopClip build_transition_loop(const AsfSkeleton& asf, const Skeleton& skeleton,
                               const RawClip& clip, const LoopAction& action,
                               const LoopSettings& settings, const std::string& why,
                               const LoopTransitionOptions& options) {
  const LoopTransition cycle = synthesize_loop_transition(asf, skeleton, clip, action, options);
  const RawClip cycles(skeleton, cycle.motion, clip.fps());
  LoopWindow window{cycle.cycle_frames, 2 * cycle.cycle_frames, 0.0};
  const detail::Changes median = FrameCalm(skeleton, clip).median();
  window.median_position = median.position;
  window.median_velocity = median.velocity;
  window.median_acceleration = median.acceleration;
  window.has_action = true;
  window.action_first = action.first_frame;
  window.action_last = action.last_frame;
  LoopTransitionReport& t = window.transition;
  t.synthesized = true;
  t.kept_first = cycle.kept_first;
  t.kept_last = cycle.kept_last;
  t.seconds = static_cast<double>(cycle.transition_frames) / clip.fps();
  t.start_s = static_cast<double>(cycle.kept_last - cycle.kept_first) / clip.fps();
  t.pivot_slide = cycle.pivot_slide;
  t.stepped = cycle.stepped;
  t.step_length = cycle.step_length;
  t.long_transition = t.seconds > options.long_seconds;
  char text[200];
  std::snprintf(text, sizeof text,
                "the cycle plays frames %zu..%zu as recorded and closes through a synthesised "
                "%stransition of %.3g s (%s foot planted%s)",
                cycle.kept_first, cycle.kept_last, t.long_transition ? "long " : "", t.seconds,
                cycle.pivot_foot == 0 ? "left" : "right", cycle.stepped ? ", the other steps" : "");
  window.warning = (why.empty() ? std::string() : why + "; ") + text;
  return build_loop_clip(skeleton, cycles, window, settings);
}

}  // namespace mocap::motion
