#include "playback.hpp"

#include <cmath>

namespace mocap::viewer {

void Playback::set_clip(const ClipSummary& clip, SampleMode mode) {
  clip_ = clip;
  mode_ = mode;
  time_ = 0.0;
}

void Playback::set_mode(SampleMode mode) {
  if (mode == SampleMode::loop && !clip_.has_loop) return;
  mode_ = mode;
  seek(time_);
}

void Playback::advance(double wall_dt_s) {
  if (playing) seek(time_ + wall_dt_s * speed);
}

void Playback::seek(double clip_time_s) {
  if (!std::isfinite(clip_time_s)) return;
  // The loop runs on forever (the server repeats it); raw and fit wrap at the clip's end.
  if (mode_ != SampleMode::loop && clip_.duration_s > 0.0) {
    clip_time_s = std::fmod(clip_time_s, clip_.duration_s);
    if (clip_time_s < 0.0) clip_time_s += clip_.duration_s;
  }
  time_ = clip_time_s;
}

void Playback::step_frames(int frames, double fps) {
  playing = false;
  if (!(fps > 0.0)) return;
  seek((std::round(time_ * fps) + frames) / fps);
}

long Playback::cycle() const {
  if (mode_ != SampleMode::loop || !(clip_.loop_period_s > 0.0)) return 0;
  return static_cast<long>(std::floor(time_ / clip_.loop_period_s));
}

double Playback::scrub_length() const {
  if (mode_ == SampleMode::loop && clip_.loop_period_s > 0.0) return clip_.loop_period_s;
  return clip_.duration_s;
}

}  // namespace mocap::viewer
