#include "mocap/motion/clip_fitter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "channel_pose.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/angles.hpp"
#include "mocap/motion/spline_refine.hpp"

namespace mocap::motion {
namespace {

bool is_angle(Dof dof) noexcept { return dof == Dof::rx || dof == Dof::ry || dof == Dof::rz; }

void check_tolerance(double tolerance) {
  if (!std::isfinite(tolerance) || tolerance <= 0.0)
    throw std::invalid_argument(
        "fit_clip: tolerance must be finite and > 0 (ASF length units), got " +
        std::to_string(tolerance));
}

// Longest chain of bone lengths from each bone's origin to any tip below it: an upper bound
// on how far a tip moves per radian of that bone's rotation (ignores `l` dofs, which the
// refinement's real FK error still catches).
std::vector<double> reach_from_origin(const Skeleton& skeleton) {
  std::vector<double> reach(skeleton.bone_count(), 0.0);
  const std::span<const int> order = skeleton.evaluation_order();
  for (auto it = order.rbegin(); it != order.rend(); ++it) {  // children before parents
    const auto index = static_cast<std::size_t>(*it);
    const BoneConstants& bone = skeleton.bone(index);
    reach[index] += bone.length;
    if (bone.parent >= 0) {
      double& parent_reach = reach[static_cast<std::size_t>(bone.parent)];
      parent_reach = std::max(parent_reach, reach[index]);
    }
  }
  return reach;
}

// World length per channel unit, the blame weights of blame_weighted_residuals.
std::vector<double> channel_lever_arms(const Skeleton& skeleton, AngleUnit unit) {
  const std::vector<double> reach = reach_from_origin(skeleton);
  std::vector<double> weights(skeleton.channel_count(), 1.0);
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
    const BoneConstants& bone = skeleton.bone(b);
    for (std::size_t k = 0; k < bone.channel_count; ++k) {
      const std::size_t channel = bone.channel_offset + k;
      if (is_angle(skeleton.channel_dofs()[channel]))
        weights[channel] = std::max(reach[b], 1e-9) * to_radians(1.0, unit);
    }
  }
  return weights;
}

// Joints compared per frame: the root origin (index 0) and every bone tip.
void world_joints(std::span<const WorldPose> world, std::span<glm::dvec3> joints) noexcept {
  joints[0] = world[0].origin;
  for (std::size_t b = 0; b < world.size(); ++b) joints[b + 1] = world[b].tip;
}

}  // namespace

FittedClip fit_clip(const Skeleton& skeleton, const AmcMotion& motion,
                    const FitSettings& settings) {
  check_tolerance(settings.tolerance);
  if (!std::isfinite(settings.fps) || settings.fps <= 0.0)
    throw std::invalid_argument("fit_clip: fps must be finite and > 0, got " +
                                std::to_string(settings.fps));
  if (motion.frame_count < 2)
    throw std::invalid_argument("fit_clip: the motion has " + std::to_string(motion.frame_count) +
                                " frame(s); fitting needs at least 2");
  return fit_clip(skeleton, RawClip(skeleton, motion, settings.fps), settings);
}

FittedClip fit_clip(const Skeleton& skeleton, const RawClip& clip, const FitSettings& settings) {
  check_tolerance(settings.tolerance);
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

  // Channel-major, angles unwrapped so no spline swings through a +-180 jump.
  const AngleUnit unit = clip.angle_unit();
  std::vector<std::vector<double>> samples(channel_count, std::vector<double>(frames));
  for (std::size_t f = 0; f < frames; ++f) {
    const std::span<const double> values = clip.frame_channels(f);
    for (std::size_t c = 0; c < channel_count; ++c) samples[c][f] = values[c];
  }
  for (std::size_t c = 0; c < channel_count; ++c)
    if (is_angle(skeleton.channel_dofs()[c])) unwrap_angles_in_place(samples[c], full_turn(unit));

  const std::size_t joint_count = bones + 1;
  std::vector<glm::dvec3> raw_joints(frames * joint_count);
  std::vector<LocalPose> local(bones);
  std::vector<WorldPose> world(bones);
  for (std::size_t f = 0; f < frames; ++f) {
    const std::span<const LocalPose> pose = clip.frame_pose(f);
    LocalToWorldJob{&skeleton, pose, world}.Run();
    world_joints(world, std::span<glm::dvec3>(raw_joints).subspan(f * joint_count, joint_count));
  }

  ChannelGrid grid;
  grid.t0 = 0.0;
  grid.dt = 1.0 / clip.fps();
  for (const std::vector<double>& channel : samples) grid.channels.emplace_back(channel);

  std::vector<glm::dvec3> fitted_joints(joint_count);
  // Largest world distance per frame; optionally the sum of squares for the RMS.
  auto measure = [&](std::span<const CubicBSpline> fits, std::span<double> frame_errors,
                     double* sum_of_squares) {
    for (std::size_t f = 0; f < frames; ++f) {
      const double time = clip.frame_time(f);
      detail::local_poses_from_channels(
          skeleton, unit, [&](std::size_t c) { return fits[c].value(time); }, local, false);
      LocalToWorldJob{&skeleton, local, world}.Run();
      world_joints(world, fitted_joints);
      double worst = 0.0;
      for (std::size_t j = 0; j < joint_count; ++j) {
        const glm::dvec3 difference = fitted_joints[j] - raw_joints[f * joint_count + j];
        const double squared = glm::dot(difference, difference);
        if (sum_of_squares != nullptr) *sum_of_squares += squared;
        worst = std::max(worst, std::sqrt(squared));
      }
      frame_errors[f] = worst;
    }
  };
  FrameErrorFn frame_error = [&](std::span<const CubicBSpline> fits,
                                 std::span<double> frame_errors) {
    measure(fits, frame_errors, nullptr);
  };
  const DemandFn demand = blame_weighted_residuals(grid, frame_error, settings.tolerance,
                                                   channel_lever_arms(skeleton, unit));
  RefineResult refined = refine(grid, demand);

  std::vector<double> frame_errors(frames);
  double sum_of_squares = 0.0;
  measure(refined.splines, frame_errors, &sum_of_squares);
  FitReport report;
  report.tolerance = settings.tolerance;
  report.frame_count = frames;
  report.channel_count = channel_count;
  report.max_tip_error = *std::max_element(frame_errors.begin(), frame_errors.end());
  report.rms_tip_error = std::sqrt(sum_of_squares / static_cast<double>(frames * joint_count));
  if (report.max_tip_error > settings.tolerance)  // refine() guarantees this; never hide it
    throw std::runtime_error("fit_clip: refinement ended with a world error of " +
                             std::to_string(report.max_tip_error) + " > tolerance " +
                             std::to_string(settings.tolerance));
  report.raw_values = frames * channel_count;
  report.raw_bytes = report.raw_values * sizeof(float);
  report.bytes = 2 * sizeof(double);  // shared t0, t1
  report.refine_rounds = refined.rounds;
  for (std::size_t c = 0; c < channel_count; ++c) {
    const CubicBSpline& spline = refined.splines[c];
    ChannelFitReport channel;
    channel.control_points = spline.control_point_count();
    channel.interpolated = refined.interpolated[c];
    channel.max_error = max_abs_error(spline, grid.channel(c));
    report.control_points += channel.control_points;
    report.bytes += channel.control_points * sizeof(double);
    if (!spline.has_uniform_knots())
      report.bytes += spline.interior_knots().size() * sizeof(double);
    report.channels.push_back(channel);
  }
  return FittedClip(skeleton, unit, clip.fps(), frames, std::move(refined.splines),
                    std::move(report));
}

}  // namespace mocap::motion
