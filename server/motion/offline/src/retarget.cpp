#include "mocap/motion/retarget.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include <glm/geometric.hpp>

#include "mocap/motion/angles.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"
#include "root_adjustment.hpp"
#include "swing_lift.hpp"

namespace mocap::motion {

namespace {

std::string dof_list(const std::vector<Dof>& dofs) {
  std::string out;
  for (const Dof dof : dofs) out += (out.empty() ? "" : " ") + std::string(dof_name(dof));
  return out.empty() ? "(none)" : out;
}

// World poses of every frame, frame-major.
std::vector<WorldPose> world_frames(const Skeleton& skeleton, const AmcMotion& motion) {
  std::vector<WorldPose> frames(motion.frame_count * skeleton.bone_count());
  std::vector<LocalPose> local(skeleton.bone_count());
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    const std::span<WorldPose> out(frames.data() + f * skeleton.bone_count(),
                                   skeleton.bone_count());
    if (!DofsToLocalJob{&skeleton, motion.frame(f), motion.angle, local}.Run() ||
        !LocalToWorldJob{&skeleton, local, out}.Run())
      throw std::invalid_argument("retarget: frame " + std::to_string(f) +
                                  " has non-finite channel values");
  }
  return frames;
}

glm::dvec3 anchor_of(const WorldPose* frame, const LegBones& leg, ContactPoint point) {
  return point == ContactPoint::ball ? frame[leg.foot].tip : frame[leg.toes].tip;
}

std::vector<glm::dvec3> anchor_track(const std::array<FootTrack, 2>& tracks,
                                     const FootContact& contact) {
  const FootTrack& track = tracks[static_cast<std::size_t>(contact.foot)];
  return contact.anchor == ContactPoint::ball ? track.ball : track.toe;
}

// Largest frame-to-frame change over angle channels, and where.
struct AngleStep {
  double value = 0.0;
  std::size_t channel = 0;
  std::size_t frame = 0;  // the later frame of the pair
};
AngleStep max_angle_step(const AmcMotion& motion, std::span<const Dof> dofs) {
  AngleStep worst;
  for (std::size_t f = 1; f < motion.frame_count; ++f)
    for (std::size_t c = 0; c < motion.channels_per_frame; ++c) {
      if (!is_angle(dofs[c])) continue;
      const double step = std::abs(
          shortest_angle_difference(motion.frame(f - 1)[c], motion.frame(f)[c], motion.angle));
      if (step > worst.value) worst = {step, c, f};
    }
  return worst;
}

std::string bone_of_channel(const Skeleton& skeleton, std::size_t channel) {
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    if (skeleton.bone(b).channel_offset <= channel &&
        channel < skeleton.bone(b).channel_offset + skeleton.bone(b).channel_count)
      return skeleton.bone_name(b);
  return {};
}

}  // namespace

AsfSkeleton scale_leg_lengths(const AsfSkeleton& skeleton, double femur_factor, double tibia_factor,
                              const std::optional<std::array<LegBoneNames, 2>>& names) {
  const std::array<LegBoneNames, 2> legs = names ? *names : leg_bone_names(skeleton);
  const std::vector<BoneLengthScale> scales{{legs[0].femur, femur_factor},
                                            {legs[0].tibia, tibia_factor},
                                            {legs[1].femur, femur_factor},
                                            {legs[1].tibia, tibia_factor}};
  return scale_bone_lengths(skeleton, scales);
}

std::vector<std::string> cmu_arm_bone_names() {
  return {"lhumerus", "lradius", "rhumerus", "rradius"};
}

std::vector<std::string> cmu_spine_bone_names() {
  return {"lowerback", "upperback", "thorax", "lowerneck", "upperneck"};
}

std::vector<BoneLengthScale> body_scale_bones(
    const AsfSkeleton& skeleton, const BodyScale& scale,
    const std::optional<std::array<LegBoneNames, 2>>& legs) {
  for (const auto& [part, factor] : {std::pair{"legs", scale.legs}, std::pair{"arms", scale.arms},
                                     std::pair{"spine", scale.spine}})
    if (!std::isfinite(factor) || factor < 0.0)
      throw std::invalid_argument(std::string("the ") + part +
                                  " factor must be finite and >= 0, got " + std::to_string(factor));
  std::vector<BoneLengthScale> bones;
  const auto add_part = [&](const char* part, double factor,
                            const std::vector<std::string>& names) {
    if (factor == 1.0) return;
    std::string missing;
    for (const std::string& name : names)
      if (skeleton.find_bone(name) < 0) missing += (missing.empty() ? "" : ", ") + name;
    if (!missing.empty())
      throw std::invalid_argument("cannot scale the " + std::string(part) + ": skeleton '" +
                                  skeleton.name + "' has no bone(s) " + missing +
                                  " (arms and spine go by the CMU bone names)");
    for (const std::string& name : names) bones.push_back({name, factor});
  };
  if (scale.legs != 1.0) {
    const std::array<LegBoneNames, 2> leg_names = legs ? *legs : leg_bone_names(skeleton);
    add_part("legs", scale.legs,
             {leg_names[0].femur, leg_names[0].tibia, leg_names[1].femur, leg_names[1].tibia});
  }
  add_part("arms", scale.arms, cmu_arm_bone_names());
  add_part("spine", scale.spine, cmu_spine_bone_names());
  return bones;
}

AsfSkeleton scale_body_lengths(const AsfSkeleton& skeleton, const BodyScale& scale,
                               const std::optional<std::array<LegBoneNames, 2>>& legs) {
  return scale_bone_lengths(skeleton, body_scale_bones(skeleton, scale, legs));
}

void check_retarget_compatible(const AsfSkeleton& src, const AsfSkeleton& dst) {
  std::string missing, extra, dofs;
  for (const AsfBone& bone : src.bones) {
    const int other = dst.find_bone(bone.name);
    if (other < 0) {
      missing += (missing.empty() ? "" : ", ") + bone.name;
    } else if (dst.bones[static_cast<std::size_t>(other)].dofs != bone.dofs) {
      dofs += (dofs.empty() ? "" : "; ") + bone.name + " has dofs '" + dof_list(bone.dofs) +
              "' in the source but '" + dof_list(dst.bones[static_cast<std::size_t>(other)].dofs) +
              "' in the target";
    }
  }
  for (const AsfBone& bone : dst.bones)
    if (src.find_bone(bone.name) < 0) extra += (extra.empty() ? "" : ", ") + bone.name;
  std::string message;
  if (!missing.empty()) message += "target skeleton lacks bone(s): " + missing;
  if (!extra.empty())
    message += (message.empty() ? "" : "; ") + std::string("target skeleton has bone(s) ") +
               "the source lacks: " + extra;
  if (!dofs.empty()) message += (message.empty() ? "" : "; ") + dofs;
  if (!message.empty()) throw std::invalid_argument(message);
}

RestHeights rest_heights(const Skeleton& skeleton, const std::array<LegBones, 2>& legs) {
  const std::vector<double> zero(skeleton.channel_count(), 0.0);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  DofsToLocalJob{&skeleton, zero, AngleUnit::degrees, local}.Run();
  LocalToWorldJob{&skeleton, local, world}.Run();
  double lowest = INFINITY;
  double hips = 0.0;
  for (const LegBones& leg : legs) {
    hips += 0.5 * world[static_cast<std::size_t>(leg.femur)].origin.y;
    for (const int bone : {leg.tibia, leg.foot, leg.toes})
      lowest = std::min(lowest, world[static_cast<std::size_t>(bone)].tip.y);
  }
  return {world[0].origin.y - lowest, hips - lowest};
}

AmcMotion scale_root_motion(const AsfSkeleton& src, const AmcMotion& motion, const AsfSkeleton& dst,
                            double root_scale, double vertical_offset) {
  check_retarget_compatible(src, dst);
  const Skeleton src_skeleton(src);
  const Skeleton dst_skeleton(dst);
  if (motion.channels_per_frame != src_skeleton.channel_count() ||
      motion.values.size() != motion.frame_count * motion.channels_per_frame)
    throw std::invalid_argument("retarget: the motion has " +
                                std::to_string(motion.channels_per_frame) +
                                " channels per frame but the source skeleton " +
                                std::to_string(src_skeleton.channel_count()));
  AmcMotion out;
  out.header_comment = motion.header_comment;
  out.fully_specified = motion.fully_specified;
  out.angle = motion.angle;
  out.force_all_joints_3dof = false;
  out.first_frame_label = motion.first_frame_label;
  out.frame_count = motion.frame_count;
  out.channels_per_frame = dst_skeleton.channel_count();
  out.channel_offset.assign(dst_skeleton.channel_offsets().begin(),
                            dst_skeleton.channel_offsets().end());
  for (const int b : motion.file_bone_order)
    out.file_bone_order.push_back(dst.find_bone(src.bones.at(static_cast<std::size_t>(b)).name));
  out.values.assign(out.frame_count * out.channels_per_frame, 0.0);

  // dst channel -> src channel by bone name (both have the same dof lists).
  std::vector<std::size_t> source_channel(out.channels_per_frame);
  for (std::size_t b = 0; b < dst.bones.size(); ++b) {
    const auto sb = static_cast<std::size_t>(src.find_bone(dst.bones[b].name));
    for (std::size_t k = 0; k < dst.bones[b].dofs.size(); ++k)
      source_channel[dst_skeleton.bone(b).channel_offset + k] =
          src_skeleton.bone(sb).channel_offset + k;
  }
  const std::span<const Dof> root_dofs = dst_skeleton.bone_dofs(0);
  for (std::size_t f = 0; f < out.frame_count; ++f) {
    const std::span<const double> in = motion.frame(f);
    double* row = out.values.data() + f * out.channels_per_frame;
    for (std::size_t c = 0; c < out.channels_per_frame; ++c) row[c] = in[source_channel[c]];
    for (std::size_t k = 0; k < root_dofs.size(); ++k) {
      const Dof dof = root_dofs[k];
      if (dof != Dof::tx && dof != Dof::ty && dof != Dof::tz) continue;
      const int axis = dof == Dof::tx ? 0 : dof == Dof::ty ? 1 : 2;
      row[k] = root_scale * (src.root.position[axis] + row[k]) - dst.root.position[axis] +
               (axis == 1 ? vertical_offset : 0.0);
    }
  }
  return out;
}

namespace {

void check_retarget_options(const RetargetOptions& options) {
  if (!std::isfinite(options.fps) || options.fps <= 0.0)
    throw std::invalid_argument("retarget: fps must be positive");
  if (!(options.angle_tolerance > 0.0) || !(options.root_tolerance > 0.0) ||
      !(options.reach_tolerance > 0.0) || !(options.miss_tolerance > 0.0))
    throw std::invalid_argument("retarget: tolerances must be > 0");
  if (options.root_rounds < 1) throw std::invalid_argument("retarget: root_rounds must be >= 1");
}

// The target's leg solvers. The rounds solve within the limits (`strict`); relax_limits applies
// only to a last round (`relaxed`) for what they leave out of reach.
struct LegSolvers {
  std::array<LegIk, 2> strict;
  std::array<LegIk, 2> relaxed;
};

LegSolvers make_leg_solvers(const AsfSkeleton& asf, const Skeleton& skeleton,
                            const std::array<LegBones, 2>& legs, AngleUnit unit,
                            const RetargetOptions& options) {
  LegIkOptions relaxed = options.ik;
  relaxed.branch_jump = options.branch_jump;
  relaxed.branch_step = options.branch_step;
  LegIkOptions strict = relaxed;
  strict.relax_limits = false;
  return LegSolvers{
      {LegIk(asf, skeleton, legs[0], unit, strict), LegIk(asf, skeleton, legs[1], unit, strict)},
      {LegIk(asf, skeleton, legs[0], unit, relaxed), LegIk(asf, skeleton, legs[1], unit, relaxed)}};
}

// One leg's IK corrections over the clip (per corrected channel, per frame), and which frames
// a plant constrains.
struct LegCorrection {
  LegCorrection(std::size_t channels, std::size_t frames)
      : displacement(channels, std::vector<double>(frames, 0.0)),
        constrained(frames, 0),
        met(frames, 0),
        met_error(frames, 0.0) {}

  std::vector<std::vector<double>> displacement;
  std::vector<char> constrained;
  std::vector<char> met;  // planted frames whose IK reached the pin
  std::vector<double> met_error;
};

// The retarget's steps, in order: (1) the naive retarget (root scaled, angles copied) and the
// source's contacts; (2) a pin per contact; then rounds of (3) moving the root where a planted
// foot would be out of reach, (4) IK on every planted frame and (5) spreading each leg's
// corrections with a displacement map; and last, measuring what the result achieves.
class Retargeter {
 public:
  Retargeter(const AsfSkeleton& src, const AmcMotion& motion, const AsfSkeleton& dst,
             const RetargetOptions& options, const ProgressCallback& progress)
      : src_(src),
        motion_(motion),
        dst_(dst),
        options_(options),
        progress_(progress),
        src_skeleton_(src),
        dst_skeleton_(dst),
        leg_names_(options.legs ? *options.legs : leg_bone_names(src)),
        src_legs_(find_leg_bones(src_skeleton_, leg_names_)),
        dst_legs_(find_leg_bones(dst_skeleton_, leg_names_)),
        // Built first: the solvers reject zero-length femurs and tibias by name.
        solvers_(make_leg_solvers(dst, dst_skeleton_, dst_legs_, motion.angle, options)) {
    static_cast<void>(LegIk(src, src_skeleton_, src_legs_[0], motion.angle, options.ik));
    static_cast<void>(LegIk(src, src_skeleton_, src_legs_[1], motion.angle, options.ik));
  }

  RetargetResult run() {
    retarget_naively();
    result_.source_max_step = max_angle_step(motion_, src_skeleton_.channel_dofs()).value;
    result_.motion = naive_;
    if (!options_.correct || naive_.frame_count == 0) {
      result_.result_max_step = max_angle_step(result_.motion, dst_skeleton_.channel_dofs()).value;
      measure_ground();
      return std::move(result_);
    }
    prepare_correction();
    correct_in_rounds();
    if (options_.floor_constraint) lift_swing_feet();
    collect_limit_reports();
    measure_result();
    measure_ground();
    return std::move(result_);
  }

 private:
  // ---- step 1: scales, contacts, the naive retarget
  void retarget_naively();
  // ---- step 2 and what every round needs
  void prepare_correction();
  void place_pins();
  void find_root_translation();
  void measure_heel_lift();
  void choose_leg_channels();
  // ---- steps 3-5 in rounds
  void correct_in_rounds();
  void start_round();
  std::vector<std::vector<detail::ReachBall>> reach_balls(std::array<LegIk, 2>& ik) const;
  void adjust_root(std::array<LegIk, 2>& ik);
  bool solve_planted_frames(std::size_t side, LegIk& ik, LegCorrection& correction);
  void smooth_corrections(std::size_t side, LegIk& ik, LegCorrection& correction);
  void apply_corrections(std::size_t side, const LegCorrection& correction);
  void note_limit(int bone, std::size_t frame);
  // ---- step 6: swing feet above the floor
  void lift_swing_feet();
  void report_progress(std::string_view stage, std::size_t done, std::size_t total) const {
    if (progress_) progress_({stage, static_cast<std::size_t>(result_.rounds) + 1, done, total});
  }
  // ---- reports
  void collect_limit_reports();
  void measure_result();
  void measure_ground() {
    result_.ground =
        motion::measure_ground(track_foot_points(src_skeleton_, motion_, src_legs_),
                               track_foot_points(dst_skeleton_, result_.motion, dst_legs_),
                               result_.contacts, result_.target_leg_length, options_.ground);
  }

  const AsfSkeleton& src_;
  const AmcMotion& motion_;
  const AsfSkeleton& dst_;
  const RetargetOptions& options_;
  const ProgressCallback& progress_;
  const Skeleton src_skeleton_;
  const Skeleton dst_skeleton_;
  const std::array<LegBoneNames, 2> leg_names_;
  const std::array<LegBones, 2> src_legs_;
  const std::array<LegBones, 2> dst_legs_;
  LegSolvers solvers_;

  RetargetResult result_;
  AmcMotion naive_;
  std::array<FootTrack, 2> naive_tracks_;
  FootPointTracks source_points_;
  double floor_ = 0.0;                  // lowest foot point of the source
  std::vector<WorldPose> naive_world_;  // frame-major
  std::size_t frames_ = 0;
  std::size_t channels_ = 0;
  std::size_t bones_ = 0;
  double reached_ = 0.0;  // an IK error up to this meets its pin
  // A pin per contact (index of result_.reports), and which contact (if any) holds each foot
  // at each frame.
  std::vector<glm::dvec3> pins_;
  std::array<std::vector<int>, 2> planted_;
  std::array<int, 3> root_translation_{-1, -1, -1};  // root channel of tx, ty, tz (-1: none)
  std::array<std::vector<double>, 2> heel_up_;
  // Where a foot its limits held short of the pin in an earlier round needs its ankle.
  std::array<std::vector<std::optional<glm::dvec3>>, 2> held_ankles_;
  // Per leg, the angle channels of femur, tibia and foot (the ones IK corrects), and per such
  // channel the gap-fill weights.
  std::array<std::vector<std::size_t>, 2> leg_channels_;
  std::array<std::vector<std::vector<double>>, 2> fill_weights_;
  std::map<std::string, LimitReport> limits_;
};

void Retargeter::retarget_naively() {
  const RestHeights src_rest = rest_heights(src_skeleton_, src_legs_);
  const RestHeights dst_rest = rest_heights(dst_skeleton_, dst_legs_);
  result_.source_hip_height = src_rest.hip;
  result_.target_hip_height = dst_rest.hip;
  if (!(src_rest.hip > 0.0) || !(dst_rest.hip > 0.0))
    throw std::invalid_argument(
        "degenerate legs: the hips must be above the feet at the zero pose (hip heights " +
        std::to_string(src_rest.hip) + " source, " + std::to_string(dst_rest.hip) + " target)");
  result_.root_scale = dst_rest.hip / src_rest.hip;
  result_.source_leg_length = mean_leg_length(src_skeleton_, src_legs_);
  result_.target_leg_length = mean_leg_length(dst_skeleton_, dst_legs_);

  const std::array<FootTrack, 2> src_tracks = track_feet(src_skeleton_, motion_, src_legs_);
  source_points_ = track_foot_points(src_skeleton_, motion_, src_legs_);
  floor_ = lowest_foot_point(source_points_);
  result_.contacts =
      detect_foot_contacts(src_tracks, options_.fps, result_.source_leg_length, options_.contacts);
  // Root at rest height above the source's ground -> target root at its rest height.
  const double ground = result_.contacts.ground_height;
  const double vertical_offset =
      ground + dst_rest.root - result_.root_scale * (ground + src_rest.root);
  naive_ = scale_root_motion(src_, motion_, dst_, result_.root_scale, vertical_offset);
  naive_tracks_ = track_feet(dst_skeleton_, naive_, dst_legs_);
  for (const FootContact& contact : result_.contacts.contacts) {
    ContactReport report;
    report.contact = contact;
    report.source_slide = horizontal_slide(anchor_track(src_tracks, contact), contact.first_frame,
                                           contact.last_frame);
    report.slide_before = horizontal_slide(anchor_track(naive_tracks_, contact),
                                           contact.first_frame, contact.last_frame);
    report.slide_after = report.slide_before;
    result_.reports.push_back(report);
  }
}

void Retargeter::prepare_correction() {
  frames_ = naive_.frame_count;
  channels_ = naive_.channels_per_frame;
  bones_ = dst_skeleton_.bone_count();
  reached_ = options_.miss_tolerance * result_.target_leg_length;
  naive_world_ = world_frames(dst_skeleton_, naive_);
  place_pins();
  find_root_translation();
  measure_heel_lift();
  choose_leg_channels();
  for (auto& held : held_ankles_) held.assign(frames_, std::nullopt);
}

void Retargeter::place_pins() {
  pins_.assign(result_.reports.size(), glm::dvec3(0.0));
  for (auto& foot : planted_) foot.assign(frames_, -1);
  for (std::size_t i = 0; i < result_.reports.size(); ++i) {
    const FootContact& contact = result_.reports[i].contact;
    const std::vector<glm::dvec3> track = anchor_track(naive_tracks_, contact);
    glm::dvec3 sum(0.0);
    for (std::size_t f = contact.first_frame; f <= contact.last_frame; ++f) {
      sum += track[f];
      planted_[static_cast<std::size_t>(contact.foot)][f] = static_cast<int>(i);
    }
    pins_[i] = sum / static_cast<double>(contact.frame_count());
    // The pin stands as high above the floor as the source's anchor stood over the plant (the
    // floor is where it is for both skeletons): no plant sinks into it or floats above it.
    if (options_.plants_on_floor) {
      const auto& source = source_points_[static_cast<std::size_t>(contact.foot)]
                                         [contact.anchor == ContactPoint::ball ? 1 : 2];
      double height = 0.0;
      for (std::size_t f = contact.first_frame; f <= contact.last_frame; ++f) height += source[f].y;
      pins_[i].y = height / static_cast<double>(contact.frame_count());
    }
  }
}

void Retargeter::find_root_translation() {
  const std::span<const Dof> root_dofs = dst_skeleton_.bone_dofs(0);
  for (std::size_t k = 0; k < root_dofs.size(); ++k) {
    if (root_dofs[k] == Dof::tx) root_translation_[0] = static_cast<int>(k);
    if (root_dofs[k] == Dof::ty) root_translation_[1] = static_cast<int>(k);
    if (root_dofs[k] == Dof::tz) root_translation_[2] = static_cast<int>(k);
  }
}

// Heel lift per planted frame: how far the lever pinned point -> ankle has pitched up since the
// flattest frame of its contact (the source's foot orientation: the naive retarget copies it).
// 0 = heel down, 1 = heel up (the foot may turn about the pin).
void Retargeter::measure_heel_lift() {
  for (auto& foot : heel_up_) foot.assign(frames_, 0.0);
  const auto pitch = [&](std::size_t f, const LegBones& leg, ContactPoint point) {
    const WorldPose* w = naive_world_.data() + f * bones_;
    const glm::dvec3 lever = w[leg.foot].origin - anchor_of(w, leg, point);
    const double length = glm::length(lever);
    return length > 0.0 ? std::asin(std::clamp(lever.y / length, -1.0, 1.0)) : 0.0;
  };
  const double start = to_radians(options_.heel_lift_start, AngleUnit::degrees);
  const double full =
      std::max(to_radians(options_.heel_lift_full, AngleUnit::degrees), start + 1e-9);
  for (const ContactReport& report : result_.reports) {
    const FootContact& c = report.contact;
    const auto side = static_cast<std::size_t>(c.foot);
    double flattest = INFINITY;
    for (std::size_t f = c.first_frame; f <= c.last_frame; ++f)
      flattest = std::min(flattest, pitch(f, dst_legs_[side], c.anchor));
    for (std::size_t f = c.first_frame; f <= c.last_frame; ++f) {
      const double t = std::clamp(
          (pitch(f, dst_legs_[side], c.anchor) - flattest - start) / (full - start), 0.0, 1.0);
      heel_up_[side][f] = t * t * (3.0 - 2.0 * t);
    }
  }
}

// The gap-fill weights: a frame's step fills fastest where the channel's own naive step is
// furthest below the source's largest, so the fill does not push a fast swing past it.
void Retargeter::choose_leg_channels() {
  for (std::size_t side = 0; side < 2; ++side) {
    const LegBones& leg = dst_legs_[side];
    for (const int bone : {leg.femur, leg.tibia, leg.foot}) {
      const std::span<const Dof> dofs = dst_skeleton_.bone_dofs(static_cast<std::size_t>(bone));
      for (std::size_t k = 0; k < dofs.size(); ++k)
        if (is_angle(dofs[k]))
          leg_channels_[side].push_back(
              dst_skeleton_.bone(static_cast<std::size_t>(bone)).channel_offset + k);
    }
    for (const std::size_t channel : leg_channels_[side]) {
      std::vector<double>& weights = fill_weights_[side].emplace_back(frames_, 1.0);
      if (!options_.headroom_fill || !(result_.source_max_step > 0.0)) continue;
      for (std::size_t f = 1; f < frames_; ++f) {
        const double own = std::abs(
            shortest_angle_difference(naive_.values[(f - 1) * channels_ + channel],
                                      naive_.values[f * channels_ + channel], naive_.angle));
        weights[f] = std::max(1e-3, 1.0 - own / result_.source_max_step);
      }
    }
  }
}

// The reach balls assume a heel-up foot may turn freely about its pin, but its dofs and the
// femur's have limits: where they hold a planted foot short of its pin, its ankle must be where
// that foot, moved onto the pin, puts it, and the next round's root adjustment also brings the
// hip within reach of that point (smoothly and bounded like the rest), up to `root_rounds`.
void Retargeter::correct_in_rounds() {
  bool relaxing = false;
  for (int round = 0;; ++round) {
    std::array<LegIk, 2>& ik = relaxing ? solvers_.relaxed : solvers_.strict;
    start_round();
    adjust_root(ik);
    bool missed = false;
    for (std::size_t side = 0; side < 2; ++side) {
      LegCorrection correction(leg_channels_[side].size(), frames_);
      missed |= solve_planted_frames(side, ik[side], correction);
      smooth_corrections(side, ik[side], correction);
      apply_corrections(side, correction);
    }
    result_.rounds = round + 1;
    if (!missed || relaxing) break;
    if (round + 1 >= options_.root_rounds) {
      if (!options_.ik.relax_limits) break;
      relaxing = true;
    }
  }
}

void Retargeter::start_round() {
  result_.motion = naive_;
  result_.max_root_shift = result_.max_root_drop = result_.max_root_raise = 0.0;
  limits_.clear();
  result_.softened_frames.clear();
  result_.relaxed_frames = 0;
  result_.femur_limit_excess = result_.foot_limit_excess = 0.0;
  result_.displacement_levels = 0;
  for (ContactReport& report : result_.reports) report.max_ik_error = 0.0;
}

std::vector<std::vector<detail::ReachBall>> Retargeter::reach_balls(
    std::array<LegIk, 2>& ik) const {
  std::vector<std::vector<detail::ReachBall>> balls(frames_);
  for (std::size_t f = 0; f < frames_; ++f) {
    const WorldPose* w = naive_world_.data() + f * bones_;
    for (std::size_t side = 0; side < 2; ++side) {
      const int contact = planted_[side][f];
      if (contact < 0) continue;
      const FootContact& c = result_.reports[static_cast<std::size_t>(contact)].contact;
      const LegBones& leg = dst_legs_[side];
      const glm::dvec3 pin = pins_[static_cast<std::size_t>(contact)];
      const glm::dvec3 ankle = pin - (anchor_of(w, leg, c.anchor) - w[leg.foot].origin);
      const double lever = glm::distance(ankle, pin);
      // Heel down: the hip within reach of the ankle as the naive foot holds it. Heel up: the
      // foot may turn about the pin, so the ankle may lie anywhere on the sphere of radius
      // `lever` about it and the hip within reach + lever of the pin. In between the ball
      // slides from one to the other (each contains the one before).
      const double reach = ik[side].soft_reach() - options_.reach_margin * ik[side].leg_length();
      const auto add_ball = [&](const glm::dvec3& ball_ankle, double ball_reach) {
        detail::ReachBall ball;
        ball.ankle = ball_ankle;
        ball.hip = w[leg.femur].origin;
        ball.reach = ball_reach;
        // Only axes the root can translate along can help.
        for (int axis = 0; axis < 3; ++axis)
          if (root_translation_[static_cast<std::size_t>(axis)] < 0)
            ball.hip[axis] = ball.ankle[axis];
        balls[f].push_back(ball);
      };
      const double u = heel_up_[side][f];
      add_ball(ankle + u * (pin - ankle), reach + u * lever);
      // A foot its limits held short of the pin in an earlier round: the hip within reach of
      // where its ankle must then be (the foot as the limits hold it, moved onto the pin).
      if (const auto& held = held_ankles_[side][f]) add_ball(*held, reach);
    }
  }
  return balls;
}

// Step 3: move the root (smoothly) where a planted foot would be out of the leg's reach.
void Retargeter::adjust_root(std::array<LegIk, 2>& ik) {
  detail::RootAdjustmentOptions adjust;
  adjust.window_frames = options_.root_window * options_.fps;
  adjust.tolerance = options_.root_tolerance * result_.target_leg_length;
  adjust.max_shift = options_.max_root_shift * result_.target_leg_length;
  const detail::RootAdjustment root = detail::adjust_root(reach_balls(ik), adjust);
  for (std::size_t f = 0; f < frames_; ++f) {
    for (std::size_t axis = 0; axis < 3; ++axis)
      if (root_translation_[axis] >= 0)
        result_.motion.values[f * channels_ + static_cast<std::size_t>(root_translation_[axis])] +=
            root.offsets[f][static_cast<glm::length_t>(axis)];
    result_.max_root_shift = std::max(result_.max_root_shift, glm::length(root.offsets[f]));
    result_.max_root_drop = std::max(result_.max_root_drop, -root.offsets[f].y);
    result_.max_root_raise = std::max(result_.max_root_raise, root.offsets[f].y);
  }
}

// Step 6: each swing foot pitched and raised where a point is lower than the floor or than
// the source's clearance at that frame (swing_lift.hpp); planted frames keep their pins.
void Retargeter::lift_swing_feet() {
  detail::SwingLiftOptions lift;
  lift.floor = floor_;
  lift.clearance_band = options_.ground.clearance_band * result_.target_leg_length;
  lift.window_frames = options_.swing_window * options_.fps;
  lift.max_step = result_.source_max_step;
  for (std::size_t side = 0; side < 2; ++side) {
    const detail::SwingLiftReport report = detail::lift_swing_foot(
        solvers_.strict[side], result_.motion, naive_, planted_[side], source_points_[side], lift);
    result_.lifted_frames += report.lifted_frames;
    result_.max_swing_lift = std::max(result_.max_swing_lift, report.max_lift);
    result_.max_swing_pitch =
        std::max(result_.max_swing_pitch, from_radians(report.max_pitch, naive_.angle));
  }
}

void Retargeter::note_limit(int bone, std::size_t frame) {
  LimitReport& report = limits_[dst_skeleton_.bone_name(static_cast<std::size_t>(bone))];
  if (report.frames++ == 0) report.first_frame = frame;
}

// Step 4: IK on every planted frame of one leg. Returns whether a pin was missed (the limits
// held the foot short of it: the next round then brings the hip within reach of where the
// ankle must be).
bool Retargeter::solve_planted_frames(std::size_t side, LegIk& ik, LegCorrection& correction) {
  const LegBones& leg = dst_legs_[side];
  const std::vector<std::size_t>& leg_channels = leg_channels_[side];
  bool missed = false;
  std::vector<double> row(channels_);
  // Each planted frame starts from the previous frame's correction, so the solver follows one
  // branch through a plant (a leg and foot stretched back at a 10 % toe-off have several).
  std::vector<double> previous(leg_channels.size(), 0.0);
  for (std::size_t f = 0; f < frames_; ++f) {
    report_progress("retarget: solving planted frames", side * frames_ + f + 1, 2 * frames_);
    const int contact = planted_[side][f];
    if (contact < 0) continue;
    correction.constrained[f] = 1;
    const std::span<const double> current(result_.motion.values.data() + f * channels_, channels_);
    std::copy(current.begin(), current.end(), row.begin());
    if (f > 0 && planted_[side][f - 1] == contact)
      for (std::size_t i = 0; i < leg_channels.size(); ++i) row[leg_channels[i]] += previous[i];
    const FootContact& c = result_.reports[static_cast<std::size_t>(contact)].contact;
    const glm::dvec3& pin = pins_[static_cast<std::size_t>(contact)];
    const LegIkResult solved =
        ik.solve(row, naive_.frame(f), c.anchor, pin,
                 naive_world_[f * bones_ + static_cast<std::size_t>(leg.foot)].rotation);
    if (solved.error > reached_) {
      // The ankle must be where this foot, as the limits hold it, puts it with the anchor on
      // the pin.
      const std::span<const WorldPose> w = ik.world(row);
      missed = true;
      held_ankles_[side][f] =
          pin + (w[static_cast<std::size_t>(leg.foot)].origin - anchor_of(w.data(), leg, c.anchor));
    }
    correction.met[f] = solved.error <= reached_;
    correction.met_error[f] = std::max(solved.error, 1e-9 * result_.target_leg_length);
    ContactReport& report = result_.reports[static_cast<std::size_t>(contact)];
    report.max_ik_error = std::max(report.max_ik_error, solved.error);
    if (solved.softened) result_.softened_frames.push_back(f);
    if (solved.femur_limited) note_limit(leg.femur, f);
    if (solved.knee_limited) note_limit(leg.tibia, f);
    if (solved.foot_limited) note_limit(leg.foot, f);
    if (solved.relaxed) {
      ++result_.relaxed_frames;
      result_.femur_limit_excess =
          std::max(result_.femur_limit_excess, from_radians(solved.femur_excess, naive_.angle));
      result_.foot_limit_excess =
          std::max(result_.foot_limit_excess, from_radians(solved.foot_excess, naive_.angle));
    }
    for (std::size_t i = 0; i < leg_channels.size(); ++i) {
      previous[i] =
          shortest_angle_difference(current[leg_channels[i]], row[leg_channels[i]], naive_.angle);
      correction.displacement[i][f] = previous[i];
    }
  }
  return missed;
}

// Temporal smoothing: each planted frame's correction is pulled to the mean of its planted
// neighbours' and projected back onto its pin by the least-change solve; kept only if the pin
// is still met, so a limit that starts to bind hands over over several frames.
void Retargeter::smooth_corrections(std::size_t side, LegIk& ik, LegCorrection& correction) {
  const std::vector<std::size_t>& leg_channels = leg_channels_[side];
  std::vector<std::vector<double>>& displacement = correction.displacement;
  std::vector<double> row(channels_);
  const auto sweeps = static_cast<std::size_t>(std::max(options_.ik_smoothing_sweeps, 0));
  for (int sweep = 0; sweep < options_.ik_smoothing_sweeps; ++sweep) {
    report_progress("retarget: smoothing corrections",
                    side * sweeps + static_cast<std::size_t>(sweep) + 1, 2 * sweeps);
    double moved = 0.0;
    for (std::size_t f = 0; f < frames_; ++f) {
      const int contact = planted_[side][f];
      if (contact < 0 || !correction.met[f]) continue;
      const bool before = f > 0 && planted_[side][f - 1] == contact;
      const bool after = f + 1 < frames_ && planted_[side][f + 1] == contact;
      if (!before && !after) continue;
      const std::span<const double> current(result_.motion.values.data() + f * channels_,
                                            channels_);
      std::copy(current.begin(), current.end(), row.begin());
      for (std::size_t i = 0; i < leg_channels.size(); ++i) {
        const double mean = before && after
                                ? 0.5 * (displacement[i][f - 1] + displacement[i][f + 1])
                            : before ? displacement[i][f - 1]
                                     : displacement[i][f + 1];
        row[leg_channels[i]] += mean;
      }
      const FootContact& c = result_.reports[static_cast<std::size_t>(contact)].contact;
      const LegIkResult solved = ik.solve_least_change(row, naive_.frame(f), c.anchor,
                                                       pins_[static_cast<std::size_t>(contact)]);
      if (!(solved.error <= correction.met_error[f])) continue;
      for (std::size_t i = 0; i < leg_channels.size(); ++i) {
        const double d =
            shortest_angle_difference(current[leg_channels[i]], row[leg_channels[i]], naive_.angle);
        moved = std::max(moved, std::abs(d - displacement[i][f]));
        displacement[i][f] = d;
      }
    }
    if (moved < options_.angle_tolerance) break;
  }
}

// Step 5: spread each channel's corrections over the unplanted frames with a displacement map.
void Retargeter::apply_corrections(std::size_t side, const LegCorrection& correction) {
  const std::vector<std::size_t>& leg_channels = leg_channels_[side];
  const double dt = 1.0 / options_.fps;
  for (std::size_t i = 0; i < leg_channels.size(); ++i) {
    const DisplacementMap map =
        smooth_displacement(correction.displacement[i], correction.constrained, dt,
                            {options_.angle_tolerance, 4, 12}, fill_weights_[side][i]);
    result_.displacement_levels = std::max(result_.displacement_levels, map.levels);
    // Planted frames take their correction exactly (the map is within angle_tolerance of it
    // there; a smooth correction can meet that tolerance before the last, interpolating level,
    // which would leave the pins ~1e-4 degrees off).
    for (std::size_t f = 0; f < frames_; ++f)
      result_.motion.values[f * channels_ + leg_channels[i]] +=
          correction.constrained[f] ? correction.displacement[i][f] : map.values[f];
  }
}

void Retargeter::collect_limit_reports() {
  std::vector<std::size_t>& softened = result_.softened_frames;
  std::sort(softened.begin(), softened.end());
  softened.erase(std::unique(softened.begin(), softened.end()), softened.end());
  for (auto& [bone, report] : limits_) {
    report.bone = bone;
    result_.limits.push_back(report);
  }
}

// What the corrected motion achieves: slide and pin error per contact, the largest change from
// the naive retarget, and the largest frame-to-frame step.
void Retargeter::measure_result() {
  const std::array<FootTrack, 2> final_tracks =
      track_feet(dst_skeleton_, result_.motion, dst_legs_);
  const double reach_tolerance = options_.reach_tolerance * result_.target_leg_length;
  for (std::size_t i = 0; i < result_.reports.size(); ++i) {
    ContactReport& report = result_.reports[i];
    const std::vector<glm::dvec3> track = anchor_track(final_tracks, report.contact);
    report.slide_after =
        horizontal_slide(track, report.contact.first_frame, report.contact.last_frame);
    for (std::size_t f = report.contact.first_frame; f <= report.contact.last_frame; ++f) {
      const double error = glm::distance(track[f], pins_[i]);
      report.max_pin_error = std::max(report.max_pin_error, error);
      if (error > reach_tolerance) report.unreachable_frames.push_back(f);
    }
  }
  const std::span<const Dof> dofs = dst_skeleton_.channel_dofs();
  for (std::size_t f = 0; f < frames_; ++f)
    for (std::size_t c = 0; c < channels_; ++c) {
      if (!is_angle(dofs[c])) continue;
      const double change = std::abs(
          shortest_angle_difference(naive_.values[f * channels_ + c],
                                    result_.motion.values[f * channels_ + c], naive_.angle));
      if (change > result_.max_angle_change) {
        result_.max_angle_change = change;
        result_.max_angle_frame = f;
        result_.max_angle_dof = dofs[c];
        result_.max_angle_bone = bone_of_channel(dst_skeleton_, c);
      }
    }
  const AngleStep step = max_angle_step(result_.motion, dofs);
  result_.result_max_step = step.value;
  result_.max_step_bone = bone_of_channel(dst_skeleton_, step.channel);
  result_.max_step_dof = dofs[step.channel];
  result_.max_step_frame = step.frame;
}

}  // namespace

RetargetResult retarget(const AsfSkeleton& src, const AmcMotion& motion, const AsfSkeleton& dst,
                        const RetargetOptions& options, const ProgressCallback& progress) {
  check_retarget_compatible(src, dst);
  check_retarget_options(options);
  return Retargeter(src, motion, dst, options, progress).run();
}

}  // namespace mocap::motion
