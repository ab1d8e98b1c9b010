// LoopDofSampleJob: the loop as AMC channel values.

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include "mocap/motion/angles.hpp"
#include "mocap/motion/loop_clip.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {
namespace {

// Angles (by axis) with R = R_k(a[k]) R_j(a[j]) R_i(a[i]) for order = (i, j, k), i applied
// first; the middle angle in [-pi/2, pi/2].
glm::dvec3 euler_angles(const glm::dquat& q, const AxisOrder& order) noexcept {
  const glm::dmat3 m = glm::mat3_cast(q);
  const auto r = [&](int row, int col) { return m[col][row]; };  // glm is column-major
  const int i = axis_index(order[0]);
  const int j = axis_index(order[1]);
  const int k = axis_index(order[2]);
  const double s = (j - i + 3) % 3 == 1 ? 1.0 : -1.0;  // +1 when i, j, k is cyclic
  glm::dvec3 angles(0.0);
  angles[j] = std::asin(std::clamp(-s * r(k, i), -1.0, 1.0));
  angles[i] = std::atan2(s * r(k, j), r(k, k));
  angles[k] = std::atan2(s * r(j, i), r(i, i));
  return angles;
}

double nearest_turn(double angle, double reference) noexcept {
  constexpr double kTurn = 2.0 * std::numbers::pi;
  return angle + kTurn * std::round((reference - angle) / kTurn);
}

// Rates (radians per second, by axis) of the Euler angles `angles` of `local` in `order`,
// given local's time derivative. With order (i, j, k), local = R_k R_j R_i and its angular
// velocity w = 2 vec(local' conj(local)) = a_k' e_k + a_j' R_k e_j + a_i' R_k R_j e_i.
glm::dvec3 euler_angle_rates(const glm::dquat& local, const glm::dquat& local_rate,
                             const glm::dvec3& angles, const AxisOrder& order) noexcept {
  const glm::dquat spin = local_rate * glm::conjugate(local);
  const glm::dvec3 angular = 2.0 * glm::dvec3(spin.x, spin.y, spin.z);
  const int i = axis_index(order[0]);
  const int j = axis_index(order[1]);
  const int k = axis_index(order[2]);
  glm::dvec3 e_i(0.0), e_j(0.0), e_k(0.0);
  e_i[i] = 1.0;
  e_j[j] = 1.0;
  e_k[k] = 1.0;
  const glm::dquat r_k = axis_rotation(k, angles[k]);
  const glm::dquat r_j = axis_rotation(j, angles[j]);
  const glm::dmat3 columns(r_k * (r_j * e_i), r_k * e_j, e_k);
  const glm::dvec3 solved = glm::inverse(columns) * angular;  // (a_i', a_j', a_k')
  glm::dvec3 rates(0.0);
  rates[i] = solved[0];
  rates[j] = solved[1];
  rates[k] = solved[2];
  return rates;
}

}  // namespace

bool LoopDofSampleJob::Validate() const {
  return clip != nullptr && std::isfinite(time) &&
         output.size() == clip->skeleton().channel_count() &&
         (rates.empty() || rates.size() == output.size());
}

bool LoopDofSampleJob::Run() const {
  if (!Validate()) return false;
  const Skeleton& skeleton = clip->skeleton();
  const std::span<const Dof> dofs = skeleton.channel_dofs();
  for (std::size_t c = 0; c < dofs.size(); ++c)
    if (const PeriodicCubicBSpline* curve = clip->channel_curve(c)) output[c] = curve->value(time);

  const LoopRootMotion root = clip->root_motion(time);
  const RootConstants& constants = skeleton.root();
  const glm::dquat local = glm::conjugate(constants.orientation) * root.rotation;
  // Both Euler solutions, each angle moved by whole turns towards the reference; the closer
  // one keeps the channels continuous (the yaw leaves [-90, 90] degrees on a turning loop).
  const AxisOrder& order = constants.axis_order;
  const glm::dvec3 first = euler_angles(local, order);
  glm::dvec3 second = first + glm::dvec3(std::numbers::pi);
  const int middle = axis_index(order[1]);
  second[middle] = std::numbers::pi - first[middle];
  glm::dvec3 reference = clip->root_angles_at_start_;
  reference.y += root.heading - clip->start_heading_;
  double best = std::numeric_limits<double>::infinity();
  glm::dvec3 angles = first;
  for (const glm::dvec3& candidate : {first, second}) {
    glm::dvec3 moved;
    double distance = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      moved[axis] = nearest_turn(candidate[axis], reference[axis]);
      distance += (moved[axis] - reference[axis]) * (moved[axis] - reference[axis]);
    }
    if (distance < best) {
      best = distance;
      angles = moved;
    }
  }
  const glm::dvec3 translation = root.position - constants.position;

  const BoneConstants& bone = skeleton.bone(0);
  for (std::size_t k = 0; k < bone.channel_count; ++k) {
    const std::size_t c = bone.channel_offset + k;
    const int index = static_cast<int>(dofs[c]);
    if (dofs[c] == Dof::rx || dofs[c] == Dof::ry || dofs[c] == Dof::rz)
      output[c] = from_radians(angles[index - static_cast<int>(Dof::rx)], clip->angle_unit());
    else if (dofs[c] == Dof::tx || dofs[c] == Dof::ty || dofs[c] == Dof::tz)
      output[c] = translation[index - static_cast<int>(Dof::tx)];
    else
      output[c] = 0.0;  // a root length channel: the loop has none
  }
  if (rates.empty()) return true;

  for (std::size_t c = 0; c < dofs.size(); ++c)
    if (const PeriodicCubicBSpline* curve = clip->channel_curve(c))
      rates[c] = curve->evaluate(time).first;
  const LoopRootMotion root_rate = clip->root_rate(time);
  const glm::dvec3 angle_rates = euler_angle_rates(
      local, glm::conjugate(constants.orientation) * root_rate.rotation, angles, order);
  for (std::size_t k = 0; k < bone.channel_count; ++k) {
    const std::size_t c = bone.channel_offset + k;
    const int index = static_cast<int>(dofs[c]);
    if (dofs[c] == Dof::rx || dofs[c] == Dof::ry || dofs[c] == Dof::rz)
      rates[c] = from_radians(angle_rates[index - static_cast<int>(Dof::rx)], clip->angle_unit());
    else if (dofs[c] == Dof::tx || dofs[c] == Dof::ty || dofs[c] == Dof::tz)
      rates[c] = root_rate.position[index - static_cast<int>(Dof::tx)];
    else
      rates[c] = 0.0;
  }
  return true;
}

}  // namespace mocap::motion
