#include "mocap/motion/clip_fitter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/gtx/norm.hpp>

#include "channel_quantizer.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/fitted_clip_format.hpp"

namespace mocap::motion {
namespace {

void check_tolerance(double tolerance) {
  if (!std::isfinite(tolerance) || tolerance <= 0.0)
    throw std::invalid_argument(
        "fit_clip: tolerance must be finite and > 0 (ASF length units), got " +
        std::to_string(tolerance));
}

// Channel tolerances start at this share of the world tolerance over their lever arm; the
// world-error rounds then tighten the channels that cause failing joints.
constexpr double kInitialShare = 0.5;
// Each tightening multiplies a channel tolerance by 1/demand, clamped to this range.
constexpr double kMinTighten = 0.5;
constexpr double kMaxTighten = 0.8;
constexpr std::size_t kMaxRounds = 200;

// Joints compared per frame: 0 is the root origin, 1 + b the tip of bone b.
void world_joints(std::span<const WorldPose> world, std::span<glm::dvec3> joints) noexcept {
  joints[0] = world[0].origin;
  for (std::size_t b = 0; b < world.size(); ++b) joints[b + 1] = world[b].tip;
}

// For each joint, the channels that move it: those of every bone on its path from the root
// (a bone's own rotation moves its tip). The root origin moves with the root's channels only.
struct JointInfluence {
  std::vector<std::vector<std::size_t>> bones;  // per joint: bones whose rotation moves it
};

JointInfluence joint_influence(const Skeleton& skeleton) {
  JointInfluence influence;
  influence.bones.resize(skeleton.bone_count() + 1);
  influence.bones[0].push_back(0);
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b)
    for (int a = static_cast<int>(b); a >= 0; a = skeleton.bone(static_cast<std::size_t>(a)).parent)
      influence.bones[b + 1].push_back(static_cast<std::size_t>(a));
  return influence;
}

// Joint index of bone b's origin: its parent's tip, or the root origin.
std::size_t origin_joint(const Skeleton& skeleton, std::size_t bone) {
  const int parent = skeleton.bone(bone).parent;
  return parent < 0 ? 0 : static_cast<std::size_t>(parent) + 1;
}

// What every round of the fit compares against: the raw clip's channels (channel-major,
// angles unwrapped so no spline swings through a +-180 jump) and its joints at every frame.
struct FitTarget {
  const Skeleton& skeleton;
  const RawClip& clip;
  std::size_t frames = 0;
  std::size_t joint_count = 0;
  std::vector<std::vector<double>> samples;  // [channel][frame]
  std::vector<glm::dvec3> raw_joints;        // [frame * joint_count + joint]
  double per_unit = 1.0;                     // radians per angle unit

  FitTarget(const Skeleton& skeleton_, const RawClip& clip_)
      : skeleton(skeleton_),
        clip(clip_),
        frames(clip_.frame_count()),
        joint_count(skeleton_.bone_count() + 1),
        samples(skeleton_.channel_count(), std::vector<double>(clip_.frame_count())),
        raw_joints(frames * joint_count),
        per_unit(to_radians(1.0, clip_.angle_unit())) {
    const std::size_t channel_count = skeleton.channel_count();
    for (std::size_t f = 0; f < frames; ++f) {
      const std::span<const double> values = clip.frame_channels(f);
      for (std::size_t c = 0; c < channel_count; ++c) samples[c][f] = values[c];
    }
    for (std::size_t c = 0; c < channel_count; ++c)
      if (is_angle(skeleton.channel_dofs()[c]))
        unwrap_angles_in_place(samples[c], full_turn(clip.angle_unit()));
    std::vector<WorldPose> world(skeleton.bone_count());
    for (std::size_t f = 0; f < frames; ++f) {
      LocalToWorldJob{&skeleton, clip.frame_pose(f), world}.Run();
      world_joints(world, frame_joints(raw_joints, f));
    }
  }

  std::span<glm::dvec3> frame_joints(std::vector<glm::dvec3>& joints, std::size_t frame) const {
    return std::span<glm::dvec3>(joints).subspan(frame * joint_count, joint_count);
  }
  const glm::dvec3* raw_frame(std::size_t frame) const {
    return raw_joints.data() + frame * joint_count;
  }
  // World length per channel unit at `joint` for `channel` of `bone` at `frame`: for angles
  // |joint - origin of the channel's bone| (per radian); translations and lengths move joints
  // one for one.
  double lever(std::size_t frame, std::size_t bone, std::size_t channel, std::size_t joint) const {
    if (!is_angle(skeleton.channel_dofs()[channel])) return 1.0;
    const glm::dvec3* joints = raw_frame(frame);
    return glm::distance(joints[joint], joints[origin_joint(skeleton, bone)]) * per_unit;
  }
};

// Channel tolerances to start from: kInitialShare of the world tolerance over the worst lever
// arm of the channel over the clip. The joints a bone's rotation moves are its own tip and its
// descendants' tips: walking each subtree costs the sum of the bones' depths, where testing
// every joint's path would cost bones x joints x depth (minutes for a wide, deep skeleton).
std::vector<double> initial_tolerances(const FitTarget& target, double tolerance) {
  const Skeleton& skeleton = target.skeleton;
  const std::size_t bones = skeleton.bone_count();
  const std::span<const Dof> dofs = skeleton.channel_dofs();
  std::vector<double> tolerances(skeleton.channel_count(), 0.0);
  std::vector<std::vector<std::size_t>> children(bones);
  for (std::size_t b = 0; b < bones; ++b)
    if (const int parent = skeleton.bone(b).parent; parent >= 0)
      children[static_cast<std::size_t>(parent)].push_back(b);
  std::vector<std::size_t> subtree;
  for (std::size_t b = 0; b < bones; ++b) {
    const BoneConstants& bone = skeleton.bone(b);
    const std::size_t origin = origin_joint(skeleton, b);
    double reach = 0.0;  // farthest joint the bone's rotation moves, over the clip
    subtree.assign(1, b);
    while (!subtree.empty()) {
      const std::size_t moved = subtree.back();
      subtree.pop_back();
      for (std::size_t f = 0; f < target.frames; ++f) {
        const glm::dvec3* joints = target.raw_frame(f);
        reach = std::max(reach, glm::distance(joints[moved + 1], joints[origin]));
      }
      subtree.insert(subtree.end(), children[moved].begin(), children[moved].end());
    }
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const std::size_t c = bone.channel_offset + k;
      const double worst_lever = is_angle(dofs[c]) ? reach * target.per_unit : 1.0;
      tolerances[c] = kInitialShare * tolerance / std::max(worst_lever, 1e-9);
    }
  }
  return tolerances;
}

FittedClip candidate_clip(const FitTarget& target,
                          const std::vector<detail::ChannelEncoding>& encodings) {
  std::vector<QuantizedChannel> descriptors;
  std::vector<std::vector<std::uint32_t>> codes;
  for (const detail::ChannelEncoding& encoding : encodings) {
    descriptors.push_back(encoding.descriptor);
    codes.push_back(encoding.codes);
  }
  return FittedClip(target.skeleton, target.clip.angle_unit(), target.clip.fps(), target.frames,
                    QuantizedChannels(target.clip.duration(), std::move(descriptors), codes),
                    FitReport{});
}

struct WorldError {
  double worst = 0.0;
  double sum_of_squares = 0.0;
};

// Real FK of the runtime form at every frame, into `fitted_joints`.
WorldError measure_world_error(const FitTarget& target, const FittedClip& candidate,
                               std::vector<glm::dvec3>& fitted_joints, std::size_t round,
                               const ProgressCallback& progress) {
  std::vector<LocalPose> local(target.skeleton.bone_count());
  std::vector<WorldPose> world(target.skeleton.bone_count());
  WorldError error;
  for (std::size_t f = 0; f < target.frames; ++f) {
    FittedSampleJob{&candidate, target.clip.frame_time(f), local}.Run();
    LocalToWorldJob{&target.skeleton, local, world}.Run();
    const std::span<glm::dvec3> joints = target.frame_joints(fitted_joints, f);
    world_joints(world, joints);
    const glm::dvec3* raw = target.raw_frame(f);
    for (std::size_t j = 0; j < target.joint_count; ++j) {
      const double squared = glm::distance2(joints[j], raw[j]);
      error.sum_of_squares += squared;
      error.worst = std::max(error.worst, std::sqrt(squared));
    }
    if (progress) progress({"fit: checking frames", round, f + 1, target.frames});
  }
  return error;
}

FittedClip finished_clip(const FitTarget& target, const FittedClip& candidate,
                         const std::vector<detail::ChannelEncoding>& encodings,
                         const WorldError& error, double tolerance, std::size_t rounds) {
  const std::size_t frames = target.frames;
  const std::size_t channel_count = target.skeleton.channel_count();
  FitReport report;
  report.tolerance = tolerance;
  report.frame_count = frames;
  report.channel_count = channel_count;
  report.max_tip_error = error.worst;
  report.rms_tip_error =
      std::sqrt(error.sum_of_squares / static_cast<double>(frames * target.joint_count));
  report.raw_values = frames * channel_count;
  report.raw_bytes = report.raw_values * sizeof(float);
  report.bytes = encoded_fitted_clip_size(candidate.channels());
  report.refine_rounds = rounds;
  for (std::size_t c = 0; c < channel_count; ++c) {
    ChannelFitReport channel;
    channel.control_points = encodings[c].descriptor.control_points;
    channel.bits = encodings[c].descriptor.bits;
    channel.interpolated = channel.control_points >= frames;
    for (std::size_t f = 0; f < frames; ++f)
      channel.max_error = std::max(
          channel.max_error, std::abs(candidate.channels().value(c, target.clip.frame_time(f)) -
                                      target.samples[c][f]));
    report.control_points += channel.control_points;
    report.channels.push_back(channel);
  }
  return FittedClip(target.skeleton, target.clip.angle_unit(), target.clip.fps(), frames,
                    QuantizedChannels(candidate.channels()), std::move(report));
}

// Blame: at every failing joint, the channels on its path by lever-weighted residual;
// demand = joint error / tolerance * share of the largest contributor (as
// blame_weighted_residuals, but per joint so only channels that move it are blamed).
void blame_failing_joints(const FitTarget& target, const JointInfluence& influence,
                          const FittedClip& candidate, const std::vector<glm::dvec3>& fitted_joints,
                          double tolerance, std::vector<double>& demand) {
  const Skeleton& skeleton = target.skeleton;
  const std::span<const Dof> dofs = skeleton.channel_dofs();
  std::vector<double> channel_values(skeleton.channel_count());
  std::fill(demand.begin(), demand.end(), 0.0);
  for (std::size_t f = 0; f < target.frames; ++f) {
    const glm::dvec3* joints = fitted_joints.data() + f * target.joint_count;
    const glm::dvec3* raw = target.raw_frame(f);
    bool sampled = false;
    for (std::size_t j = 0; j < target.joint_count; ++j) {
      const double error = glm::distance(joints[j], raw[j]);
      if (error <= tolerance) continue;
      if (!sampled) {
        FittedDofSampleJob{&candidate, target.clip.frame_time(f), channel_values}.Run();
        sampled = true;
      }
      // Each channel on the joint's path once; the root's rotation leaves its origin.
      const auto for_each_blamed = [&](auto&& visit) {
        for (const std::size_t b : influence.bones[j])
          for (std::size_t k = 0; k < skeleton.bone(b).channel_count; ++k) {
            const std::size_t c = skeleton.bone(b).channel_offset + k;
            if (j == 0 && is_angle(dofs[c])) continue;
            visit(c, target.lever(f, b, c, j) * std::abs(channel_values[c] - target.samples[c][f]));
          }
      };
      double largest = 0.0;
      for_each_blamed([&](std::size_t, double residual) { largest = std::max(largest, residual); });
      if (largest <= 0.0) continue;
      for_each_blamed([&](std::size_t c, double residual) {
        demand[c] = std::max(demand[c], error / tolerance * residual / largest);
      });
    }
  }
}

void check_fit_inputs(const Skeleton& skeleton, const RawClip& clip) {
  const std::size_t frames = clip.frame_count();
  const std::size_t channel_count = skeleton.channel_count();
  const std::size_t bones = skeleton.bone_count();
  if (frames < 2)
    throw std::invalid_argument("fit_clip: the clip has " + std::to_string(frames) +
                                " frame(s); fitting needs at least 2");
  if (clip.channel_count() != channel_count || clip.bone_count() != bones)
    throw std::invalid_argument("fit_clip: the clip has " + std::to_string(clip.channel_count()) +
                                " channels and " + std::to_string(clip.bone_count()) +
                                " bones but the skeleton has " + std::to_string(channel_count) +
                                " channels and " + std::to_string(bones) + " bones");
  if (channel_count == 0) throw std::invalid_argument("fit_clip: the skeleton has no channels");
}

}  // namespace

FittedClip fit_clip(const Skeleton& skeleton, const AmcMotion& motion, const FitSettings& settings,
                    const ProgressCallback& progress) {
  check_tolerance(settings.tolerance);
  if (!std::isfinite(settings.fps) || settings.fps <= 0.0)
    throw std::invalid_argument("fit_clip: fps must be finite and > 0, got " +
                                std::to_string(settings.fps));
  if (motion.frame_count < 2)
    throw std::invalid_argument("fit_clip: the motion has " + std::to_string(motion.frame_count) +
                                " frame(s); fitting needs at least 2");
  return fit_clip(skeleton, RawClip(skeleton, motion, settings.fps), settings, progress);
}

FittedClip fit_clip(const Skeleton& skeleton, const RawClip& clip, const FitSettings& settings,
                    const ProgressCallback& progress) {
  check_tolerance(settings.tolerance);
  check_fit_inputs(skeleton, clip);
  const FitTarget target(skeleton, clip);
  const JointInfluence influence = joint_influence(skeleton);
  const std::size_t channel_count = skeleton.channel_count();
  std::vector<double> tolerances = initial_tolerances(target, settings.tolerance);
  std::vector<detail::ChannelEncoding> encodings(channel_count);
  std::vector<bool> dirty(channel_count, true);
  std::vector<glm::dvec3> fitted_joints(target.frames * target.joint_count);
  std::vector<double> demand(channel_count);
  for (std::size_t rounds = 1;; ++rounds) {
    for (std::size_t c = 0; c < channel_count; ++c) {
      if (dirty[c])
        encodings[c] = detail::encode_channel(target.samples[c], tolerances[c],
                                              encodings[c].descriptor.control_points);
      if (progress) progress({"fit: encoding channels", rounds, c + 1, channel_count});
    }
    const FittedClip candidate = candidate_clip(target, encodings);
    const WorldError error =
        measure_world_error(target, candidate, fitted_joints, rounds, progress);
    if (error.worst <= settings.tolerance || rounds >= kMaxRounds) {
      if (error.worst > settings.tolerance)  // never hide a missed bound
        throw std::runtime_error("fit_clip: after " + std::to_string(rounds) +
                                 " rounds the world error is " + std::to_string(error.worst) +
                                 " > tolerance " + std::to_string(settings.tolerance));
      return finished_clip(target, candidate, encodings, error, settings.tolerance, rounds);
    }
    blame_failing_joints(target, influence, candidate, fitted_joints, settings.tolerance, demand);
    bool changed = false;
    for (std::size_t c = 0; c < channel_count; ++c) {
      dirty[c] = demand[c] > 1.0 && !encodings[c].exhausted;
      if (!dirty[c]) continue;
      tolerances[c] *= std::clamp(1.0 / demand[c], kMinTighten, kMaxTighten);
      changed = true;
    }
    if (!changed)
      throw std::runtime_error("fit_clip: world error " + std::to_string(error.worst) +
                               " > tolerance " + std::to_string(settings.tolerance) +
                               " and no channel can be refined further");
  }
}

}  // namespace mocap::motion
