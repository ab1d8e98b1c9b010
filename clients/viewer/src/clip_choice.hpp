#pragma once
// Which clip and sampling mode to show, from the server's clip list and the command line.

#include <optional>
#include <string>
#include <vector>

#include "pose_source.hpp"

namespace mocap::viewer {

struct ClipChoice {
  ClipSummary clip;
  SampleMode mode = SampleMode::fit;
};

// `requested` empty: the first clip. Mode defaults to loop when the clip has one, else fit.
// Throws std::runtime_error for an unknown clip (listing the known ones) or loop without one.
// `flag` names the option in the error (--clip, or --compare for the second clip).
ClipChoice choose_clip(const std::vector<ClipSummary>& clips, const std::string& requested,
                       std::optional<SampleMode> mode, const std::string& flag = "--clip");

// Samples `choice` once at `time`; when the mode was not asked for explicitly and the server
// refuses it (e.g. a server that serves only raw frames), falls back to raw. Returns that
// first pose.
PoseFrame first_pose_with_fallback(PoseSource& source, ClipChoice& choice, bool mode_explicit,
                                   double time);

}  // namespace mocap::viewer
