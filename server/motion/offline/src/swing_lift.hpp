#pragma once
// The floor constraint of the retarget's swing frames (docs/retargeting.md, step 6): where a
// swing foot's ankle, ball or toe tip is lower than it is asked to be (never under the floor,
// and as high above it as the source's same point at the same frame, up to a band), the foot's
// own dofs pitch the toe up about the ankle and, what they cannot give, hip and knee raise the
// foot (LegIk::lift_point: the least change of those dofs, within their limits). The heights
// asked of each are smoothed over time, never below what a frame needs, so the motion gains
// no jump.

#include <array>
#include <cstddef>
#include <vector>

#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/two_bone_ik.hpp"

namespace mocap::motion::detail {

struct SwingLiftOptions {
  double floor = 0.0;           // Y of the floor
  double clearance_band = 0.0;  // asked clearance is the source's, up to this (length units)
  double window_frames = 6.0;   // half width of the need-preserving smoothing
  // Largest frame-to-frame change any channel may make (the source's, motion's angle unit;
  // 0: unchecked): where the lift would step further, its changes are smoothed.
  double max_step = 0.0;
};

struct SwingLiftReport {
  std::size_t lifted_frames = 0;
  double max_lift = 0.0;   // length units the ankle was asked to rise
  double max_pitch = 0.0;  // radians the toe lever turned at most
};

// One leg: `motion` (target channels, in place) at every frame where `planted[f] < 0`.
// `source_points` are the source's ankle, ball and toe tip of this foot per frame; `naive` the
// naive retarget (the IK widens limits to its values).
SwingLiftReport lift_swing_foot(LegIk& ik, AmcMotion& motion, const AmcMotion& naive,
                                const std::vector<int>& planted,
                                const std::array<std::vector<glm::dvec3>, 3>& source_points,
                                const SwingLiftOptions& options);

}  // namespace mocap::motion::detail
