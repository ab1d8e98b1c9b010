// Cases for QUERY / POSES (SPEC.md 4.2, 4.3, 5.8, 5.9). The suite has no motion library, so
// "equal to offline evaluation" is checked against what the SPEC defines: raw mode at a frame
// time is that AMC frame, so its world kinds must equal forward kinematics (computed here) of
// its dof_values; at any time and in every mode the kinds must agree with each other.

#include <algorithm>
#include <cmath>
#include <numbers>

#include "forward_kinematics.hpp"
#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::PoseKind;
using protocol::QueryMode;

constexpr double kPositionTolerance = 1e-6;  // ASF units, relative to max(1, |p|)
constexpr double kRotationTolerance = 1e-9;
// Fit mode is itself an approximation; SPEC 4.2 lets its kinds agree only to 1e-4.
constexpr double kFitTolerance = 1e-4;

protocol::Poses query(Connection& connection, const std::string& clip, QueryMode mode,
                      PoseKind kind, std::vector<double> times, bool velocities = false,
                      std::vector<std::uint16_t> bones = {}) {
  const std::string what = "QUERY " + clip + " " + std::string(protocol::query_mode_name(mode)) +
                           " " + std::string(protocol::pose_kind_name(kind));
  const std::size_t count = times.size();
  const std::uint32_t id =
      connection.send(protocol::Query{clip, mode, kind, velocities, bones, std::move(times)});
  protocol::Poses poses = require_body<protocol::Poses>(connection.reply_to(id, what),
                                                        what + " must be answered with POSES");
  require(poses.layout.kind == kind, what + ": POSES layout kind differs (SPEC 5.9)");
  require(poses.layout.velocities == velocities, what + ": POSES velocity flag differs");
  require(poses.clip_times.size() == count, what + ": POSES time_count differs from the QUERY's");
  return poses;
}

std::span<const double> values_at(const protocol::Poses& poses, std::size_t time) {
  const std::size_t per = poses.layout.values_per_pose();
  return std::span(poses.values).subspan(time * per, per);
}

// Bone b's block within one pose (all bones in ASF order, no velocities).
std::span<const double> block(const protocol::Poses& poses, std::size_t time, std::size_t bone) {
  std::size_t offset = 0;
  for (std::size_t i = 0; i < bone; ++i) offset += poses.layout.values_per_bone[i];
  return values_at(poses, time).subspan(offset, poses.layout.values_per_bone[bone]);
}

glm::dquat quat_at(std::span<const double> v) { return glm::dquat(v[3], v[0], v[1], v[2]); }
glm::dvec3 vec_at(std::span<const double> v) { return glm::dvec3(v[0], v[1], v[2]); }

void require_close(const glm::dvec3& got, const glm::dvec3& want, const std::string& what,
                   double tolerance = kPositionTolerance) {
  const double scale = std::max(1.0, glm::length(want));
  const double error = glm::length(got - want);
  require(error <= tolerance * scale, what + " off by " + std::to_string(error) + " (got " +
                                          std::to_string(got.x) + " " + std::to_string(got.y) +
                                          " " + std::to_string(got.z) + ", expected " +
                                          std::to_string(want.x) + " " + std::to_string(want.y) +
                                          " " + std::to_string(want.z) + ")");
}

void require_close(const glm::dquat& got, const glm::dquat& want, const std::string& what,
                   double tolerance = kRotationTolerance) {
  const double error = rotation_distance(got, want);
  require(error <= tolerance, what + " off by " + std::to_string(error));
}

std::vector<std::size_t> check_layout(const protocol::Poses& poses,
                                      const protocol::Skeleton& skeleton, std::size_t per_bone,
                                      const std::string& what) {
  require(poses.layout.bones.size() == skeleton.bones.size(),
          what + ": bone_count 0 must return all " + std::to_string(skeleton.bones.size()) +
              " bones (SPEC 5.8)");
  std::vector<std::size_t> expected;
  for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
    require(poses.layout.bones[b] == b, what + ": bone_count 0 must list bones in ASF order");
    const std::size_t want = per_bone == 0 ? skeleton.bones[b].dofs.size() : per_bone;
    require(poses.layout.values_per_bone[b] == want,
            what + ": bone " + std::to_string(b) + " has " +
                std::to_string(poses.layout.values_per_bone[b]) + " values, SPEC 4.2 says " +
                std::to_string(want));
    expected.push_back(want);
  }
  return expected;
}

// Frame i of a clip is at i / fps (SPEC 4.1, mode raw).
std::vector<double> frame_times(const protocol::ClipInfo& clip) {
  std::vector<std::uint32_t> frames{0, 1, clip.frame_count / 3, clip.frame_count / 2,
                                    clip.frame_count >= 1 ? clip.frame_count - 1 : 0};
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  std::vector<double> times;
  for (const std::uint32_t f : frames)
    if (f < clip.frame_count) times.push_back(static_cast<double>(f) / clip.fps);
  return times;
}

void query_fk_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  const auto& skeleton = context.skeleton(clip.name);
  const std::vector<double> times = frame_times(clip);
  require(!times.empty(), "clip " + clip.name + " lists no frames");
  Connection connection = context.session();
  const auto dofs = query(connection, clip.name, QueryMode::raw, PoseKind::dof_values, times);
  const auto transforms =
      query(connection, clip.name, QueryMode::raw, PoseKind::world_transforms, times);
  const auto tips = query(connection, clip.name, QueryMode::raw, PoseKind::world_tips, times);
  const auto locals =
      query(connection, clip.name, QueryMode::raw, PoseKind::local_quaternions, times);
  check_layout(dofs, skeleton, 0, "dof_values");
  check_layout(transforms, skeleton, 7, "world_transforms");
  check_layout(tips, skeleton, 3, "world_tips");
  check_layout(locals, skeleton, 4, "local_quaternions");
  for (std::size_t t = 0; t < times.size(); ++t) {
    const auto world = forward_kinematics(skeleton, values_at(dofs, t));
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
      const std::string where =
          "raw t=" + std::to_string(times[t]) + " bone " + skeleton.bones[b].name + ": ";
      const auto transform = block(transforms, t, b);
      require_close(quat_at(transform), world[b].rotation,
                    where + "world_transforms rotation vs FK of dof_values");
      require_close(vec_at(transform.subspan(4)), world[b].origin,
                    where + "world_transforms origin vs FK of dof_values");
      require_close(vec_at(block(tips, t, b)), world[b].tip,
                    where + "world_tips vs FK of dof_values");
      require_close(quat_at(block(locals, t, b)), world[b].local_rotation,
                    where + "local_quaternions vs FK of dof_values");
    }
  }
}

bool moves_joint(const protocol::Bone& bone) {
  return std::any_of(bone.dofs.begin(), bone.dofs.end(), [](protocol::Dof d) {
    return d == protocol::Dof::tx || d == protocol::Dof::ty || d == protocol::Dof::tz ||
           d == protocol::Dof::l;
  });
}

void query_kinds_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  const auto& skeleton = context.skeleton(clip.name);
  Connection connection = context.session();
  std::vector<std::pair<QueryMode, std::vector<double>>> runs{
      {QueryMode::raw, {0.0, clip.duration_s * 0.377, clip.duration_s * 0.81}},
      {QueryMode::fit, {clip.duration_s * 0.123, clip.duration_s * 0.5}}};
  if (clip.loop.has_loop)
    runs.push_back({QueryMode::loop, {clip.loop.period_s * 0.3, clip.loop.period_s * 2.61}});
  for (const auto& [mode, times] : runs) {
    const std::string m(protocol::query_mode_name(mode));
    const bool fit = mode == QueryMode::fit;
    const double rotation_tolerance = fit ? kFitTolerance : kRotationTolerance;
    const double position_tolerance = fit ? kFitTolerance : kPositionTolerance;
    const auto transforms = query(connection, clip.name, mode, PoseKind::world_transforms, times);
    const auto tips = query(connection, clip.name, mode, PoseKind::world_tips, times);
    const auto locals = query(connection, clip.name, mode, PoseKind::local_quaternions, times);
    for (std::size_t t = 0; t < times.size(); ++t)
      for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
        const auto& bone = skeleton.bones[b];
        const std::string where =
            m + " t=" + std::to_string(times[t]) + " bone " + bone.name + ": ";
        const auto transform = block(transforms, t, b);
        const glm::dquat rotation = quat_at(transform);
        const glm::dvec3 origin = vec_at(transform.subspan(4));
        require(std::abs(glm::length(glm::dvec4(rotation.x, rotation.y, rotation.z, rotation.w)) -
                         1.0) < 1e-9,
                where + "world rotation is not a unit quaternion (SPEC 4.2)");
        if (b == 0 || bone.parent < 0) {
          require_close(quat_at(block(locals, t, b)), rotation,
                        where + "a root's local rotation must equal its world rotation",
                        rotation_tolerance);
        } else {
          const auto parent = static_cast<std::size_t>(bone.parent);
          require_close(quat_at(block(transforms, t, parent)) * quat_at(block(locals, t, b)),
                        rotation, where + "parent world rotation * local rotation vs world",
                        rotation_tolerance);
          if (!moves_joint(bone))
            require_close(origin, vec_at(block(tips, t, parent)),
                          where + "origin vs the parent's tip (no translation dofs)",
                          position_tolerance);
        }
        if (!moves_joint(bone)) {
          const glm::dvec3 direction(bone.direction[0], bone.direction[1], bone.direction[2]);
          const glm::dvec3 along = b == 0 ? glm::dvec3(0) : direction * bone.length;
          require_close(vec_at(block(tips, t, b)), origin + rotation * along,
                        where + "world_tips vs origin + rotation * direction * length",
                        position_tolerance);
        }
      }
  }
}

void query_subset_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  const auto n = static_cast<std::uint16_t>(context.skeleton(clip.name).bones.size());
  std::vector<std::uint16_t> subset{static_cast<std::uint16_t>(n - 1), 0};
  if (n > 2) subset.push_back(static_cast<std::uint16_t>(n / 2));
  const std::vector<double> times{clip.duration_s * 0.25, clip.duration_s * 0.75};
  Connection connection = context.session();
  for (const PoseKind kind : {PoseKind::world_transforms, PoseKind::dof_values}) {
    const std::string k(protocol::pose_kind_name(kind));
    const auto all = query(connection, clip.name, QueryMode::raw, kind, times);
    const auto some = query(connection, clip.name, QueryMode::raw, kind, times, false, subset);
    require(some.layout.bones == subset,
            k + ": POSES layout.bones must be the requested subset in request order (SPEC 5.8)");
    for (std::size_t t = 0; t < times.size(); ++t) {
      std::size_t offset = 0;
      for (std::size_t i = 0; i < subset.size(); ++i) {
        const auto want = block(all, t, subset[i]);
        require(some.layout.values_per_bone[i] == want.size(),
                k + ": values_per_bone of a subset bone differs from the full pose");
        const auto got = values_at(some, t).subspan(offset, want.size());
        for (std::size_t v = 0; v < want.size(); ++v)
          require(std::abs(got[v] - want[v]) <= 1e-12 * std::max(1.0, std::abs(want[v])),
                  k + ": bone " + std::to_string(subset[i]) +
                      " in a subset differs from the same bone in the full pose");
        offset += want.size();
      }
    }
  }
}

void query_clamp_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  const auto outside = query(connection, clip.name, QueryMode::raw, PoseKind::world_tips,
                             {-1.0, clip.duration_s + 1.0, -1e9});
  const auto inside =
      query(connection, clip.name, QueryMode::raw, PoseKind::world_tips, {0.0, clip.duration_s});
  const std::vector<double> expected{0.0, clip.duration_s, 0.0};
  for (std::size_t i = 0; i < expected.size(); ++i)
    require(std::abs(outside.clip_times[i] - expected[i]) < 1e-9,
            "raw QUERY time outside [0, duration] must be clamped and POSES.clip_time report "
            "the time sampled (SPEC 5.8, 5.9): got " +
                std::to_string(outside.clip_times[i]) + ", expected " +
                std::to_string(expected[i]));
  for (std::size_t i = 0; i < 2; ++i) {
    const auto got = values_at(outside, i);
    const auto want = values_at(inside, i);
    for (std::size_t v = 0; v < got.size(); ++v)
      require(std::abs(got[v] - want[v]) <= 1e-9 * std::max(1.0, std::abs(want[v])),
              "a clamped time's pose differs from the pose at the clamped time");
  }
}

double wrapped(double delta, double turn) { return delta - turn * std::round(delta / turn); }

// Velocities are per clip second (SPEC 4.2). Between raw frames dof values move linearly, so a
// dof velocity there is (next frame - this frame) * fps.
void query_velocities_case(Context& context) {
  require_capability(context, "query");
  const auto& clip = context.any_clip();
  const auto& skeleton = context.skeleton(clip.name);
  if (clip.frame_count < 2) throw CaseSkipped("clip " + clip.name + " has one frame");
  const double turn =
      skeleton.angle_unit == protocol::AngleUnit::degrees ? 360.0 : 2 * std::numbers::pi;
  Connection connection = context.session();
  for (const std::uint32_t frame : {0u, clip.frame_count / 2 - 1, clip.frame_count - 2}) {
    const double t0 = frame / clip.fps;
    const double t1 = (frame + 1) / clip.fps;
    const double t = (frame + 0.3) / clip.fps;  // off the midpoint, where angles may re-wrap
    const auto ends = query(connection, clip.name, QueryMode::raw, PoseKind::dof_values, {t0, t1});
    const auto moving =
        query(connection, clip.name, QueryMode::raw, PoseKind::dof_values, {t}, true);
    std::size_t plain = 0;
    std::size_t with = 0;
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
      const std::size_t d = skeleton.bones[b].dofs.size();
      require(moving.layout.values_per_bone[b] == 2 * d,
              "dof_values with velocities: bone " + std::to_string(b) + " must have " +
                  std::to_string(2 * d) + " values (SPEC 4.2)");
      for (std::size_t i = 0; i < d; ++i) {
        const double a = values_at(ends, 0)[plain + i];
        const double c = values_at(ends, 1)[plain + i];
        const bool angle = static_cast<int>(skeleton.bones[b].dofs[i]) <= 2;
        const double expected = (angle ? wrapped(c - a, turn) : c - a) * clip.fps;
        const double got = values_at(moving, 0)[with + d + i];
        require(std::abs(got - expected) <= 1e-4 * (1.0 + std::abs(expected)),
                "raw dof velocity of bone " + skeleton.bones[b].name + " dof " + std::to_string(i) +
                    " at t=" + std::to_string(t) + " is " + std::to_string(got) +
                    ", the frames give " + std::to_string(expected) + " per clip second");
      }
      plain += d;
      with += 2 * d;
    }
    // World tip velocities against a central difference of the tips themselves.
    const double h = 1e-5;
    const auto around =
        query(connection, clip.name, QueryMode::raw, PoseKind::world_tips, {t - h, t + h});
    const auto tips = query(connection, clip.name, QueryMode::raw, PoseKind::world_tips, {t}, true);
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b) {
      const glm::dvec3 expected =
          (vec_at(block(around, 1, b)) - vec_at(block(around, 0, b))) / (2 * h);
      const auto values = values_at(tips, 0).subspan(6 * b, 6);
      const glm::dvec3 got = vec_at(values.subspan(3));
      require(glm::length(got - expected) <= 1e-3 * (1.0 + glm::length(expected)),
              "world_tips velocity of bone " + skeleton.bones[b].name +
                  " at t=" + std::to_string(t) + " differs from the tips' central difference");
    }
  }
}

}  // namespace

std::vector<Case> query_cases() {
  return {
      {"query_fk", "raw poses at frame times: world kinds equal FK of the dof_values",
       query_fk_case},
      {"query_kinds", "raw/fit/loop: local, world and tip kinds agree with each other",
       query_kinds_case},
      {"query_subset", "a bone subset comes back in request order with the full pose's values",
       query_subset_case},
      {"query_clamp", "raw times outside [0, duration] are clamped and reported", query_clamp_case},
      {"query_velocities", "velocities are time derivatives per clip second",
       query_velocities_case},
  };
}

}  // namespace mocap::conformance
