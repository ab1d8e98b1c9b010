#pragma once
// The Dear ImGui controls: the panel (mode with loop cycle count, ghost overlay, contact
// display, camera choice, connection status and the last error) and the timeline along the
// bottom of the window (play/pause, frame steps, speed, the scrubber with frame and cycle).

#include <optional>
#include <string>

#include "playback.hpp"
#include "viewer_options.hpp"

namespace mocap::viewer {

struct PanelState {
  CameraKind camera = CameraKind::track;
  bool ghost = false;
  bool hud = false;
  bool bone_names = false;
  bool trails = false;
  float trail_seconds = 1.0f;
  bool reset_camera = false;  // set by the panel's button, cleared by the app
};

// Call between ImGui::NewFrame and ImGui::Render.
void draw_playback_panel(Playback& playback, PanelState& state, const std::string& status,
                         const std::string& error);

// `source_frame`: in loop mode, the raw frame the current phase came from, when known.
void draw_timeline(Playback& playback, std::optional<int> source_frame);

// Keys: space play/pause, left/right one frame back/on, H the HUD, N bone names, G the ghost,
// T the trails. Ignored while an ImGui widget has the keyboard.
void apply_playback_keys(Playback& playback, PanelState& state);

}  // namespace mocap::viewer
