#pragma once
// --dump-camera: the exact view and projection of a screenshot as JSON, so a test can project
// known joint positions onto the image. Matrices are column-major arrays of 16 numbers.

#include <filesystem>
#include <string>

#include "camera_view.hpp"

namespace mocap::viewer {

struct CameraDump {
  std::string clip;
  std::string mode;
  std::string camera;
  double time = 0.0;
  int width = 0;
  int height = 0;
  double floor_height = 0.0;  // the floor the scene is drawn on, world units
  CameraPose pose;
  glm::dmat4 view{1.0};
  glm::dmat4 projection{1.0};
};

void write_camera_json(const std::filesystem::path& path, const CameraDump& dump);

}  // namespace mocap::viewer
