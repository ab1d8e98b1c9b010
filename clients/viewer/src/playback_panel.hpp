#pragma once
// The Dear ImGui control panel: play/pause, scrub, speed, mode with loop cycle count, ghost
// overlay, camera choice, connection status and the last error.

#include <string>

#include "playback.hpp"
#include "viewer_options.hpp"

namespace mocap::viewer {

struct PanelState {
  CameraKind camera = CameraKind::track;
  bool ghost = false;
  bool reset_camera = false;  // set by the panel's button, cleared by the app
};

// Call between ImGui::NewFrame and ImGui::Render.
void draw_playback_panel(Playback& playback, PanelState& state, const std::string& status,
                         const std::string& error);

}  // namespace mocap::viewer
