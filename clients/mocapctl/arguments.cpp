#include "arguments.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

#include "command.hpp"
#include "mocap/client/client.hpp"

namespace mocap::ctl {

namespace {

std::string_view trimmed(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

std::vector<std::string_view> split_commas(std::string_view text, std::string_view option,
                                           const char* what) {
  if (trimmed(text).empty())
    throw UsageError(std::string(option) + ": expected a comma-separated list of " + what +
                     ", got nothing");
  std::vector<std::string_view> items;
  std::size_t position = 0;
  while (true) {
    const std::size_t comma = text.find(',', position);
    items.push_back(trimmed(text.substr(
        position, comma == std::string_view::npos ? std::string_view::npos : comma - position)));
    if (comma == std::string_view::npos) return items;
    position = comma + 1;
  }
}

}  // namespace

std::vector<double> parse_times(std::string_view text, std::string_view option) {
  std::vector<double> times;
  for (std::string_view item : split_commas(text, option, "finite numbers")) {
    const std::string original(item);
    if (!item.empty() && item.front() == '+') item.remove_prefix(1);
    double value = 0.0;
    const char* end = item.data() + item.size();
    const auto [ptr, ec] = std::from_chars(item.data(), end, value);
    if (item.empty() || ec != std::errc{} || ptr != end || !std::isfinite(value))
      throw UsageError(std::string(option) + ": item " + std::to_string(times.size() + 1) + " '" +
                       original + "' is not a finite number");
    times.push_back(value);
  }
  return times;
}

std::vector<std::uint16_t> parse_bones(std::string_view text, const protocol::Skeleton& skeleton) {
  std::vector<std::uint16_t> bones;
  for (const std::string_view item : split_commas(text, "--bones", "bone names or indices")) {
    std::size_t index = skeleton.bones.size();
    for (std::size_t b = 0; b < skeleton.bones.size(); ++b)
      if (skeleton.bones[b].name == item) index = b;
    if (index == skeleton.bones.size()) {
      std::size_t number = 0;
      const char* end = item.data() + item.size();
      const auto [ptr, ec] = std::from_chars(item.data(), end, number);
      if (item.empty() || ec != std::errc{} || ptr != end || number >= skeleton.bones.size())
        throw UsageError("--bones: '" + std::string(item) + "' is neither a bone of clip '" +
                         skeleton.clip + "' nor an index below " +
                         std::to_string(skeleton.bones.size()));
      index = number;
    }
    const auto bone = static_cast<std::uint16_t>(index);
    if (std::find(bones.begin(), bones.end(), bone) != bones.end())
      throw UsageError("--bones: bone '" + skeleton.bones[index].name + "' listed twice");
    bones.push_back(bone);
  }
  return bones;
}

protocol::QueryMode parse_mode(const std::string& name) {
  if (const auto mode = client::query_mode_from_name(name)) return *mode;
  throw UsageError("--mode: unknown mode '" + name + "' (known: raw, fit, loop)");
}

protocol::PoseKind parse_kind(const std::string& name) {
  if (const auto kind = client::pose_kind_from_name(name)) return *kind;
  throw UsageError("--kind: unknown kind '" + name +
                   "' (known: dof_values, local_quaternions, world_transforms, world_tips)");
}

}  // namespace mocap::ctl
