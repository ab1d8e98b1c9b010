#include "playback_panel.hpp"

#include <array>
#include <cmath>
#include <cstdio>

#include <imgui.h>

#include "hud_text.hpp"

namespace mocap::viewer {

namespace {
constexpr std::array<float, 6> kSpeedPresets{0.1f, 0.25f, 0.5f, 1.0f, 1.5f, 2.0f};
}  // namespace

void draw_playback_panel(Playback& playback, PanelState& state, const std::string& status,
                         const std::string& error) {
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(340, 0), ImGuiCond_FirstUseEver);
  ImGui::Begin("mocap-view");
  ImGui::TextUnformatted(status.c_str());
  ImGui::Text("clip \"%s\"  %.2f s", playback.clip().name.c_str(), playback.clip().duration_s);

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
  ImGui::Checkbox("ghost: raw frames over the curve (G)", &state.ghost);
  ImGui::Checkbox("HUD (H)", &state.hud);
  ImGui::SameLine();
  ImGui::Checkbox("bone names (N)", &state.bone_names);
  ImGui::Checkbox("trails (T)", &state.trails);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(120);
  ImGui::SliderFloat("s##trail", &state.trail_seconds, 0.2f, 5.0f, "%.1f s");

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

void draw_timeline(Playback& playback, std::optional<int> source_frame) {
  const ImVec2 display = ImGui::GetIO().DisplaySize;
  ImGui::SetNextWindowPos(ImVec2(10, display.y - 10), ImGuiCond_Always, ImVec2(0.0f, 1.0f));
  ImGui::SetNextWindowSize(ImVec2(display.x - 20, 0), ImGuiCond_Always);
  ImGui::Begin("timeline", nullptr,
               ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoMove |
                   ImGuiWindowFlags_NoSavedSettings);
  const ClipSummary& clip = playback.clip();
  if (ImGui::Button(playback.playing ? "Pause" : "Play ", ImVec2(60, 0)))
    playback.playing = !playback.playing;
  ImGui::SameLine();
  if (ImGui::Button("|<"))
    playback.seek(playback.mode() == SampleMode::loop ? playback.cycle() * clip.loop_period_s
                                                      : 0.0);
  ImGui::SameLine();
  if (ImGui::Button("<")) playback.step_frames(-1, clip.fps);
  ImGui::SameLine();
  if (ImGui::Button(">")) playback.step_frames(1, clip.fps);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(90);
  float speed = static_cast<float>(playback.speed);
  if (ImGui::BeginCombo("##speed", "speeds")) {
    for (const float preset : kSpeedPresets) {
      char label[16];
      std::snprintf(label, sizeof label, "%.2gx", preset);
      if (ImGui::Selectable(label, std::abs(speed - preset) < 1e-3f)) playback.speed = preset;
    }
    ImGui::EndCombo();
  }
  ImGui::SameLine();
  ImGui::SetNextItemWidth(140);
  if (ImGui::SliderFloat("speed", &speed, -2.0f, 2.0f, "%.2fx")) playback.speed = speed;

  // The scrubber: the clip, or the current loop cycle (with its number) in loop mode.
  const double length = playback.scrub_length();
  const bool loop = playback.mode() == SampleMode::loop;
  const double cycle_start = loop ? playback.cycle() * clip.loop_period_s : 0.0;
  HudInfo timeline;
  timeline.mode = playback.mode();
  timeline.time_s = playback.time();
  timeline.fps = clip.fps;
  timeline.frame_count = clip.frame_count;
  timeline.cycle = playback.cycle();
  timeline.source_frame = source_frame;
  timeline.in_transition = loop && clip.loop_window && !source_frame;
  const std::string label = timeline_format(timeline);
  ImGui::SameLine();
  if (loop) {
    if (ImGui::ArrowButton("##previous_cycle", ImGuiDir_Left))
      playback.seek(playback.time() - clip.loop_period_s);
    ImGui::SameLine();
    if (ImGui::ArrowButton("##next_cycle", ImGuiDir_Right))
      playback.seek(playback.time() + clip.loop_period_s);
    ImGui::SameLine();
  }
  ImGui::SetNextItemWidth(-1.0f);
  if (length > 0.0) {
    float within = static_cast<float>(playback.time() - cycle_start);
    if (ImGui::SliderFloat("##time", &within, 0.0f, static_cast<float>(length), label.c_str()))
      playback.seek(cycle_start + within);
  }
  ImGui::End();
}

void apply_playback_keys(Playback& playback, PanelState& state) {
  if (ImGui::GetIO().WantCaptureKeyboard) return;
  // ImGui 1.86 indexes keys by the platform's codes; GLFW's letter and space codes are ASCII.
  const auto pressed = [](int key, bool repeat = false) {
    return ImGui::IsKeyPressed(key, repeat);
  };
  if (pressed(ImGui::GetKeyIndex(ImGuiKey_Space))) playback.playing = !playback.playing;
  if (pressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow), true))
    playback.step_frames(-1, playback.clip().fps);
  if (pressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow), true))
    playback.step_frames(1, playback.clip().fps);
  if (pressed('H')) state.hud = !state.hud;
  if (pressed('N')) state.bone_names = !state.bone_names;
  if (pressed('G')) state.ghost = !state.ghost;
  if (pressed('T')) state.trails = !state.trails;
}

}  // namespace mocap::viewer
