#pragma once
// Parsing of the list and enum arguments mocapctl commands share (--times, --bones, --mode).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "mocap/protocol/messages.hpp"

namespace mocap::ctl {

// "0,0.5,1e-3": finite numbers; UsageError naming `option` and the bad item otherwise.
std::vector<double> parse_times(std::string_view text, std::string_view option);

// "lfemur,3": bone names or indices into `skeleton` -> indices (no repeats).
std::vector<std::uint16_t> parse_bones(std::string_view text, const protocol::Skeleton& skeleton);

protocol::QueryMode parse_mode(const std::string& name);
protocol::PoseKind parse_kind(const std::string& name);

inline const std::vector<std::string> kModeNames{"raw", "fit", "loop"};
inline const std::vector<std::string> kKindNames{"dof_values", "local_quaternions",
                                                 "world_transforms", "world_tips"};

}  // namespace mocap::ctl
