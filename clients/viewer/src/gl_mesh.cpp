#include "gl_mesh.hpp"

#include <cmath>
#include <cstdint>
#include <numbers>

namespace mocap::viewer {

namespace {
constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;
}

std::vector<MeshVertex> make_cylinder_triangles(int segments) {
  std::vector<MeshVertex> out;
  for (int i = 0; i < segments; ++i) {
    const float a0 = kTwoPi * static_cast<float>(i) / static_cast<float>(segments);
    const float a1 = kTwoPi * static_cast<float>(i + 1) / static_cast<float>(segments);
    const glm::vec3 n0{std::cos(a0), 0.0f, std::sin(a0)};
    const glm::vec3 n1{std::cos(a1), 0.0f, std::sin(a1)};
    const MeshVertex bottom0{n0, n0}, bottom1{n1, n1};
    const MeshVertex top0{n0 + glm::vec3(0, 1, 0), n0}, top1{n1 + glm::vec3(0, 1, 0), n1};
    out.insert(out.end(), {bottom0, top0, top1, bottom0, top1, bottom1});
  }
  return out;
}

std::vector<MeshVertex> make_sphere_triangles(int slices, int stacks) {
  auto point = [&](int slice, int stack) {
    const float theta =
        std::numbers::pi_v<float> * static_cast<float>(stack) / static_cast<float>(stacks);
    const float phi = kTwoPi * static_cast<float>(slice) / static_cast<float>(slices);
    const glm::vec3 p{std::sin(theta) * std::cos(phi), std::cos(theta),
                      std::sin(theta) * std::sin(phi)};
    return MeshVertex{p, p};
  };
  std::vector<MeshVertex> out;
  for (int stack = 0; stack < stacks; ++stack)
    for (int slice = 0; slice < slices; ++slice) {
      const MeshVertex a = point(slice, stack), b = point(slice + 1, stack);
      const MeshVertex c = point(slice + 1, stack + 1), d = point(slice, stack + 1);
      out.insert(out.end(), {a, b, c, a, c, d});
    }
  return out;
}

std::vector<MeshVertex> make_grid_lines(float spacing, int half_cells) {
  std::vector<MeshVertex> out;
  const float extent = spacing * static_cast<float>(half_cells);
  const glm::vec3 up{0.0f, 1.0f, 0.0f};
  for (int i = -half_cells; i <= half_cells; ++i) {
    const float offset = spacing * static_cast<float>(i);
    out.push_back({{offset, 0.0f, -extent}, up});
    out.push_back({{offset, 0.0f, extent}, up});
    out.push_back({{-extent, 0.0f, offset}, up});
    out.push_back({{extent, 0.0f, offset}, up});
  }
  return out;
}

std::vector<MeshVertex> make_disc_triangles(int segments) {
  std::vector<MeshVertex> out;
  const glm::vec3 up{0.0f, 1.0f, 0.0f};
  for (int i = 0; i < segments; ++i) {
    const float a0 = kTwoPi * static_cast<float>(i) / static_cast<float>(segments);
    const float a1 = kTwoPi * static_cast<float>(i + 1) / static_cast<float>(segments);
    out.push_back({{0.0f, 0.0f, 0.0f}, up});
    out.push_back({{std::cos(a0), 0.0f, std::sin(a0)}, up});
    out.push_back({{std::cos(a1), 0.0f, std::sin(a1)}, up});
  }
  return out;
}

std::vector<MeshVertex> make_square_triangles() {
  const glm::vec3 up{0.0f, 1.0f, 0.0f};
  const MeshVertex a{{-1, 0, -1}, up}, b{{1, 0, -1}, up}, c{{1, 0, 1}, up}, d{{-1, 0, 1}, up};
  return {a, b, c, a, c, d};
}

void GlMesh::update(const std::vector<MeshVertex>& vertices) {
  vertex_count_ = static_cast<GLsizei>(vertices.size());
  glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(MeshVertex)),
               vertices.data(), GL_DYNAMIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

GlMesh::GlMesh(const std::vector<MeshVertex>& vertices, GLenum primitive)
    : vertex_count_(static_cast<GLsizei>(vertices.size())), primitive_(primitive) {
  glGenVertexArrays(1, &vertex_array_);
  glGenBuffers(1, &vertex_buffer_);
  glBindVertexArray(vertex_array_);
  glBindBuffer(GL_ARRAY_BUFFER, vertex_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(MeshVertex)),
               vertices.data(), GL_STATIC_DRAW);
  // GL takes attribute offsets as pointers into the bound buffer.
  const auto offset_pointer = [](std::uintptr_t offset) {
    return reinterpret_cast<const void*>(offset);
  };
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(MeshVertex),
                        offset_pointer(offsetof(MeshVertex, position)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(MeshVertex),
                        offset_pointer(offsetof(MeshVertex, normal)));
  glBindVertexArray(0);
}

GlMesh::~GlMesh() {
  glDeleteBuffers(1, &vertex_buffer_);
  glDeleteVertexArrays(1, &vertex_array_);
}

void GlMesh::draw() const {
  glBindVertexArray(vertex_array_);
  glDrawArrays(primitive_, 0, vertex_count_);
  glBindVertexArray(0);
}

}  // namespace mocap::viewer
