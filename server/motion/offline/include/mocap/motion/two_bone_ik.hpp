#pragma once
// Analytic two-bone IK for a femur/tibia leg whose knee is a hinge, expressed back as the AMC
// dof values of femur, tibia and foot.
//
// The knee angle follows in closed form from the hip-ankle distance (law of cosines about the
// hinge axis, which need not be perpendicular to the bones); the femur then swings the leg
// onto the target by the smallest rotation and twists about the hip-ankle line so the knee
// points where it pointed before (knee direction preserved). Near full extension the distance
// is softened (an exponential approach to the full reach) so the knee never snaps straight.
// Bone rotations are mapped back to each bone's own dof list (any order, 1-3 rotation dofs) by
// damped Gauss-Newton from the current values, so angles stay on the same branch frame to frame.

#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include <glm/ext/quaternion_double.hpp>
#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/foot_contacts.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

struct AngleRange {
  double min = -INFINITY;  // radians
  double max = INFINITY;
};

// Rotation of a bone's rotation dofs: axis * R_n(a_n) ... R_1(a_1) * axis^-1 (first listed
// first), axes[k] in {0, 1, 2}, angles in radians.
glm::dquat dof_rotation(const glm::dquat& axis, std::span<const int> axes,
                        std::span<const double> radians);

struct DofFitResult {
  double residual = 0.0;  // angle of the remaining rotation error, radians
  bool limited = false;   // a range stopped some dof
};

// Dof angles (radians; in: start, out: solution) whose dof_rotation is closest to `target`,
// each kept inside ranges[k] (ranges may be empty: unbounded).
DofFitResult fit_dof_angles(const glm::dquat& axis, std::span<const int> axes,
                            const glm::dquat& target, std::span<double> radians,
                            std::span<const AngleRange> ranges = {});

// Knee hinge in the femur frame: ankle - hip = femur + R(hinge_axis, angle) * tibia.
struct KneeHinge {
  glm::dvec3 femur{0.0};
  glm::dvec3 tibia{0.0};       // the tibia vector at hinge angle 0 (other tibia dofs applied)
  glm::dvec3 hinge_axis{0.0};  // unit
  AngleRange range;            // hinge angle limits

  double distance(double angle) const;  // |femur + R(angle) tibia|
  double max_reach() const;             // over all angles (limits ignored)
};

struct KneeSolution {
  double angle = 0.0;
  double distance = 0.0;  // achieved hip-ankle distance
  bool softened = false;  // the target was inside the soft zone near full extension
  bool limited = false;   // the hinge range or the reach stopped it
};

// Hinge angle giving hip-ankle distance `target_distance` (softened within `softness` of the
// full reach), on the same side of straight as `current_angle` and nearest to it.
KneeSolution solve_knee(const KneeHinge& hinge, double target_distance, double current_angle,
                        double softness);

// Softened distance: identity below max_reach - softness, then an exponential approach to
// max_reach (C1 at the join).
double soften_reach(double distance, double max_reach, double softness);

struct LegIkOptions {
  double softness = 0.02;  // soft zone near full extension, fraction of the leg length
  // A pin out of reach turns the foot about it until the ankle is this far (fraction of the
  // leg length) inside the soft reach. 0 lets a knee straighten fully: a recorded pose on
  // straight legs is then its own solution (loop transitions, without a soft zone).
  double reach_margin = 1e-3;
  int foot_iterations = 16;  // leg/foot passes: the foot's achievable orientation moves the ankle
  // Where the ASF limits of femur and foot keep the pin out of reach, solve again without
  // them (the knee keeps its range); LegIkResult says by how much they are exceeded. Off by
  // default: at 10 % legs it reaches toe-off pins only with feet and femurs turned far past
  // any human range (docs/retargeting.md).
  bool relax_limits = false;
  // A solve that moves any leg dof further than this (degrees) from its start is replaced by
  // damped least squares from the start alone (least change, even if it misses the pin); one
  // that misses the pin is replaced when that gets as close. Off (infinite) by default: a
  // lone solve may move far; retargeting sets it (RetargetOptions::branch_jump).
  double branch_jump = INFINITY;
  // A solve that reaches the pin but moves a leg dof further than this (degrees) gives way to
  // the least-change solve when that reaches it too, with the knee out of its soft zone.
  double branch_step = INFINITY;
};

struct LegIkResult {
  double error = 0.0;  // distance of the pinned point from its target after the solve
  bool softened = false;
  bool knee_limited = false;
  bool femur_limited = false;
  bool foot_limited = false;
  double foot_rotation_residual = 0.0;  // radians the foot's dofs could not follow
  bool relaxed = false;                 // solved without the femur and foot limits
  double femur_excess = 0.0;            // radians outside the (source-widened) ASF limits
  double foot_excess = 0.0;
};

// Solves one leg in place on a frame's channel values (AMC layout and angle unit).
class LegIk {
 public:
  // `asf` supplies the dof limits (in its angle unit); `skeleton` must be built from it.
  // Throws std::invalid_argument when the tibia has no rotation dof, the femur has none, or
  // femur or tibia has zero length (a degenerate leg).
  LegIk(const AsfSkeleton& asf, const Skeleton& skeleton, LegBones leg, AngleUnit channel_unit,
        const LegIkOptions& options = {});

  double leg_length() const noexcept { return leg_length_; }
  double max_reach() const noexcept { return hinge_reach_; }  // hip-ankle, at hinge angle 0 dofs
  double soft_reach() const noexcept { return hinge_reach_ - softness_; }
  const LegBones& bones() const noexcept { return leg_; }

  // Moves femur, tibia and foot rotation dofs so that `point` of the foot reaches `target`
  // and the foot's world rotation is as close to `foot_rotation` as its dofs allow. Limits
  // are the ASF's, widened to include the value in `source_channels` (never pushes a joint
  // further out of range than the source already was). Never produces non-finite values.
  LegIkResult solve(std::span<double> channels, std::span<const double> source_channels,
                    ContactPoint point, const glm::dvec3& target, const glm::dquat& foot_rotation);

  // Damped least squares alone from `channels` (the least change towards the target, within
  // the same limits as solve): where a continuous motion from this pose can get.
  LegIkResult solve_least_change(std::span<double> channels,
                                 std::span<const double> source_channels, ContactPoint point,
                                 const glm::dvec3& target);

  // The least change (damped least squares on height alone, active set at the same limits as
  // solve) of the foot's dofs (`foot`: the ankle stays) or of femur and tibia (`leg`: the foot
  // keeps its dofs) that brings `point`'s height (world Y) to `height`, up or down. Returns
  // the height still missing (negative: still above it).
  enum class LiftDofs { foot, leg };
  double lift_point(std::span<double> channels, std::span<const double> source_channels,
                    ContactPoint point, double height, LiftDofs dofs);

  // World pose of `channels` (buffers are the solver's own; valid until the next call).
  std::span<const WorldPose> world(std::span<const double> channels);

 private:
  struct BoneDofs {
    int bone = -1;
    std::vector<std::size_t> channels;  // channel index of each rotation dof
    std::vector<int> axes;              // 0, 1, 2
    std::vector<AngleRange> limits;     // radians, ASF limits (unbounded if none)
  };
  BoneDofs bone_dofs(const AsfSkeleton& asf, int bone) const;
  std::vector<double> read_radians(const BoneDofs& dofs, std::span<const double> channels) const;
  void write_radians(const BoneDofs& dofs, std::span<const double> radians,
                     std::span<double> channels) const;
  std::vector<AngleRange> widened(const BoneDofs& dofs, std::span<const double> source) const;
  KneeHinge hinge(std::span<const double> tibia_radians) const;
  struct Ranges {
    std::vector<AngleRange> femur, tibia, foot;
  };
  LegIkResult solve_within(std::span<double> channels, ContactPoint point, const glm::dvec3& target,
                           const glm::dquat& foot_rotation, const Ranges& ranges);
  // The steps of one pass of solve_within. The pinned point is held in the foot's frame
  // (`point_in_foot`, from the ankle); the ankle sits `ankle_from_tibia_tip` past the tibia.
  struct FootHold {
    glm::dvec3 point_in_foot{0.0};
    glm::dvec3 ankle_from_tibia_tip{0.0};
  };
  // Out of reach with the foot held as wanted: turns `foot_goal` and `foot_used` about the
  // pinned point (least rotation) until the ankle is within reach; returns the ankle target.
  glm::dvec3 ankle_target_within_reach(const glm::dvec3& hip, const glm::dvec3& target,
                                       const FootHold& hold, glm::dquat& foot_goal,
                                       glm::dquat& foot_used) const;
  // Knee angle for the hip-ankle distance, femur aimed at the ankle with the knee hinge axis
  // as `hinge_before`, both written to `channels` within the ranges.
  void place_leg(std::span<double> channels, std::span<const WorldPose> w,
                 const glm::dvec3& ankle_target, const glm::dvec3& hinge_before,
                 const Ranges& ranges, LegIkResult& result) const;
  // The foot's dofs towards `foot_goal`, then swung so the lever to the pinned point matches.
  void fit_foot(std::span<double> channels, const glm::dquat& foot_goal,
                const glm::dvec3& point_in_foot, const Ranges& ranges, LegIkResult& result);
  // Damped least squares on every femur, tibia and foot dof towards the pin.
  void refine(std::span<double> channels, ContactPoint point, const glm::dvec3& target,
              const Ranges& ranges);

  const Skeleton* skeleton_;
  LegBones leg_;
  AngleUnit unit_;
  double softness_;
  double reach_margin_;
  int foot_iterations_;
  bool relax_limits_;
  double branch_jump_;
  double branch_step_;
  double leg_length_ = 0.0;
  double hinge_reach_ = 0.0;
  BoneDofs femur_, tibia_, foot_;
  std::vector<LocalPose> local_;
  std::vector<WorldPose> world_;
};

}  // namespace mocap::motion
