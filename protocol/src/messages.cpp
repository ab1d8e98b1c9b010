#include "mocap/protocol/messages.hpp"

#include <array>
#include <utility>

namespace mocap::protocol {
namespace {

// Body's alternatives are declared in type-code order, the same order as all_message_types().
static_assert(std::variant_size_v<Body> == 23);

template <std::size_t... Index>
Body make_body_at(std::size_t index, std::index_sequence<Index...> /*indices*/) {
  Body body;
  static_cast<void>(((index == Index ? (body.emplace<Index>(), true) : false) || ...));
  return body;
}

}  // namespace

std::string_view query_mode_name(QueryMode mode) noexcept {
  switch (mode) {
    case QueryMode::raw:
      return "raw";
    case QueryMode::fit:
      return "fit";
    case QueryMode::loop:
      return "loop";
  }
  return "unknown";
}

std::string_view pose_kind_name(PoseKind kind) noexcept {
  switch (kind) {
    case PoseKind::dof_values:
      return "dof_values";
    case PoseKind::local_quaternions:
      return "local_quaternions";
    case PoseKind::world_transforms:
      return "world_transforms";
    case PoseKind::world_tips:
      return "world_tips";
  }
  return "unknown";
}

std::string_view dof_name(Dof dof) noexcept {
  constexpr std::array<std::string_view, 7> kNames{"rx", "ry", "rz", "tx", "ty", "tz", "l"};
  const auto index = static_cast<std::size_t>(dof);
  return index < kNames.size() ? kNames[index] : "unknown";
}

std::string_view angle_unit_name(AngleUnit unit) noexcept {
  return unit == AngleUnit::degrees   ? "degrees"
         : unit == AngleUnit::radians ? "radians"
                                      : "unknown";
}

std::string_view rig_command_name(RigCommand command) noexcept {
  constexpr std::array<std::string_view, 7> kNames{"arm",  "disarm", "estop", "start",
                                                   "stop", "seek",   "select"};
  const auto index = static_cast<std::size_t>(command);
  return index < kNames.size() ? kNames[index] : "unknown";
}

std::string_view rig_state_name(RigState state) noexcept {
  constexpr std::array<std::string_view, 5> kNames{"disarmed", "armed", "running", "estopped",
                                                   "fault"};
  const auto index = static_cast<std::size_t>(state);
  return index < kNames.size() ? kNames[index] : "unknown";
}

std::size_t values_per_bone(PoseKind kind, std::size_t dof_count, bool velocities) noexcept {
  std::size_t base = 0;
  switch (kind) {
    case PoseKind::dof_values:
      base = dof_count;
      break;
    case PoseKind::local_quaternions:
      base = 4;
      break;
    case PoseKind::world_transforms:
      base = 7;
      break;
    case PoseKind::world_tips:
      base = 3;
      break;
  }
  return velocities ? 2 * base : base;
}

std::size_t PoseLayout::values_per_pose() const noexcept {
  std::size_t total = 0;
  for (std::uint8_t count : values_per_bone) total += count;
  return total;
}

MessageType message_type(const Body& body) noexcept { return all_message_types()[body.index()]; }

Body make_body(MessageType type) {
  const auto types = all_message_types();
  for (std::size_t i = 0; i < types.size(); ++i) {
    if (types[i] == type) return make_body_at(i, std::make_index_sequence<23>{});
  }
  return Body{};
}

}  // namespace mocap::protocol
