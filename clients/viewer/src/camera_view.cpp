#include "camera_view.hpp"

#include <glm/gtc/matrix_transform.hpp>

namespace mocap::viewer {

glm::dmat4 view_matrix(const CameraPose& pose) {
  return glm::lookAt(pose.eye, pose.target, kWorldUp);
}

glm::dmat4 projection_matrix(const Lens& lens, double aspect_ratio) {
  return glm::perspective(lens.vertical_fov_rad, aspect_ratio, lens.near_plane, lens.far_plane);
}

bool project_to_pixel(const glm::dmat4& view_projection, const glm::dvec3& world, int width,
                      int height, glm::dvec2& pixel) {
  const glm::dvec4 clip = view_projection * glm::dvec4(world, 1.0);
  if (clip.w <= 0.0) return false;
  const glm::dvec3 ndc = glm::dvec3(clip) / clip.w;
  pixel.x = (ndc.x * 0.5 + 0.5) * width;
  pixel.y = (1.0 - (ndc.y * 0.5 + 0.5)) * height;
  return true;
}

}  // namespace mocap::viewer
