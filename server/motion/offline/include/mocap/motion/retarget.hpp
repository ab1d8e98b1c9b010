#pragma once
// Retargeting a motion onto a skeleton with different bone lengths, without foot skate.
//
// 1. The root's translation is scaled by the ratio k of rest hip heights (hip joint, i.e. the
//    femur's origin, above the lowest foot point at the zero pose), DST / SRC: horizontally
//    about the origin, vertically about the rest height (a source root at its rest height
//    above the ground maps to the target root at its own), so the hips bob k times as much.
//    Joint angles are copied. This "naive" retarget keeps the gait's proportions but the feet
//    slide wherever legs and root no longer agree.
// 2. Foot contacts are detected on the source (foot_contacts.hpp). Each contact pins its
//    anchor point at the mean of that point's naive positions over the plant.
// 3. Where a planted leg would have to stretch into its soft zone, the root moves (in any
//    direction, smoothed over a window: Lee & Shin's root adjustment) just enough: within
//    reach of the ankle while the heel is down, within reach + lever of the pin once it lifts
//    (the foot may turn about the pin), blended between. Where the foot's and femur's limits
//    then hold a planted foot short of its pin (step 4), steps 3-5 run again with the hip also
//    kept within reach of where that held foot puts the ankle (RetargetOptions::root_rounds).
// 4. Analytic two-bone IK (two_bone_ik.hpp) puts each planted foot on its pin at every contact
//    frame, keeping the foot's world orientation as far as its dofs allow.
// 5. The corrections (root height, femur/tibia/foot dofs) are spread over the clip with a
//    multilevel B-spline displacement map (displacement_map.hpp): no jump at contact ends.
// 6. Swing feet lower than the source's floor or its clearance at that frame are pitched
//    toe-up and raised (LegIk::lift_point), never stepping further in a frame than the source;
//    RetargetResult::ground measures every foot point against the source (foot_ground.hpp).
// See docs/retargeting.md.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/displacement_map.hpp"
#include "mocap/motion/foot_contacts.hpp"
#include "mocap/motion/foot_ground.hpp"
#include "mocap/motion/progress.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/two_bone_ik.hpp"

namespace mocap::motion {

// A copy of `skeleton` with both legs' femur and tibia lengths multiplied by the factors
// (e.g. 0.6 and 0.6, or 0.1 and 0.1). Throws std::invalid_argument like scale_bone_lengths, and
// like leg_bone_names when `legs` is not given and the skeleton's legs cannot be found.
AsfSkeleton scale_leg_lengths(const AsfSkeleton& skeleton, double femur_factor, double tibia_factor,
                              const std::optional<std::array<LegBoneNames, 2>>& legs = {});

// Length factors per body part for scale_body_lengths (1: the part keeps its lengths).
struct BodyScale {
  double legs = 1.0;   // femur and tibia of both legs (leg_bone_names)
  double arms = 1.0;   // humerus and radius of both arms (cmu_arm_bone_names)
  double spine = 1.0;  // lowerback to upperneck (cmu_spine_bone_names)
};

// The CMU bone names of the arm and spine parts: lhumerus, lradius, rhumerus, rradius; and
// lowerback, upperback, thorax, lowerneck, upperneck. Clavicles, wrists, hands and the head
// keep their lengths.
std::vector<std::string> cmu_arm_bone_names();
std::vector<std::string> cmu_spine_bone_names();

// Every bone a BodyScale changes, with its factor: the legs' femurs and tibias (`legs`, or
// leg_bone_names), the CMU arm and spine bones. A part at factor 1 lists nothing and need not
// exist in the skeleton; a part to scale whose bones are missing throws std::invalid_argument
// naming the part and the missing bones, a factor that is not finite and >= 0 naming the part.
std::vector<BoneLengthScale> body_scale_bones(
    const AsfSkeleton& skeleton, const BodyScale& scale,
    const std::optional<std::array<LegBoneNames, 2>>& legs = {});

// A copy of `skeleton` with the bones of body_scale_bones scaled (scale_bone_lengths): joint
// angles mean the same thing on it, so `retarget` copies them and corrects the legs only.
AsfSkeleton scale_body_lengths(const AsfSkeleton& skeleton, const BodyScale& scale,
                               const std::optional<std::array<LegBoneNames, 2>>& legs = {});

// Throws std::invalid_argument unless `dst` has exactly the bones of `src` (by name) with the
// same dof lists: the message lists missing bones, extra bones and dof mismatches.
void check_retarget_compatible(const AsfSkeleton& src, const AsfSkeleton& dst);

// Heights above the lowest foot/toes tip at the zero pose (all channels 0): of the root, and
// of the hip joints (femur origins, mean of both legs).
struct RestHeights {
  double root = 0.0;
  double hip = 0.0;
};
RestHeights rest_heights(const Skeleton& skeleton, const std::array<LegBones, 2>& legs);

// Step 1 alone: `motion` (on `src`) in `dst`'s channel layout with the root's world position
// mapped to (k x, k y + vertical_offset, k z), k = root_scale.
AmcMotion scale_root_motion(const AsfSkeleton& src, const AmcMotion& motion, const AsfSkeleton& dst,
                            double root_scale, double vertical_offset = 0.0);

struct RetargetOptions {
  // None: leg_bone_names(src) (the CMU names, or the legs found from the skeleton's shape).
  std::optional<std::array<LegBoneNames, 2>> legs;
  FootContactOptions contacts{};
  LegIkOptions ik{};
  double fps = 120.0;
  // Displacement map tolerances: angles in the motion's angle unit (the default 1e-4 degrees
  // moves a CMU ankle by ~0.01 mm), root height as a fraction of the DST leg length.
  double angle_tolerance = 1e-4;
  double root_tolerance = 1e-6;
  // Pins whose achieved error after the displacement map exceeds this (fraction of the DST
  // leg length) count as unreachable frames.
  double reach_tolerance = 1e-4;
  // Root adjustment: planted ankles are brought this fraction of the DST leg length inside the
  // soft zone by moving the root, smoothed over a Gaussian window of `root_window` seconds and
  // at most `max_root_shift` DST leg lengths; beyond it a planted foot turns about its pin
  // (the pin has priority over the foot's orientation).
  double reach_margin = 0.01;
  double root_window = 0.05;
  double max_root_shift = 1.0;
  // Heel lift (degrees the lever from the pinned point to the ankle pitched up since the
  // flattest frame of its contact): below `start` the root keeps the ankle, as the source
  // foot holds it, within reach; past `full` only the pin (the foot may turn about it);
  // smoothstep in between.
  double heel_lift_start = 2.0;
  double heel_lift_full = 10.0;
  // Each planted frame's IK starts from the previous frame's solution; a solve that would
  // still move a leg dof more than this (degrees) jumped to another branch (a leg folded back
  // at a 10 % toe-off) and gives way to the least-change solve (LegIkOptions::branch_jump).
  double branch_jump = 30.0;
  // ... and one that reaches the pin but moves a dof more than this gives way to the
  // least-change solve if that reaches it too (LegIkOptions::branch_step).
  double branch_step = 5.0;
  // Rounds of root adjustment and IK: after each, a planted frame whose IK missed its pin by
  // more than `miss_tolerance` DST leg lengths (the foot's or femur's limits held it short)
  // gives the next round's root adjustment a ball about where that foot, moved onto the pin,
  // puts the ankle (1: a single round, as before).
  int root_rounds = 8;
  double miss_tolerance = 1e-5;
  // Temporal smoothing of the IK corrections across each plant, before the displacement map:
  // up to this many Gauss-Seidel sweeps, each moving a planted frame's correction to the mean
  // of its planted neighbours' and projecting it back onto the pin by the least-change solve
  // (within the same limits); a frame keeps a smoothed correction only if its pin is still
  // met. Where a limit starts to bind (a foot reaching its rx limit at toe-off) this spreads
  // the hand-over to femur and knee over several frames instead of one (0: off).
  int ik_smoothing_sweeps = 60;
  // Unplanted gaps of the displacement map change fastest where the channel's own step is
  // furthest below the source's largest step (smooth_displacement's step weights), so the
  // fill does not add to a swing's fastest frames (false: uniform smoothstep, as before).
  bool headroom_fill = true;
  bool correct = true;  // false: stop after step 1 (naive), still measuring skate
  // The floor (step 6): swing feet pitched toe-up and raised where a foot point is lower than
  // asked (ground.clearance_band), the asked heights smoothed over +-`swing_window` seconds,
  // never stepping further in a frame than the source does. Off by default: at 100 % legs it
  // moves swing feet further from the source than the slide correction did (docs/retargeting.md,
  // "Floor").
  bool floor_constraint = false;
  // Pins at the source anchor's own height above the floor instead of the mean naive height.
  // Off by default: at 10 % legs the raised pins are out of reach within the ASF limits on the
  // CMU walks (docs/retargeting.md, "Limits").
  bool plants_on_floor = false;
  double swing_window = 0.05;
  GroundMeasureOptions ground{};  // what the floor constraint asks for, and how it is measured
};

struct ContactReport {
  FootContact contact;         // frames of the source motion
  double source_slide = 0.0;   // SRC units: the anchor's slide in the source
  double slide_before = 0.0;   // DST units: naive retarget
  double slide_after = 0.0;    // DST units: corrected
  double max_pin_error = 0.0;  // DST units: anchor distance from its pin after correction
  double max_ik_error = 0.0;   // DST units: the same right after IK (the best achievable)
  std::vector<std::size_t> unreachable_frames;  // pin error > reach_tolerance * leg length
};

struct LimitReport {
  std::string bone;        // femur, tibia (knee range or full reach) or foot
  std::size_t frames = 0;  // planted frames where a dof limit stopped the solve
  std::size_t first_frame = 0;
};

struct RetargetResult {
  AmcMotion motion;  // for DST
  double root_scale = 1.0;
  double source_hip_height = 0.0;
  double target_hip_height = 0.0;
  double source_leg_length = 0.0;
  double target_leg_length = 0.0;
  FootContactResult contacts;  // detected on the source
  std::vector<ContactReport> reports;
  double max_root_shift = 0.0;  // DST units: largest root adjustment (length of the offset)
  double max_root_drop = 0.0;   // DST units the root was lowered at most
  double max_root_raise = 0.0;  // DST units the root was raised at most
  // Largest |corrected - naive| over angle channels (motion's angle unit), where and which.
  double max_angle_change = 0.0;
  std::string max_angle_bone;
  Dof max_angle_dof = Dof::rx;
  std::size_t max_angle_frame = 0;
  // Largest frame-to-frame change over all angle channels: the source's and the result's.
  double source_max_step = 0.0;
  double result_max_step = 0.0;
  std::string max_step_bone;  // where the result's largest step is (frame: the later one)
  Dof max_step_dof = Dof::rx;
  std::size_t max_step_frame = 0;
  std::vector<LimitReport> limits;
  // Planted frames solved without the femur and foot limits (LegIkOptions::relax_limits) and
  // the most any of their dofs went outside the source-widened ASF limits (angle unit).
  std::size_t relaxed_frames = 0;
  double femur_limit_excess = 0.0;
  double foot_limit_excess = 0.0;
  std::vector<std::size_t> softened_frames;  // a planted knee entered its soft zone
  std::size_t displacement_levels = 0;       // most multilevel B-spline levels of any channel
  int rounds = 0;                            // root adjustment + IK rounds run
  // Every foot point of the result against the source's floor, swing clearance and plant
  // windows (foot_ground.hpp); contacts in the order of `reports`.
  GroundMeasure ground;
  // The floor constraint's swing frames: how many were solved, and the most a foot was asked
  // to rise by hip and knee (DST units) and how far its toe lever turned (motion's angle unit).
  std::size_t lifted_frames = 0;
  double max_swing_lift = 0.0;
  double max_swing_pitch = 0.0;
};

// Throws std::invalid_argument for incompatible skeletons (check_retarget_compatible), missing
// leg bones, degenerate legs (zero femur/tibia length or zero hip height), or a motion that does
// not fit `src`. `progress` hears of every correction round (pass): "retarget: solving planted
// frames" (one unit per frame and leg) and "retarget: smoothing corrections" (one per sweep and
// leg).
RetargetResult retarget(const AsfSkeleton& src, const AmcMotion& motion, const AsfSkeleton& dst,
                        const RetargetOptions& options = {}, const ProgressCallback& progress = {});

}  // namespace mocap::motion
