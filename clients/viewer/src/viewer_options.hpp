#pragma once
// Command line of mocap-view.

#include <optional>
#include <string>

#include "pose_source.hpp"

namespace mocap::viewer {

enum class CameraKind { track, orbit };
// --compare: the second figure beside the first (offset to the camera's right) or on it.
enum class CompareLayout { side, overlay };

struct ViewerOptions {
  std::string server = "127.0.0.1:47800";
  // The TLS flags (--ca, ...) are main.cpp's: this library has no network code.
  std::string clip;                // empty: the first clip the server lists
  std::optional<SampleMode> mode;  // empty: loop when the clip has one, else fit
  CameraKind camera = CameraKind::track;
  bool ghost = false;   // translucent raw pose over the fitted one
  std::string compare;  // a second clip of the same server, drawn time-locked
  CompareLayout compare_layout = CompareLayout::side;
  bool hud = false;                    // clip, mode, time, frame and cycle in a corner
  bool bone_names = false;             // every bone's name next to it
  double trails_s = 0.0;               // > 0: paths of the feet and the root over this many seconds
  std::optional<double> floor_height;  // empty: the lowest point of the clip's raw frames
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
std::optional<CompareLayout> parse_compare_layout(const std::string& text);
// --floor: a finite number; throws std::invalid_argument naming the flag and the value.
double parse_floor_height(const std::string& text);

}  // namespace mocap::viewer
