#include "clip_messages.hpp"

#include <numbers>

namespace mocap::daemon {
namespace {

std::array<double, 3> to_array(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

// motion::Dof and protocol::Dof share the SPEC.md numbering (rx = 0 ... l = 6).
protocol::Dof to_wire(motion::Dof dof) { return static_cast<protocol::Dof>(dof); }

}  // namespace

protocol::ClipInfo clip_info(const motion::Clip& clip) {
  protocol::ClipInfo info;
  info.name = clip.name;
  info.duration_s = clip.raw.duration();
  info.fps = clip.raw.fps();
  info.frame_count = static_cast<std::uint32_t>(clip.raw.frame_count());
  info.fit_rms_error = clip.fit_errors.rms;
  info.fit_max_error = clip.fit_errors.max;
  if (clip.loop) {
    const motion::LoopReport& report = clip.loop->report();
    info.loop.has_loop = true;
    info.loop.period_s = report.period_s;
    info.loop.stride = to_array(report.stride);
    info.loop.yaw_per_cycle_rad = report.yaw_per_cycle_deg * std::numbers::pi / 180.0;
    // The source window (SPEC.md 5.5): a recorded window's frames A..B, or a synthesised
    // transition's kept frames (the report gives those as start and end) and its length.
    info.loop.first_frame = static_cast<std::uint32_t>(report.start_frame);
    info.loop.last_frame = static_cast<std::uint32_t>(report.end_frame);
    info.loop.transition_s = report.transition.synthesized ? report.transition.seconds : 0.0;
  }
  return info;
}

protocol::Clips clip_list(const ClipSet& clips) {
  protocol::Clips list;
  for (const auto& clip : clips.clips()) list.clips.push_back(clip_info(*clip));
  return list;
}

protocol::Skeleton skeleton_message(const motion::Clip& clip) {
  return skeleton_message(clip.name, clip.asf);
}

protocol::Skeleton skeleton_message(std::string_view clip_name, const motion::AsfSkeleton& asf) {
  protocol::Skeleton out;
  out.clip = std::string(clip_name);
  out.name = asf.name;
  out.length_unit = asf.units.length;
  out.angle_unit = asf.units.angle == motion::AngleUnit::degrees ? protocol::AngleUnit::degrees
                                                                 : protocol::AngleUnit::radians;
  out.root_position = to_array(asf.root.position);
  out.root_orientation = to_array(asf.root.orientation);
  for (const motion::AsfBone& bone : asf.bones) {
    protocol::Bone wire;
    wire.name = bone.name;
    wire.parent = bone.parent;
    wire.direction = to_array(bone.direction);
    wire.length = bone.length;
    wire.axis = to_array(bone.axis);
    wire.axis_order = bone.axis_order;
    for (const motion::Dof dof : bone.dofs) wire.dofs.push_back(to_wire(dof));
    for (const motion::DofLimit& limit : bone.limits) wire.limits.push_back({limit.min, limit.max});
    out.bones.push_back(std::move(wire));
  }
  return out;
}

void append_clip_stats(const motion::Clip& clip, std::vector<protocol::StatEntry>& entries) {
  const std::string prefix = "clip." + clip.name;
  entries.push_back({prefix + ".frames", static_cast<std::uint64_t>(clip.raw.frame_count())});
  entries.push_back({prefix + ".bones", static_cast<std::uint64_t>(clip.skeleton.bone_count())});
  entries.push_back(
      {prefix + ".duration_ms", static_cast<std::uint64_t>(clip.raw.duration() * 1000.0 + 0.5)});
  entries.push_back({prefix + ".modes", std::string(clip.loop ? "raw,fit,loop" : "raw,fit")});
}

}  // namespace mocap::daemon
