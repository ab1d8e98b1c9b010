#pragma once
// What every camera produces: an eye looking at a target with world +Y as up (Acclaim data
// is Y-up), and the perspective projection. The screenshot test rebuilds the same matrices
// from the JSON written by --dump-camera, so this is the single definition of both.

#include <glm/glm.hpp>

namespace mocap::viewer {

inline constexpr glm::dvec3 kWorldUp{0.0, 1.0, 0.0};

struct CameraPose {
  glm::dvec3 eye{0.0, 0.0, 1.0};
  glm::dvec3 target{0.0, 0.0, 0.0};
};

struct Lens {
  double vertical_fov_rad = 0.7853981633974483;  // 45 degrees
  double near_plane = 0.1;
  double far_plane = 1000.0;
};

// lookAt with world up: the camera's right vector is always horizontal, so it never rolls.
// The eye must not be straight above or below the target (cameras clamp their pitch).
glm::dmat4 view_matrix(const CameraPose& pose);
glm::dmat4 projection_matrix(const Lens& lens, double aspect_ratio);

// Pixel position (x right, y down, origin top-left) of a world point, or false when the
// point is behind the camera.
bool project_to_pixel(const glm::dmat4& view_projection, const glm::dvec3& world, int width,
                      int height, glm::dvec2& pixel);

}  // namespace mocap::viewer
