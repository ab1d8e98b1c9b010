#include "rig_playback.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "mocap/motion/acclaim.hpp"

namespace mocap::daemon {
namespace {

protocol::QueryMode mode_of(const std::string& name) {
  if (name == "fit") return protocol::QueryMode::fit;
  if (name == "raw") return protocol::QueryMode::raw;
  if (name == "loop") return protocol::QueryMode::loop;
  throw std::runtime_error(fmt::format("rig.mode: \"{}\" is not raw, fit or loop", name));
}

LayoutSampler make_sampler(const std::shared_ptr<const motion::Clip>& clip,
                           protocol::QueryMode mode) {
  if (auto error = check_mode(*clip, mode, protocol::PoseKind::dof_values, "rig"))
    throw std::runtime_error(error->text);
  protocol::PoseLayout layout;
  if (auto error = make_layout(*clip, protocol::PoseKind::dof_values, false, {}, "rig", layout))
    throw std::runtime_error(error->text);
  return LayoutSampler(clip, std::move(layout), mode);
}

}  // namespace

std::vector<std::string> channel_labels(const motion::Skeleton& skeleton) {
  std::vector<std::string> labels(skeleton.channel_count());
  for (std::size_t b = 0; b < skeleton.bone_count(); ++b) {
    const std::span<const motion::Dof> dofs = skeleton.bone_dofs(b);
    const std::size_t first = skeleton.channel_offsets()[b];
    for (std::size_t d = 0; d < dofs.size(); ++d)
      labels[first + d] = skeleton.bone_name(b) + "." + std::string(motion::dof_name(dofs[d]));
  }
  return labels;
}

RigPlayback::RigPlayback(const RigSettings& settings, std::shared_ptr<const motion::Clip> clip,
                         const rig::RigConfig& config)
    : clip_(std::move(clip)),
      sampler_(make_sampler(clip_, mode_of(settings.mode))),
      mapping_([&] {
        const std::vector<std::string> labels = channel_labels(clip_->skeleton);
        try {
          return rig::ChannelMapping(config, labels);
        } catch (const std::invalid_argument& e) {
          throw std::runtime_error(fmt::format("clip \"{}\": {}", clip_->name, e.what()));
        }
      }()),
      speed_(settings.speed),
      loop_(settings.loop),
      endless_(settings.mode == "loop") {
  channels_.resize(sampler_.values_per_pose());
  const std::vector<std::string> labels = channel_labels(clip_->skeleton);
  std::set<std::string> wanted;
  for (const rig::ActuatorConfig& actuator : config.actuators)
    for (const rig::SourceTerm& term : actuator.source) wanted.insert(term.channel);
  for (std::size_t c = 0; c < labels.size(); ++c)
    if (wanted.count(labels[c])) {
      used_index_.push_back(c);
      used_names_.push_back(labels[c]);
    }
  used_values_.resize(used_index_.size());
  if (!seek(settings.start_time))
    throw std::runtime_error(
        fmt::format("rig.start_time: {} s is past the end of clip \"{}\" "
                    "({:.3f} s) and rig.loop is false",
                    settings.start_time, clip_->name, duration()));
}

bool RigPlayback::seek(double time) {
  if (!std::isfinite(time) || time < 0.0) return false;
  const double length = duration();
  if (endless_) {
    time_ = time;
  } else if (loop_) {
    time_ = length > 0.0 ? std::fmod(time, length) : 0.0;
  } else {
    if (time > length) return false;
    time_ = time;
  }
  finished_ = !wraps() && time_ >= length;
  return true;
}

void RigPlayback::advance(double dt) {
  if (finished_ || !(dt > 0.0)) return;
  const double length = duration();
  time_ += speed_ * dt;
  if (endless_ || time_ < length) return;
  if (loop_ && length > 0.0) {
    time_ = std::fmod(time_, length);
  } else {
    time_ = length;
    finished_ = true;
  }
}

void RigPlayback::rewind_if_finished() {
  if (finished_) {
    time_ = 0.0;
    finished_ = false;
  }
}

void RigPlayback::evaluate(std::span<double> source_values) {
  sampler_.sample(time_, channels_);
  mapping_.combine(channels_, source_values);
  for (std::size_t i = 0; i < used_index_.size(); ++i) used_values_[i] = channels_[used_index_[i]];
}

}  // namespace mocap::daemon
