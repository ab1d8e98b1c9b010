#pragma once
// Playback clock of the interactive viewer: play/pause, scrub, speed, and where the time
// wraps for each mode (raw/fit repeat the clip; loop runs on, counting cycles).

#include "pose_source.hpp"

namespace mocap::viewer {

class Playback {
 public:
  void set_clip(const ClipSummary& clip, SampleMode mode);
  void advance(double wall_dt_s);
  void seek(double clip_time_s);
  // Pauses and moves `frames` frames from the frame nearest the current time (the panel's
  // step buttons and the arrow keys).
  void step_frames(int frames, double fps);

  double time() const { return time_; }
  bool playing = true;
  double speed = 1.0;
  SampleMode mode() const { return mode_; }
  void set_mode(SampleMode mode);
  // Loop mode: whole cycles since time 0 (negative before it); 0 otherwise.
  long cycle() const;
  // Scrub range of the current mode: the clip, or one loop period in loop mode.
  double scrub_length() const;
  const ClipSummary& clip() const { return clip_; }

 private:
  ClipSummary clip_;
  SampleMode mode_ = SampleMode::fit;
  double time_ = 0.0;
};

}  // namespace mocap::viewer
