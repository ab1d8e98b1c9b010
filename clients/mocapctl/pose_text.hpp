#pragma once
// Human-readable and `mocap sample`-compatible JSON renderings of poses.

#include <span>
#include <string>
#include <vector>

#include "mocap/protocol/messages.hpp"

namespace mocap::ctl {

// One line per bone of `layout`: "  name v1 v2 ..." (values in shortest round-trip form).
std::string format_pose_lines(const protocol::Skeleton& skeleton,
                              const protocol::PoseLayout& layout, std::span<const double> values);

// Non-root bones breadth first from the root, children in ASF order (the "tips" order of
// /work/shared/data/reference/*.fk.json and `mocap sample`).
std::vector<std::size_t> breadth_first_bones(const protocol::Skeleton& skeleton);

// {"bones": [...], "samples": [{"time": t, "root": [x, y, z], "tips": {...}}, ...]} from a
// world_tips query of every bone; `root_origins` holds x, y, z of the root per time.
std::string sample_json(const protocol::Skeleton& skeleton, std::span<const double> times,
                        const protocol::Poses& tips, std::span<const double> root_origins);

}  // namespace mocap::ctl
