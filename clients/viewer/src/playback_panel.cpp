#include "playback_panel.hpp"

#include <imgui.h>

namespace mocap::viewer {

void draw_playback_panel(Playback& playback, PanelState& state, const std::string& status,
                         const std::string& error) {
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(340, 0), ImGuiCond_FirstUseEver);
  ImGui::Begin("mocap-view");
  ImGui::TextUnformatted(status.c_str());
  if (!playback.clip().name.empty())
    ImGui::Text("clip \"%s\"  %.2f s", playback.clip().name.c_str(), playback.clip().duration_s);

  if (ImGui::Button(playback.playing ? "Pause" : "Play")) playback.playing = !playback.playing;
  ImGui::SameLine();
  if (ImGui::Button("Restart")) playback.seek(0.0);

  // Scrub within the clip, or within the current loop cycle so the slider stays usable.
  const double length = playback.scrub_length();
  if (length > 0.0) {
    const double cycle_start = playback.cycle() * playback.clip().loop_period_s;
    float within = static_cast<float>(playback.time() - cycle_start);
    if (ImGui::SliderFloat("time", &within, 0.0f, static_cast<float>(length), "%.3f s"))
      playback.seek(cycle_start + within);
  }
  float speed = static_cast<float>(playback.speed);
  if (ImGui::SliderFloat("speed", &speed, -2.0f, 2.0f, "%.2fx")) playback.speed = speed;

  int mode = static_cast<int>(playback.mode());
  ImGui::RadioButton("raw", &mode, static_cast<int>(SampleMode::raw));
  ImGui::SameLine();
  ImGui::RadioButton("fit", &mode, static_cast<int>(SampleMode::fit));
  if (playback.clip().has_loop) {
    ImGui::SameLine();
    ImGui::RadioButton("loop", &mode, static_cast<int>(SampleMode::loop));
  }
  if (mode != static_cast<int>(playback.mode())) playback.set_mode(static_cast<SampleMode>(mode));
  if (playback.mode() == SampleMode::loop)
    ImGui::Text("cycle %ld  (period %.3f s)", playback.cycle(), playback.clip().loop_period_s);
  ImGui::Checkbox("ghost: raw frames over the curve", &state.ghost);

  int camera = state.camera == CameraKind::track ? 0 : 1;
  ImGui::RadioButton("tracking camera", &camera, 0);
  ImGui::SameLine();
  ImGui::RadioButton("orbit", &camera, 1);
  state.camera = camera == 0 ? CameraKind::track : CameraKind::orbit;
  if (ImGui::Button("Reset camera")) state.reset_camera = true;
  ImGui::TextDisabled("orbit: left drag rotate, right drag pan, wheel dolly");

  if (!error.empty()) {
    ImGui::Separator();
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.4f, 0.35f, 1.0f));
    ImGui::TextWrapped("%s", error.c_str());
    ImGui::PopStyleColor();
  }
  ImGui::End();
}

}  // namespace mocap::viewer
