#include "mocap/motion/foot_ground.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <glm/geometric.hpp>

#include "mocap/motion/pose.hpp"

namespace mocap::motion {

const char* foot_point_name(FootPoint point) noexcept {
  switch (point) {
    case FootPoint::ankle:
      return "ankle";
    case FootPoint::ball:
      return "ball";
    case FootPoint::toe:
      return "toe";
  }
  return "?";
}

FootPointTracks track_foot_points(const Skeleton& skeleton, const AmcMotion& motion,
                                  const std::array<LegBones, 2>& legs) {
  if (motion.channels_per_frame != skeleton.channel_count() ||
      motion.values.size() != motion.frame_count * motion.channels_per_frame)
    throw std::invalid_argument(
        "track_foot_points: motion has " + std::to_string(motion.channels_per_frame) +
        " channels per frame, skeleton " + std::to_string(skeleton.channel_count()));
  FootPointTracks tracks;
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    if (!DofsToLocalJob{&skeleton, motion.frame(f), motion.angle, local}.Run() ||
        !LocalToWorldJob{&skeleton, local, world}.Run())
      throw std::invalid_argument("track_foot_points: frame " + std::to_string(f) +
                                  " has non-finite channel values");
    for (std::size_t side = 0; side < 2; ++side) {
      const WorldPose& foot = world[static_cast<std::size_t>(legs[side].foot)];
      tracks[side][0].push_back(foot.origin);
      tracks[side][1].push_back(foot.tip);
      tracks[side][2].push_back(world[static_cast<std::size_t>(legs[side].toes)].tip);
    }
  }
  return tracks;
}

double lowest_foot_point(const FootPointTracks& tracks) {
  double lowest = INFINITY;
  for (const auto& foot : tracks)
    for (const auto& point : foot)
      for (const glm::dvec3& p : point) lowest = std::min(lowest, p.y);
  return lowest;
}

namespace {

// Which source contact (index) holds each foot at each frame, -1 in swing.
std::array<std::vector<int>, 2> planted_frames(const FootContactResult& contacts,
                                               std::size_t frames) {
  std::array<std::vector<int>, 2> planted{std::vector<int>(frames, -1),
                                          std::vector<int>(frames, -1)};
  for (std::size_t i = 0; i < contacts.contacts.size(); ++i) {
    const FootContact& c = contacts.contacts[i];
    for (std::size_t f = c.first_frame; f <= c.last_frame && f < frames; ++f)
      planted[static_cast<std::size_t>(c.foot)][f] = static_cast<int>(i);
  }
  return planted;
}

}  // namespace

GroundMeasure measure_ground(const FootPointTracks& source, const FootPointTracks& target,
                             const FootContactResult& contacts, double target_leg_length,
                             const GroundMeasureOptions& options) {
  const std::size_t frames = source[0][0].size();
  for (std::size_t side = 0; side < 2; ++side)
    for (std::size_t p = 0; p < 3; ++p)
      if (source[side][p].size() != frames || target[side][p].size() != frames)
        throw std::invalid_argument("measure_ground: source and target tracks differ in length");
  GroundMeasure out;
  out.floor = lowest_foot_point(source);
  const double band = options.clearance_band * target_leg_length;
  const std::array<std::vector<int>, 2> planted = planted_frames(contacts, frames);
  const auto deficit = [&](std::size_t side, std::size_t p, std::size_t f) {
    const double asked = std::min(source[side][p][f].y - out.floor, band);
    return asked - (target[side][p][f].y - out.floor);
  };
  for (std::size_t side = 0; side < 2; ++side)
    for (std::size_t p = 0; p < 3; ++p) {
      FootPointGround& figures = out.points[side][p];
      figures.penetration = -INFINITY;
      for (std::size_t f = 0; f < frames; ++f) {
        const double below = out.floor - target[side][p][f].y;
        if (below > figures.penetration) {
          figures.penetration = below;
          figures.penetration_frame = f;
        }
        figures.deviation =
            std::max(figures.deviation, glm::distance(source[side][p][f], target[side][p][f]));
        if (planted[side][f] < 0 && deficit(side, p, f) > figures.clearance_deficit) {
          figures.clearance_deficit = deficit(side, p, f);
          figures.clearance_frame = f;
        }
      }
      if (frames == 0) figures.penetration = 0.0;
    }
  for (const FootContact& c : contacts.contacts) {
    ContactGround& g = out.contacts.emplace_back();
    const auto side = static_cast<std::size_t>(c.foot);
    for (std::size_t p = 0; p < 3; ++p) {
      g.slide[p] = horizontal_slide(target[side][p], c.first_frame, c.last_frame);
      g.source_slide[p] = horizontal_slide(source[side][p], c.first_frame, c.last_frame);
      g.penetration[p] = -INFINITY;
      for (std::size_t f = c.first_frame; f <= c.last_frame && f < frames; ++f)
        g.penetration[p] = std::max(g.penetration[p], out.floor - target[side][p][f].y);
      FootPointGround& figures = out.points[side][p];
      figures.plant_slide = std::max(figures.plant_slide, g.slide[p]);
      figures.source_plant_slide = std::max(figures.source_plant_slide, g.source_slide[p]);
    }
    g.swing_first = c.last_frame + 1;
    g.swing_last = c.last_frame;
    for (std::size_t f = g.swing_first; f < frames && planted[side][f] < 0; ++f) {
      g.swing_last = f;
      for (std::size_t p = 0; p < 3; ++p)
        g.swing_clearance_deficit = std::max(g.swing_clearance_deficit, deficit(side, p, f));
    }
  }
  for (const auto& foot : out.points)
    for (const FootPointGround& figures : foot) {
      out.penetration = std::max(out.penetration, figures.penetration);
      out.clearance_deficit = std::max(out.clearance_deficit, figures.clearance_deficit);
      out.plant_slide = std::max(out.plant_slide, figures.plant_slide);
      out.source_plant_slide = std::max(out.source_plant_slide, figures.source_plant_slide);
      out.deviation = std::max(out.deviation, figures.deviation);
    }
  return out;
}

}  // namespace mocap::motion
