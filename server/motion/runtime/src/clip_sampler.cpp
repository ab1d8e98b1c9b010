#include "mocap/motion/clip_sampler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mocap::motion {
namespace {

bool is_world(SampleKind kind) noexcept {
  return kind == SampleKind::world_transforms || kind == SampleKind::world_tips;
}

[[noreturn]] void bad_output(const char* what) {
  throw std::invalid_argument(std::string("ClipSampler::sample: ") + what);
}

}  // namespace

const char* sample_mode_name(SampleMode mode) noexcept {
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

bool uses_fast_world(const Clip& clip, SampleMode mode, SampleKind kind, bool rates) {
  if (mode != SampleMode::fit || rates || !is_world(kind) || !clip.fitted) return false;
  std::vector<WorldPose> probe(clip.skeleton.bone_count());
  return FittedWorldJob{.clip = &*clip.fitted, .time = 0.0, .output = probe}.Validate();
}

ClipSampler::ClipSampler(const Clip& clip, SampleMode mode, SampleKind kind, bool rates)
    : clip_(&clip), mode_(mode), kind_(kind), rates_(rates) {
  if (mode_ == SampleMode::fit && !clip.fitted)
    throw std::invalid_argument("ClipSampler: clip \"" + clip.name + "\" has no fitted form");
  if (mode_ == SampleMode::loop && !clip.loop)
    throw std::invalid_argument("ClipSampler: clip \"" + clip.name +
                                "\" has no loop: " + clip.loop_unavailable);
  fast_world_ = motion::uses_fast_world(clip, mode, kind, rates);
  if (is_world(kind_) && !fast_world_) {
    local_.resize(clip.skeleton.bone_count());
    if (rates_) local_rates_.resize(local_.size());
  }
}

double ClipSampler::begin_time() const noexcept {
  if (mode_ == SampleMode::loop) return -std::numeric_limits<double>::infinity();
  return 0.0;
}

double ClipSampler::end_time() const noexcept {
  if (mode_ == SampleMode::loop) return std::numeric_limits<double>::infinity();
  return clip_->raw.duration();
}

double ClipSampler::clamp_time(double time) const noexcept {
  return std::clamp(time, begin_time(), end_time());
}

void ClipSampler::check_output(const ClipSampleOutput& out) const {
  const std::size_t channels = clip_->skeleton.channel_count();
  const std::size_t bones = clip_->skeleton.bone_count();
  switch (kind_) {
    case SampleKind::dof_values:
      if (out.channels.size() != channels) bad_output("channels must hold every channel");
      if (out.channel_rates.size() != (rates_ ? channels : 0))
        bad_output("channel_rates must hold every channel with rates, nothing without");
      return;
    case SampleKind::local_rotations:
      if (out.local.size() != bones) bad_output("local must hold every bone");
      if (out.local_rates.size() != (rates_ ? bones : 0))
        bad_output("local_rates must hold every bone with rates, nothing without");
      return;
    case SampleKind::world_transforms:
    case SampleKind::world_tips:
      if (out.world.size() != bones) bad_output("world must hold every bone");
      if (out.world_rates.size() != (rates_ ? bones : 0))
        bad_output("world_rates must hold every bone with rates, nothing without");
      return;
  }
}

void ClipSampler::sample_channels(double time, std::span<double> out,
                                  std::span<double> rates) const {
  switch (mode_) {
    case SampleMode::fit: {
      const FittedDofSampleJob job{
          .clip = &*clip_->fitted, .time = time, .output = out, .rates = rates};
      if (!job.Run()) throw std::logic_error("FittedDofSampleJob rejected its inputs");
      return;
    }
    case SampleMode::loop: {
      const LoopDofSampleJob job{
          .clip = &*clip_->loop, .time = time, .output = out, .rates = rates};
      if (!job.Run()) throw std::logic_error("LoopDofSampleJob rejected its inputs");
      return;
    }
    case SampleMode::raw: {
      const RawDofSampleJob job{.clip = &clip_->raw, .time = time, .output = out, .rates = rates};
      if (!job.Run()) throw std::logic_error("RawDofSampleJob rejected its inputs");
      return;
    }
  }
}

void ClipSampler::sample_local(double time, std::span<LocalPose> out,
                               std::span<LocalPoseRate> rates) const {
  switch (mode_) {
    case SampleMode::fit: {
      const FittedSampleJob job{
          .clip = &*clip_->fitted, .time = time, .output = out, .rates = rates};
      if (!job.Run()) throw std::logic_error("FittedSampleJob rejected its inputs");
      return;
    }
    case SampleMode::loop: {
      const LoopSampleJob job{.clip = &*clip_->loop, .time = time, .output = out, .rates = rates};
      if (!job.Run()) throw std::logic_error("LoopSampleJob rejected its inputs");
      return;
    }
    case SampleMode::raw: {
      const RawSampleJob job{.clip = &clip_->raw, .time = time, .output = out, .rates = rates};
      if (!job.Run()) throw std::logic_error("RawSampleJob rejected its inputs");
      return;
    }
  }
}

void ClipSampler::sample_world(double time, const ClipSampleOutput& out) {
  if (fast_world_) {
    const FittedWorldJob job{.clip = &*clip_->fitted, .time = time, .output = out.world};
    if (!job.Run()) throw std::logic_error("FittedWorldJob rejected its inputs");
    return;
  }
  sample_local(time, local_, local_rates_);
  const LocalToWorldJob fk{.skeleton = &clip_->skeleton,
                           .input = local_,
                           .output = out.world,
                           .tips = kind_ == SampleKind::world_tips,
                           .input_rates = local_rates_,
                           .output_rates = out.world_rates};
  if (!fk.Run()) throw std::logic_error("LocalToWorldJob rejected its inputs");
}

double ClipSampler::sample(double time, const ClipSampleOutput& out) {
  check_output(out);
  const double clamped = clamp_time(time);
  switch (kind_) {
    case SampleKind::dof_values:
      sample_channels(clamped, out.channels, out.channel_rates);
      break;
    case SampleKind::local_rotations:
      sample_local(clamped, out.local, out.local_rates);
      break;
    case SampleKind::world_transforms:
    case SampleKind::world_tips:
      sample_world(clamped, out);
      break;
  }
  return clamped;
}

}  // namespace mocap::motion
