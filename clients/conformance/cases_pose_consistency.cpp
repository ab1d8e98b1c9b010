// Cases for SPEC.md 4.2: in raw mode every kind at a time describes one pose, the forward
// kinematics of the dof_values sent for that time (checked with this suite's own FK), also
// between frames; and velocities are that pose's time derivative: the slope of the segment
// between two frames, at a frame time the segment that starts there.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "forward_kinematics.hpp"
#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::PoseKind;
using protocol::QueryMode;

constexpr double kPositionTolerance = 1e-6;  // ASF units, relative to max(1, |p|) (SPEC 4.2)
constexpr double kRotationTolerance = 1e-9;  // radians

protocol::Poses raw_query(Connection& connection, const std::string& clip, PoseKind kind,
                          std::vector<double> times, bool velocities) {
  const std::string what = "raw QUERY " + clip + " " + std::string(protocol::pose_kind_name(kind));
  const std::size_t count = times.size();
  const std::uint32_t id = connection.send(
      protocol::Query{clip, QueryMode::raw, kind, velocities, {}, std::move(times)});
  protocol::Poses poses = require_body<protocol::Poses>(connection.reply_to(id, what),
                                                        what + " must be answered with POSES");
  require(poses.clip_times.size() == count, what + ": POSES time_count differs from the QUERY's");
  require(poses.layout.velocities == velocities, what + ": POSES velocity flag differs");
  return poses;
}

// Bone b's block of time point t (all bones in ASF order).
std::span<const double> block(const protocol::Poses& poses, std::size_t t, std::size_t b) {
  std::size_t offset = t * poses.layout.values_per_pose();
  for (std::size_t i = 0; i < b; ++i) offset += poses.layout.values_per_bone[i];
  return std::span(poses.values).subspan(offset, poses.layout.values_per_bone[b]);
}

// The dof values (rates = false) or their velocities of time point t, all bones in ASF order.
std::vector<double> dof_pose(const protocol::Poses& dofs, std::size_t t, bool rates) {
  std::vector<double> out;
  for (std::size_t b = 0; b < dofs.layout.bones.size(); ++b) {
    const auto values = block(dofs, t, b);
    // With velocities a bone's block is [values, velocities] (SPEC 4.2).
    const std::size_t count = dofs.layout.velocities ? values.size() / 2 : values.size();
    const auto first = values.begin() + static_cast<std::ptrdiff_t>(rates ? count : 0);
    out.insert(out.end(), first, first + static_cast<std::ptrdiff_t>(count));
  }
  return out;
}

glm::dquat quat_at(std::span<const double> v) { return glm::dquat(v[3], v[0], v[1], v[2]); }
glm::dvec3 vec_at(std::span<const double> v) { return glm::dvec3(v[0], v[1], v[2]); }

void require_close(const glm::dvec3& got, const glm::dvec3& want, double tolerance,
                   const std::string& what) {
  const double error = glm::length(got - want);
  require(error <= tolerance * std::max(1.0, glm::length(want)),
          what + " off by " + std::to_string(error) + " (tolerance " + std::to_string(tolerance) +
              ", SPEC 4.2)");
}

// Times between frames (never on one), spread over the clip.
std::vector<double> off_grid_times(const protocol::ClipInfo& clip) {
  std::vector<double> times;
  const std::uint32_t segments = clip.frame_count - 1;
  for (const double fraction : {0.013, 0.21, 0.37, 0.5, 0.64, 0.88, 0.999}) {
    const auto frame = std::min(segments - 1, static_cast<std::uint32_t>(fraction * segments));
    times.push_back((frame + 0.137 + 0.7 * fraction) / clip.fps);
  }
  return times;
}

void raw_kinds_one_pose_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  if (clip.frame_count < 2) throw CaseSkipped("clip " + clip.name + " has one frame");
  const auto& skeleton = context.skeleton(clip.name);
  const std::vector<double> times = off_grid_times(clip);
  Connection connection = context.session();
  const auto dofs = raw_query(connection, clip.name, PoseKind::dof_values, times, false);
  const auto locals = raw_query(connection, clip.name, PoseKind::local_quaternions, times, false);
  const auto transforms =
      raw_query(connection, clip.name, PoseKind::world_transforms, times, false);
  const auto tips = raw_query(connection, clip.name, PoseKind::world_tips, times, false);
  for (std::size_t t = 0; t < times.size(); ++t) {
    const auto world = forward_kinematics(skeleton, dof_pose(dofs, t, false));
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
      const std::string where = "raw t=" + std::to_string(times[t]) + " (between frames) bone " +
                                skeleton.bones[b].name + ": ";
      const double local_error =
          rotation_distance(quat_at(block(locals, t, b)), world[b].local_rotation);
      require(local_error <= kRotationTolerance,
              where +
                  "local_quaternions differ from FK of the dof_values sent for the same "
                  "time by " +
                  std::to_string(local_error) + " rad (SPEC 4.2: one pose per time)");
      const auto transform = block(transforms, t, b);
      const double world_error = rotation_distance(quat_at(transform), world[b].rotation);
      require(world_error <= kRotationTolerance,
              where + "world_transforms rotation differs from FK of the dof_values by " +
                  std::to_string(world_error) + " rad (SPEC 4.2: one pose per time)");
      require_close(vec_at(transform.subspan(4)), world[b].origin, kPositionTolerance,
                    where + "world_transforms origin vs FK of the dof_values");
      require_close(vec_at(block(tips, t, b)), world[b].tip, kPositionTolerance,
                    where + "world_tips vs FK of the dof_values");
    }
  }
}

double wrapped(double delta, double turn) { return delta - turn * std::round(delta / turn); }

// Raw velocities: dof velocities are the segment's slope (at a frame, the segment that starts
// there; the last frame, the one that ends there), and tip velocities are the derivative of FK
// along that motion of the dofs.
void raw_velocities_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  if (clip.frame_count < 3) throw CaseSkipped("clip " + clip.name + " has under 3 frames");
  const auto& skeleton = context.skeleton(clip.name);
  const double turn =
      skeleton.angle_unit == protocol::AngleUnit::degrees ? 360.0 : 2 * std::numbers::pi;
  const std::uint32_t last = clip.frame_count - 1;
  const std::vector<std::uint32_t> frames{0, last / 2, last};
  std::vector<double> times, frame_times;
  for (const std::uint32_t f : frames) times.push_back(f / clip.fps);
  for (const std::uint32_t f : {0u, 1u, last / 2, last / 2 + 1, last - 1, last})
    frame_times.push_back(f / clip.fps);
  const std::vector<double> between = off_grid_times(clip);
  times.insert(times.end(), between.begin(), between.end());

  Connection connection = context.session();
  const auto ends = raw_query(connection, clip.name, PoseKind::dof_values, frame_times, false);
  const auto dofs = raw_query(connection, clip.name, PoseKind::dof_values, times, true);
  const auto tips = raw_query(connection, clip.name, PoseKind::world_tips, times, true);

  // At frame times: the slope of the segment that starts there (the last frame: that ends).
  const std::size_t ends_for[3][2] = {{0, 1}, {2, 3}, {4, 5}};
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto from = dof_pose(ends, ends_for[i][0], false);
    const auto to = dof_pose(ends, ends_for[i][1], false);
    const auto rates = dof_pose(dofs, i, true);
    std::size_t channel = 0;
    for (const auto& bone : skeleton.bones)
      for (const protocol::Dof dof : bone.dofs) {
        const bool angle = static_cast<int>(dof) <= 2;
        const double change = to[channel] - from[channel];
        const double expected = (angle ? wrapped(change, turn) : change) * clip.fps;
        require(std::abs(rates[channel] - expected) <= 1e-6 * (1.0 + std::abs(expected)),
                "raw dof velocity of bone " + bone.name + " at frame " + std::to_string(frames[i]) +
                    " is " + std::to_string(rates[channel]) + ", the slope of the segment " +
                    (frames[i] == last ? "ending" : "starting") + " there is " +
                    std::to_string(expected) + " (SPEC 4.2)");
        ++channel;
      }
  }
  // Everywhere: tip velocities are d/dt FK(dof_values(t)) with the dofs moving at their sent
  // velocities (exactly the motion between frames, where the dofs are linear).
  const double h = 1e-6;
  for (std::size_t t = 0; t < times.size(); ++t) {
    const auto values = dof_pose(dofs, t, false);
    const auto rates = dof_pose(dofs, t, true);
    std::vector<double> ahead(values), behind(values);
    for (std::size_t c = 0; c < values.size(); ++c) {
      ahead[c] += h * rates[c];
      behind[c] -= h * rates[c];
    }
    const auto world_ahead = forward_kinematics(skeleton, ahead);
    const auto world_behind = forward_kinematics(skeleton, behind);
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
      const auto sent = block(tips, t, b);
      const glm::dvec3 expected = (world_ahead[b].tip - world_behind[b].tip) / (2 * h);
      const glm::dvec3 got = vec_at(sent.subspan(3));
      const double error = glm::length(got - expected);
      require(error <= 1e-6 * (1.0 + glm::length(expected)),
              "world_tips velocity of bone " + skeleton.bones[b].name +
                  " at t=" + std::to_string(times[t]) + " is off by " + std::to_string(error) +
                  " from the derivative of FK of the dof_values moving at their velocities "
                  "(SPEC 4.2)");
    }
  }
}

}  // namespace

std::vector<Case> pose_consistency_cases() {
  return {
      {"raw_kinds_one_pose",
       "raw between frames: local, world and tip kinds are FK of the dof_values of that time",
       raw_kinds_one_pose_case},
      {"raw_velocities",
       "raw velocities: the segment's slope (at a frame, the one starting there), FK's "
       "derivative for the world kinds",
       raw_velocities_case},
  };
}

}  // namespace mocap::conformance
