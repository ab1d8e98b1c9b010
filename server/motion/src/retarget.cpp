#include "mocap/motion/retarget.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>

#include "mocap/motion/angles.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"
#include "root_adjustment.hpp"

namespace mocap::motion {

namespace {

bool is_angle(Dof dof) { return dof == Dof::rx || dof == Dof::ry || dof == Dof::rz; }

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
                              const std::array<LegBoneNames, 2>& legs) {
  const std::vector<BoneLengthScale> scales{{legs[0].femur, femur_factor},
                                            {legs[0].tibia, tibia_factor},
                                            {legs[1].femur, femur_factor},
                                            {legs[1].tibia, tibia_factor}};
  return scale_bone_lengths(skeleton, scales);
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

RetargetResult retarget(const AsfSkeleton& src, const AmcMotion& motion, const AsfSkeleton& dst,
                        const RetargetOptions& options) {
  check_retarget_compatible(src, dst);
  if (!std::isfinite(options.fps) || options.fps <= 0.0)
    throw std::invalid_argument("retarget: fps must be positive");
  if (!(options.angle_tolerance > 0.0) || !(options.root_tolerance > 0.0) ||
      !(options.reach_tolerance > 0.0) || !(options.miss_tolerance > 0.0))
    throw std::invalid_argument("retarget: tolerances must be > 0");
  if (options.root_rounds < 1) throw std::invalid_argument("retarget: root_rounds must be >= 1");
  const Skeleton src_skeleton(src);
  const Skeleton dst_skeleton(dst);
  const std::array<LegBones, 2> src_legs = find_leg_bones(src_skeleton, options.legs);
  const std::array<LegBones, 2> dst_legs = find_leg_bones(dst_skeleton, options.legs);
  // Builds the solvers first: they reject zero-length femurs and tibias by name.
  LegIkOptions ik_options = options.ik;
  ik_options.branch_jump = options.branch_jump;
  ik_options.branch_step = options.branch_step;
  // The rounds solve within the limits; relax_limits applies only to a last round for what
  // they leave out of reach.
  LegIkOptions strict_options = ik_options;
  strict_options.relax_limits = false;
  std::array<LegIk, 2> strict{LegIk(dst, dst_skeleton, dst_legs[0], motion.angle, strict_options),
                              LegIk(dst, dst_skeleton, dst_legs[1], motion.angle, strict_options)};
  std::array<LegIk, 2> relaxed{LegIk(dst, dst_skeleton, dst_legs[0], motion.angle, ik_options),
                               LegIk(dst, dst_skeleton, dst_legs[1], motion.angle, ik_options)};
  static_cast<void>(LegIk(src, src_skeleton, src_legs[0], motion.angle, options.ik));
  static_cast<void>(LegIk(src, src_skeleton, src_legs[1], motion.angle, options.ik));

  RetargetResult result;
  const RestHeights src_rest = rest_heights(src_skeleton, src_legs);
  const RestHeights dst_rest = rest_heights(dst_skeleton, dst_legs);
  result.source_hip_height = src_rest.hip;
  result.target_hip_height = dst_rest.hip;
  if (!(src_rest.hip > 0.0) || !(dst_rest.hip > 0.0))
    throw std::invalid_argument(
        "degenerate legs: the hips must be above the feet at the zero pose (hip heights " +
        std::to_string(src_rest.hip) + " source, " + std::to_string(dst_rest.hip) + " target)");
  result.root_scale = dst_rest.hip / src_rest.hip;
  result.source_leg_length = mean_leg_length(src_skeleton, src_legs);
  result.target_leg_length = mean_leg_length(dst_skeleton, dst_legs);

  const std::array<FootTrack, 2> src_tracks = track_feet(src_skeleton, motion, src_legs);
  result.contacts =
      detect_foot_contacts(src_tracks, options.fps, result.source_leg_length, options.contacts);
  // Root at rest height above the source's ground -> target root at its rest height.
  const double ground = result.contacts.ground_height;
  const double vertical_offset =
      ground + dst_rest.root - result.root_scale * (ground + src_rest.root);
  AmcMotion naive = scale_root_motion(src, motion, dst, result.root_scale, vertical_offset);
  const std::array<FootTrack, 2> naive_tracks = track_feet(dst_skeleton, naive, dst_legs);
  for (const FootContact& contact : result.contacts.contacts) {
    ContactReport report;
    report.contact = contact;
    report.source_slide = horizontal_slide(anchor_track(src_tracks, contact), contact.first_frame,
                                           contact.last_frame);
    report.slide_before = horizontal_slide(anchor_track(naive_tracks, contact), contact.first_frame,
                                           contact.last_frame);
    report.slide_after = report.slide_before;
    result.reports.push_back(report);
  }
  result.source_max_step = max_angle_step(motion, src_skeleton.channel_dofs()).value;
  result.motion = naive;
  if (!options.correct || naive.frame_count == 0) {
    result.result_max_step = max_angle_step(result.motion, dst_skeleton.channel_dofs()).value;
    return result;
  }

  const std::size_t frames = naive.frame_count;
  const std::size_t channels = naive.channels_per_frame;
  const std::size_t bones = dst_skeleton.bone_count();
  const double dt = 1.0 / options.fps;
  const std::vector<WorldPose> naive_world = world_frames(dst_skeleton, naive);

  // Pins, and which contact (if any) holds each foot at each frame.
  std::vector<glm::dvec3> pins(result.reports.size());
  std::array<std::vector<int>, 2> planted{std::vector<int>(frames, -1),
                                          std::vector<int>(frames, -1)};
  for (std::size_t i = 0; i < result.reports.size(); ++i) {
    const FootContact& contact = result.reports[i].contact;
    const std::vector<glm::dvec3> track = anchor_track(naive_tracks, contact);
    glm::dvec3 sum(0.0);
    for (std::size_t f = contact.first_frame; f <= contact.last_frame; ++f) {
      sum += track[f];
      planted[static_cast<std::size_t>(contact.foot)][f] = static_cast<int>(i);
    }
    pins[i] = sum / static_cast<double>(contact.frame_count());
  }

  // Step 3: move the root (smoothly) where a planted foot would be out of the leg's reach.
  std::array<int, 3> root_translation{-1, -1, -1};
  const std::span<const Dof> root_dofs = dst_skeleton.bone_dofs(0);
  for (std::size_t k = 0; k < root_dofs.size(); ++k) {
    if (root_dofs[k] == Dof::tx) root_translation[0] = static_cast<int>(k);
    if (root_dofs[k] == Dof::ty) root_translation[1] = static_cast<int>(k);
    if (root_dofs[k] == Dof::tz) root_translation[2] = static_cast<int>(k);
  }
  // Heel lift per planted frame: how far the lever pinned point -> ankle has pitched up
  // since the flattest frame of its contact (the source's foot orientation: the naive
  // retarget copies it). 0 = heel down, 1 = heel up (the foot may turn about the pin).
  std::array<std::vector<double>, 2> heel_up{std::vector<double>(frames, 0.0),
                                             std::vector<double>(frames, 0.0)};
  {
    const auto pitch = [&](std::size_t f, const LegBones& leg, ContactPoint point) {
      const WorldPose* w = naive_world.data() + f * bones;
      const glm::dvec3 lever = w[leg.foot].origin - anchor_of(w, leg, point);
      const double length = glm::length(lever);
      return length > 0.0 ? std::asin(std::clamp(lever.y / length, -1.0, 1.0)) : 0.0;
    };
    const double start = to_radians(options.heel_lift_start, AngleUnit::degrees);
    const double full =
        std::max(to_radians(options.heel_lift_full, AngleUnit::degrees), start + 1e-9);
    for (const ContactReport& report : result.reports) {
      const FootContact& c = report.contact;
      const auto side = static_cast<std::size_t>(c.foot);
      double flattest = INFINITY;
      for (std::size_t f = c.first_frame; f <= c.last_frame; ++f)
        flattest = std::min(flattest, pitch(f, dst_legs[side], c.anchor));
      for (std::size_t f = c.first_frame; f <= c.last_frame; ++f) {
        const double t = std::clamp(
            (pitch(f, dst_legs[side], c.anchor) - flattest - start) / (full - start), 0.0, 1.0);
        heel_up[side][f] = t * t * (3.0 - 2.0 * t);
      }
    }
  }
  // Rounds of root adjustment (step 3), IK and displacement map (steps 4, 5). The reach balls
  // assume a heel-up foot may turn freely about its pin, but its dofs and the femur's have
  // limits: where they hold a planted foot short of its pin, its ankle must be where that
  // foot, moved onto the pin, puts it, and the next round's root adjustment also brings the
  // hip within reach of that point (smoothly and bounded like the rest), up to `root_rounds`.
  std::array<std::vector<std::optional<glm::dvec3>>, 2> held_ankles{
      std::vector<std::optional<glm::dvec3>>(frames),
      std::vector<std::optional<glm::dvec3>>(frames)};
  // Per leg, the angle channels of femur, tibia and foot (the ones IK corrects), and per such
  // channel the gap-fill weights: a frame's step fills fastest where the channel's own naive
  // step is furthest below the source's largest, so the fill does not push a fast swing past it.
  std::array<std::vector<std::size_t>, 2> leg_channels_of;
  std::array<std::vector<std::vector<double>>, 2> fill_weights;
  for (std::size_t side = 0; side < 2; ++side) {
    const LegBones& leg = dst_legs[side];
    for (const int bone : {leg.femur, leg.tibia, leg.foot}) {
      const std::span<const Dof> dofs = dst_skeleton.bone_dofs(static_cast<std::size_t>(bone));
      for (std::size_t k = 0; k < dofs.size(); ++k)
        if (is_angle(dofs[k]))
          leg_channels_of[side].push_back(
              dst_skeleton.bone(static_cast<std::size_t>(bone)).channel_offset + k);
    }
    for (const std::size_t channel : leg_channels_of[side]) {
      std::vector<double>& weights = fill_weights[side].emplace_back(frames, 1.0);
      if (!options.headroom_fill || !(result.source_max_step > 0.0)) continue;
      for (std::size_t f = 1; f < frames; ++f) {
        const double own =
            std::abs(shortest_angle_difference(naive.values[(f - 1) * channels + channel],
                                               naive.values[f * channels + channel], naive.angle));
        weights[f] = std::max(1e-3, 1.0 - own / result.source_max_step);
      }
    }
  }
  std::map<std::string, LimitReport> limits;
  const auto note_limit = [&](int bone, std::size_t f) {
    LimitReport& report = limits[dst_skeleton.bone_name(static_cast<std::size_t>(bone))];
    if (report.frames++ == 0) report.first_frame = f;
  };
  const double reached = options.miss_tolerance * result.target_leg_length;
  bool relaxing = false;
  for (int round = 0;; ++round) {
    std::array<LegIk, 2>& ik = relaxing ? relaxed : strict;
    result.motion = naive;
    result.max_root_shift = result.max_root_drop = result.max_root_raise = 0.0;
    limits.clear();
    result.softened_frames.clear();
    result.relaxed_frames = 0;
    result.femur_limit_excess = result.foot_limit_excess = 0.0;
    result.displacement_levels = 0;
    for (ContactReport& report : result.reports) report.max_ik_error = 0.0;
    bool missed = false;
    {
      std::vector<std::vector<detail::ReachBall>> balls(frames);
      for (std::size_t f = 0; f < frames; ++f) {
        const WorldPose* w = naive_world.data() + f * bones;
        for (std::size_t side = 0; side < 2; ++side) {
          const int contact = planted[side][f];
          if (contact < 0) continue;
          const FootContact& c = result.reports[static_cast<std::size_t>(contact)].contact;
          const LegBones& leg = dst_legs[side];
          const glm::dvec3 pin = pins[static_cast<std::size_t>(contact)];
          const glm::dvec3 ankle = pin - (anchor_of(w, leg, c.anchor) - w[leg.foot].origin);
          const double lever = glm::distance(ankle, pin);
          // Heel down: the hip within reach of the ankle as the naive foot holds it. Heel up:
          // the foot may turn about the pin, so the ankle may lie anywhere on the sphere of
          // radius `lever` about it and the hip within reach + lever of the pin. In between the
          // ball slides from one to the other (each contains the one before).
          const double reach = ik[side].soft_reach() - options.reach_margin * ik[side].leg_length();
          const auto add_ball = [&](const glm::dvec3& ball_ankle, double ball_reach) {
            detail::ReachBall ball;
            ball.ankle = ball_ankle;
            ball.hip = w[leg.femur].origin;
            ball.reach = ball_reach;
            // Only axes the root can translate along can help.
            for (int axis = 0; axis < 3; ++axis)
              if (root_translation[static_cast<std::size_t>(axis)] < 0)
                ball.hip[axis] = ball.ankle[axis];
            balls[f].push_back(ball);
          };
          const double u = heel_up[side][f];
          add_ball(ankle + u * (pin - ankle), reach + u * lever);
          // A foot its limits held short of the pin in an earlier round: the hip within reach
          // of where its ankle must then be (the foot as the limits hold it, moved onto the pin).
          if (const auto& held = held_ankles[side][f]) add_ball(*held, reach);
        }
      }
      detail::RootAdjustmentOptions adjust;
      adjust.window_frames = options.root_window * options.fps;
      adjust.tolerance = options.root_tolerance * result.target_leg_length;
      adjust.max_shift = options.max_root_shift * result.target_leg_length;
      const detail::RootAdjustment root = detail::adjust_root(balls, adjust);
      for (std::size_t f = 0; f < frames; ++f) {
        for (std::size_t axis = 0; axis < 3; ++axis)
          if (root_translation[axis] >= 0)
            result.motion.values[f * channels + static_cast<std::size_t>(root_translation[axis])] +=
                root.offsets[f][static_cast<glm::length_t>(axis)];
        result.max_root_shift = std::max(result.max_root_shift, glm::length(root.offsets[f]));
        result.max_root_drop = std::max(result.max_root_drop, -root.offsets[f].y);
        result.max_root_raise = std::max(result.max_root_raise, root.offsets[f].y);
      }
    }
    // Step 4: IK on every planted frame; step 5: spread each leg's corrections.
    for (std::size_t side = 0; side < 2; ++side) {
      const LegBones& leg = dst_legs[side];
      const std::vector<std::size_t>& leg_channels = leg_channels_of[side];
      std::vector<std::vector<double>> displacement(leg_channels.size(),
                                                    std::vector<double>(frames, 0.0));
      std::vector<char> constrained(frames, 0);
      std::vector<char> met(frames, 0);  // planted frames whose IK reached the pin
      std::vector<double> met_error(frames, 0.0);
      std::vector<double> row(channels);
      // Each planted frame starts from the previous frame's correction, so the solver follows
      // one branch through a plant (a leg and foot stretched back at a 10 % toe-off have
      // several).
      std::vector<double> previous(leg_channels.size(), 0.0);
      for (std::size_t f = 0; f < frames; ++f) {
        const int contact = planted[side][f];
        if (contact < 0) continue;
        constrained[f] = 1;
        const std::span<const double> current(result.motion.values.data() + f * channels, channels);
        std::copy(current.begin(), current.end(), row.begin());
        if (f > 0 && planted[side][f - 1] == contact)
          for (std::size_t i = 0; i < leg_channels.size(); ++i) row[leg_channels[i]] += previous[i];
        const FootContact& c = result.reports[static_cast<std::size_t>(contact)].contact;
        const glm::dvec3& pin = pins[static_cast<std::size_t>(contact)];
        const LegIkResult solved =
            ik[side].solve(row, naive.frame(f), c.anchor, pin,
                           naive_world[f * bones + static_cast<std::size_t>(leg.foot)].rotation);
        if (solved.error > reached) {
          // Held short of the pin: the ankle must be where this foot, as the limits hold it,
          // puts it with the anchor on the pin; the next round brings the hip within reach.
          const std::span<const WorldPose> w = ik[side].world(row);
          missed = true;
          held_ankles[side][f] = pin + (w[static_cast<std::size_t>(leg.foot)].origin -
                                        anchor_of(w.data(), leg, c.anchor));
        }
        met[f] = solved.error <= reached;
        met_error[f] = std::max(solved.error, 1e-9 * result.target_leg_length);
        ContactReport& report = result.reports[static_cast<std::size_t>(contact)];
        report.max_ik_error = std::max(report.max_ik_error, solved.error);
        if (solved.softened) result.softened_frames.push_back(f);
        if (solved.femur_limited) note_limit(leg.femur, f);
        if (solved.knee_limited) note_limit(leg.tibia, f);
        if (solved.foot_limited) note_limit(leg.foot, f);
        if (solved.relaxed) {
          ++result.relaxed_frames;
          result.femur_limit_excess =
              std::max(result.femur_limit_excess, from_radians(solved.femur_excess, naive.angle));
          result.foot_limit_excess =
              std::max(result.foot_limit_excess, from_radians(solved.foot_excess, naive.angle));
        }
        for (std::size_t i = 0; i < leg_channels.size(); ++i) {
          previous[i] = shortest_angle_difference(current[leg_channels[i]], row[leg_channels[i]],
                                                  naive.angle);
          displacement[i][f] = previous[i];
        }
      }
      // Temporal smoothing: each planted frame's correction is pulled to the mean of its planted
      // neighbours' and projected back onto its pin by the least-change solve; kept only if the
      // pin is still met, so a limit that starts to bind hands over over several frames.
      for (int sweep = 0; sweep < options.ik_smoothing_sweeps; ++sweep) {
        double moved = 0.0;
        for (std::size_t f = 0; f < frames; ++f) {
          const int contact = planted[side][f];
          if (contact < 0 || !met[f]) continue;
          const bool before = f > 0 && planted[side][f - 1] == contact;
          const bool after = f + 1 < frames && planted[side][f + 1] == contact;
          if (!before && !after) continue;
          const std::span<const double> current(result.motion.values.data() + f * channels,
                                                channels);
          std::copy(current.begin(), current.end(), row.begin());
          for (std::size_t i = 0; i < leg_channels.size(); ++i) {
            const double mean = before && after
                                    ? 0.5 * (displacement[i][f - 1] + displacement[i][f + 1])
                                : before ? displacement[i][f - 1]
                                         : displacement[i][f + 1];
            row[leg_channels[i]] += mean;
          }
          const FootContact& c = result.reports[static_cast<std::size_t>(contact)].contact;
          const LegIkResult solved = ik[side].solve_least_change(
              row, naive.frame(f), c.anchor, pins[static_cast<std::size_t>(contact)]);
          if (!(solved.error <= met_error[f])) continue;
          for (std::size_t i = 0; i < leg_channels.size(); ++i) {
            const double d = shortest_angle_difference(current[leg_channels[i]],
                                                       row[leg_channels[i]], naive.angle);
            moved = std::max(moved, std::abs(d - displacement[i][f]));
            displacement[i][f] = d;
          }
        }
        if (moved < options.angle_tolerance) break;
      }
      for (std::size_t i = 0; i < leg_channels.size(); ++i) {
        const DisplacementMap map =
            smooth_displacement(displacement[i], constrained, dt, {options.angle_tolerance, 4, 12},
                                fill_weights[side][i]);
        result.displacement_levels = std::max(result.displacement_levels, map.levels);
        // Planted frames take their correction exactly (the map is within angle_tolerance of
        // it there; a smooth correction can meet that tolerance before the last, interpolating
        // level, which would leave the pins ~1e-4 degrees off).
        for (std::size_t f = 0; f < frames; ++f)
          result.motion.values[f * channels + leg_channels[i]] +=
              constrained[f] ? displacement[i][f] : map.values[f];
      }
    }
    result.rounds = round + 1;
    if (!missed || relaxing) break;
    if (round + 1 >= options.root_rounds) {
      if (!options.ik.relax_limits) break;
      relaxing = true;
    }
  }
  std::sort(result.softened_frames.begin(), result.softened_frames.end());
  result.softened_frames.erase(
      std::unique(result.softened_frames.begin(), result.softened_frames.end()),
      result.softened_frames.end());
  for (auto& [bone, report] : limits) {
    report.bone = bone;
    result.limits.push_back(report);
  }

  // Measure what the corrected motion achieves.
  const std::array<FootTrack, 2> final_tracks = track_feet(dst_skeleton, result.motion, dst_legs);
  const double reach_tolerance = options.reach_tolerance * result.target_leg_length;
  for (std::size_t i = 0; i < result.reports.size(); ++i) {
    ContactReport& report = result.reports[i];
    const std::vector<glm::dvec3> track = anchor_track(final_tracks, report.contact);
    report.slide_after =
        horizontal_slide(track, report.contact.first_frame, report.contact.last_frame);
    for (std::size_t f = report.contact.first_frame; f <= report.contact.last_frame; ++f) {
      const double error = glm::distance(track[f], pins[i]);
      report.max_pin_error = std::max(report.max_pin_error, error);
      if (error > reach_tolerance) report.unreachable_frames.push_back(f);
    }
  }
  const std::span<const Dof> dofs = dst_skeleton.channel_dofs();
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t c = 0; c < channels; ++c) {
      if (!is_angle(dofs[c])) continue;
      const double change = std::abs(shortest_angle_difference(
          naive.values[f * channels + c], result.motion.values[f * channels + c], naive.angle));
      if (change > result.max_angle_change) {
        result.max_angle_change = change;
        result.max_angle_frame = f;
        result.max_angle_dof = dofs[c];
        result.max_angle_bone = bone_of_channel(dst_skeleton, c);
      }
    }
  const AngleStep step = max_angle_step(result.motion, dofs);
  result.result_max_step = step.value;
  result.max_step_bone = bone_of_channel(dst_skeleton, step.channel);
  result.max_step_dof = dofs[step.channel];
  result.max_step_frame = step.frame;
  return result;
}

}  // namespace mocap::motion
