#include "mocap/motion/foot_contacts.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "mocap/motion/pose.hpp"

namespace mocap::motion {

std::array<LegBoneNames, 2> cmu_leg_bone_names() {
  return {LegBoneNames{"lfemur", "ltibia", "lfoot", "ltoes"},
          LegBoneNames{"rfemur", "rtibia", "rfoot", "rtoes"}};
}

namespace {

// Rest-pose (zero channels) bone tips, in skeleton bone order.
std::vector<glm::dvec3> rest_tips(const Skeleton& skeleton) {
  const std::vector<double> zeros(skeleton.channel_count(), 0.0);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  DofsToLocalJob{.skeleton = &skeleton, .channels = zeros, .output = local}.Run();
  LocalToWorldJob{.skeleton = &skeleton, .input = local, .output = world}.Run();
  std::vector<glm::dvec3> tips;
  for (const WorldPose& pose : world) tips.push_back(pose.tip);
  return tips;
}

}  // namespace

std::array<LegBoneNames, 2> leg_bone_names(const AsfSkeleton& asf) {
  const std::array<LegBoneNames, 2> cmu = cmu_leg_bone_names();
  bool has_cmu = true;
  for (const LegBoneNames& leg : cmu)
    for (const std::string* name : {&leg.femur, &leg.tibia, &leg.foot, &leg.toes})
      has_cmu = has_cmu && asf.find_bone(*name) >= 0;
  if (has_cmu) return cmu;

  const Skeleton skeleton(asf);
  const std::vector<glm::dvec3> tips = rest_tips(skeleton);
  const std::vector<std::vector<int>> children = asf.children();
  struct Chain {
    std::array<int, 4> bones;  // femur, tibia, foot, toes
    glm::dvec3 toe_tip;
  };
  std::vector<Chain> chains;
  for (std::size_t leaf = 0; leaf < asf.bones.size(); ++leaf) {
    if (!children[leaf].empty()) continue;
    std::array<int, 4> bones{-1, -1, -1, static_cast<int>(leaf)};
    for (int i = 2; i >= 0 && bones[i + 1] > 0; --i)
      bones[i] = asf.bones[static_cast<std::size_t>(bones[i + 1])].parent;
    if (bones[0] > 0) chains.push_back({bones, tips[leaf]});
  }
  std::sort(chains.begin(), chains.end(),
            [](const Chain& a, const Chain& b) { return a.toe_tip.y < b.toe_tip.y; });
  // The lowest chain, and the lowest other one that shares none of its bones.
  const auto disjoint = [](const Chain& a, const Chain& b) {
    for (const int x : a.bones)
      if (std::find(b.bones.begin(), b.bones.end(), x) != b.bones.end()) return false;
    return true;
  };
  for (std::size_t second = 1; second < chains.size(); ++second) {
    if (!disjoint(chains[0], chains[second])) continue;
    const bool first_is_left = chains[0].toe_tip.x >= chains[second].toe_tip.x;
    const Chain& left = first_is_left ? chains[0] : chains[second];
    const Chain& right = first_is_left ? chains[second] : chains[0];
    const auto names = [&](const Chain& chain) {
      const auto name = [&](int b) { return asf.bones[static_cast<std::size_t>(b)].name; };
      return LegBoneNames{name(chain.bones[0]), name(chain.bones[1]), name(chain.bones[2]),
                          name(chain.bones[3])};
    };
    return {names(left), names(right)};
  }
  throw std::invalid_argument(
      "cannot find two legs: the skeleton has neither the CMU leg bones (lfemur, ltibia, lfoot, "
      "ltoes and the r* ones) nor two separate chains of four bones ending in a leaf");
}

std::array<LegBones, 2> find_leg_bones(const Skeleton& skeleton,
                                       const std::array<LegBoneNames, 2>& names) {
  std::array<LegBones, 2> legs;
  std::string missing;
  const auto find = [&](const std::string& name) {
    const int index = skeleton.find_bone(name);
    if (index < 0) missing += (missing.empty() ? "" : ", ") + name;
    return index;
  };
  for (std::size_t side = 0; side < 2; ++side) {
    legs[side] = {find(names[side].femur), find(names[side].tibia), find(names[side].foot),
                  find(names[side].toes)};
  }
  if (!missing.empty()) throw std::invalid_argument("skeleton lacks the leg bone(s): " + missing);
  for (std::size_t side = 0; side < 2; ++side) {
    const LegBones& leg = legs[side];
    const auto check_parent = [&](int child, int parent) {
      if (skeleton.bone(static_cast<std::size_t>(child)).parent != parent)
        throw std::invalid_argument(
            "leg bone '" + skeleton.bone_name(static_cast<std::size_t>(child)) +
            "' is not a child of '" + skeleton.bone_name(static_cast<std::size_t>(parent)) + "'");
    };
    check_parent(leg.tibia, leg.femur);
    check_parent(leg.foot, leg.tibia);
    check_parent(leg.toes, leg.foot);
  }
  return legs;
}

double mean_leg_length(const Skeleton& skeleton, const std::array<LegBones, 2>& legs) {
  double sum = 0.0;
  for (const LegBones& leg : legs)
    sum += glm::length(skeleton.bone(static_cast<std::size_t>(leg.femur)).offset) +
           glm::length(skeleton.bone(static_cast<std::size_t>(leg.tibia)).offset);
  return 0.5 * sum;
}

const char* contact_point_name(ContactPoint point) noexcept {
  return point == ContactPoint::ball ? "ball" : "toe";
}

std::array<FootTrack, 2> track_feet(const Skeleton& skeleton, const AmcMotion& motion,
                                    const std::array<LegBones, 2>& legs) {
  if (motion.channels_per_frame != skeleton.channel_count() ||
      motion.values.size() != motion.frame_count * motion.channels_per_frame)
    throw std::invalid_argument(
        "track_feet: motion has " + std::to_string(motion.channels_per_frame) +
        " channels per frame, skeleton " + std::to_string(skeleton.channel_count()));
  std::array<FootTrack, 2> tracks;
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    if (!DofsToLocalJob{&skeleton, motion.frame(f), motion.angle, local}.Run() ||
        !LocalToWorldJob{&skeleton, local, world}.Run())
      throw std::invalid_argument("track_feet: frame " + std::to_string(f) +
                                  " has non-finite channel values");
    for (std::size_t side = 0; side < 2; ++side) {
      tracks[side].ball.push_back(world[static_cast<std::size_t>(legs[side].foot)].tip);
      tracks[side].toe.push_back(world[static_cast<std::size_t>(legs[side].toes)].tip);
    }
  }
  return tracks;
}

double horizontal_slide(std::span<const glm::dvec3> points, std::size_t first_frame,
                        std::size_t last_frame) {
  double worst = 0.0;
  for (std::size_t a = first_frame; a <= last_frame && a < points.size(); ++a)
    for (std::size_t b = a + 1; b <= last_frame && b < points.size(); ++b)
      worst = std::max(worst, std::hypot(points[a].x - points[b].x, points[a].z - points[b].z));
  return worst;
}

namespace {

void check_option(double value, const char* name) {
  if (!std::isfinite(value) || value < 0.0)
    throw std::invalid_argument(std::string("foot contacts: ") + name +
                                " must be finite and >= 0, got " + std::to_string(value));
}

// Horizontal speed by central differences (one-sided at the ends), units per second.
std::vector<double> horizontal_speed(std::span<const glm::dvec3> points, double fps) {
  std::vector<double> speed(points.size(), 0.0);
  if (points.size() < 2) return speed;
  for (std::size_t f = 0; f < points.size(); ++f) {
    const std::size_t a = f == 0 ? 0 : f - 1;
    const std::size_t b = f + 1 == points.size() ? f : f + 1;
    speed[f] = std::hypot(points[b].x - points[a].x, points[b].z - points[a].z) * fps /
               static_cast<double>(b - a);
  }
  return speed;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(
      std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1) + 0.5);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace

FootContactResult detect_foot_contacts(const std::array<FootTrack, 2>& tracks, double fps,
                                       double leg_length, const FootContactOptions& options) {
  check_option(options.height_enter, "height_enter");
  check_option(options.height_exit, "height_exit");
  check_option(options.speed_enter, "speed_enter");
  check_option(options.speed_exit, "speed_exit");
  check_option(options.min_duration, "min_duration");
  check_option(options.ground_quantile, "ground_quantile");
  if (options.height_exit < options.height_enter || options.speed_exit < options.speed_enter)
    throw std::invalid_argument(
        "foot contacts: exit thresholds must not be tighter than enter thresholds");
  if (!std::isfinite(fps) || fps <= 0.0)
    throw std::invalid_argument("foot contacts: fps must be positive, got " + std::to_string(fps));
  if (!std::isfinite(leg_length) || leg_length <= 0.0)
    throw std::invalid_argument(
        "foot contacts: leg length must be positive (degenerate legs), got " +
        std::to_string(leg_length));
  const std::size_t frames = tracks[0].ball.size();
  for (const FootTrack& track : tracks)
    if (track.ball.size() != frames || track.toe.size() != frames)
      throw std::invalid_argument("foot contacts: feet tracked over different frame counts");

  FootContactResult result;
  result.leg_length = leg_length;
  if (options.use_ground_height) {
    if (!std::isfinite(options.ground_height))
      throw std::invalid_argument("foot contacts: ground height must be finite");
    result.ground_height = options.ground_height;
  } else {
    double ground = INFINITY;
    for (const FootTrack& track : tracks) {
      std::vector<double> lows(frames);
      for (std::size_t f = 0; f < frames; ++f) lows[f] = std::min(track.ball[f].y, track.toe[f].y);
      if (frames > 0) ground = std::min(ground, quantile(std::move(lows), options.ground_quantile));
    }
    result.ground_height = std::isfinite(ground) ? ground : 0.0;
  }

  const double h_enter = result.ground_height + options.height_enter * leg_length;
  const double h_exit = result.ground_height + options.height_exit * leg_length;
  const double v_enter = options.speed_enter * leg_length;
  const double v_exit = options.speed_exit * leg_length;
  const auto min_frames =
      static_cast<std::size_t>(std::max(1.0, std::ceil(options.min_duration * fps)));

  for (int foot = 0; foot < 2; ++foot) {
    const FootTrack& track = tracks[static_cast<std::size_t>(foot)];
    const std::vector<double> ball_speed = horizontal_speed(track.ball, fps);
    const std::vector<double> toe_speed = horizontal_speed(track.toe, fps);
    const auto holds = [&](std::size_t f, double h, double v) {
      return (track.ball[f].y < h && ball_speed[f] < v) || (track.toe[f].y < h && toe_speed[f] < v);
    };
    bool planted = false;
    std::size_t start = 0;
    const auto close = [&](std::size_t last) {
      if (last + 1 - start < min_frames) return;
      FootContact contact{foot, start, last, ContactPoint::ball};
      if (horizontal_slide(track.toe, start, last) < horizontal_slide(track.ball, start, last))
        contact.anchor = ContactPoint::toe;
      result.contacts.push_back(contact);
    };
    for (std::size_t f = 0; f < frames; ++f) {
      if (!planted && holds(f, h_enter, v_enter)) {
        planted = true;
        start = f;
      } else if (planted && !holds(f, h_exit, v_exit)) {
        planted = false;
        close(f - 1);
      }
    }
    if (planted) close(frames - 1);
  }
  return result;
}

}  // namespace mocap::motion
