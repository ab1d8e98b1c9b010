#include "mocap/motion/two_bone_ik.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>

#include "mocap/motion/angles.hpp"
#include "mocap/motion/rotation.hpp"

namespace mocap::motion {

namespace {

constexpr double kPi = std::numbers::pi;

glm::dvec3 unit_axis(int axis) {
  glm::dvec3 e(0.0);
  e[axis] = 1.0;
  return e;
}

// Rotation vector (axis * angle) of a unit quaternion, on the short arc.
glm::dvec3 rotation_vector(glm::dquat q) {
  if (q.w < 0.0) q = -q;
  const glm::dvec3 v(q.x, q.y, q.z);
  const double s = glm::length(v);
  if (s < 1e-300) return 2.0 * v;
  return (2.0 * std::atan2(s, q.w) / s) * v;
}

glm::dquat angle_axis(double angle, const glm::dvec3& unit) {
  const double s = std::sin(0.5 * angle);
  return {std::cos(0.5 * angle), s * unit.x, s * unit.y, s * unit.z};
}

// Smallest rotation taking unit vector `from` onto unit vector `to`.
glm::dquat rotation_between(const glm::dvec3& from, const glm::dvec3& to) {
  const double d = glm::dot(from, to);
  if (d < -1.0 + 1e-12) {
    glm::dvec3 axis = glm::cross(from, glm::dvec3(1, 0, 0));
    if (glm::length(axis) < 1e-6) axis = glm::cross(from, glm::dvec3(0, 1, 0));
    return angle_axis(kPi, glm::normalize(axis));
  }
  const glm::dvec3 c = glm::cross(from, to);
  return glm::normalize(glm::dquat(1.0 + d, c.x, c.y, c.z));
}

// Solves the small damped normal equations A x = b (symmetric, n <= 6) with Eigen's LDL^T;
// b becomes x. False when A is singular.
bool solve_small(std::vector<double>& a, std::vector<double>& b, std::size_t n) {
  using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const auto size = static_cast<Eigen::Index>(n);
  const Eigen::LDLT<Matrix> ldlt(Eigen::Map<const Matrix>(a.data(), size, size));
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().cwiseAbs().minCoeff() > 1e-300))
    return false;
  Eigen::Map<Eigen::VectorXd> x(b.data(), size);
  x = ldlt.solve(x).eval();
  return x.allFinite();
}

// Hinge terms: femur . R(angle) tibia = c0 + m cos(angle - phi).
struct HingeTerms {
  double ff = 0.0, tt = 0.0, c0 = 0.0, m = 0.0, phi = 0.0;
};

HingeTerms hinge_terms(const KneeHinge& h) {
  HingeTerms terms;
  terms.ff = glm::dot(h.femur, h.femur);
  terms.tt = glm::dot(h.tibia, h.tibia);
  const glm::dvec3 a = h.hinge_axis;
  const glm::dvec3 along = glm::dot(a, h.tibia) * a;
  terms.c0 = glm::dot(h.femur, along);
  const double p = glm::dot(h.femur, h.tibia - along);
  const double s = glm::dot(h.femur, glm::cross(a, h.tibia));
  terms.m = std::hypot(p, s);
  terms.phi = std::atan2(s, p);
  return terms;
}

// Angle wrapped into [-pi, pi).
double wrap(double angle) { return shortest_angle_difference(0.0, angle, AngleUnit::radians); }

}  // namespace

glm::dquat dof_rotation(const glm::dquat& axis, std::span<const int> axes,
                        std::span<const double> radians) {
  glm::dquat r(1.0, 0.0, 0.0, 0.0);
  for (std::size_t k = 0; k < axes.size(); ++k) r = axis_rotation(axes[k], radians[k]) * r;
  return axis * r * glm::conjugate(axis);
}

DofFitResult fit_dof_angles(const glm::dquat& axis, std::span<const int> axes,
                            const glm::dquat& target, std::span<double> radians,
                            std::span<const AngleRange> ranges) {
  const std::size_t n = axes.size();
  const glm::dquat target_inner = glm::conjugate(axis) * target * axis;
  const auto inner = [&] {
    glm::dquat r(1.0, 0.0, 0.0, 0.0);
    for (std::size_t k = 0; k < n; ++k) r = axis_rotation(axes[k], radians[k]) * r;
    return r;
  };
  DofFitResult result;
  for (int iteration = 0; iteration < 60 && n > 0; ++iteration) {
    const glm::dvec3 error = rotation_vector(target_inner * glm::conjugate(inner()));
    if (glm::length(error) < 1e-15) break;
    // Column k: the world-side axis of dof k, i.e. (R_n ... R_{k+1}) e_k.
    std::vector<glm::dvec3> columns(n);
    glm::dquat outer(1.0, 0.0, 0.0, 0.0);
    for (std::size_t k = n; k-- > 0;) {
      columns[k] = outer * unit_axis(axes[k]);
      outer = outer * axis_rotation(axes[k], radians[k]);
    }
    std::vector<double> normal(n * n), rhs(n);
    for (std::size_t i = 0; i < n; ++i) {
      rhs[i] = glm::dot(columns[i], error);
      for (std::size_t j = 0; j < n; ++j) normal[i * n + j] = glm::dot(columns[i], columns[j]);
      normal[i * n + i] += 1e-9;  // damping keeps gimbal-locked and repeated dofs solvable
    }
    if (!solve_small(normal, rhs, n)) break;
    double step = 0.0;
    for (const double d : rhs) step = std::max(step, std::abs(d));
    const double scale = step > 0.5 ? 0.5 / step : 1.0;  // trust region: at most 0.5 rad a step
    bool clamped = false;
    for (std::size_t k = 0; k < n; ++k) {
      double value = radians[k] + scale * rhs[k];
      if (k < ranges.size()) {
        const double bounded = std::clamp(value, ranges[k].min, ranges[k].max);
        clamped = clamped || bounded != value;
        value = bounded;
      }
      radians[k] = value;
    }
    result.limited = clamped;
    if (step * scale < 1e-14) break;
  }
  result.residual = glm::length(rotation_vector(target_inner * glm::conjugate(inner())));
  return result;
}

double KneeHinge::distance(double angle) const {
  return glm::length(femur + angle_axis(angle, hinge_axis) * tibia);
}

double KneeHinge::max_reach() const {
  const HingeTerms t = hinge_terms(*this);
  return std::sqrt(std::max(0.0, t.ff + t.tt + 2.0 * (t.c0 + t.m)));
}

double soften_reach(double distance, double max_reach, double softness) {
  if (softness <= 0.0) return std::min(distance, max_reach);
  const double start = max_reach - softness;
  if (distance <= start) return distance;
  return start + softness * (1.0 - std::exp(-(distance - start) / softness));
}

KneeSolution solve_knee(const KneeHinge& hinge, double target_distance, double current_angle,
                        double softness) {
  KneeSolution solution;
  const HingeTerms t = hinge_terms(hinge);
  const double reach = std::sqrt(std::max(0.0, t.ff + t.tt + 2.0 * (t.c0 + t.m)));
  const auto in_range = [&](double angle) {
    return angle >= hinge.range.min && angle <= hinge.range.max;
  };
  if (!(t.m > 1e-12 * (t.ff + t.tt)) || !std::isfinite(target_distance)) {
    // The hinge cannot change the distance (tibia along the axis): keep the knee.
    solution.angle = std::clamp(current_angle, hinge.range.min, hinge.range.max);
    solution.distance = hinge.distance(solution.angle);
    solution.limited = true;
    return solution;
  }
  const double wanted = soften_reach(std::max(0.0, target_distance), reach, softness);
  solution.softened = wanted < target_distance;
  double c = (wanted * wanted - t.ff - t.tt - 2.0 * t.c0) / (2.0 * t.m);
  if (c > 1.0 || c < -1.0) solution.limited = true;
  c = std::clamp(c, -1.0, 1.0);
  const double delta = std::acos(c);
  // Same side of straight as now: the knee keeps bending the way it bends.
  const double side = wrap(current_angle - t.phi) < 0.0 ? -1.0 : 1.0;
  double best = NAN;
  for (const double s : {side, -side}) {
    const double raw = t.phi + s * delta;
    const double candidate = current_angle + wrap(raw - current_angle);  // nearest turn
    if (in_range(candidate)) {
      best = candidate;
      break;
    }
  }
  if (std::isnan(best)) {
    const double raw = t.phi + side * delta;
    best = std::clamp(current_angle + wrap(raw - current_angle), hinge.range.min, hinge.range.max);
    solution.limited = true;
  }
  solution.angle = best;
  solution.distance = hinge.distance(best);
  return solution;
}

LegIk::LegIk(const AsfSkeleton& asf, const Skeleton& skeleton, LegBones leg, AngleUnit channel_unit,
             const LegIkOptions& options)
    : skeleton_(&skeleton),
      leg_(leg),
      unit_(channel_unit),
      foot_iterations_(std::max(1, options.foot_iterations)),
      relax_limits_(options.relax_limits),
      branch_jump_(to_radians(options.branch_jump, AngleUnit::degrees)),
      branch_step_(to_radians(options.branch_step, AngleUnit::degrees)),
      local_(skeleton.bone_count()),
      world_(skeleton.bone_count()) {
  for (const int bone : {leg.femur, leg.tibia}) {
    if (glm::length(skeleton.bone(static_cast<std::size_t>(bone)).offset) <= 0.0)
      throw std::invalid_argument("degenerate leg: bone '" +
                                  skeleton.bone_name(static_cast<std::size_t>(bone)) +
                                  "' has zero length");
  }
  femur_ = bone_dofs(asf, leg.femur);
  tibia_ = bone_dofs(asf, leg.tibia);
  foot_ = bone_dofs(asf, leg.foot);
  for (const BoneDofs* dofs : {&femur_, &tibia_})
    if (dofs->axes.empty())
      throw std::invalid_argument("leg IK: bone '" +
                                  skeleton.bone_name(static_cast<std::size_t>(dofs->bone)) +
                                  "' has no rotation dof");
  leg_length_ = glm::length(skeleton.bone(static_cast<std::size_t>(leg.femur)).offset) +
                glm::length(skeleton.bone(static_cast<std::size_t>(leg.tibia)).offset);
  softness_ = std::max(0.0, options.softness) * leg_length_;
  reach_margin_ = std::max(0.0, options.reach_margin) * leg_length_;
  const std::vector<double> zero(tibia_.axes.size(), 0.0);
  hinge_reach_ = hinge(zero).max_reach();
}

LegIk::BoneDofs LegIk::bone_dofs(const AsfSkeleton& asf, int bone) const {
  BoneDofs dofs;
  dofs.bone = bone;
  const auto index = static_cast<std::size_t>(bone);
  const std::span<const Dof> list = skeleton_->bone_dofs(index);
  const AsfBone& asf_bone = asf.bones.at(index);
  for (std::size_t k = 0; k < list.size(); ++k) {
    const Dof dof = list[k];
    if (dof != Dof::rx && dof != Dof::ry && dof != Dof::rz) continue;
    dofs.channels.push_back(skeleton_->bone(index).channel_offset + k);
    dofs.axes.push_back(dof == Dof::rx ? 0 : dof == Dof::ry ? 1 : 2);
    AngleRange range;
    if (k < asf_bone.limits.size()) {
      range.min = to_radians(asf_bone.limits[k].min, asf.units.angle);
      range.max = to_radians(asf_bone.limits[k].max, asf.units.angle);
      if (!(range.min <= range.max)) range = AngleRange{};
    }
    dofs.limits.push_back(range);
  }
  return dofs;
}

std::vector<double> LegIk::read_radians(const BoneDofs& dofs,
                                        std::span<const double> channels) const {
  std::vector<double> radians(dofs.channels.size());
  for (std::size_t k = 0; k < radians.size(); ++k)
    radians[k] = to_radians(channels[dofs.channels[k]], unit_);
  return radians;
}

void LegIk::write_radians(const BoneDofs& dofs, std::span<const double> radians,
                          std::span<double> channels) const {
  for (std::size_t k = 0; k < radians.size(); ++k)
    if (std::isfinite(radians[k])) channels[dofs.channels[k]] = from_radians(radians[k], unit_);
}

std::vector<AngleRange> LegIk::widened(const BoneDofs& dofs, std::span<const double> source) const {
  std::vector<AngleRange> ranges = dofs.limits;
  const std::vector<double> values = read_radians(dofs, source);
  for (std::size_t k = 0; k < ranges.size(); ++k) {
    ranges[k].min = std::min(ranges[k].min, values[k]);
    ranges[k].max = std::max(ranges[k].max, values[k]);
  }
  return ranges;
}

// The hinge is the tibia's first rotation dof: R = A R_h B with A the dofs listed after it and
// B none (it is first), so axis = L A e_h and the hinged vector = L A L^-1 d in the femur frame.
KneeHinge LegIk::hinge(std::span<const double> tibia_radians) const {
  const BoneConstants& tibia = skeleton_->bone(static_cast<std::size_t>(leg_.tibia));
  glm::dquat after(1.0, 0.0, 0.0, 0.0);
  for (std::size_t k = 1; k < tibia_.axes.size(); ++k)
    after = axis_rotation(tibia_.axes[k], tibia_radians[k]) * after;
  const glm::dquat frame = tibia.axis * after;
  KneeHinge h;
  h.femur = skeleton_->bone(static_cast<std::size_t>(leg_.femur)).offset;
  h.hinge_axis = glm::normalize(frame * unit_axis(tibia_.axes[0]));
  h.tibia = frame * (tibia.axis_inverse * tibia.offset);
  h.range = tibia_.limits[0];
  return h;
}

std::span<const WorldPose> LegIk::world(std::span<const double> channels) {
  if (!DofsToLocalJob{skeleton_, channels, unit_, local_}.Run() ||
      !LocalToWorldJob{skeleton_, local_, world_}.Run())
    throw std::invalid_argument("leg IK: channel values do not fit the skeleton or are not finite");
  return world_;
}

namespace {

// Radians by which `value` lies outside `range` (0 inside).
double excess(double value, const AngleRange& range) {
  return std::max({0.0, value - range.max, range.min - value});
}

}  // namespace

LegIkResult LegIk::solve(std::span<double> channels, std::span<const double> source_channels,
                         ContactPoint point, const glm::dvec3& target,
                         const glm::dquat& foot_rotation) {
  const Ranges limited{widened(femur_, source_channels), widened(tibia_, source_channels),
                       widened(foot_, source_channels)};
  const std::vector<double> start(channels.begin(), channels.end());
  LegIkResult result = solve_within(channels, point, target, foot_rotation, limited);
  const bool reached = result.error <= 1e-6 * leg_length_;
  double largest_change = 0.0;
  for (const BoneDofs* dofs : {&femur_, &tibia_, &foot_})
    for (const std::size_t c : dofs->channels)
      largest_change =
          std::max(largest_change, std::abs(to_radians(channels[c] - start[c], unit_)));
  if (!reached || largest_change > std::min(branch_jump_, branch_step_)) {
    // Out of reach, or reached by a large move: damped least squares from the start pose
    // alone changes it least. It wins over a jump to another branch (a leg folded back) even
    // if it ends further from the pin, else if it gets as close with the knee out of its soft
    // zone (it does not soften).
    const std::vector<double> analytic(channels.begin(), channels.end());
    std::copy(start.begin(), start.end(), channels.begin());
    refine(channels, point, target, limited);
    const std::span<const WorldPose> w = world(channels);
    const double error =
        glm::distance(point == ContactPoint::ball ? w[static_cast<std::size_t>(leg_.foot)].tip
                                                  : w[static_cast<std::size_t>(leg_.toes)].tip,
                      target);
    const bool knee_soft =
        glm::distance(w[static_cast<std::size_t>(leg_.femur)].origin,
                      w[static_cast<std::size_t>(leg_.foot)].origin) > soft_reach();
    if (largest_change > branch_jump_ ||
        (!knee_soft && error <= std::max(result.error, 1e-6 * leg_length_))) {
      result.error = error;
    } else {
      std::copy(analytic.begin(), analytic.end(), channels.begin());
    }
  }
  if (!relax_limits_ || result.error <= 1e-6 * leg_length_) return result;
  // The limits of femur and foot keep the pin out of reach: solve again without them (the
  // knee keeps its range) and keep that if it gets closer, reporting by how much they are
  // exceeded.
  const std::vector<double> strict(channels.begin(), channels.end());
  std::copy(start.begin(), start.end(), channels.begin());
  Ranges free = limited;
  for (AngleRange& range : free.femur) range = AngleRange{};
  for (AngleRange& range : free.foot) range = AngleRange{};
  LegIkResult relaxed = solve_within(channels, point, target, foot_rotation, free);
  if (!(relaxed.error < result.error)) {
    std::copy(strict.begin(), strict.end(), channels.begin());
    return result;
  }
  relaxed.relaxed = true;
  const std::vector<double> femur_radians = read_radians(femur_, channels);
  const std::vector<double> foot_radians = read_radians(foot_, channels);
  for (std::size_t k = 0; k < femur_radians.size(); ++k)
    relaxed.femur_excess =
        std::max(relaxed.femur_excess, excess(femur_radians[k], limited.femur[k]));
  for (std::size_t k = 0; k < foot_radians.size(); ++k)
    relaxed.foot_excess = std::max(relaxed.foot_excess, excess(foot_radians[k], limited.foot[k]));
  return relaxed;
}

LegIkResult LegIk::solve_least_change(std::span<double> channels,
                                      std::span<const double> source_channels, ContactPoint point,
                                      const glm::dvec3& target) {
  const Ranges limited{widened(femur_, source_channels), widened(tibia_, source_channels),
                       widened(foot_, source_channels)};
  refine(channels, point, target, limited);
  const std::span<const WorldPose> w = world(channels);
  LegIkResult result;
  result.error =
      glm::distance(point == ContactPoint::ball ? w[static_cast<std::size_t>(leg_.foot)].tip
                                                : w[static_cast<std::size_t>(leg_.toes)].tip,
                    target);
  return result;
}

double LegIk::lift_point(std::span<double> channels, std::span<const double> source_channels,
                         ContactPoint point, double height, LiftDofs which) {
  std::vector<std::size_t> dofs;
  std::vector<AngleRange> bounds;
  const auto add = [&](const BoneDofs& bone) {
    const std::vector<AngleRange> ranges = widened(bone, source_channels);
    for (std::size_t k = 0; k < bone.channels.size(); ++k) {
      dofs.push_back(bone.channels[k]);
      bounds.push_back(ranges[k]);
    }
  };
  if (which == LiftDofs::foot) {
    add(foot_);
  } else {
    add(femur_);
    add(tibia_);
  }
  const auto point_height = [&] {
    const std::span<const WorldPose> w = world(channels);
    return (point == ContactPoint::ball ? w[static_cast<std::size_t>(leg_.foot)].tip
                                        : w[static_cast<std::size_t>(leg_.toes)].tip)
        .y;
  };
  const double h = 1e-6;  // radians
  double lambda = 1e-6 * leg_length_ * leg_length_;
  double missing = height - point_height();
  std::vector<double> slope(dofs.size()), saved(dofs.size());
  for (int iteration = 0; iteration < 40 && std::abs(missing) > 1e-10 * leg_length_; ++iteration) {
    const double base = height - missing;
    double norm = lambda;
    for (std::size_t i = 0; i < dofs.size(); ++i) {
      saved[i] = channels[dofs[i]];
      channels[dofs[i]] = saved[i] + from_radians(h, unit_);
      slope[i] = (point_height() - base) / h;
      channels[dofs[i]] = saved[i];
      // Active set: a dof at a bound that would have to go further out is held.
      const double value = to_radians(saved[i], unit_);
      if ((slope[i] > 0.0 && value >= bounds[i].max - 1e-9) ||
          (slope[i] < 0.0 && value <= bounds[i].min + 1e-9))
        slope[i] = 0.0;
      norm += slope[i] * slope[i];
    }
    // Minimal-norm step for one equation; at most 0.1 rad per dof.
    double largest = 0.0;
    for (const double s : slope) largest = std::max(largest, std::abs(s * missing / norm));
    const double shrink = largest > 0.1 ? 0.1 / largest : 1.0;
    for (std::size_t i = 0; i < dofs.size(); ++i)
      channels[dofs[i]] =
          from_radians(std::clamp(to_radians(saved[i], unit_) + shrink * slope[i] * missing / norm,
                                  bounds[i].min, bounds[i].max),
                       unit_);
    const double next = height - point_height();
    if (std::abs(next) < std::abs(missing)) {
      missing = next;
      lambda = std::max(lambda / 3.0, 1e-12 * leg_length_ * leg_length_);
    } else {
      for (std::size_t i = 0; i < dofs.size(); ++i) channels[dofs[i]] = saved[i];
      lambda *= 10.0;
      if (lambda > 1e6 * leg_length_ * leg_length_) break;
    }
  }
  return missing;
}

void LegIk::refine(std::span<double> channels, ContactPoint point, const glm::dvec3& target,
                   const Ranges& ranges) {
  const auto foot = static_cast<std::size_t>(leg_.foot);
  const auto toes = static_cast<std::size_t>(leg_.toes);
  std::vector<std::size_t> dofs;
  std::vector<AngleRange> bounds;
  const std::array<std::pair<const BoneDofs*, const std::vector<AngleRange>*>, 3> bones{
      std::pair{&femur_, &ranges.femur}, std::pair{&tibia_, &ranges.tibia},
      std::pair{&foot_, &ranges.foot}};
  for (const auto& [bone, range] : bones)
    for (std::size_t k = 0; k < bone->channels.size(); ++k) {
      dofs.push_back(bone->channels[k]);
      bounds.push_back((*range)[k]);
    }
  const std::size_t n = dofs.size();
  const auto pinned = [&] {
    const std::span<const WorldPose> w = world(channels);
    return point == ContactPoint::ball ? w[foot].tip : w[toes].tip;
  };
  const double h = 1e-6;  // radians
  const double scale2 = leg_length_ * leg_length_;
  double lambda = 1e-3 * scale2;
  glm::dvec3 error = target - pinned();
  std::vector<glm::dvec3> jacobian(n);
  std::vector<double> saved(n);
  for (int iteration = 0; iteration < 60; ++iteration) {
    const double length = glm::length(error);
    if (length < 1e-10 * leg_length_) break;
    const glm::dvec3 base = target - error;
    for (std::size_t i = 0; i < n; ++i) {
      const double value = channels[dofs[i]];
      saved[i] = value;
      channels[dofs[i]] = value + from_radians(h, unit_);
      jacobian[i] = (pinned() - base) / h;
      channels[dofs[i]] = value;
    }
    // Active set: a dof at a bound whose step would push it further out is held there and
    // the step solved again without it (plain clamping stalls the descent at a limit).
    std::vector<char> held(n, 0);
    std::vector<double> rhs(n, 0.0);
    bool solved = false;
    for (std::size_t pass = 0; pass <= n; ++pass) {
      std::vector<double> normal(n * n, 0.0), b(n, 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        if (held[i]) {
          normal[i * n + i] = 1.0;  // step 0
          continue;
        }
        b[i] = glm::dot(jacobian[i], error);
        for (std::size_t j = 0; j < n; ++j)
          if (!held[j]) normal[i * n + j] = glm::dot(jacobian[i], jacobian[j]);
        normal[i * n + i] += lambda;
      }
      if (!solve_small(normal, b, n)) break;
      solved = true;
      rhs = b;
      bool changed = false;
      for (std::size_t i = 0; i < n; ++i) {
        if (held[i]) continue;
        const double value = to_radians(saved[i], unit_);
        const double room = 1e-9;
        if ((rhs[i] > 0.0 && value >= bounds[i].max - room) ||
            (rhs[i] < 0.0 && value <= bounds[i].min + room)) {
          held[i] = 1;
          changed = true;
        }
      }
      if (!changed) break;
    }
    if (!solved) break;
    double step = 0.0;
    for (const double d : rhs) step = std::max(step, std::abs(d));
    const double shrink = step > 0.2 ? 0.2 / step : 1.0;  // at most 0.2 rad a step
    for (std::size_t i = 0; i < n; ++i)
      channels[dofs[i]] = from_radians(
          std::clamp(to_radians(saved[i], unit_) + shrink * rhs[i], bounds[i].min, bounds[i].max),
          unit_);
    const glm::dvec3 next = target - pinned();
    if (glm::length(next) < length) {
      error = next;
      lambda = std::max(lambda / 3.0, 1e-12 * scale2);
    } else {
      for (std::size_t i = 0; i < n; ++i) channels[dofs[i]] = saved[i];
      lambda *= 10.0;
      if (lambda > 1e6 * scale2) break;
    }
  }
}

glm::dvec3 LegIk::ankle_target_within_reach(const glm::dvec3& hip, const glm::dvec3& target,
                                            const FootHold& hold, glm::dquat& foot_goal,
                                            glm::dquat& foot_used) const {
  const glm::dvec3 ankle_target =
      target - foot_used * hold.point_in_foot - hold.ankle_from_tibia_tip;
  const double reach = soft_reach() - reach_margin_;
  const double lever = glm::length(hold.point_in_foot);
  if (glm::distance(ankle_target, hip) <= reach || lever <= 1e-12) return ankle_target;
  const glm::dvec3 d = hip - target;
  const double dl = glm::length(d);
  const glm::dvec3 wanted = glm::normalize(ankle_target + hold.ankle_from_tibia_tip - target);
  glm::dvec3 v = dl > 1e-12 ? d / dl : wanted;
  const double cos_beta =
      dl > 1e-12 ? (dl * dl + lever * lever - reach * reach) / (2.0 * lever * dl) : 1.0;
  if (cos_beta < 1.0 && cos_beta > -1.0) {
    // Rotate from the hip direction towards `wanted` by beta, in their common plane.
    glm::dvec3 side = wanted - glm::dot(wanted, v) * v;
    if (glm::length(side) > 1e-12) {
      side = glm::normalize(side);
      const double beta = std::acos(cos_beta);
      v = std::cos(beta) * v + std::sin(beta) * side;
    }
  }
  if (!(cos_beta > -1.0)) return ankle_target;  // also NaN: no turn
  const glm::dquat turn = rotation_between(wanted, glm::normalize(v));
  foot_goal = glm::normalize(turn * foot_goal);
  foot_used = glm::normalize(turn * foot_used);
  return target - foot_used * hold.point_in_foot - hold.ankle_from_tibia_tip;
}

void LegIk::place_leg(std::span<double> channels, std::span<const WorldPose> w,
                      const glm::dvec3& ankle_target, const glm::dvec3& hinge_before,
                      const Ranges& ranges, LegIkResult& result) const {
  const auto femur = static_cast<std::size_t>(leg_.femur);
  const glm::dvec3 hip = w[femur].origin;
  const glm::dquat parent = w[static_cast<std::size_t>(skeleton_->bone(femur).parent)].rotation;
  const glm::dquat femur_world = w[femur].rotation;

  std::vector<double> tibia_radians = read_radians(tibia_, channels);
  KneeHinge h = hinge(tibia_radians);
  h.range = ranges.tibia[0];
  const glm::dvec3 to_target = ankle_target - hip;
  const double distance = glm::length(to_target);
  const KneeSolution knee = solve_knee(h, distance, tibia_radians[0], softness_);
  result.softened = knee.softened;
  result.knee_limited = knee.limited;
  tibia_radians[0] = knee.angle;

  const glm::dvec3 leg_local = h.femur + angle_axis(knee.angle, h.hinge_axis) * h.tibia;
  const glm::dvec3 current = femur_world * leg_local;
  glm::dquat femur_new = femur_world;
  if (distance > 1e-12 && glm::length(current) > 1e-12) {
    const glm::dvec3 u = to_target / distance;
    femur_new = rotation_between(glm::normalize(current), u) * femur_world;
    // Twist about the hip-ankle line so the knee hinge axis points as it did before the
    // solve: unlike the knee's offset from that line it stays defined for a straight leg.
    const glm::dvec3 axis_now = femur_new * h.hinge_axis;
    const glm::dvec3 a = axis_now - glm::dot(axis_now, u) * u;
    const glm::dvec3 b = hinge_before - glm::dot(hinge_before, u) * u;
    if (glm::length(a) > 1e-6 && glm::length(b) > 1e-6) {
      const double twist = std::atan2(glm::dot(u, glm::cross(a, b)), glm::dot(a, b));
      femur_new = angle_axis(twist, u) * femur_new;
    }
  }
  std::vector<double> femur_radians = read_radians(femur_, channels);
  const DofFitResult femur_fit = fit_dof_angles(skeleton_->bone(femur).axis, femur_.axes,
                                                glm::normalize(glm::conjugate(parent) * femur_new),
                                                femur_radians, ranges.femur);
  result.femur_limited = femur_fit.limited;
  write_radians(femur_, femur_radians, channels);
  write_radians(tibia_, tibia_radians, channels);
}

void LegIk::fit_foot(std::span<double> channels, const glm::dquat& foot_goal,
                     const glm::dvec3& point_in_foot, const Ranges& ranges, LegIkResult& result) {
  const auto tibia = static_cast<std::size_t>(leg_.tibia);
  const auto foot = static_cast<std::size_t>(leg_.foot);
  std::span<const WorldPose> w = world(channels);
  std::vector<double> foot_radians = read_radians(foot_, channels);
  const DofFitResult foot_fit = fit_dof_angles(
      skeleton_->bone(foot).axis, foot_.axes,
      glm::normalize(glm::conjugate(w[tibia].rotation) * foot_goal), foot_radians, ranges.foot);
  result.foot_limited = foot_fit.limited;
  result.foot_rotation_residual = foot_fit.residual;
  write_radians(foot_, foot_radians, channels);
  w = world(channels);
  // Fewer than three foot dofs cannot always follow the goal, and what places the ankle is
  // where the pinned point's lever points: refit towards the achieved rotation swung so the
  // lever matches the goal's (twist about the lever is free).
  const double lever_length = glm::length(point_in_foot);
  for (int swing = 0; swing < 4 && lever_length > 1e-12; ++swing) {
    const glm::dvec3 achieved = glm::normalize(w[foot].rotation * point_in_foot);
    const glm::dvec3 wanted = glm::normalize(foot_goal * point_in_foot);
    if (glm::dot(achieved, wanted) > 1.0 - 1e-12) break;
    const glm::dquat swung = rotation_between(achieved, wanted) * w[foot].rotation;
    const DofFitResult refit = fit_dof_angles(
        skeleton_->bone(foot).axis, foot_.axes,
        glm::normalize(glm::conjugate(w[tibia].rotation) * swung), foot_radians, ranges.foot);
    result.foot_limited = refit.limited;
    write_radians(foot_, foot_radians, channels);
    w = world(channels);
  }
}

LegIkResult LegIk::solve_within(std::span<double> channels, ContactPoint point,
                                const glm::dvec3& target, const glm::dquat& foot_rotation,
                                const Ranges& ranges) {
  const auto femur = static_cast<std::size_t>(leg_.femur);
  const auto tibia = static_cast<std::size_t>(leg_.tibia);
  const auto foot = static_cast<std::size_t>(leg_.foot);
  const auto toes = static_cast<std::size_t>(leg_.toes);
  const auto pinned = [&](std::span<const WorldPose> pose) {
    return point == ContactPoint::ball ? pose[foot].tip : pose[toes].tip;
  };

  LegIkResult result;
  const std::vector<double> start(channels.begin(), channels.end());
  std::span<const WorldPose> w = world(channels);
  const glm::dvec3 point_world = pinned(w);
  const double start_error = glm::distance(point_world, target);
  const FootHold hold{glm::conjugate(w[foot].rotation) * (point_world - w[foot].origin),
                      w[foot].origin - w[tibia].tip};
  const glm::dvec3 hinge_before =
      w[femur].rotation * hinge(read_radians(tibia_, channels)).hinge_axis;
  glm::dquat foot_used = foot_rotation;
  glm::dquat foot_goal = foot_rotation;
  for (int pass = 0; pass < foot_iterations_; ++pass) {
    const glm::dvec3 ankle_target =
        ankle_target_within_reach(w[femur].origin, target, hold, foot_goal, foot_used);
    place_leg(channels, w, ankle_target, hinge_before, ranges, result);
    if (!foot_.axes.empty()) fit_foot(channels, foot_goal, hold.point_in_foot, ranges, result);
    w = world(channels);
    foot_used = w[foot].rotation;  // what the foot's dofs achieved, for the next pass
    if (glm::distance(pinned(w), target) < 1e-10 * leg_length_) break;
  }
  glm::dvec3 achieved = pinned(w);
  if (glm::distance(achieved, target) > 1e-10 * leg_length_) {
    // The leg/foot alternation did not converge (a foot with fewer than three dofs, or
    // limits): damped least squares on all leg dofs from here, the least change that helps.
    refine(channels, point, target, ranges);
    w = world(channels);
    achieved = pinned(w);
  }
  result.error = glm::distance(achieved, target);
  if (result.error > start_error) {
    // Limits or the foot's missing dofs made it worse than not moving: keep the start pose.
    std::copy(start.begin(), start.end(), channels.begin());
    result.error = start_error;
  }
  return result;
}

}  // namespace mocap::motion
