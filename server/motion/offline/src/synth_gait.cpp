// Procedural gaits of make_synthetic_motion() (see synth.hpp).
//
// The gait is phase driven: every joint angle is a short sum of harmonics of the stride phase,
// plus smooth stance windows for the ankles. The root path is not a harmonic guess: a planar
// (sagittal) model of each leg gives the foot contact point relative to the hip; the root is
// kept at the height that puts the lowest stance contact on the ground (y = 0) and, for walk,
// moved so that the stance foot stays where it touched down. With both feet off the ground (run),
// the root follows a gravity parabola from take-off to landing.

#include "mocap/motion/synth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace mocap::motion {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Gravity in ASF length units per s^2 (1 unit = 1/0.45 inch = 0.05644 m).
constexpr double kGravityUnits = 9.81 / (0.0254 / 0.45);

// Gait model

struct GaitParams {
  double stride_seconds;
  double stance_fraction;  // of one leg's cycle spent on the ground
  // Hip flexion (leg forward, degrees) = mean + amp * cos(2 pi (phase - shift)).
  double hip_mean, hip_amp, hip_shift;
  // Knee flexion = c0 + sum over k = 1..3 of a_k cos(2 pi k phase) + b_k sin(2 pi k phase),
  // as {c0, a1, b1, a2, b2, a3, b3}: a least-squares fit to key poses of the gait (loading
  // flexion after contact, near-straight at push-off, peak flexion in mid swing).
  std::array<double, 7> knee_fourier;
  double push_off;      // ankle plantar flexion at toe-off, degrees
  double swing_dorsi;   // ankle dorsiflexion in swing, degrees
  double trunk_lean;    // forward lean of the spine, degrees
  double pelvis_twist;  // pelvis yaw amplitude, degrees
  double pelvis_list;   // pelvis roll amplitude, degrees
  double lateral_sway;  // root side-to-side amplitude, ASF units
  double arm_down;      // humerus abduction from the T pose down to the side, degrees
  double arm_swing;     // humerus forward/back amplitude, degrees
  double elbow_mean, elbow_amp;
};

GaitParams gait_params(SynthKind kind) {
  // The gaits side by side, one row per parameter.
  struct Row {
    double GaitParams::*field;
    double walk, run;
  };
  static constexpr Row kRows[] = {
      {&GaitParams::stride_seconds, 1.10, 0.72},
      {&GaitParams::stance_fraction, 0.62, 0.38},
      {&GaitParams::hip_mean, 8, 8},
      {&GaitParams::hip_amp, 20, 27},
      {&GaitParams::hip_shift, 0.04, 0.02},
      {&GaitParams::push_off, 18, 25},
      {&GaitParams::swing_dorsi, 6, 10},
      {&GaitParams::trunk_lean, 2, 7},
      {&GaitParams::pelvis_twist, 5, 8},
      {&GaitParams::pelvis_list, 3, 4},
      {&GaitParams::lateral_sway, 0.5, 0.35},
      {&GaitParams::arm_down, 70, 72},
      {&GaitParams::arm_swing, 18, 30},
      {&GaitParams::elbow_mean, 18, 85},
      {&GaitParams::elbow_amp, 6, 10},
  };
  static constexpr std::array<double, 7> kWalkKnee{22.957, -6.099, -20.425, -10.848,
                                                   9.911,  -1.048, 3.389};
  static constexpr std::array<double, 7> kRunKnee{52.329, -17.578, -28.925, -8.467,
                                                  19.255, -3.845,  -4.704};
  const bool walk = kind == SynthKind::walk;
  GaitParams gait{};
  for (const Row& row : kRows) gait.*row.field = walk ? row.walk : row.run;
  gait.knee_fourier = walk ? kWalkKnee : kRunKnee;
  return gait;
}

double wrap01(double x) { return x - std::floor(x); }

double smoothstep(double edge0, double edge1, double x) {
  const double t = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// 1 in mid stance, easing in after heel strike and out before toe-off.
double stance_window(const GaitParams& gait, double phase) {
  const double s = gait.stance_fraction;
  return smoothstep(0.0, 0.08, phase) * (1.0 - smoothstep(s - 0.18, s - 0.02, phase));
}

// Periodic bump of unit height centred on `centre` (phase units), width ~`width`.
double bump(double phase, double centre, double width) {
  const double d = wrap01(phase - centre + 0.5) - 0.5;
  return std::exp(-0.5 * (d / width) * (d / width));
}

// Sagittal joint angles of one leg, as ASF rx values (degrees). Positive rx swings a
// downward-pointing segment backwards (-Z), so hip flexion is negative rx.
struct LegAngles {
  double femur_rx, tibia_rx, foot_rx, toes_rx;
};

LegAngles leg_angles(const GaitParams& gait, double phase, double root_rx) {
  LegAngles leg{};
  const double hip_flexion =
      gait.hip_mean + gait.hip_amp * std::cos(kTwoPi * (phase - gait.hip_shift));
  double knee_flexion = gait.knee_fourier[0];
  for (std::size_t k = 1; k <= 3; ++k) {
    const double angle = kTwoPi * static_cast<double>(k) * phase;
    knee_flexion +=
        gait.knee_fourier[2 * k - 1] * std::cos(angle) + gait.knee_fourier[2 * k] * std::sin(angle);
  }
  leg.femur_rx = -hip_flexion;
  leg.tibia_rx = knee_flexion;
  // Keep the foot flat in stance by cancelling the shank's pitch, then push off and lift the
  // toes in swing for clearance.
  const double shank_pitch = root_rx + leg.femur_rx + leg.tibia_rx;
  const double push = gait.push_off * bump(phase, gait.stance_fraction, 0.05);
  // 1 in swing, 0 in stance, with short ramps at heel strike and toe-off.
  const double swing =
      1.0 - smoothstep(0.0, 0.06, phase) *
                (1.0 - smoothstep(gait.stance_fraction, gait.stance_fraction + 0.06, phase));
  leg.foot_rx = -shank_pitch * stance_window(gait, phase) + push - gait.swing_dorsi * swing;
  leg.toes_rx = -push;
  return leg;
}

// (y, z) rotation about X by `degrees`, matching ASF Rx.
glm::dvec2 rotate_x(glm::dvec2 yz, double degrees) {
  const double a = degrees * kPi / 180.0;
  return {yz.x * std::cos(a) - yz.y * std::sin(a), yz.x * std::sin(a) + yz.y * std::cos(a)};
}

struct LegGeometry {
  glm::dvec2 hip_offset{0.0, 0.0};  // (y, z) of the hip joint relative to the root
  glm::dvec2 femur{0.0, -7.4}, tibia{0.0, -7.2}, foot{-0.95, 1.87}, toes{0.0, 1.05};
};

glm::dvec2 segment_yz(const AsfSkeleton& skeleton, std::string_view name, glm::dvec2 fallback) {
  const int b = skeleton.find_bone(name);
  if (b < 0) return fallback;
  const AsfBone& bone = skeleton.bones[static_cast<std::size_t>(b)];
  return glm::dvec2{bone.direction.y, bone.direction.z} * bone.length;
}

LegGeometry leg_geometry(const AsfSkeleton& skeleton) {
  LegGeometry g;
  g.hip_offset = segment_yz(skeleton, "lhipjoint", {-1.82, 0.6});
  g.femur = segment_yz(skeleton, "lfemur", g.femur);
  g.tibia = segment_yz(skeleton, "ltibia", g.tibia);
  g.foot = segment_yz(skeleton, "lfoot", g.foot);
  g.toes = segment_yz(skeleton, "ltoes", g.toes);
  return g;
}

// Points of a leg that can touch the ground, relative to the root, as (y, z): heel (under
// the ankle), ball (end of the foot) and toe tip.
std::array<glm::dvec2, 3> foot_points(const LegGeometry& g, const LegAngles& leg, double root_rx) {
  double pitch = root_rx + leg.femur_rx;
  const glm::dvec2 knee = g.hip_offset + rotate_x(g.femur, pitch);
  pitch += leg.tibia_rx;
  const glm::dvec2 ankle = knee + rotate_x(g.tibia, pitch);
  pitch += leg.foot_rx;
  const glm::dvec2 ball = ankle + rotate_x(g.foot, pitch);
  pitch += leg.toes_rx;
  const glm::dvec2 toe = ball + rotate_x(g.toes, pitch);
  constexpr double kHeelBelowAnkle = 0.5;
  return {ankle - glm::dvec2{kHeelBelowAnkle, 0.0}, ball, toe};
}

// Soft-minimum weights over the foot points: the contact rolls smoothly from heel to toe.
std::array<double, 3> contact_weights(const std::array<glm::dvec2, 3>& points) {
  double lowest = points[0].x;
  for (const auto& p : points) lowest = std::min(lowest, p.x);
  constexpr double kSoftness = 0.15;
  std::array<double, 3> weights{};
  double sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    weights[i] = std::exp(-(points[i].x - lowest) / kSoftness);
    sum += weights[i];
  }
  for (double& w : weights) w /= sum;
  return weights;
}

double lowest_point(const std::array<glm::dvec2, 3>& points) {
  return std::min({points[0].x, points[1].x, points[2].x});
}

struct FramePose {
  glm::dvec3 root_translation{0.0};
  glm::dvec3 root_rotation{0.0};
  // Per bone name: rx, ry, rz.
  std::vector<std::pair<std::string, glm::dvec3>> rotations;
  void set(const std::string& name, glm::dvec3 r) { rotations.emplace_back(name, r); }
};

double root_pitch(const GaitParams& gait, double left_phase) {
  return 0.5 * gait.trunk_lean + 1.0 * std::cos(2.0 * kTwoPi * left_phase);
}

// Joint rotations at one instant (root translation is filled in by the caller).
FramePose gait_pose(const GaitParams& gait, double time) {
  FramePose pose;
  const double phase_l = wrap01(time / gait.stride_seconds);
  const double phase_r = wrap01(phase_l + 0.5);
  const double c_l = std::cos(kTwoPi * phase_l);
  const double s_l = std::sin(kTwoPi * phase_l);
  const double pitch = root_pitch(gait, phase_l);
  // Left leg forward at phase 0 brings the left pelvis forward: negative yaw.
  const double twist = -gait.pelvis_twist * c_l;
  const double list = gait.pelvis_list * std::sin(2.0 * kTwoPi * phase_l);
  pose.root_rotation = {pitch, twist, list};

  for (const auto& [side, phase] : {std::pair{'l', phase_l}, std::pair{'r', phase_r}}) {
    const LegAngles leg = leg_angles(gait, phase, pitch);
    const double mirror = side == 'l' ? 1.0 : -1.0;
    const std::string p(1, side);
    pose.set(p + "femur", {leg.femur_rx, 0.0, -0.5 * mirror * list});
    pose.set(p + "tibia", {leg.tibia_rx, 0.0, 0.0});
    pose.set(p + "foot", {leg.foot_rx, 0.0, 0.0});
    pose.set(p + "toes", {leg.toes_rx, 0.0, 0.0});
  }

  // Spine leans forward and counter-rotates the shoulders against the pelvis; the neck and
  // head undo the rest so the gaze stays level and forward.
  const double lean = gait.trunk_lean - pitch;
  pose.set("lowerback", {0.5 * lean, -0.3 * twist, -0.6 * list});
  pose.set("upperback", {0.3 * lean, -0.5 * twist, -0.3 * list});
  pose.set("thorax", {0.2 * lean, -0.6 * twist, -0.1 * list});
  const double trunk_twist = twist * (1.0 - 0.3 - 0.5 - 0.6);
  pose.set("lowerneck", {-0.4 * gait.trunk_lean, -0.5 * trunk_twist, 0.0});
  pose.set("upperneck", {-0.3 * gait.trunk_lean, -0.5 * trunk_twist, 0.0});
  pose.set("head", {-0.3 * gait.trunk_lean - 0.5 * pitch, 0.0, 0.0});

  // Arms swing against the legs on the same side.
  const double swing_l = -gait.arm_swing * c_l;  // left arm forward when the right leg is
  const double swing_r = gait.arm_swing * c_l;
  const double elbow_l = gait.elbow_mean + gait.elbow_amp * std::cos(kTwoPi * phase_r);
  const double elbow_r = gait.elbow_mean + gait.elbow_amp * std::cos(kTwoPi * phase_l);
  const double shrug = 2.0 * std::cos(2.0 * kTwoPi * phase_l);
  pose.set("lclavicle", {0.0, 0.0, shrug});
  pose.set("rclavicle", {0.0, 0.0, -shrug});
  pose.set("lhumerus", {0.0, -swing_l, -gait.arm_down});
  pose.set("rhumerus", {0.0, swing_r, gait.arm_down});
  pose.set("lradius", {0.0, -elbow_l, 0.0});
  pose.set("rradius", {0.0, elbow_r, 0.0});
  pose.set("lwrist", {10.0 * s_l, 0.0, 0.0});
  pose.set("rwrist", {-10.0 * s_l, 0.0, 0.0});
  pose.set("lhand", {0.0, -8.0, 0.0});
  pose.set("rhand", {0.0, 8.0, 0.0});
  pose.set("lfingers", {0.0, -20.0, 0.0});
  pose.set("rfingers", {0.0, 20.0, 0.0});
  pose.set("lthumb", {10.0, 0.0, 0.0});
  pose.set("rthumb", {10.0, 0.0, 0.0});
  return pose;
}

// Root height that puts the stance contact on the ground, for one leg at `phase`.
double stance_height(const GaitParams& gait, const LegGeometry& g, double leg_phase,
                     double left_phase) {
  const double pitch = root_pitch(gait, left_phase);
  return -lowest_point(foot_points(g, leg_angles(gait, leg_phase, pitch), pitch));
}

// Root height and the legs on the ground at `time`.
struct Support {
  double root_height;
  std::array<bool, 2> on_ground;  // left, right
};

Support support_at(const GaitParams& gait, const LegGeometry& g, double time) {
  const double phase_l = wrap01(time / gait.stride_seconds);
  const std::array<double, 2> phases{phase_l, wrap01(phase_l + 0.5)};
  Support support{0.0, {phases[0] < gait.stance_fraction, phases[1] < gait.stance_fraction}};
  if (support.on_ground[0] || support.on_ground[1]) {
    double height = -1e300;
    for (int leg = 0; leg < 2; ++leg)
      if (support.on_ground[static_cast<std::size_t>(leg)])
        height = std::max(height,
                          stance_height(gait, g, phases[static_cast<std::size_t>(leg)], phase_l));
    support.root_height = height;
    return support;
  }
  // Flight: the leg whose stance ended most recently took off; the other one lands next.
  const std::size_t took_off =
      (phases[0] - gait.stance_fraction) < (phases[1] - gait.stance_fraction) ? 0 : 1;
  const std::size_t lands = 1 - took_off;
  const double since = (phases[took_off] - gait.stance_fraction) * gait.stride_seconds;
  const double until = (1.0 - phases[lands]) * gait.stride_seconds;
  const double duration = since + until;
  const double take_off_time = time - since;
  const double landing_time = time + until;
  const auto height_at = [&](double t, double leg_phase) {
    return stance_height(gait, g, leg_phase, wrap01(t / gait.stride_seconds));
  };
  const double y0 = height_at(take_off_time, gait.stance_fraction);
  const double y1 = height_at(landing_time, 0.0);
  support.root_height = y0 + (y1 - y0) * since / duration + 0.5 * kGravityUnits * since * until;
  return support;
}

// The value a `dof` channel takes from a bone's rotation (rx ry rz) and translation (tx ty tz);
// a length channel (l) stays 0.
double channel_value(Dof dof, const glm::dvec3& rotation, const glm::dvec3& translation) {
  static_assert(static_cast<int>(Dof::rx) == 0 && static_cast<int>(Dof::tx) == 3 &&
                static_cast<int>(Dof::l) == 6);
  const int index = static_cast<int>(dof);
  if (index < 3) return rotation[index];
  if (index < 6) return translation[index - 3];
  return 0.0;
}

}  // namespace

const char* synth_kind_name(SynthKind kind) noexcept {
  return kind == SynthKind::walk ? "walk" : "run";
}

std::optional<SynthKind> synth_kind_from_name(std::string_view name) noexcept {
  if (name == "run") return SynthKind::run;
  if (name == "walk") return SynthKind::walk;
  return std::nullopt;
}

double synth_stride_seconds(SynthKind kind) noexcept { return gait_params(kind).stride_seconds; }

AmcMotion make_synthetic_motion(const AsfSkeleton& skeleton, SynthKind kind, double seconds,
                                double fps) {
  if (!std::isfinite(seconds) || seconds <= 0.0)
    throw std::invalid_argument("synthetic motion: seconds must be positive, got " +
                                std::to_string(seconds));
  if (!std::isfinite(fps) || fps <= 0.0)
    throw std::invalid_argument("synthetic motion: fps must be positive, got " +
                                std::to_string(fps));
  const double frames_real = std::round(seconds * fps);
  if (frames_real > 1e7)
    throw std::invalid_argument("synthetic motion: too many frames (" +
                                std::to_string(frames_real) + ")");

  const GaitParams gait = gait_params(kind);
  const LegGeometry geometry = leg_geometry(skeleton);

  AmcMotion motion;
  motion.header_comment = std::string("synthetic ") + synth_kind_name(kind) +
                          " generated by mocapd (make_synthetic_motion), " +
                          std::to_string(static_cast<int>(fps)) + " fps";
  motion.fully_specified = true;
  motion.angle = AngleUnit::degrees;
  motion.first_frame_label = 1;
  motion.frame_count = std::max<std::size_t>(1, static_cast<std::size_t>(frames_real));
  motion.channel_offset.resize(skeleton.bones.size());
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    motion.channel_offset[b] = motion.channels_per_frame;
    motion.channels_per_frame += skeleton.bones[b].dofs.size();
    if (!skeleton.bones[b].dofs.empty()) motion.file_bone_order.push_back(static_cast<int>(b));
  }
  motion.values.assign(motion.frame_count * motion.channels_per_frame, 0.0);

  // Root forward travel. Walk: move the root by what the ground contact of each stance foot
  // moved relative to it (the same material points, weighted as at the earlier time), so
  // planted feet stay put. Run: the short, hard stance makes that jerky, so the root keeps the
  // average stance speed throughout (a few cm of slip, smooth speed through flight).
  const auto leg_points = [&](double time, int leg) {
    const double phase_l = wrap01(time / gait.stride_seconds);
    const double phase = leg == 0 ? phase_l : wrap01(phase_l + 0.5);
    const double pitch = root_pitch(gait, phase_l);
    return foot_points(geometry, leg_angles(gait, phase, pitch), pitch);
  };
  const auto contact_travel = [&](double from, double to, int leg) {
    const auto before = leg_points(from, leg);
    const auto after = leg_points(to, leg);
    const auto weights = contact_weights(before);
    double travel = 0.0;
    for (std::size_t i = 0; i < weights.size(); ++i)
      travel += weights[i] * (before[i].y - after[i].y);
    return travel;
  };
  const double stance_seconds = gait.stance_fraction * gait.stride_seconds;
  const double mean_speed = [&] {
    constexpr int kSteps = 400;
    double travel = 0.0;
    for (int i = 0; i < kSteps; ++i)
      travel += contact_travel(stance_seconds * i / kSteps, stance_seconds * (i + 1) / kSteps, 0);
    return travel / stance_seconds;
  }();

  double forward = 0.0;
  for (std::size_t f = 0; f < motion.frame_count; ++f) {
    const double time = static_cast<double>(f) / fps;
    if (f > 0) {
      const double previous = static_cast<double>(f - 1) / fps;
      const Support support = support_at(gait, geometry, previous);
      double step = 0.0;
      int planted = 0;
      for (int leg = 0; leg < 2; ++leg) {
        if (!support.on_ground[static_cast<std::size_t>(leg)]) continue;
        step += contact_travel(previous, time, leg);
        ++planted;
      }
      const bool track_stance = planted > 0 && kind == SynthKind::walk;
      forward += track_stance ? step / planted : mean_speed * (time - previous);
    }

    FramePose pose = gait_pose(gait, time);
    const double phase_l = wrap01(time / gait.stride_seconds);
    pose.root_translation = {gait.lateral_sway * std::sin(kTwoPi * phase_l),
                             support_at(gait, geometry, time).root_height, forward};

    double* frame = motion.values.data() + f * motion.channels_per_frame;
    const auto assign = [&](std::size_t bone, const glm::dvec3& rotation,
                            const glm::dvec3& translation) {
      const AsfBone& b = skeleton.bones[bone];
      for (std::size_t k = 0; k < b.dofs.size(); ++k)
        frame[motion.channel_offset[bone] + k] = channel_value(b.dofs[k], rotation, translation);
    };
    assign(0, pose.root_rotation, pose.root_translation);
    for (const auto& [name, rotation] : pose.rotations) {
      const int b = skeleton.find_bone(name);
      if (b > 0) assign(static_cast<std::size_t>(b), rotation, glm::dvec3{0.0});
    }
  }
  return motion;
}

}  // namespace mocap::motion
