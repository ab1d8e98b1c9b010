#pragma once
// GLFW initialisation and an OpenGL 3.3 core window (hidden for screenshots). Failures throw
// std::runtime_error with GLFW's own description (e.g. "X11: The DISPLAY environment
// variable is missing").

#include <string>

struct GLFWwindow;

namespace mocap::viewer {

class GlWindow {
 public:
  GlWindow(int width, int height, const std::string& title, bool visible);
  ~GlWindow();
  GlWindow(const GlWindow&) = delete;
  GlWindow& operator=(const GlWindow&) = delete;
  GLFWwindow* handle() const { return window_; }

 private:
  GLFWwindow* window_ = nullptr;
};

}  // namespace mocap::viewer
