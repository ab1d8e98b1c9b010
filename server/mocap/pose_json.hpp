#pragma once
// The pose part of `mocap fk` / `mocap sample` output: "bones", "root" and "tips" in the JSON
// layout of /work/shared/data/reference/*.fk.json, and the same pose as text.

#include <span>
#include <string>
#include <vector>

#include "json_writer.hpp"
#include "mocap/motion/acclaim.hpp"
#include "mocap/motion/pose.hpp"

namespace mocap::cli {

// Non-root bones breadth first from the root, children in :bonedata order: the order in
// which the reference files list "tips".
std::vector<int> breadth_first_bones(const motion::AsfSkeleton& skeleton);

// "bones": [names in :bonedata order, root excluded]
void write_bone_names(JsonWriter& json, const motion::AsfSkeleton& skeleton);

// "root": [x, y, z], "tips": {bone: [x, y, z], ...} in `tip_order`.
void write_root_and_tips(JsonWriter& json, const motion::AsfSkeleton& skeleton,
                         std::span<const int> tip_order, std::span<const motion::WorldPose> world);

// "  root x y z\n", then "  bone x y z\n" for each bone in `tip_order`.
std::string root_and_tips_text(const motion::AsfSkeleton& skeleton, std::span<const int> tip_order,
                               std::span<const motion::WorldPose> world);

}  // namespace mocap::cli
