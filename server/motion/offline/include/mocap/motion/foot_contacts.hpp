#pragma once
// Foot contacts of a motion: frame ranges during which a foot is planted on the ground.
//
// A foot is tracked by two points, the tip of its foot bone (the ball of the foot) and the tip
// of its toes bone. A frame is a contact frame when either point is near the ground and slow
// horizontally; thresholds are fractions of the leg length (femur + tibia), so the same
// options work for any skeleton size. Hysteresis: a contact starts only under the tighter
// `enter` thresholds and ends only when both points exceed the looser `exit` ones, so noise
// near a threshold does not chop a plant into pieces. Y is up (as in CMU and HDM05 data).

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

// Bone names of one leg, hip to toes.
struct LegBoneNames {
  std::string femur;
  std::string tibia;
  std::string foot;
  std::string toes;
};

// CMU names: [0] = left (lfemur, ltibia, lfoot, ltoes), [1] = right.
std::array<LegBoneNames, 2> cmu_leg_bone_names();

// The legs of `skeleton`: the CMU names when it has them all; otherwise (a BVH file names its
// joints as it likes: LeftUpLeg, LeftHip, ...) found from its shape: the two chains of four
// bones, each the parent of the next and ending in a leaf, whose leaf tips are lowest (y) at the
// zero pose; the one further along +x is the left (the CMU and BVH convention). Throws
// std::invalid_argument when no two such chains exist.
std::array<LegBoneNames, 2> leg_bone_names(const AsfSkeleton& skeleton);

// Bone indices of one leg in a Skeleton.
struct LegBones {
  int femur = -1;
  int tibia = -1;
  int foot = -1;
  int toes = -1;
};

// Throws std::invalid_argument listing every missing bone, and when the chain is not
// femur -> tibia -> foot -> toes (each the parent of the next).
std::array<LegBones, 2> find_leg_bones(const Skeleton& skeleton,
                                       const std::array<LegBoneNames, 2>& names);

// Sum of femur and tibia lengths of both legs divided by two (ASF length units).
double mean_leg_length(const Skeleton& skeleton, const std::array<LegBones, 2>& legs);

// Which point of the foot a contact pins.
enum class ContactPoint { ball, toe };  // foot bone tip, toes bone tip
const char* contact_point_name(ContactPoint point) noexcept;

// World positions of both tracked points of one foot, one per frame.
struct FootTrack {
  std::vector<glm::dvec3> ball;
  std::vector<glm::dvec3> toe;
};

// Every frame of `motion` evaluated on `skeleton`: tracks of [0] left and [1] right foot.
// Throws std::invalid_argument when the motion does not fit the skeleton.
std::array<FootTrack, 2> track_feet(const Skeleton& skeleton, const AmcMotion& motion,
                                    const std::array<LegBones, 2>& legs);

struct FootContactOptions {
  // Heights above the ground and horizontal speeds, as fractions of the leg length (per
  // second for speeds). CMU legs are ~0.85 m: enter at ~4 cm and ~0.26 m/s.
  double height_enter = 0.05;
  double height_exit = 0.08;
  double speed_enter = 0.30;
  double speed_exit = 0.55;
  double min_duration = 0.04;  // seconds; shorter contacts are dropped
  // Ground height: this quantile of each frame's lower foot point over the clip (robust to a
  // few low outliers). Ignored when ground_height is given.
  double ground_quantile = 0.02;
  bool use_ground_height = false;
  double ground_height = 0.0;
};

struct FootContact {
  int foot = 0;                              // 0 = left, 1 = right
  std::size_t first_frame = 0;               // inclusive
  std::size_t last_frame = 0;                // inclusive
  ContactPoint anchor = ContactPoint::ball;  // the point that slid least in the source
  std::size_t frame_count() const noexcept { return last_frame - first_frame + 1; }
};

struct FootContactResult {
  double ground_height = 0.0;  // Y of the ground used
  double leg_length = 0.0;
  std::vector<FootContact> contacts;  // ordered by foot, then first frame
};

// Throws std::invalid_argument for bad options (non-finite, negative, exit tighter than enter),
// fps not positive, leg_length not positive, or tracks of different lengths.
FootContactResult detect_foot_contacts(const std::array<FootTrack, 2>& tracks, double fps,
                                       double leg_length, const FootContactOptions& options = {});

// Largest horizontal (XZ) distance between any two of points[first_frame..last_frame]: how far
// a point slid while it should have stayed put.
double horizontal_slide(std::span<const glm::dvec3> points, std::size_t first_frame,
                        std::size_t last_frame);

}  // namespace mocap::motion
