// POSE and POSES payloads: the server's hot path, so values move as whole arrays.
#include <string>

#include "message_codec.hpp"

namespace mocap::protocol::detail {
namespace {

std::string indexed(const char* field, std::size_t index) {
  return std::string(field) + "[" + std::to_string(index) + "]";
}

}  // namespace

std::size_t check_layout(const CodecBase& io, PoseKind kind, bool velocities,
                         std::span<const std::uint8_t> values_per_bone_list) {
  const std::size_t fixed = values_per_bone(kind, 0, velocities);
  const std::size_t max_dof_values = values_per_bone(kind, enum_count(Dof{}), velocities);
  std::size_t total = 0;
  for (std::size_t i = 0; i < values_per_bone_list.size(); ++i) {
    const std::size_t count = values_per_bone_list[i];
    if (kind == PoseKind::dof_values) {
      if (count > max_dof_values || (velocities && count % 2 != 0)) {
        io.fail(indexed("values_per_bone", i),
                "must be " + std::string(velocities ? "an even count 0.." : "0..") +
                    std::to_string(max_dof_values) + " for dof_values, got " +
                    std::to_string(count));
      }
    } else if (count != fixed) {
      io.fail(indexed("values_per_bone", i), "must be " + std::to_string(fixed) + " for " +
                                                 std::string(pose_kind_name(kind)) + ", got " +
                                                 std::to_string(count));
    }
    total += count;
  }
  return total;
}

std::size_t write_layout(Writer& io, const PoseLayoutView& layout) {
  io.enumeration("kind", layout.kind);
  io.flags("flags", layout.velocities ? kFlagVelocities : 0, kFlagVelocities);
  if (layout.values_per_bone.size() != layout.bones.size()) {
    io.fail("values_per_bone", "must have one entry per bone");
  }
  io.count16("bone_count", layout.bones, 3);
  io.u16_array("bones", layout.bones);
  io.u8_array("values_per_bone", layout.values_per_bone);
  return check_layout(io, layout.kind, layout.velocities, layout.values_per_bone);
}

std::size_t read_layout(Reader& io, PoseLayout& layout) {
  io.enumeration("kind", layout.kind);
  std::uint8_t flags = 0;
  io.flags("flags", flags, kFlagVelocities);
  layout.velocities = (flags & kFlagVelocities) != 0;
  const std::size_t bone_count = io.count16("bone_count", layout.bones, 3);
  layout.values_per_bone.resize(bone_count);
  io.u16_array("bones", layout.bones);
  io.u8_array("values_per_bone", layout.values_per_bone);
  return check_layout(io, layout.kind, layout.velocities, layout.values_per_bone);
}

void write_pose(Writer& io, const PoseStamp& stamp, const PoseLayoutView& layout,
                std::span<const double> values, Real rule) {
  nonzero_id(io, "subscription_id", stamp.subscription_id);
  io.number("sequence", stamp.sequence);
  io.number("server_time_ns", stamp.server_time_ns);
  io.real("clip_time", stamp.clip_time, rule);
  io.number("dropped_frames", stamp.dropped_frames);
  const std::size_t per_pose = write_layout(io, layout);
  if (values.size() != per_pose) {
    io.fail("values", "holds " + std::to_string(values.size()) + " values, the layout needs " +
                          std::to_string(per_pose));
  }
  io.number("value_count", static_cast<std::uint32_t>(per_pose));
  io.real_array("values", values, rule);
}

void read_pose(Reader& io, Pose& pose) {
  nonzero_id(io, "subscription_id", pose.subscription_id);
  io.number("sequence", pose.sequence);
  io.number("server_time_ns", pose.server_time_ns);
  io.real("clip_time", pose.clip_time);
  io.number("dropped_frames", pose.dropped_frames);
  const std::size_t per_pose = read_layout(io, pose.layout);
  std::uint32_t value_count = 0;
  io.number("value_count", value_count);
  if (value_count != per_pose) {
    io.fail("value_count", "is " + std::to_string(value_count) + " but the layout needs " +
                               std::to_string(per_pose));
  }
  if (io.remaining() / 8 < per_pose) {
    io.fail("values", "truncated: needs " + std::to_string(per_pose * 8) + " bytes, only " +
                          std::to_string(io.remaining()) + " left");
  }
  pose.values.resize(per_pose);
  io.real_array("values", pose.values);
}

void write_poses(Writer& io, const PoseLayoutView& layout, std::span<const double> clip_times,
                 std::span<const double> values, Real rule) {
  const std::size_t per_pose = write_layout(io, layout);
  io.count32("time_count", clip_times, 8 * (1 + per_pose), 1);
  if (values.size() != clip_times.size() * per_pose) {
    io.fail("values", "holds " + std::to_string(values.size()) + " values, " +
                          std::to_string(clip_times.size()) + " poses of " +
                          std::to_string(per_pose) + " need " +
                          std::to_string(clip_times.size() * per_pose));
  }
  for (std::size_t t = 0; t < clip_times.size(); ++t) {
    auto element = io.element("poses", t);
    io.real("clip_time", clip_times[t], rule);
    io.real_array("values", values.subspan(t * per_pose, per_pose), rule);
  }
}

void read_poses(Reader& io, Poses& poses) {
  const std::size_t per_pose = read_layout(io, poses.layout);
  const std::size_t time_count = io.count32("time_count", poses.clip_times, 8 * (1 + per_pose), 1);
  poses.values.resize(time_count * per_pose);
  const std::span<double> all_values(poses.values);
  for (std::size_t t = 0; t < time_count; ++t) {
    auto element = io.element("poses", t);
    io.real("clip_time", poses.clip_times[t]);
    io.real_array("values", all_values.subspan(t * per_pose, per_pose));
  }
}

}  // namespace mocap::protocol::detail
