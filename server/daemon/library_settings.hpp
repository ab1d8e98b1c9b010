#pragma once
// [library] settings (config_library.hpp reads and scans them; docs/server.md "A clip library").

#include <filesystem>
#include <string>

#include "mocap/motion/loop_choice.hpp"

namespace mocap::daemon {

// A library file left out, and why (the scan's and the build's reports).
struct SkippedFile {
  std::filesystem::path file;
  std::string why;
};

struct LibrarySettings {
  std::filesystem::path path;  // resolved against the config file's folder
  std::string origin;          // "FILE:LINE:COLUMN: library.path", for errors about the folder
  // Defaults for every library clip: the [[clip]] keys' meanings and checks.
  double fps = 120.0;
  double fit_tolerance = 0.01;
  motion::LoopChoice loop{.kind = motion::LoopChoice::Kind::automatic};
};

}  // namespace mocap::daemon
