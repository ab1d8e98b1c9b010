#pragma once
// The byte layout of every payload, written once per message for both directions (see
// codec_io.hpp). The order of calls here *is* the wire format documented in SPEC.md.

#include <algorithm>
#include <bitset>
#include <memory>
#include <string_view>
#include <vector>

#include "codec_io.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::protocol::detail {

inline constexpr std::uint8_t kFlagVelocities = 0x01;
inline constexpr std::uint8_t kFlagRepeat = 0x02;
inline constexpr std::uint8_t kFlagCatchUp = 0x04;
inline constexpr std::size_t kMaxHelloVersions = 64;
inline constexpr std::uint32_t kMinAdvertisedPayload = 1024;

template <class Io>
void nonzero_id(Io& io, const char* field, Field<Io, std::uint32_t>& id) {
  io.number(field, id);
  if (id == 0) io.fail(field, "must not be 0");
}

// Bone subsets name each bone once: their order is the output order.
inline void check_distinct_bones(const CodecBase& io, const char* field,
                                 std::span<const std::uint16_t> bones) {
  if (bones.size() < 2) return;
  auto seen = std::make_unique<std::bitset<0x10000>>();
  for (std::uint16_t bone : bones) {
    if (seen->test(bone)) io.fail(field, "bone " + std::to_string(bone) + " listed twice");
    seen->set(bone);
  }
}

template <class Io>
void bone_subset(Io& io, Field<Io, std::vector<std::uint16_t>>& bones) {
  io.count16("bone_count", bones, 2);
  io.u16_array("bones", bones);
  check_distinct_bones(io, "bones", bones);
}

template <class Io>
void codec(Io& io, Field<Io, Hello>& m) {
  io.count16("version_count", m.versions, 2, 1, kMaxHelloVersions);
  io.u16_array("versions", m.versions);
  for (std::size_t i = 0; i < m.versions.size(); ++i) {
    if (m.versions[i] == 0) io.fail("versions[" + std::to_string(i) + "]", "must not be 0");
  }
  io.text("client_name", m.client_name);
}

template <class Io>
void codec(Io& io, Field<Io, Welcome>& m) {
  io.number("version", m.version);
  if (m.version == 0) io.fail("version", "must not be 0");
  io.number("max_payload_size", m.max_payload_size);
  if (m.max_payload_size < kMinAdvertisedPayload || m.max_payload_size > kMaxPayloadSize) {
    io.fail("max_payload_size", "must be 1024.." + std::to_string(kMaxPayloadSize) + ", got " +
                                    std::to_string(m.max_payload_size));
  }
  io.text("server_name", m.server_name);
  io.count16("capability_count", m.capabilities, 2);
  for (std::size_t i = 0; i < m.capabilities.size(); ++i) {
    auto element = io.element("capabilities", i);
    io.text("", m.capabilities[i], Text::non_empty);
  }
}

template <class Io>
void codec(Io& io, Field<Io, Error>& m) {
  std::uint16_t code = static_cast<std::uint16_t>(m.code);
  io.number("code", code);
  if (code == 0) io.fail("code", "must not be 0");
  if constexpr (Io::reading) m.code = static_cast<ErrorCode>(code);
  io.number("failed_type", m.failed_type);
  io.text("text", m.text);
}

template <class Io>
void codec(Io& /*io*/, Field<Io, ListClips>& /*m*/) {}

template <class Io>
void codec(Io& /*io*/, Field<Io, StatsRequest>& /*m*/) {}

inline constexpr std::size_t kMinClipBytesV1 = 2 + 8 + 8 + 4 + 1 + 8 + 24 + 8 + 8 + 8;
inline constexpr std::size_t kLoopWindowBytes = 4 + 4 + 8;  // version 2 on

// Version 2's loop window after the version 1 fields (SPEC.md 5.5); a version 1 entry has none.
template <class Io>
void loop_window_codec(Io& io, Field<Io, ClipInfo>& clip) {
  if (io.version() < 2) {
    if constexpr (Io::reading) {
      clip.loop.first_frame = 0;
      clip.loop.last_frame = 0;
      clip.loop.transition_s = 0.0;
    }
    return;
  }
  io.number("loop_first_frame", clip.loop.first_frame);
  io.number("loop_last_frame", clip.loop.last_frame);
  io.real("loop_transition_s", clip.loop.transition_s, Real::non_negative);
  if (!clip.loop.has_loop) {
    if (clip.loop.first_frame != 0 || clip.loop.last_frame != 0 || clip.loop.transition_s != 0.0)
      io.fail("has_loop", "is 0 but the loop window fields are not all 0");
    return;
  }
  if (clip.loop.first_frame >= clip.loop.last_frame || clip.loop.last_frame >= clip.frame_count)
    io.fail("loop_last_frame", "must be above loop_first_frame (" +
                                   std::to_string(clip.loop.first_frame) +
                                   ") and below frame_count (" + std::to_string(clip.frame_count) +
                                   "), got " + std::to_string(clip.loop.last_frame));
}

template <class Io>
void codec(Io& io, Field<Io, Clips>& m) {
  const std::size_t min_clip_bytes = kMinClipBytesV1 + (io.version() >= 2 ? kLoopWindowBytes : 0);
  io.count32("clip_count", m.clips, min_clip_bytes);
  for (std::size_t i = 0; i < m.clips.size(); ++i) {
    auto element = io.element("clips", i);
    auto& clip = m.clips[i];
    io.text("name", clip.name, Text::non_empty);
    io.real("duration_s", clip.duration_s, Real::non_negative);
    io.real("fps", clip.fps, Real::positive);
    io.number("frame_count", clip.frame_count);
    io.boolean("has_loop", clip.loop.has_loop);
    io.real("loop_period_s", clip.loop.period_s,
            clip.loop.has_loop ? Real::positive : Real::non_negative);
    io.real_array("loop_stride", clip.loop.stride);
    io.real("loop_yaw_per_cycle_rad", clip.loop.yaw_per_cycle_rad);
    if (!clip.loop.has_loop &&
        (clip.loop.period_s != 0.0 || clip.loop.stride[0] != 0.0 || clip.loop.stride[1] != 0.0 ||
         clip.loop.stride[2] != 0.0 || clip.loop.yaw_per_cycle_rad != 0.0)) {
      io.fail("has_loop", "is 0 but the loop fields are not all 0");
    }
    io.real("fit_rms_error", clip.fit_rms_error, Real::non_negative);
    io.real("fit_max_error", clip.fit_max_error, Real::non_negative);
    loop_window_codec(io, clip);
  }
}

template <class Io>
void codec(Io& io, Field<Io, GetSkeleton>& m) {
  io.text("clip", m.clip, Text::non_empty);
}

inline constexpr std::size_t kMinBoneBytes = 2 + 4 + 24 + 8 + 24 + 3 + 1 + 1;

template <class Io>
void bone_codec(Io& io, Field<Io, Bone>& bone, std::size_t index, std::size_t bone_count) {
  io.text("name", bone.name, Text::non_empty);
  io.number("parent", bone.parent);
  if (index == 0 && bone.parent != -1) io.fail("parent", "the root (bone 0) must have parent -1");
  if (bone.parent < -1 || bone.parent >= static_cast<std::int64_t>(bone_count) ||
      bone.parent == static_cast<std::int64_t>(index)) {
    io.fail("parent", "must be -1 or another bone's index below " + std::to_string(bone_count) +
                          ", got " + std::to_string(bone.parent));
  }
  io.real_array("direction", bone.direction);
  io.real("length", bone.length, Real::non_negative);
  io.real_array("axis", bone.axis);
  io.axis_order("axis_order", bone.axis_order);

  std::uint8_t dof_count = static_cast<std::uint8_t>(bone.dofs.size());
  if constexpr (!Io::reading) {
    if (bone.dofs.size() > enum_count(Dof{})) io.fail("dof_count", "more than 7 dofs");
  }
  io.number("dof_count", dof_count);
  if (dof_count > enum_count(Dof{})) {
    io.fail("dof_count", "must be 0..7, got " + std::to_string(dof_count));
  }
  if constexpr (Io::reading) bone.dofs.resize(dof_count);
  unsigned seen = 0;
  for (std::size_t k = 0; k < dof_count; ++k) {
    const std::string field = "dofs[" + std::to_string(k) + "]";
    io.enumeration(field.c_str(), bone.dofs[k]);
    const unsigned bit = 1u << static_cast<unsigned>(bone.dofs[k]);
    if ((seen & bit) != 0) io.fail(field, "dof listed twice");
    seen |= bit;
  }

  bool has_limits = !bone.limits.empty();
  if constexpr (!Io::reading) {
    if (has_limits && bone.limits.size() != bone.dofs.size()) {
      io.fail("limits", "must be empty or one per dof");
    }
  }
  io.boolean("has_limits", has_limits);
  if constexpr (Io::reading) bone.limits.resize(has_limits ? dof_count : 0);
  for (std::size_t k = 0; k < bone.limits.size(); ++k) {
    auto element = io.element("limits", k);
    io.real("min", bone.limits[k].min, Real::not_nan);
    io.real("max", bone.limits[k].max, Real::not_nan);
    if (bone.limits[k].min > bone.limits[k].max) io.fail("min", "is greater than max");
  }
}

template <class Io>
void codec(Io& io, Field<Io, Skeleton>& m) {
  io.text("clip", m.clip, Text::non_empty);
  io.text("name", m.name);
  io.real("length_unit", m.length_unit, Real::positive);
  io.enumeration("angle_unit", m.angle_unit);
  io.real_array("root_position", m.root_position);
  io.real_array("root_orientation", m.root_orientation);
  io.count16("bone_count", m.bones, kMinBoneBytes, 1);
  for (std::size_t i = 0; i < m.bones.size(); ++i) {
    auto element = io.element("bones", i);
    bone_codec(io, m.bones[i], i, m.bones.size());
  }
}

template <class Io>
void codec(Io& io, Field<Io, Query>& m) {
  io.text("clip", m.clip, Text::non_empty);
  io.enumeration("mode", m.mode);
  io.enumeration("kind", m.kind);
  std::uint8_t flags = m.velocities ? kFlagVelocities : 0;
  io.flags("flags", flags, kFlagVelocities);
  if constexpr (Io::reading) m.velocities = (flags & kFlagVelocities) != 0;
  bone_subset(io, m.bones);
  io.count32("time_count", m.times, 8, 1);
  io.real_array("times", m.times);
}

template <class Io>
void codec(Io& io, Field<Io, Subscribe>& m) {
  io.text("clip", m.clip, Text::non_empty);
  io.enumeration("mode", m.mode);
  io.enumeration("kind", m.kind);
  std::uint8_t flags =
      static_cast<std::uint8_t>((m.velocities ? kFlagVelocities : 0) |
                                (m.repeat ? kFlagRepeat : 0) | (m.catch_up ? kFlagCatchUp : 0));
  io.flags("flags", flags, kFlagVelocities | kFlagRepeat | kFlagCatchUp);
  if constexpr (Io::reading) {
    m.velocities = (flags & kFlagVelocities) != 0;
    m.repeat = (flags & kFlagRepeat) != 0;
    m.catch_up = (flags & kFlagCatchUp) != 0;
  }
  io.real("rate_hz", m.rate_hz, Real::positive);
  io.real("start_time", m.start_time);
  io.real("speed", m.speed);
  bone_subset(io, m.bones);
}

template <class Io>
void codec(Io& io, Field<Io, Subscribed>& m) {
  nonzero_id(io, "subscription_id", m.subscription_id);
  io.real("rate_hz", m.rate_hz, Real::positive);
}

template <class Io>
void codec(Io& io, Field<Io, Unsubscribe>& m) {
  nonzero_id(io, "subscription_id", m.subscription_id);
}

template <class Io>
void codec(Io& io, Field<Io, Unsubscribed>& m) {
  nonzero_id(io, "subscription_id", m.subscription_id);
  io.number("frames_sent", m.frames_sent);
  io.number("frames_dropped", m.frames_dropped);
}

template <class Io>
void codec(Io& io, Field<Io, TimeRequest>& m) {
  io.number("client_send_ns", m.client_send_ns);
}

template <class Io>
void codec(Io& io, Field<Io, TimeReply>& m) {
  io.number("client_send_ns", m.client_send_ns);
  io.number("server_receive_ns", m.server_receive_ns);
  io.number("server_send_ns", m.server_send_ns);
  if (m.server_send_ns < m.server_receive_ns) {
    io.fail("server_send_ns", "is earlier than server_receive_ns");
  }
}

inline void check_unique_keys(const CodecBase& io, std::span<const StatEntry> entries) {
  std::vector<std::string_view> keys;
  keys.reserve(entries.size());
  for (const auto& entry : entries) keys.push_back(entry.key);
  std::sort(keys.begin(), keys.end());
  if (const auto twin = std::adjacent_find(keys.begin(), keys.end()); twin != keys.end()) {
    io.fail("entries", "key \"" + std::string(*twin) + "\" appears twice");
  }
}

template <class Io>
void codec(Io& io, Field<Io, StatsReply>& m) {
  io.count32("entry_count", m.entries, 2 + 1 + 2);
  for (std::size_t i = 0; i < m.entries.size(); ++i) {
    auto element = io.element("entries", i);
    auto& entry = m.entries[i];
    io.text("key", entry.key, Text::non_empty);
    std::uint8_t value_type = static_cast<std::uint8_t>(entry.value.index());
    io.number("value_type", value_type);
    if (value_type > 1) {
      io.fail("value_type", "must be 0 (u64) or 1 (string), got " + std::to_string(value_type));
    }
    if constexpr (Io::reading) {
      if (value_type == 0) {
        std::uint64_t number = 0;
        io.number("value", number);
        entry.value = number;
      } else {
        // Reuse the string already held by this entry when the type repeats.
        if (!std::holds_alternative<std::string>(entry.value)) entry.value = std::string();
        io.text("value", std::get<std::string>(entry.value));
      }
    } else {
      if (value_type == 0) {
        io.number("value", std::get<std::uint64_t>(entry.value));
      } else {
        io.text("value", std::get<std::string>(entry.value));
      }
    }
  }
  check_unique_keys(io, m.entries);
}

template <class Io>
void codec(Io& io, Field<Io, Reload>& m) {
  io.text("token", m.token);
}

template <class Io>
void codec(Io& io, Field<Io, Reloaded>& m) {
  io.number("clip_count", m.clip_count);
}

template <class Io>
void codec(Io& io, Field<Io, RigControl>& m) {
  io.text("token", m.token);
  io.enumeration("command", m.command);
  io.real("seek_time", m.seek_time);
}

template <class Io>
void codec(Io& io, Field<Io, RigStatus>& m) {
  io.enumeration("command", m.command);
  io.enumeration("state", m.state);
}

template <class Io>
void codec(Io& io, Field<Io, RigPlayback>& m) {
  io.text("token", m.token);
  io.text("clip", m.clip, Text::non_empty);
  io.enumeration("mode", m.mode);
  io.real("speed", m.speed, Real::positive);
  io.boolean("loop", m.loop);
}

// ---- POSE / POSES: the hot path, written from spans and read into reused vectors. ----

// Checks every bone's value count against the kind; returns values per pose.
std::size_t check_layout(const CodecBase& io, PoseKind kind, bool velocities,
                         std::span<const std::uint8_t> values_per_bone);

// Both return the values per pose.
std::size_t write_layout(Writer& io, const PoseLayoutView& layout);
std::size_t read_layout(Reader& io, PoseLayout& layout);

constexpr Real real_rule_for(ValueCheck check) noexcept {
  return check == ValueCheck::trusted ? Real::trusted : Real::finite;
}

void write_pose(Writer& io, const PoseStamp& stamp, const PoseLayoutView& layout,
                std::span<const double> values, Real rule = Real::finite);
void read_pose(Reader& io, Pose& pose);

void write_poses(Writer& io, const PoseLayoutView& layout, std::span<const double> clip_times,
                 std::span<const double> values, Real rule = Real::finite);
void read_poses(Reader& io, Poses& poses);

inline void codec(Writer& io, const Pose& m) {
  write_pose(
      io, PoseStamp{m.subscription_id, m.sequence, m.server_time_ns, m.clip_time, m.dropped_frames},
      view_of(m.layout), m.values);
}
inline void codec(Reader& io, Pose& m) { read_pose(io, m); }
inline void codec(Writer& io, const Poses& m) {
  write_poses(io, view_of(m.layout), m.clip_times, m.values);
}
inline void codec(Reader& io, Poses& m) { read_poses(io, m); }

}  // namespace mocap::protocol::detail
