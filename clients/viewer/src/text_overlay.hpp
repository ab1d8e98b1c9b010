#pragma once
// Text over the 3-D view: the --hud box (top right) and bone names, drawn with Dear ImGui's
// built-in font on a draw list, so the window and the screenshots show the same text.

#include <string>
#include <vector>

#include <imgui.h>
#include <glm/glm.hpp>

#include "body_parts.hpp"
#include "pose_source.hpp"

namespace mocap::viewer {

struct TextLabel {
  glm::vec2 pixel;  // x right, y down
  std::string text;
};

// The HUD box, its top-right corner `margin` pixels in from the display's.
void draw_hud(ImDrawList& draw_list, const std::vector<std::string>& lines,
              const ImVec2& display_size);
// Each bone's name at the middle of the bone, where the camera sees it.
std::vector<TextLabel> bone_name_labels(const PoseFrame& pose, const SkeletonInfo& skeleton,
                                        const glm::dmat4& view_projection, int width, int height);
void draw_labels(ImDrawList& draw_list, const std::vector<TextLabel>& labels);

// An ImGui context of its own for one off-screen frame (no window, no input): draw on the
// foreground list in `draw`, then it renders into the bound framebuffer.
class OffscreenTextOverlay {
 public:
  OffscreenTextOverlay();
  ~OffscreenTextOverlay();
  OffscreenTextOverlay(const OffscreenTextOverlay&) = delete;
  OffscreenTextOverlay& operator=(const OffscreenTextOverlay&) = delete;

  template <typename Draw>
  void render(int width, int height, Draw&& draw) {
    begin(width, height);
    draw(*ImGui::GetForegroundDrawList());
    end();
  }

 private:
  void begin(int width, int height);
  void end();
  ImGuiContext* context_ = nullptr;
};

}  // namespace mocap::viewer
