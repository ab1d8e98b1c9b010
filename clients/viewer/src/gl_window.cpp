#include "gl_window.hpp"

#include <stdexcept>

#include <epoxy/gl.h>
// epoxy/gl.h first: GLFW must not pull in the system GL header.
#include <GLFW/glfw3.h>

namespace mocap::viewer {

namespace {

std::string last_glfw_error() {
  const char* description = nullptr;
  glfwGetError(&description);
  return description ? description : "no description";
}

}  // namespace

GlWindow::GlWindow(int width, int height, const std::string& title, bool visible) {
  if (glfwInit() != GLFW_TRUE)
    throw std::runtime_error("cannot initialise GLFW: " + last_glfw_error());
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_SAMPLES, visible ? 4 : 0);
  window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window_) {
    const std::string why = last_glfw_error();
    glfwTerminate();
    throw std::runtime_error("cannot create an OpenGL 3.3 core window: " + why);
  }
  glfwMakeContextCurrent(window_);
  if (epoxy_gl_version() < 33) {
    glfwDestroyWindow(window_);
    glfwTerminate();
    throw std::runtime_error("OpenGL 3.3 is required");
  }
}

GlWindow::~GlWindow() {
  glfwDestroyWindow(window_);
  glfwTerminate();
}

}  // namespace mocap::viewer
