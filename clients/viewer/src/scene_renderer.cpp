#include "scene_renderer.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace mocap::viewer {

namespace {

constexpr int kGridHalfCells = 16;  // +-8 body heights; further lines only alias

constexpr const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 model;
uniform mat4 view_projection;
out vec3 world_normal;
out vec3 world_position;
void main() {
  vec4 world = model * vec4(position, 1.0);
  world_position = world.xyz;
  world_normal = mat3(transpose(inverse(model))) * normal;
  gl_Position = view_projection * world;
}
)";

// One directional key light plus a dim headlight so no side of a bone goes black.
constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 world_normal;
in vec3 world_position;
uniform vec4 colour;
uniform float lit;
uniform vec3 eye;
uniform vec3 light_direction;
out vec4 fragment;
void main() {
  vec3 n = normalize(world_normal);
  vec3 to_eye = normalize(eye - world_position);
  float key = max(dot(n, light_direction), 0.0);
  float head = max(dot(n, to_eye), 0.0);
  float shade = mix(1.0, 0.35 + 0.45 * key + 0.25 * head, lit);
  fragment = vec4(min(colour.rgb * shade, vec3(1.0)), colour.a);
}
)";

// Model matrix taking the unit +Y cylinder onto the segment from `a` to `b`.
glm::mat4 segment_transform(const glm::vec3& a, const glm::vec3& b, float radius) {
  const glm::vec3 axis = b - a;
  const float length = glm::length(axis);
  const glm::vec3 y = axis / length;
  const glm::vec3 helper = std::abs(y.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0);
  const glm::vec3 x = glm::normalize(glm::cross(helper, y));
  const glm::vec3 z = glm::cross(x, y);
  glm::mat4 model(1.0f);
  model[0] = glm::vec4(x * radius, 0.0f);
  model[1] = glm::vec4(y * length, 0.0f);
  model[2] = glm::vec4(z * radius, 0.0f);
  model[3] = glm::vec4(a, 1.0f);
  return model;
}

glm::mat4 sphere_transform(const glm::vec3& centre, float radius) {
  return glm::scale(glm::translate(glm::mat4(1.0f), centre), glm::vec3(radius));
}

}  // namespace

SceneScale scale_for(const PoseFrame& pose) {
  if (pose.tips.empty()) return {};
  float low = static_cast<float>(pose.tips.front().y);
  float high = low;
  for (const glm::dvec3& tip : pose.tips) {
    low = std::min(low, static_cast<float>(tip.y));
    high = std::max(high, static_cast<float>(tip.y));
  }
  for (const glm::dvec3& origin : pose.origins) {
    low = std::min(low, static_cast<float>(origin.y));
    high = std::max(high, static_cast<float>(origin.y));
  }
  const float height = std::max(high - low, 1e-3f);
  SceneScale scale;
  scale.bone_radius = 0.022f * height;
  scale.joint_radius = 0.032f * height;
  scale.ground_height = low - scale.joint_radius;
  scale.grid_spacing = 0.5f * height;
  return scale;
}

SceneRenderer::SceneRenderer()
    : lit_(kVertexShader, kFragmentShader),
      cylinder_(make_cylinder_triangles(20), GL_TRIANGLES),
      sphere_(make_sphere_triangles(20, 12), GL_TRIANGLES),
      grid_(make_grid_lines(1.0f, kGridHalfCells), GL_LINES) {}

void SceneRenderer::render(const glm::mat4& view, const glm::mat4& projection, const glm::vec3& eye,
                           const SceneScale& scale, const glm::vec3& grid_centre,
                           const PoseFrame& pose, const PoseFrame* ghost) {
  glClearColor(kBackgroundColour.r, kBackgroundColour.g, kBackgroundColour.b, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);

  lit_.use();
  lit_.set("view_projection", projection * view);
  lit_.set("eye", eye);
  lit_.set("light_direction", glm::normalize(glm::vec3(0.4f, 1.0f, 0.3f)));

  // Grid: unlit lines, snapped to whole cells so it does not slide with the camera.
  const float cell = scale.grid_spacing;
  const glm::vec3 snapped{std::round(grid_centre.x / cell) * cell, scale.ground_height,
                          std::round(grid_centre.z / cell) * cell};
  lit_.set("model", glm::scale(glm::translate(glm::mat4(1.0f), snapped), glm::vec3(cell)));
  lit_.set("lit", 0.0f);
  lit_.set("colour", glm::vec4(kGridColour, 1.0f));
  grid_.draw();

  lit_.set("lit", 1.0f);
  draw_pose(pose, scale, kBoneColour, kJointColour, 1.0f);
  if (ghost) {
    // Translucent on top: blend, and keep depth testing so it sorts against the grid.
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    draw_pose(*ghost, scale, kGhostColour, kGhostColour, 0.45f);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
}

void SceneRenderer::draw_pose(const PoseFrame& pose, const SceneScale& scale,
                              const glm::vec3& bone_colour, const glm::vec3& joint_colour,
                              float alpha) {
  const float min_length = scale.bone_radius * 0.05f;
  lit_.set("colour", glm::vec4(bone_colour, alpha));
  for (std::size_t b = 0; b < pose.tips.size() && b < pose.origins.size(); ++b) {
    const glm::vec3 a(pose.origins[b]);
    const glm::vec3 tip(pose.tips[b]);
    if (glm::length(tip - a) <= min_length) continue;
    lit_.set("model", segment_transform(a, tip, scale.bone_radius));
    cylinder_.draw();
  }
  lit_.set("colour", glm::vec4(joint_colour, alpha));
  for (std::size_t b = 0; b < pose.tips.size(); ++b) {
    lit_.set("model", sphere_transform(glm::vec3(pose.tips[b]), scale.joint_radius));
    sphere_.draw();
  }
  if (!pose.origins.empty()) {
    lit_.set("model", sphere_transform(glm::vec3(pose.origins[0]), scale.joint_radius * 1.4f));
    sphere_.draw();
  }
}

}  // namespace mocap::viewer
