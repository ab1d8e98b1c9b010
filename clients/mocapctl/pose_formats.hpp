#pragma once
// Machine-readable poses for `query` and `stream --format json|csv`: the name of every value a
// pose carries (bone.field, docs/clients.md "Output formats") and its NDJSON and CSV spelling.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/protocol/messages.hpp"

namespace mocap::ctl {

enum class OutputFormat { text, json, csv };

inline const std::vector<std::string> kFormatNames{"text", "json", "csv"};

// "text", "json" or "csv"; UsageError naming --format otherwise.
OutputFormat parse_format(const std::string& name);

// Names of the values one bone contributes to a pose, in wire order (SPEC 4.2): dof_values the
// bone's dof names (rx ry rz tx ty tz l), local_quaternions qx qy qz qw, world_transforms
// qx qy qz qw x y z, world_tips x y z; with velocities the same names again, each + "_rate".
std::vector<std::string> value_names(protocol::PoseKind kind, std::span<const protocol::Dof> dofs,
                                     bool velocities);

// The layout a QUERY or SUBSCRIBE for `bones` (empty: every bone, in skeleton order) is answered
// with, so a CSV header can be written before the first frame arrives.
protocol::PoseLayout requested_layout(const protocol::Skeleton& skeleton, protocol::PoseKind kind,
                                      bool velocities, std::span<const std::uint16_t> bones);

// `text` as one CSV cell (RFC 4180): in double quotes, its quotes doubled, when it holds a
// comma, a quote, CR or LF; as it is otherwise.
std::string csv_cell(std::string_view text);

// Names every value of the poses of one layout.
class PoseFields {
 public:
  // client::ProtocolError when the layout lists a bone the skeleton does not have, or gives a
  // bone another number of values than its kind has.
  PoseFields(const protocol::Skeleton& skeleton, const protocol::PoseLayout& layout);

  const protocol::PoseLayout& layout() const noexcept { return layout_; }
  std::size_t value_count() const noexcept { return value_count_; }

  // One CSV column name per value: "root.tx,root.ty,...,lfemur.rx,..." (cells quoted as needed).
  std::string csv_header() const;
  // The values of one pose as CSV cells, in the header's order.
  std::string csv_cells(std::span<const double> values) const;
  // The values of one pose as a JSON object: {"root": {"tx": v, ...}, "lfemur": {...}, ...}.
  std::string json_bones(std::span<const double> values) const;

 private:
  void check_size(std::span<const double> values) const;

  protocol::PoseLayout layout_;
  std::vector<std::string> bone_names_;                // per layout bone
  std::vector<std::vector<std::string>> field_names_;  // per layout bone, per value
  std::size_t value_count_ = 0;
};

}  // namespace mocap::ctl
