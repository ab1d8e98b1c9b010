#pragma once
// Names of a skeleton's channels ("lfemur", "rx") in the AMC frame layout, for reports, CSV
// headers and `--channels bone.dof` selections.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/motion/skeleton.hpp"

namespace mocap::cli {

struct ChannelName {
  std::string bone;
  std::string dof;
  std::string label() const { return bone + "." + dof; }
};

// One entry per channel of skeleton.channel_dofs(), in that order.
std::vector<ChannelName> channel_names(const motion::Skeleton& skeleton);

// Index of the channel "bone.dof"; UsageError naming `option` and the known bones otherwise.
std::size_t find_channel(const std::vector<ChannelName>& names, std::string_view label,
                         std::string_view option);

}  // namespace mocap::cli
