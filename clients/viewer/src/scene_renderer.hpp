#pragma once
// Draws one frame: the floor with its grid, contact shadows under the feet and the root,
// motion trails, figures with left and right limbs in their own colours (every part whose
// bone line is under the floor tinted as a warning), and optionally a translucent ghost pose
// (raw frames over the fitted curve or the loop). Needs a current OpenGL 3.3 core context.

#include <vector>

#include <glm/glm.hpp>

#include "body_parts.hpp"
#include "gl_mesh.hpp"
#include "pose_source.hpp"
#include "shader_program.hpp"

namespace mocap::viewer {

// Sizes in world units, derived from the character so any ASF length unit looks right.
struct SceneScale {
  float bone_radius = 0.03f;
  float joint_radius = 0.045f;
  float ground_height = 0.0f;  // the floor
  float grid_spacing = 0.5f;
  float height() const { return 2.0f * grid_spacing; }
};

// Body size from a pose: bone radius ~2.5% of the height, grid cell half of it. The ground is
// just under the pose's lowest joint (callers with a better floor set ground_height).
SceneScale scale_for(const PoseFrame& pose);

// The colours the screenshot tests look for (linear RGB, what lands in the PNG unlit parts).
inline constexpr glm::vec3 kBackgroundColour{0.11f, 0.12f, 0.15f};
inline constexpr glm::vec3 kFloorColour{0.17f, 0.18f, 0.21f};
inline constexpr glm::vec3 kGridColour{0.32f, 0.34f, 0.40f};
inline constexpr glm::vec3 kGhostColour{0.30f, 0.60f, 1.00f};
inline constexpr glm::vec3 kUnderFloorColour{1.00f, 0.92f, 0.10f};  // warning yellow

struct FigurePalette {
  glm::vec3 centre;
  glm::vec3 left;
  glm::vec3 right;
};
// The figure: spine orange, left limbs red, right limbs green (port and starboard).
inline constexpr FigurePalette kMainPalette{
    {0.95f, 0.50f, 0.12f}, {0.90f, 0.18f, 0.20f}, {0.20f, 0.78f, 0.32f}};
// The --compare figure: violet, its left darker and its right lighter.
inline constexpr FigurePalette kComparePalette{
    {0.62f, 0.45f, 0.95f}, {0.45f, 0.28f, 0.85f}, {0.80f, 0.70f, 1.00f}};
// Joint spheres: the bone colour mixed this far towards white (same hue).
inline constexpr float kJointLightening = 0.3f;

struct FigureDraw {
  const PoseFrame* pose = nullptr;
  const std::vector<BodySide>* sides = nullptr;  // null or short: centre colour
  FigurePalette palette = kMainPalette;
  // Below 1: drawn translucent and a little thicker after the opaque figures, so a figure
  // overlaid on another shows as a tinted shell where the two agree.
  float alpha = 1.0f;
};

struct TrailDraw {
  std::vector<glm::vec3> points;  // oldest first
  glm::vec3 colour{1.0f};
};

struct SceneContents {
  std::vector<FigureDraw> figures;
  const PoseFrame* ghost = nullptr;
  std::vector<glm::vec3> foot_points;  // world points that cast a contact shadow
  std::vector<glm::vec3> root_points;  // the roots: a wider, lighter shadow
  std::vector<TrailDraw> trails;
  // Parts of a figure more than this far below the floor get kUnderFloorColour.
  float floor_tolerance = 0.0f;
};

class SceneRenderer {
 public:
  SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // `grid_centre`: the floor is re-centred under it (snapped to whole cells, so it looks fixed).
  void render(const glm::mat4& view, const glm::mat4& projection, const glm::vec3& eye,
              const SceneScale& scale, const glm::vec3& grid_centre, const SceneContents& scene);

 private:
  void draw_floor(const SceneScale& scale, const glm::vec3& grid_centre);
  void draw_shadows(const SceneScale& scale, const SceneContents& scene);
  void draw_trails(const SceneScale& scale, const SceneContents& scene);
  void draw_figure(const FigureDraw& figure, const SceneScale& scale);
  void draw_shell(const PoseFrame& pose, const SceneScale& scale, const glm::vec4& colour);

  ShaderProgram lit_;
  GlMesh cylinder_;
  GlMesh sphere_;
  GlMesh dot_;
  GlMesh grid_;
  GlMesh disc_;
  GlMesh square_;
  GlMesh trail_lines_;
};

}  // namespace mocap::viewer
