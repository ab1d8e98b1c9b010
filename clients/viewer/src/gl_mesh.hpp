#pragma once
// Static meshes in GPU buffers: unit cylinder and sphere for bones and joints, and line
// lists (the ground grid). Vertices are position + normal.

#include <vector>

#include <epoxy/gl.h>
#include <glm/glm.hpp>

namespace mocap::viewer {

struct MeshVertex {
  glm::vec3 position;
  glm::vec3 normal;
};

// Radius 1 around +Y from y = 0 to y = 1, without caps (joint spheres close the ends).
std::vector<MeshVertex> make_cylinder_triangles(int segments);
// Radius 1 around the origin.
std::vector<MeshVertex> make_sphere_triangles(int slices, int stacks);
// Lines on the plane y = 0 every `spacing` out to +-half_extent, normals up.
std::vector<MeshVertex> make_grid_lines(float spacing, int half_cells);
// Radius 1 disc on the plane y = 0 around the origin, normals up (shadows, the floor).
std::vector<MeshVertex> make_disc_triangles(int segments);
// The square [-1, 1]^2 on the plane y = 0, normals up.
std::vector<MeshVertex> make_square_triangles();

class GlMesh {
 public:
  GlMesh(const std::vector<MeshVertex>& vertices, GLenum primitive);
  ~GlMesh();
  GlMesh(const GlMesh&) = delete;
  GlMesh& operator=(const GlMesh&) = delete;
  void draw() const;
  // Replaces the vertices (trails change every frame).
  void update(const std::vector<MeshVertex>& vertices);

 private:
  GLuint vertex_array_ = 0;
  GLuint vertex_buffer_ = 0;
  GLsizei vertex_count_ = 0;
  GLenum primitive_;
};

}  // namespace mocap::viewer
