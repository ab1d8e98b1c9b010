#pragma once
// A framebuffer object with RGBA8 colour and a depth buffer, for screenshots that do not
// depend on the window's size or visibility.

#include <cstdint>
#include <vector>

#include <epoxy/gl.h>

namespace mocap::viewer {

class OffscreenTarget {
 public:
  OffscreenTarget(int width, int height);  // throws when the FBO is incomplete
  ~OffscreenTarget();
  OffscreenTarget(const OffscreenTarget&) = delete;
  OffscreenTarget& operator=(const OffscreenTarget&) = delete;

  void bind() const;  // also sets the viewport
  // The colour buffer as RGBA, top row first (GL reads bottom row first).
  std::vector<std::uint8_t> read_rgba() const;
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  int width_;
  int height_;
  GLuint framebuffer_ = 0;
  GLuint colour_ = 0;
  GLuint depth_ = 0;
};

}  // namespace mocap::viewer
