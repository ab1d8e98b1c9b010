#pragma once
// Which side of the body each bone is on and which bones are feet, from the SKELETON reply
// alone: bone names first (the CMU l*/r* convention and the Left/Right, L_/_L, .L spellings of
// BVH and DCC rigs), then the rest pose (a bone off the mid-line by more than 4 % of the
// height, +X being the character's left as in CMU data, which faces +Z with +Y up).

#include <vector>

#include <glm/glm.hpp>

#include "pose_source.hpp"

namespace mocap::viewer {

enum class BodySide { centre, left, right };

// Rest-pose world tips (root at the origin): tip = parent's tip + direction * length.
std::vector<glm::dvec3> rest_tips(const SkeletonInfo& skeleton);

// One side per bone. A bone whose name says nothing takes its parent's side when the parent
// has one, else the side of its rest-pose midpoint.
std::vector<BodySide> body_sides(const SkeletonInfo& skeleton);

// Side from the name only; centre when the name does not say (exposed for the tests).
BodySide side_from_name(const std::string& bone_name, bool& named);

// Bones whose tips are foot points (ankle, ball, toe tip): bones named foot/toe/ankle/heel and
// the parents of foot bones (their tip is the ankle). Without such names: leaf bones whose
// rest tip is in the lowest 10 % of the body. Sorted, no duplicates.
std::vector<int> foot_point_bones(const SkeletonInfo& skeleton);

}  // namespace mocap::viewer
