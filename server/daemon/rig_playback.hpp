#pragma once
// The motion a rig follows: one clip played at a speed from a start time, optionally wrapping
// at the end, evaluated with the server's LayoutSampler (dof_values, AMC units) and mapped to one
// source value per actuator with the rig's ChannelMapping. Used by the rig thread only.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "clip_store.hpp"
#include "mocap/rig/channel_mapping.hpp"
#include "mocap/rig/rig_config.hpp"
#include "pose_service.hpp"
#include "rig_settings.hpp"

namespace mocap::daemon {

// "lfemur.rx" per channel of the skeleton, in the AMC frame layout.
std::vector<std::string> channel_labels(const motion::Skeleton& skeleton);

class RigPlayback {
 public:
  // Throws std::runtime_error when the clip cannot be played in `settings.mode` or a mapped
  // channel does not exist in it (naming the actuator and the channel).
  RigPlayback(const RigSettings& settings, std::shared_ptr<const motion::Clip> clip,
              const rig::RigConfig& config);

  const std::string& clip_name() const { return clip_->name; }
  double duration() const { return clip_->raw.duration(); }
  double time() const { return time_; }
  // The time wraps at the clip end (loop), or runs on for ever (mode loop: cycles repeat).
  bool wraps() const { return loop_ || endless_; }
  bool finished() const { return finished_; }
  // Clip seconds; with loop the time wraps into [0, duration) (mode loop: any time >= 0).
  // Returns false (and changes nothing) for a non-finite or negative time, or one past the
  // end without loop.
  bool seek(double time);
  // Moves on by speed x dt seconds of wall time; without loop it stops at the end (finished).
  void advance(double dt);
  void rewind_if_finished();

  // Samples the clip at time() and writes one source value per actuator.
  void evaluate(std::span<double> source_values);
  // The mapped channels (names and the values of the last evaluate()), for the command log.
  const std::vector<std::string>& used_channels() const { return used_names_; }
  const std::vector<double>& used_values() const { return used_values_; }

 private:
  std::shared_ptr<const motion::Clip> clip_;
  LayoutSampler sampler_;
  rig::ChannelMapping mapping_;
  double speed_;
  bool loop_;
  bool endless_;  // mode loop: the travelling loop has no end, time is not wrapped
  double time_ = 0.0;
  bool finished_ = false;
  std::vector<double> channels_;
  std::vector<std::size_t> used_index_;
  std::vector<std::string> used_names_;
  std::vector<double> used_values_;
};

}  // namespace mocap::daemon
