#include "message_json.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace mocap::protocol {
namespace {

using nlohmann::json;

template <class E, std::size_t N>
E enum_from_name(const json& value, std::string_view (*name_of)(E), const char* what) {
  const auto text = value.get<std::string>();
  for (std::size_t i = 0; i < N; ++i) {
    if (name_of(static_cast<E>(i)) == text) return static_cast<E>(i);
  }
  throw std::runtime_error(std::string(what) + ": unknown name \"" + text + "\"");
}

json real_to_json(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

double real_from_json(const json& value) {
  if (value.is_string()) {
    const auto text = value.get<std::string>();
    if (text == "inf") return std::numeric_limits<double>::infinity();
    if (text == "-inf") return -std::numeric_limits<double>::infinity();
    throw std::runtime_error("expected a number, \"inf\" or \"-inf\", got \"" + text + "\"");
  }
  return value.get<double>();
}

std::array<double, 3> triple(const json& value) {
  if (!value.is_array() || value.size() != 3) {
    throw std::runtime_error("expected an array of 3 numbers, got " + value.dump());
  }
  return {value[0].get<double>(), value[1].get<double>(), value[2].get<double>()};
}

json layout_to_json(const PoseLayout& layout) {
  return {{"kind", pose_kind_name(layout.kind)},
          {"velocities", layout.velocities},
          {"bones", layout.bones},
          {"values_per_bone", layout.values_per_bone}};
}

PoseLayout layout_from_json(const json& j) {
  PoseLayout layout;
  layout.kind = enum_from_name<PoseKind, 4>(j.at("kind"), pose_kind_name, "kind");
  layout.velocities = j.at("velocities").get<bool>();
  layout.bones = j.at("bones").get<std::vector<std::uint16_t>>();
  layout.values_per_bone = j.at("values_per_bone").get<std::vector<std::uint8_t>>();
  return layout;
}

json to_fields(const Hello& m) {
  return {{"versions", m.versions}, {"client_name", m.client_name}};
}
json to_fields(const Welcome& m) {
  return {{"version", m.version},
          {"max_payload_size", m.max_payload_size},
          {"server_name", m.server_name},
          {"capabilities", m.capabilities}};
}
json to_fields(const Error& m) {
  return {{"code", static_cast<std::uint16_t>(m.code)},
          {"failed_type", m.failed_type},
          {"text", m.text}};
}
json to_fields(const ListClips&) { return json::object(); }
json to_fields(const StatsRequest&) { return json::object(); }
// Version 1 entries have no loop window (SPEC.md 5.5), so their fields leave it out.
json clips_to_fields(const Clips& m, std::uint16_t version) {
  json clips = json::array();
  for (const auto& clip : m.clips) {
    json entry = {{"name", clip.name},
                  {"duration_s", clip.duration_s},
                  {"fps", clip.fps},
                  {"frame_count", clip.frame_count},
                  {"has_loop", clip.loop.has_loop},
                  {"loop_period_s", clip.loop.period_s},
                  {"loop_stride", clip.loop.stride},
                  {"loop_yaw_per_cycle_rad", clip.loop.yaw_per_cycle_rad},
                  {"fit_rms_error", clip.fit_rms_error},
                  {"fit_max_error", clip.fit_max_error}};
    if (version >= 2) {
      entry["loop_first_frame"] = clip.loop.first_frame;
      entry["loop_last_frame"] = clip.loop.last_frame;
      entry["loop_transition_s"] = clip.loop.transition_s;
    }
    clips.push_back(std::move(entry));
  }
  return {{"clips", clips}};
}
json to_fields(const GetSkeleton& m) { return {{"clip", m.clip}}; }
json to_fields(const Skeleton& m) {
  json bones = json::array();
  for (const auto& bone : m.bones) {
    json dofs = json::array();
    for (Dof dof : bone.dofs) dofs.push_back(dof_name(dof));
    json limits = json::array();
    for (const auto& limit : bone.limits) {
      limits.push_back(json::array({real_to_json(limit.min), real_to_json(limit.max)}));
    }
    bones.push_back({{"name", bone.name},
                     {"parent", bone.parent},
                     {"direction", bone.direction},
                     {"length", bone.length},
                     {"axis", bone.axis},
                     {"axis_order", std::string(bone.axis_order.begin(), bone.axis_order.end())},
                     {"dofs", dofs},
                     {"limits", limits}});
  }
  return {{"clip", m.clip},
          {"name", m.name},
          {"length_unit", m.length_unit},
          {"angle_unit", angle_unit_name(m.angle_unit)},
          {"root_position", m.root_position},
          {"root_orientation", m.root_orientation},
          {"bones", bones}};
}
json to_fields(const Query& m) {
  return {{"clip", m.clip},
          {"mode", query_mode_name(m.mode)},
          {"kind", pose_kind_name(m.kind)},
          {"velocities", m.velocities},
          {"bones", m.bones},
          {"times", m.times}};
}
json to_fields(const Poses& m) {
  return {{"layout", layout_to_json(m.layout)}, {"clip_times", m.clip_times}, {"values", m.values}};
}
json to_fields(const Subscribe& m) {
  return {{"clip", m.clip},
          {"mode", query_mode_name(m.mode)},
          {"kind", pose_kind_name(m.kind)},
          {"velocities", m.velocities},
          {"repeat", m.repeat},
          {"rate_hz", m.rate_hz},
          {"start_time", m.start_time},
          {"speed", m.speed},
          {"bones", m.bones},
          {"catch_up", m.catch_up}};
}
json to_fields(const Subscribed& m) {
  return {{"subscription_id", m.subscription_id}, {"rate_hz", m.rate_hz}};
}
json to_fields(const Pose& m) {
  return {{"subscription_id", m.subscription_id},
          {"sequence", m.sequence},
          {"server_time_ns", m.server_time_ns},
          {"clip_time", m.clip_time},
          {"dropped_frames", m.dropped_frames},
          {"layout", layout_to_json(m.layout)},
          {"values", m.values}};
}
json to_fields(const Unsubscribe& m) { return {{"subscription_id", m.subscription_id}}; }
json to_fields(const Unsubscribed& m) {
  return {{"subscription_id", m.subscription_id},
          {"frames_sent", m.frames_sent},
          {"frames_dropped", m.frames_dropped}};
}
json to_fields(const TimeRequest& m) { return {{"client_send_ns", m.client_send_ns}}; }
json to_fields(const TimeReply& m) {
  return {{"client_send_ns", m.client_send_ns},
          {"server_receive_ns", m.server_receive_ns},
          {"server_send_ns", m.server_send_ns}};
}
json to_fields(const StatsReply& m) {
  json entries = json::array();
  for (const auto& entry : m.entries) {
    if (const auto* number = std::get_if<std::uint64_t>(&entry.value)) {
      entries.push_back({{"key", entry.key}, {"type", "u64"}, {"value", *number}});
    } else {
      entries.push_back(
          {{"key", entry.key}, {"type", "string"}, {"value", std::get<std::string>(entry.value)}});
    }
  }
  return {{"entries", entries}};
}
json to_fields(const Reload& m) { return {{"token", m.token}}; }
json to_fields(const Reloaded& m) { return {{"clip_count", m.clip_count}}; }
json to_fields(const RigControl& m) {
  return {{"token", m.token}, {"command", rig_command_name(m.command)}, {"seek_time", m.seek_time}};
}
json to_fields(const RigStatus& m) {
  return {{"command", rig_command_name(m.command)}, {"state", rig_state_name(m.state)}};
}
json to_fields(const RigPlayback& m) {
  return {{"token", m.token},
          {"clip", m.clip},
          {"mode", query_mode_name(m.mode)},
          {"speed", m.speed},
          {"loop", m.loop}};
}

void from_fields(const json& j, Hello& m) {
  m.versions = j.at("versions").get<std::vector<std::uint16_t>>();
  m.client_name = j.at("client_name").get<std::string>();
}
void from_fields(const json& j, Welcome& m) {
  m.version = j.at("version").get<std::uint16_t>();
  m.max_payload_size = j.at("max_payload_size").get<std::uint32_t>();
  m.server_name = j.at("server_name").get<std::string>();
  m.capabilities = j.at("capabilities").get<std::vector<std::string>>();
}
void from_fields(const json& j, Error& m) {
  m.code = static_cast<ErrorCode>(j.at("code").get<std::uint16_t>());
  m.failed_type = j.at("failed_type").get<std::uint16_t>();
  m.text = j.at("text").get<std::string>();
}
void from_fields(const json&, ListClips&) {}
void from_fields(const json&, StatsRequest&) {}
// The loop window is in CLIPS from version 2 on (SPEC.md 5.5): required there, and not a field of
// a version 1 entry.
void loop_window_from_fields(const json& c, std::size_t index, std::uint16_t version,
                             LoopInfo& loop) {
  constexpr const char* kWindowFields[] = {"loop_first_frame", "loop_last_frame",
                                           "loop_transition_s"};
  if (version < 2) {
    for (const char* field : kWindowFields)
      if (c.contains(field))
        throw std::runtime_error("CLIPS.clips[" + std::to_string(index) + "]." + field +
                                 ": not a field of protocol version " + std::to_string(version));
    loop.first_frame = loop.last_frame = 0;
    loop.transition_s = 0.0;
    return;
  }
  for (const char* field : kWindowFields)
    if (!c.contains(field))
      throw std::runtime_error("CLIPS.clips[" + std::to_string(index) + "]." + field +
                               ": missing (required from protocol version 2 on)");
  loop.first_frame = c.at("loop_first_frame").get<std::uint32_t>();
  loop.last_frame = c.at("loop_last_frame").get<std::uint32_t>();
  loop.transition_s = c.at("loop_transition_s").get<double>();
}

void clips_from_fields(const json& j, Clips& m, std::uint16_t version) {
  m.clips.clear();
  for (const auto& c : j.at("clips")) {
    ClipInfo clip;
    clip.name = c.at("name").get<std::string>();
    clip.duration_s = c.at("duration_s").get<double>();
    clip.fps = c.at("fps").get<double>();
    clip.frame_count = c.at("frame_count").get<std::uint32_t>();
    clip.loop.has_loop = c.at("has_loop").get<bool>();
    clip.loop.period_s = c.at("loop_period_s").get<double>();
    clip.loop.stride = triple(c.at("loop_stride"));
    clip.loop.yaw_per_cycle_rad = c.at("loop_yaw_per_cycle_rad").get<double>();
    clip.fit_rms_error = c.at("fit_rms_error").get<double>();
    clip.fit_max_error = c.at("fit_max_error").get<double>();
    loop_window_from_fields(c, m.clips.size(), version, clip.loop);
    m.clips.push_back(std::move(clip));
  }
}
void from_fields(const json& j, GetSkeleton& m) { m.clip = j.at("clip").get<std::string>(); }
void from_fields(const json& j, Skeleton& m) {
  m.clip = j.at("clip").get<std::string>();
  m.name = j.at("name").get<std::string>();
  m.length_unit = j.at("length_unit").get<double>();
  m.angle_unit = enum_from_name<AngleUnit, 2>(j.at("angle_unit"), angle_unit_name, "angle_unit");
  m.root_position = triple(j.at("root_position"));
  m.root_orientation = triple(j.at("root_orientation"));
  m.bones.clear();
  for (const auto& b : j.at("bones")) {
    Bone bone;
    bone.name = b.at("name").get<std::string>();
    bone.parent = b.at("parent").get<std::int32_t>();
    bone.direction = triple(b.at("direction"));
    bone.length = b.at("length").get<double>();
    bone.axis = triple(b.at("axis"));
    const auto order = b.at("axis_order").get<std::string>();
    if (order.size() != 3) throw std::runtime_error("axis_order must have 3 letters: " + order);
    bone.axis_order = {order[0], order[1], order[2]};
    for (const auto& dof : b.at("dofs"))
      bone.dofs.push_back(enum_from_name<Dof, 7>(dof, dof_name, "dofs"));
    for (const auto& limit : b.at("limits")) {
      bone.limits.push_back({real_from_json(limit.at(0)), real_from_json(limit.at(1))});
    }
    m.bones.push_back(std::move(bone));
  }
}
void from_fields(const json& j, Query& m) {
  m.clip = j.at("clip").get<std::string>();
  m.mode = enum_from_name<QueryMode, 3>(j.at("mode"), query_mode_name, "mode");
  m.kind = enum_from_name<PoseKind, 4>(j.at("kind"), pose_kind_name, "kind");
  m.velocities = j.at("velocities").get<bool>();
  m.bones = j.at("bones").get<std::vector<std::uint16_t>>();
  m.times = j.at("times").get<std::vector<double>>();
}
void from_fields(const json& j, Poses& m) {
  m.layout = layout_from_json(j.at("layout"));
  m.clip_times = j.at("clip_times").get<std::vector<double>>();
  m.values = j.at("values").get<std::vector<double>>();
}
void from_fields(const json& j, Subscribe& m) {
  m.clip = j.at("clip").get<std::string>();
  m.mode = enum_from_name<QueryMode, 3>(j.at("mode"), query_mode_name, "mode");
  m.kind = enum_from_name<PoseKind, 4>(j.at("kind"), pose_kind_name, "kind");
  m.velocities = j.at("velocities").get<bool>();
  m.repeat = j.at("repeat").get<bool>();
  m.rate_hz = j.at("rate_hz").get<double>();
  m.start_time = j.at("start_time").get<double>();
  m.speed = j.at("speed").get<double>();
  m.bones = j.at("bones").get<std::vector<std::uint16_t>>();
  m.catch_up = j.at("catch_up").get<bool>();
}
void from_fields(const json& j, Subscribed& m) {
  m.subscription_id = j.at("subscription_id").get<std::uint32_t>();
  m.rate_hz = j.at("rate_hz").get<double>();
}
void from_fields(const json& j, Pose& m) {
  m.subscription_id = j.at("subscription_id").get<std::uint32_t>();
  m.sequence = j.at("sequence").get<std::uint64_t>();
  m.server_time_ns = j.at("server_time_ns").get<std::uint64_t>();
  m.clip_time = j.at("clip_time").get<double>();
  m.dropped_frames = j.at("dropped_frames").get<std::uint32_t>();
  m.layout = layout_from_json(j.at("layout"));
  m.values = j.at("values").get<std::vector<double>>();
}
void from_fields(const json& j, Unsubscribe& m) {
  m.subscription_id = j.at("subscription_id").get<std::uint32_t>();
}
void from_fields(const json& j, Unsubscribed& m) {
  m.subscription_id = j.at("subscription_id").get<std::uint32_t>();
  m.frames_sent = j.at("frames_sent").get<std::uint64_t>();
  m.frames_dropped = j.at("frames_dropped").get<std::uint64_t>();
}
void from_fields(const json& j, TimeRequest& m) {
  m.client_send_ns = j.at("client_send_ns").get<std::uint64_t>();
}
void from_fields(const json& j, TimeReply& m) {
  m.client_send_ns = j.at("client_send_ns").get<std::uint64_t>();
  m.server_receive_ns = j.at("server_receive_ns").get<std::uint64_t>();
  m.server_send_ns = j.at("server_send_ns").get<std::uint64_t>();
}
void from_fields(const json& j, StatsReply& m) {
  m.entries.clear();
  for (const auto& e : j.at("entries")) {
    StatEntry entry;
    entry.key = e.at("key").get<std::string>();
    const auto type = e.at("type").get<std::string>();
    if (type == "u64") {
      entry.value = e.at("value").get<std::uint64_t>();
    } else if (type == "string") {
      entry.value = e.at("value").get<std::string>();
    } else {
      throw std::runtime_error("entries: type must be \"u64\" or \"string\", got \"" + type + "\"");
    }
    m.entries.push_back(std::move(entry));
  }
}
void from_fields(const json& j, Reload& m) { m.token = j.at("token").get<std::string>(); }
void from_fields(const json& j, Reloaded& m) {
  m.clip_count = j.at("clip_count").get<std::uint32_t>();
}
void from_fields(const json& j, RigControl& m) {
  m.token = j.at("token").get<std::string>();
  m.command = enum_from_name<RigCommand, 7>(j.at("command"), rig_command_name, "command");
  m.seek_time = j.at("seek_time").get<double>();
}
void from_fields(const json& j, RigStatus& m) {
  m.command = enum_from_name<RigCommand, 7>(j.at("command"), rig_command_name, "command");
  m.state = enum_from_name<RigState, 5>(j.at("state"), rig_state_name, "state");
}
void from_fields(const json& j, RigPlayback& m) {
  m.token = j.at("token").get<std::string>();
  m.clip = j.at("clip").get<std::string>();
  m.mode = enum_from_name<QueryMode, 3>(j.at("mode"), query_mode_name, "mode");
  m.speed = j.at("speed").get<double>();
  m.loop = j.at("loop").get<bool>();
}

}  // namespace

nlohmann::json body_to_json(const Body& body, std::uint16_t version) {
  return std::visit(
      [version](const auto& m) {
        if constexpr (std::is_same_v<std::decay_t<decltype(m)>, Clips>)
          return clips_to_fields(m, version);
        else
          return to_fields(m);
      },
      body);
}

Body body_from_json(MessageType type, const nlohmann::json& fields, std::uint16_t version) {
  if (!is_known_version(version))
    throw std::runtime_error(std::string(message_type_name(type)) + ": protocol version " +
                             std::to_string(version) + " is not one this codec speaks");
  Body body = make_body(type);
  std::visit(
      [&](auto& m) {
        if constexpr (std::is_same_v<std::decay_t<decltype(m)>, Clips>)
          clips_from_fields(fields, m, version);
        else
          from_fields(fields, m);
      },
      body);
  return body;
}

std::string to_hex(std::span<const std::byte> bytes) {
  constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(bytes.size() * 2);
  for (std::byte b : bytes) {
    const auto bits = std::to_integer<unsigned>(b);
    hex += kDigits[bits >> 4];
    hex += kDigits[bits & 0xF];
  }
  return hex;
}

std::vector<std::byte> from_hex(std::string_view hex) {
  if (hex.size() % 2 != 0) throw std::invalid_argument("hex string has odd length");
  auto digit = [&](char c) -> unsigned {
    if (c >= '0' && c <= '9') return static_cast<unsigned>(c - '0');
    if (c >= 'a' && c <= 'f') return static_cast<unsigned>(c - 'a' + 10);
    if (c >= 'A' && c <= 'F') return static_cast<unsigned>(c - 'A' + 10);
    throw std::invalid_argument(std::string("not a hex digit: '") + c + "'");
  };
  std::vector<std::byte> bytes(hex.size() / 2);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bytes[i] = static_cast<std::byte>(digit(hex[2 * i]) << 4 | digit(hex[2 * i + 1]));
  }
  return bytes;
}

}  // namespace mocap::protocol
