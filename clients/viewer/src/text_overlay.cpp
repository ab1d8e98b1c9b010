#include "text_overlay.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <imgui_impl_opengl3.h>

#include "camera_view.hpp"

namespace mocap::viewer {

namespace {
constexpr float kMargin = 10.0f;
constexpr float kPadding = 6.0f;
}  // namespace

void draw_hud(ImDrawList& draw_list, const std::vector<std::string>& lines,
              const ImVec2& display_size) {
  if (lines.empty()) return;
  const float line_height = ImGui::GetTextLineHeightWithSpacing();
  float width = 0.0f;
  for (const std::string& line : lines)
    width = std::max(width, ImGui::CalcTextSize(line.c_str()).x);
  const ImVec2 box_max(display_size.x - kMargin,
                       kMargin + 2.0f * kPadding + line_height * static_cast<float>(lines.size()));
  const ImVec2 box_min(box_max.x - width - 2.0f * kPadding, kMargin);
  draw_list.AddRectFilled(box_min, box_max, IM_COL32(8, 9, 12, 200), 4.0f);
  for (std::size_t i = 0; i < lines.size(); ++i)
    draw_list.AddText(
        ImVec2(box_min.x + kPadding, box_min.y + kPadding + line_height * static_cast<float>(i)),
        IM_COL32(235, 235, 225, 255), lines[i].c_str());
}

std::vector<TextLabel> bone_name_labels(const PoseFrame& pose, const SkeletonInfo& skeleton,
                                        const glm::dmat4& view_projection, int width, int height) {
  std::vector<TextLabel> out;
  for (std::size_t b = 0; b < skeleton.bones.size() && b < pose.tips.size(); ++b) {
    const glm::dvec3 middle = 0.5 * (pose.origins.at(b) + pose.tips[b]);
    glm::dvec2 pixel;
    if (!project_to_pixel(view_projection, middle, width, height, pixel)) continue;
    out.push_back({glm::vec2(pixel), skeleton.bones[b].name});
  }
  return out;
}

void draw_labels(ImDrawList& draw_list, const std::vector<TextLabel>& labels) {
  // Names of nearby bones (a spine, the shoulders) would print over each other: each label
  // takes the first free row near its bone, with a leader line when it had to move.
  const float row = ImGui::GetTextLineHeight() + 1.0f;
  std::vector<std::pair<ImVec2, ImVec2>> placed;
  const auto overlaps = [&](const ImVec2& min, const ImVec2& max) {
    for (const auto& [other_min, other_max] : placed)
      if (min.x < other_max.x && other_min.x < max.x && min.y < other_max.y && other_min.y < max.y)
        return true;
    return false;
  };
  // Top to bottom, so a crowded column is pushed apart in one direction.
  std::vector<const TextLabel*> order;
  for (const TextLabel& label : labels) order.push_back(&label);
  std::stable_sort(order.begin(), order.end(),
                   [](const TextLabel* a, const TextLabel* b) { return a->pixel.y < b->pixel.y; });
  for (const TextLabel* label_pointer : order) {
    const TextLabel& label = *label_pointer;
    const ImVec2 size = ImGui::CalcTextSize(label.text.c_str());
    const ImVec2 anchor(label.pixel.x, label.pixel.y);
    ImVec2 at(anchor.x + 6.0f, anchor.y - 0.5f * size.y);
    // Right of the bone, then left of it, each a row further down or up in turn.
    for (int attempt = 1; attempt < 40 && overlaps(at, ImVec2(at.x + size.x, at.y + size.y));
         ++attempt) {
      const bool left = attempt % 2 == 1;
      const int rows = (attempt / 2 + 1) / 2 * ((attempt / 2) % 2 ? 1 : -1);
      const float x = left ? anchor.x - 14.0f - size.x : anchor.x + 14.0f;
      at = ImVec2(x, anchor.y - 0.5f * size.y + row * static_cast<float>(rows));
    }
    placed.emplace_back(at, ImVec2(at.x + size.x, at.y + size.y));
    if (std::abs(at.y + 0.5f * size.y - anchor.y) > 1.0f)
      draw_list.AddLine(anchor, ImVec2(at.x - 1.0f, at.y + 0.5f * size.y),
                        IM_COL32(200, 200, 200, 140));
    draw_list.AddText(ImVec2(at.x + 1.0f, at.y + 1.0f), IM_COL32(0, 0, 0, 220), label.text.c_str());
    draw_list.AddText(at, IM_COL32(240, 240, 240, 255), label.text.c_str());
  }
}

OffscreenTextOverlay::OffscreenTextOverlay() {
  context_ = ImGui::CreateContext();
  ImGui::SetCurrentContext(context_);
  ImGui::GetIO().IniFilename = nullptr;
  ImGui_ImplOpenGL3_Init("#version 330 core");
}

OffscreenTextOverlay::~OffscreenTextOverlay() {
  ImGui::SetCurrentContext(context_);
  ImGui_ImplOpenGL3_Shutdown();
  ImGui::DestroyContext(context_);
}

void OffscreenTextOverlay::begin(int width, int height) {
  ImGui::SetCurrentContext(context_);
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(static_cast<float>(width), static_cast<float>(height));
  io.DisplayFramebufferScale = ImVec2(1.0f, 1.0f);
  io.DeltaTime = 1.0f / 60.0f;
  ImGui_ImplOpenGL3_NewFrame();
  ImGui::NewFrame();
}

void OffscreenTextOverlay::end() {
  ImGui::Render();
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
}

}  // namespace mocap::viewer
