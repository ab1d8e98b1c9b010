#pragma once
// A linked GLSL 330 core program; compile and link errors throw with the driver's log.

#include <string>

#include <epoxy/gl.h>
#include <glm/glm.hpp>

namespace mocap::viewer {

class ShaderProgram {
 public:
  ShaderProgram(const char* vertex_source, const char* fragment_source);
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  void use() const { glUseProgram(program_); }
  void set(const char* name, const glm::mat4& value) const;
  void set(const char* name, const glm::vec4& value) const;
  void set(const char* name, const glm::vec3& value) const;
  void set(const char* name, float value) const;

 private:
  GLint location(const char* name) const;
  GLuint program_ = 0;
};

}  // namespace mocap::viewer
