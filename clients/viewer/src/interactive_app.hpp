#pragma once
// The interactive window: playback, cameras, the ImGui panel, and reconnection.

#include "pose_source.hpp"
#include "viewer_options.hpp"

namespace mocap::viewer {

// Returns the process exit code once the window is closed. Server trouble is shown in the
// window (and retried), not thrown; only a failure to open the window throws.
int run_interactive(PoseSource& source, const ViewerOptions& options);

}  // namespace mocap::viewer
