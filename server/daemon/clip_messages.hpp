#pragma once
// CLIPS and SKELETON message bodies describing served clips.

#include <string_view>
#include <vector>

#include "clip_store.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::daemon {

protocol::ClipInfo clip_info(const motion::Clip& clip);
protocol::Clips clip_list(const ClipSet& clips);
// Values exactly as in the clip's ASF file, in its units.
protocol::Skeleton skeleton_message(const motion::Clip& clip);
protocol::Skeleton skeleton_message(std::string_view clip_name, const motion::AsfSkeleton& asf);

// The STATS entries of one clip: clip.NAME.frames, .bones, .duration_ms, .modes.
void append_clip_stats(const motion::Clip& clip, std::vector<protocol::StatEntry>& entries);

}  // namespace mocap::daemon
