#pragma once
// CLIPS and SKELETON message bodies describing served clips.

#include "clip_store.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::daemon {

protocol::ClipInfo clip_info(const LoadedClip& clip);
protocol::Clips clip_list(const ClipSet& clips);
// Values exactly as in the clip's ASF file, in its units.
protocol::Skeleton skeleton_message(const LoadedClip& clip);

}  // namespace mocap::daemon
