#include "pose_source.hpp"

namespace mocap::viewer {

const char* sample_mode_name(SampleMode mode) {
  switch (mode) {
    case SampleMode::raw:
      return "raw";
    case SampleMode::fit:
      return "fit";
    case SampleMode::loop:
      return "loop";
  }
  return "?";
}

}  // namespace mocap::viewer
