#include "hud_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mocap::viewer {

int frame_at(double time_s, double fps, int frame_count) {
  if (!(fps > 0.0) || frame_count <= 0 || !std::isfinite(time_s)) return 0;
  const double frame = std::floor(time_s * fps + 1e-6);
  return static_cast<int>(std::clamp(frame, 0.0, static_cast<double>(frame_count - 1)));
}

std::vector<std::string> hud_lines(const HudInfo& info) {
  char line[256];
  std::vector<std::string> out;
  std::snprintf(line, sizeof line, "clip %s   mode %s", info.clip.c_str(),
                sample_mode_name(info.mode));
  out.emplace_back(line);
  if (info.mode == SampleMode::loop) {
    std::snprintf(line, sizeof line, "t %.3f s   cycle %ld   phase %.3f s", info.time_s, info.cycle,
                  info.phase_s);
    out.emplace_back(line);
    if (info.source_frame) {
      std::snprintf(line, sizeof line, "source frame %d / %d", *info.source_frame,
                    info.frame_count);
      out.emplace_back(line);
    } else if (info.in_transition) {
      out.emplace_back("synthesised transition: no source frame");
    }
  } else {
    std::snprintf(line, sizeof line, "t %.3f s   frame %d / %d", info.time_s,
                  frame_at(info.time_s, info.fps, info.frame_count), info.frame_count);
    out.emplace_back(line);
  }
  if (!info.compare.empty()) out.push_back("compare " + info.compare);
  if (info.ghost && info.mode == SampleMode::loop && info.source_frame) {
    std::snprintf(line, sizeof line, "ghost: raw frame %d moved onto cycle %ld", *info.source_frame,
                  info.cycle);
    out.emplace_back(line);
  } else if (info.ghost) {
    out.emplace_back("ghost: the raw frame at this time");
  }
  return out;
}

std::string timeline_format(const HudInfo& info) {
  char label[96];
  if (info.mode != SampleMode::loop)
    std::snprintf(label, sizeof label, "%%.3f s  frame %d / %d",
                  frame_at(info.time_s, info.fps, info.frame_count), info.frame_count);
  else if (info.source_frame)
    std::snprintf(label, sizeof label, "cycle %ld  %%.3f s  source frame %d", info.cycle,
                  *info.source_frame);
  else
    std::snprintf(label, sizeof label, "cycle %ld  %%.3f s  %s", info.cycle,
                  info.in_transition ? "synthesised transition" : "no source frame");
  return label;
}

}  // namespace mocap::viewer
