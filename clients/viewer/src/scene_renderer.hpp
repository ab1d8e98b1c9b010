#pragma once
// Draws one frame: ground grid, bones as cylinders with joint spheres (together they read as
// capsules), and optionally a translucent ghost pose (raw frames over the fitted curve).
// Needs a current OpenGL 3.3 core context.

#include <memory>
#include <optional>

#include <glm/glm.hpp>

#include "gl_mesh.hpp"
#include "pose_source.hpp"
#include "shader_program.hpp"

namespace mocap::viewer {

// Sizes in world units, derived from the character so any ASF length unit looks right.
struct SceneScale {
  float bone_radius = 0.03f;
  float joint_radius = 0.045f;
  float ground_height = 0.0f;
  float grid_spacing = 0.5f;
};

// Body size from a pose: bone radius ~2.5% of the height, grid cell half of it.
SceneScale scale_for(const PoseFrame& pose);

// The colours the screenshot test looks for (linear RGB, what lands in the PNG unlit parts).
inline constexpr glm::vec3 kBackgroundColour{0.11f, 0.12f, 0.15f};
inline constexpr glm::vec3 kBoneColour{0.95f, 0.50f, 0.12f};
inline constexpr glm::vec3 kJointColour{1.00f, 0.78f, 0.25f};
inline constexpr glm::vec3 kGhostColour{0.30f, 0.60f, 1.00f};
inline constexpr glm::vec3 kGridColour{0.32f, 0.34f, 0.40f};

class SceneRenderer {
 public:
  SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // `grid_centre`: the grid is re-centred under it (snapped to whole cells, so it looks fixed).
  void render(const glm::mat4& view, const glm::mat4& projection, const glm::vec3& eye,
              const SceneScale& scale, const glm::vec3& grid_centre, const PoseFrame& pose,
              const PoseFrame* ghost);

 private:
  void draw_pose(const PoseFrame& pose, const SceneScale& scale, const glm::vec3& bone_colour,
                 const glm::vec3& joint_colour, float alpha);

  ShaderProgram lit_;
  GlMesh cylinder_;
  GlMesh sphere_;
  GlMesh grid_;
};

}  // namespace mocap::viewer
