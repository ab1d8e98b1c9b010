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
// 1 for bone cylinders: the bone line's point at this vertex's height along the bone;
// 0: the model's origin (a joint sphere's centre).
uniform float core_along_y;
out vec3 world_normal;
out vec3 world_position;
out float core_height;
out float local_radius;
void main() {
  vec4 world = model * vec4(position, 1.0);
  world_position = world.xyz;
  world_normal = mat3(transpose(inverse(model))) * normal;
  core_height = (model * vec4(0.0, position.y * core_along_y, 0.0, 1.0)).y;
  local_radius = length(position.xz);
  gl_Position = view_projection * world;
}
)";

// One directional key light plus a dim headlight so no side of a bone goes black. A part whose
// bone line is under the floor takes the warning colour; `soft` fades a disc to its rim.
constexpr const char* kFragmentShader = R"(#version 330 core
in vec3 world_normal;
in vec3 world_position;
in float core_height;
in float local_radius;
uniform vec4 colour;
uniform float lit;
uniform vec3 eye;
uniform vec3 light_direction;
uniform float warn;
uniform float warn_below;
uniform vec3 warn_colour;
uniform float soft;
out vec4 fragment;
void main() {
  vec3 base = (warn > 0.5 && core_height < warn_below) ? warn_colour : colour.rgb;
  vec3 n = normalize(world_normal);
  vec3 to_eye = normalize(eye - world_position);
  float key = max(dot(n, light_direction), 0.0);
  float head = max(dot(n, to_eye), 0.0);
  float shade = mix(1.0, 0.35 + 0.45 * key + 0.25 * head, lit);
  float alpha = colour.a;
  if (soft > 0.5) alpha *= 1.0 - smoothstep(0.5, 1.0, local_radius);
  fragment = vec4(min(base * shade, vec3(1.0)), alpha);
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

glm::mat4 floor_disc_transform(const glm::vec3& at, float floor, float radius) {
  return glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(at.x, floor, at.z)),
                    glm::vec3(radius, 1.0f, radius));
}

glm::vec3 lightened(const glm::vec3& colour) {
  return glm::mix(colour, glm::vec3(1.0f), kJointLightening);
}

glm::vec3 side_colour(const FigurePalette& palette, BodySide side) {
  switch (side) {
    case BodySide::left:
      return palette.left;
    case BodySide::right:
      return palette.right;
    case BodySide::centre:
      break;
  }
  return palette.centre;
}

// The blend state of translucent passes that must not hide what is drawn after them.
class TranslucentPass {
 public:
  explicit TranslucentPass(bool write_depth = false) {
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(write_depth ? GL_TRUE : GL_FALSE);
  }
  ~TranslucentPass() {
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
  TranslucentPass(const TranslucentPass&) = delete;
  TranslucentPass& operator=(const TranslucentPass&) = delete;
};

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
      dot_(make_sphere_triangles(8, 5), GL_TRIANGLES),
      grid_(make_grid_lines(1.0f, kGridHalfCells), GL_LINES),
      disc_(make_disc_triangles(32), GL_TRIANGLES),
      square_(make_square_triangles(), GL_TRIANGLES),
      trail_lines_({}, GL_LINE_STRIP) {}

void SceneRenderer::render(const glm::mat4& view, const glm::mat4& projection, const glm::vec3& eye,
                           const SceneScale& scale, const glm::vec3& grid_centre,
                           const SceneContents& scene) {
  glClearColor(kBackgroundColour.r, kBackgroundColour.g, kBackgroundColour.b, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);

  lit_.use();
  lit_.set("view_projection", projection * view);
  lit_.set("eye", eye);
  lit_.set("light_direction", glm::normalize(glm::vec3(0.4f, 1.0f, 0.3f)));
  lit_.set("warn", 0.0f);
  lit_.set("warn_below", scale.ground_height - scene.floor_tolerance);
  lit_.set("warn_colour", kUnderFloorColour);
  lit_.set("soft", 0.0f);
  lit_.set("core_along_y", 0.0f);

  draw_floor(scale, grid_centre);
  draw_shadows(scale, scene);
  draw_trails(scale, scene);
  lit_.set("lit", 1.0f);
  lit_.set("warn", 1.0f);
  for (const FigureDraw& figure : scene.figures)
    if (figure.pose && figure.alpha >= 1.0f) draw_figure(figure, scale);
  for (const FigureDraw& figure : scene.figures)
    if (figure.pose && figure.alpha < 1.0f)
      draw_shell(*figure.pose, scale, glm::vec4(figure.palette.centre, figure.alpha));
  lit_.set("warn", 0.0f);
  if (scene.ghost) draw_shell(*scene.ghost, scale, glm::vec4(kGhostColour, 0.45f));
}

void SceneRenderer::draw_floor(const SceneScale& scale, const glm::vec3& grid_centre) {
  // The floor writes no depth: whatever is under it stays visible (and tinted as a warning).
  const float cell = scale.grid_spacing;
  const glm::vec3 snapped{std::round(grid_centre.x / cell) * cell, scale.ground_height,
                          std::round(grid_centre.z / cell) * cell};
  lit_.set("lit", 0.0f);
  glDepthMask(GL_FALSE);
  lit_.set("model", glm::scale(glm::translate(glm::mat4(1.0f), snapped),
                               glm::vec3(cell * kGridHalfCells, 1.0f, cell * kGridHalfCells)));
  lit_.set("colour", glm::vec4(kFloorColour, 1.0f));
  square_.draw();
  lit_.set("model", glm::scale(glm::translate(glm::mat4(1.0f), snapped), glm::vec3(cell)));
  lit_.set("colour", glm::vec4(kGridColour, 1.0f));
  grid_.draw();
  glDepthMask(GL_TRUE);
}

void SceneRenderer::draw_shadows(const SceneScale& scale, const SceneContents& scene) {
  // A point on the floor casts a small dark disc; lifted, the disc widens and fades, so a
  // planted foot reads at a glance and a sliding one shows its shadow moving.
  const float height = scale.height();
  const TranslucentPass pass;
  lit_.set("lit", 0.0f);
  lit_.set("soft", 1.0f);
  for (const glm::vec3& point : scene.foot_points) {
    const float lift = std::clamp((point.y - scale.ground_height) / (0.25f * height), 0.0f, 1.0f);
    const float alpha = 0.85f * (1.0f - lift) * (1.0f - lift);
    if (alpha < 0.02f) continue;
    lit_.set("model", floor_disc_transform(point, scale.ground_height,
                                           0.06f * height * (1.0f + 1.5f * lift)));
    lit_.set("colour", glm::vec4(0.0f, 0.0f, 0.0f, alpha));
    disc_.draw();
  }
  for (const glm::vec3& point : scene.root_points) {
    const float lift = std::clamp((point.y - scale.ground_height) / height, 0.0f, 1.0f);
    lit_.set("model", floor_disc_transform(point, scale.ground_height, 0.14f * height));
    lit_.set("colour", glm::vec4(0.0f, 0.0f, 0.0f, 0.45f * (1.0f - 0.5f * lift)));
    disc_.draw();
  }
  lit_.set("soft", 0.0f);
}

void SceneRenderer::draw_trails(const SceneScale& scale, const SceneContents& scene) {
  // A line through the samples and a dot at each: dots bunch where the point is still and
  // spread where it moves, so a foot that slides while planted shows a streak of dots.
  lit_.set("lit", 0.0f);
  for (const TrailDraw& trail : scene.trails) {
    if (trail.points.size() < 2) continue;
    std::vector<MeshVertex> vertices;
    vertices.reserve(trail.points.size());
    for (const glm::vec3& point : trail.points) vertices.push_back({point, {0.0f, 1.0f, 0.0f}});
    trail_lines_.update(vertices);
    lit_.set("model", glm::mat4(1.0f));
    lit_.set("colour", glm::vec4(trail.colour, 1.0f));
    trail_lines_.draw();
    const std::size_t count = trail.points.size();
    for (std::size_t i = 0; i < count; ++i) {
      const float age = 1.0f - static_cast<float>(i) / static_cast<float>(count - 1);
      lit_.set("colour", glm::vec4(glm::mix(trail.colour, kBackgroundColour, 0.6f * age), 1.0f));
      lit_.set("model", sphere_transform(trail.points[i], 0.3f * scale.joint_radius));
      dot_.draw();
    }
  }
}

void SceneRenderer::draw_figure(const FigureDraw& figure, const SceneScale& scale) {
  const PoseFrame& pose = *figure.pose;
  const auto side_of = [&](std::size_t bone) {
    return figure.sides && bone < figure.sides->size() ? (*figure.sides)[bone] : BodySide::centre;
  };
  const float min_length = scale.bone_radius * 0.05f;
  lit_.set("core_along_y", 1.0f);
  for (std::size_t b = 0; b < pose.tips.size() && b < pose.origins.size(); ++b) {
    const glm::vec3 a(pose.origins[b]);
    const glm::vec3 tip(pose.tips[b]);
    if (glm::length(tip - a) <= min_length) continue;
    lit_.set("colour", glm::vec4(side_colour(figure.palette, side_of(b)), 1.0f));
    lit_.set("model", segment_transform(a, tip, scale.bone_radius));
    cylinder_.draw();
  }
  lit_.set("core_along_y", 0.0f);
  for (std::size_t b = 0; b < pose.tips.size(); ++b) {
    lit_.set("colour", glm::vec4(lightened(side_colour(figure.palette, side_of(b))), 1.0f));
    lit_.set("model", sphere_transform(glm::vec3(pose.tips[b]), scale.joint_radius));
    sphere_.draw();
  }
  if (!pose.origins.empty()) {
    lit_.set("colour", glm::vec4(lightened(figure.palette.centre), 1.0f));
    lit_.set("model", sphere_transform(glm::vec3(pose.origins[0]), scale.joint_radius * 1.4f));
    sphere_.draw();
  }
}

void SceneRenderer::draw_shell(const PoseFrame& pose, const SceneScale& scale,
                               const glm::vec4& colour) {
  // Translucent on top: blend, and keep depth testing so it sorts against the figures. A
  // little thicker than the figure, so where the two agree the ghost is a blue shell around it.
  const TranslucentPass pass;
  glDepthFunc(GL_LEQUAL);
  constexpr float kShell = 1.25f;
  const float min_length = scale.bone_radius * 0.05f;
  lit_.set("colour", colour);
  lit_.set("core_along_y", 1.0f);
  for (std::size_t b = 0; b < pose.tips.size() && b < pose.origins.size(); ++b) {
    const glm::vec3 a(pose.origins[b]);
    const glm::vec3 tip(pose.tips[b]);
    if (glm::length(tip - a) <= min_length) continue;
    lit_.set("model", segment_transform(a, tip, kShell * scale.bone_radius));
    cylinder_.draw();
  }
  lit_.set("core_along_y", 0.0f);
  for (std::size_t b = 0; b < pose.tips.size(); ++b) {
    lit_.set("model", sphere_transform(glm::vec3(pose.tips[b]), kShell * scale.joint_radius));
    sphere_.draw();
  }
  glDepthFunc(GL_LESS);
}

}  // namespace mocap::viewer
