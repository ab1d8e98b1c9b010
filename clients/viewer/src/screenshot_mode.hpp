#pragma once
// --screenshot: one frame rendered off-screen (hidden window + FBO) to a PNG, then exit.

#include "pose_source.hpp"
#include "viewer_options.hpp"

namespace mocap::viewer {

// Throws std::runtime_error naming what failed (server, clip, GL, file).
void take_screenshot(PoseSource& source, const ViewerOptions& options);

}  // namespace mocap::viewer
