#pragma once
// Command line of mocap-view.

#include <optional>
#include <string>

#include "pose_source.hpp"

namespace mocap::viewer {

enum class CameraKind { track, orbit };

struct ViewerOptions {
  std::string server = "127.0.0.1:47800";
  std::string clip;                // empty: the first clip the server lists
  std::optional<SampleMode> mode;  // empty: loop when the clip has one, else fit
  CameraKind camera = CameraKind::track;
  bool ghost = false;  // translucent raw pose over the fitted one
  int width = 1280;
  int height = 720;
  // Off-screen mode: render one frame at `time` and exit.
  std::string screenshot_path;
  double time = 0.0;
  std::string dump_camera_path;  // JSON with the view and projection of that frame
};

// "1280x720" -> {1280, 720}; throws std::invalid_argument naming the flag and the value.
std::pair<int, int> parse_size(const std::string& text);
std::optional<SampleMode> parse_sample_mode(const std::string& text);

}  // namespace mocap::viewer
