#include "channel_names.hpp"

#include "command.hpp"

namespace mocap::cli {

std::vector<ChannelName> channel_names(const motion::Skeleton& skeleton) {
  std::vector<ChannelName> names(skeleton.channel_count());
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
    const std::span<const motion::Dof> dofs = skeleton.bone_dofs(b);
    const std::size_t first = skeleton.channel_offsets()[b];
    for (std::size_t d = 0; d < dofs.size(); ++d)
      names[first + d] = ChannelName{skeleton.bone_name(b), motion::dof_name(dofs[d])};
  }
  return names;
}

std::size_t find_channel(const std::vector<ChannelName>& names, std::string_view label,
                         std::string_view option) {
  for (std::size_t c = 0; c < names.size(); ++c)
    if (names[c].label() == label) return c;
  std::string bones;
  for (std::size_t c = 0; c < names.size(); ++c)
    if (c == 0 || names[c].bone != names[c - 1].bone) bones += (c == 0 ? "" : ", ") + names[c].bone;
  throw UsageError(std::string(option) + ": no channel '" + std::string(label) +
                   "' (expected bone.dof, e.g. " + (names.empty() ? "root.tx" : names[0].label()) +
                   "; bones with channels: " + bones + ")");
}

}  // namespace mocap::cli
