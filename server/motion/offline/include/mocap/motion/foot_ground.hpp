#pragma once
// How a motion's feet meet the floor, measured against the motion it was retargeted from.
//
// Three points per foot: the ankle (foot bone origin), the ball (foot bone tip) and the toe tip
// (toes bone tip). The floor is the lowest height any of the source's foot points reaches over
// the clip; the retarget keeps the ground plane where it is (docs/retargeting.md), so the
// target's floor is the same height. Per point this reports how far it goes below the floor,
// how far its swing clearance falls short of the source's at the same frame, how far it slides
// over the source's own plant windows, and how far it moves from the source at all (the figure
// that matters when nothing was rescaled). Y is up.

#include <array>
#include <cstddef>
#include <vector>

#include <glm/vec3.hpp>

#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/foot_contacts.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

enum class FootPoint { ankle, ball, toe };
inline constexpr std::array<FootPoint, 3> kFootPoints{FootPoint::ankle, FootPoint::ball,
                                                      FootPoint::toe};
const char* foot_point_name(FootPoint point) noexcept;

// World positions per foot ([0] left, [1] right), per point (kFootPoints order), per frame.
using FootPointTracks = std::array<std::array<std::vector<glm::dvec3>, 3>, 2>;

// Throws std::invalid_argument when the motion does not fit the skeleton.
FootPointTracks track_foot_points(const Skeleton& skeleton, const AmcMotion& motion,
                                  const std::array<LegBones, 2>& legs);

// Lowest Y of any tracked point of either foot over the clip.
double lowest_foot_point(const FootPointTracks& tracks);

struct GroundMeasureOptions {
  // Swing clearance asked of the target at a frame: the source's height of that point above
  // the floor at the same frame, up to this many target leg lengths (a 10 % leg cannot lift a
  // full-size foot as high as the source's knee-high kick; near the floor, where a foot trips,
  // it must clear as much as the source's).
  double clearance_band = 0.10;
};

struct FootPointGround {
  double penetration = 0.0;  // floor - lowest Y over the clip (> 0: below the floor)
  std::size_t penetration_frame = 0;
  double clearance_deficit = 0.0;  // largest (asked clearance - height) over swing frames
  std::size_t clearance_frame = 0;
  double plant_slide = 0.0;         // largest horizontal slide over the source's plant windows
  double source_plant_slide = 0.0;  // the source's own, same windows (source units)
  double deviation = 0.0;           // largest distance from the source point at the same frame
};

// One contact of the source (frames as in FootContact) seen on the target.
struct ContactGround {
  std::array<double, 3> slide{};         // per point, horizontal slide over the contact
  std::array<double, 3> source_slide{};  // the source's own
  std::array<double, 3> penetration{};   // per point, floor - lowest Y over the contact
  // The swing that follows the contact (up to the foot's next contact or the clip's end):
  // largest (asked clearance - height) of any point; 0 when the clearance is met.
  std::size_t swing_first = 0;
  std::size_t swing_last = 0;  // swing_last < swing_first: no swing follows
  double swing_clearance_deficit = 0.0;
};

struct GroundMeasure {
  double floor = 0.0;
  std::array<std::array<FootPointGround, 3>, 2> points;  // [foot][kFootPoints]
  std::vector<ContactGround> contacts;                   // one per contacts.contacts entry
  // Worst of every point of both feet.
  double penetration = 0.0;
  double clearance_deficit = 0.0;
  double plant_slide = 0.0;
  double source_plant_slide = 0.0;
  double deviation = 0.0;
};

// `source` and `target` tracked over the same frames; `contacts` detected on the source.
// Throws std::invalid_argument when the tracks differ in length.
GroundMeasure measure_ground(const FootPointTracks& source, const FootPointTracks& target,
                             const FootContactResult& contacts, double target_leg_length,
                             const GroundMeasureOptions& options = {});

}  // namespace mocap::motion
