#include "pose_formats.hpp"

#include "command.hpp"
#include "json_text.hpp"
#include "mocap/client/errors.hpp"

namespace mocap::ctl {

OutputFormat parse_format(const std::string& name) {
  if (name == "text") return OutputFormat::text;
  if (name == "json") return OutputFormat::json;
  if (name == "csv") return OutputFormat::csv;
  throw UsageError("--format: unknown format '" + name + "' (known: text, json, csv)");
}

std::vector<std::string> value_names(protocol::PoseKind kind, std::span<const protocol::Dof> dofs,
                                     bool velocities) {
  std::vector<std::string> names;
  switch (kind) {
    case protocol::PoseKind::dof_values:
      for (const protocol::Dof dof : dofs) names.emplace_back(protocol::dof_name(dof));
      break;
    case protocol::PoseKind::local_quaternions:
      names = {"qx", "qy", "qz", "qw"};
      break;
    case protocol::PoseKind::world_transforms:
      names = {"qx", "qy", "qz", "qw", "x", "y", "z"};
      break;
    case protocol::PoseKind::world_tips:
      names = {"x", "y", "z"};
      break;
  }
  if (velocities) {
    const std::size_t count = names.size();
    for (std::size_t i = 0; i < count; ++i) names.push_back(names[i] + "_rate");
  }
  return names;
}

protocol::PoseLayout requested_layout(const protocol::Skeleton& skeleton, protocol::PoseKind kind,
                                      bool velocities, std::span<const std::uint16_t> bones) {
  protocol::PoseLayout layout{
      .kind = kind, .velocities = velocities, .bones = {}, .values_per_bone = {}};
  if (bones.empty()) {
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b)
      layout.bones.push_back(static_cast<std::uint16_t>(b));
  } else {
    layout.bones.assign(bones.begin(), bones.end());
  }
  for (const std::uint16_t bone : layout.bones) {
    const std::size_t dofs = bone < skeleton.bones.size() ? skeleton.bones[bone].dofs.size() : 0;
    layout.values_per_bone.push_back(
        static_cast<std::uint8_t>(protocol::values_per_bone(kind, dofs, velocities)));
  }
  return layout;
}

std::string csv_cell(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (const char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

PoseFields::PoseFields(const protocol::Skeleton& skeleton, const protocol::PoseLayout& layout)
    : layout_(layout) {
  if (layout.values_per_bone.size() != layout.bones.size())
    throw client::ProtocolError("server sent a pose layout with " +
                                std::to_string(layout.bones.size()) + " bones but " +
                                std::to_string(layout.values_per_bone.size()) + " value counts");
  for (std::size_t i = 0; i < layout.bones.size(); ++i) {
    const std::uint16_t bone = layout.bones[i];
    if (bone >= skeleton.bones.size())
      throw client::ProtocolError("server sent a pose of bone " + std::to_string(bone) +
                                  "; the skeleton of clip '" + skeleton.clip + "' has " +
                                  std::to_string(skeleton.bones.size()) + " bones");
    const protocol::Bone& described = skeleton.bones[bone];
    std::vector<std::string> names = value_names(layout.kind, described.dofs, layout.velocities);
    if (names.size() != layout.values_per_bone[i])
      throw client::ProtocolError("server sent " + std::to_string(layout.values_per_bone[i]) +
                                  " values for bone '" + described.name + "'; " +
                                  std::string(protocol::pose_kind_name(layout.kind)) +
                                  (layout.velocities ? " with velocities" : "") + " has " +
                                  std::to_string(names.size()) + " (SPEC 4.2)");
    bone_names_.push_back(described.name);
    value_count_ += names.size();
    field_names_.push_back(std::move(names));
  }
}

void PoseFields::check_size(std::span<const double> values) const {
  if (values.size() != value_count_)
    throw client::ProtocolError("server sent a pose of " + std::to_string(values.size()) +
                                " values; its layout has " + std::to_string(value_count_));
}

std::string PoseFields::csv_header() const {
  std::string out;
  for (std::size_t i = 0; i < bone_names_.size(); ++i)
    for (const std::string& field : field_names_[i])
      out += (out.empty() ? "" : ",") + csv_cell(bone_names_[i] + "." + field);
  return out;
}

std::string PoseFields::csv_cells(std::span<const double> values) const {
  check_size(values);
  std::string out;
  for (std::size_t v = 0; v < values.size(); ++v)
    out += (v > 0 ? "," : "") + format_double(values[v]);
  return out;
}

std::string PoseFields::json_bones(std::span<const double> values) const {
  check_size(values);
  std::string out = "{";
  std::size_t next = 0;
  for (std::size_t i = 0; i < bone_names_.size(); ++i) {
    out += (i > 0 ? ", " : "") + json_quote(bone_names_[i]) + ": {";
    for (std::size_t f = 0; f < field_names_[i].size(); ++f)
      out += (f > 0 ? ", \"" : "\"") + field_names_[i][f] + "\": " + format_double(values[next++]);
    out += "}";
  }
  return out + "}";
}

}  // namespace mocap::ctl
