#pragma once
// What the --hud overlay says: clip, mode, time, frame and loop cycle (no GL, so it is tested
// without a display).

#include <optional>
#include <string>
#include <vector>

#include "pose_source.hpp"

namespace mocap::viewer {

struct HudInfo {
  std::string clip;
  SampleMode mode = SampleMode::fit;
  double time_s = 0.0;
  double fps = 0.0;
  int frame_count = 0;
  // Loop mode: the cycle, the time into it and, when known, the raw frame it came from.
  long cycle = 0;
  double phase_s = 0.0;
  std::optional<int> source_frame;
  bool in_transition = false;  // in the synthesised transition closing the cycle: no source frame
  std::string compare;         // "NAME (mode)" of the --compare clip, empty without one
  bool ghost = false;
};

// Frame shown at `time_s` in raw or fit mode: the last frame at or before it, in the clip.
int frame_at(double time_s, double fps, int frame_count);

std::vector<std::string> hud_lines(const HudInfo& info);

// The timeline scrubber's ImGui format: "%.3f" stands for the time within the clip or cycle.
// Loop mode names the cycle and the source frame, or says the phase is in the synthesised
// transition (which has none).
std::string timeline_format(const HudInfo& info);

}  // namespace mocap::viewer
