#include "pose_service.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::daemon {
namespace {

constexpr std::size_t kPrefixedTimeCount = 8;           // QUERYs answered with a cached prefix
constexpr std::size_t kKeptWorkerValues = 1024 * 1024;  // doubles a worker keeps (8 MiB)

void put_quat(const glm::dquat& q, double*& out) {
  *out++ = q.x;
  *out++ = q.y;
  *out++ = q.z;
  *out++ = q.w;
}

void put_vec(const glm::dvec3& v, double*& out) {
  *out++ = v.x;
  *out++ = v.y;
  *out++ = v.z;
}

}  // namespace

std::optional<RequestError> check_mode(const motion::Clip& clip, protocol::QueryMode mode,
                                       protocol::PoseKind kind, const char* message) {
  if (mode != protocol::QueryMode::loop) return std::nullopt;
  if (!clip.loop)
    return RequestError{protocol::ErrorCode::unsupported,
                        fmt::format("{}.mode: clip \"{}\" has no loop: {}", message, clip.name,
                                    clip.loop_unavailable)};
  (void)kind;  // every kind, dof_values included (LoopDofSampleJob)
  return std::nullopt;
}

std::optional<RequestError> make_layout(const motion::Clip& clip, protocol::PoseKind kind,
                                        bool velocities, const std::vector<std::uint16_t>& bones,
                                        const char* message, protocol::PoseLayout& layout) {
  const std::size_t bone_count = clip.skeleton.bone_count();
  layout.kind = kind;
  layout.velocities = velocities;
  layout.bones.clear();
  layout.values_per_bone.clear();
  if (bones.empty()) {
    for (std::size_t b = 0; b < bone_count; ++b)
      layout.bones.push_back(static_cast<std::uint16_t>(b));
  } else {
    std::vector<bool> seen(bone_count, false);
    for (std::size_t i = 0; i < bones.size(); ++i) {
      const std::uint16_t bone = bones[i];
      if (bone >= bone_count)
        return RequestError{protocol::ErrorCode::invalid_argument,
                            fmt::format("{}.bones[{}]: bone index {} out of range (clip \"{}\" "
                                        "has {} bones)",
                                        message, i, bone, clip.name, bone_count)};
      if (seen[bone])
        return RequestError{protocol::ErrorCode::invalid_argument,
                            fmt::format("{}.bones[{}]: bone index {} repeated", message, i, bone)};
      seen[bone] = true;
      layout.bones.push_back(bone);
    }
  }
  for (const std::uint16_t bone : layout.bones)
    layout.values_per_bone.push_back(static_cast<std::uint8_t>(
        protocol::values_per_bone(kind, clip.skeleton.bone(bone).channel_count, velocities)));
  return std::nullopt;
}

motion::SampleMode sample_mode(protocol::QueryMode mode) noexcept {
  switch (mode) {
    case protocol::QueryMode::fit:
      return motion::SampleMode::fit;
    case protocol::QueryMode::loop:
      return motion::SampleMode::loop;
    default:
      return motion::SampleMode::raw;
  }
}

motion::SampleKind sample_kind(protocol::PoseKind kind) noexcept {
  switch (kind) {
    case protocol::PoseKind::local_quaternions:
      return motion::SampleKind::local_rotations;
    case protocol::PoseKind::world_transforms:
      return motion::SampleKind::world_transforms;
    case protocol::PoseKind::world_tips:
      return motion::SampleKind::world_tips;
    default:
      return motion::SampleKind::dof_values;
  }
}

LayoutSampler::LayoutSampler(std::shared_ptr<const motion::Clip> clip, protocol::PoseLayout layout,
                             protocol::QueryMode mode)
    : clip_(std::move(clip)),
      layout_(std::move(layout)),
      mode_(mode),
      values_per_pose_(layout_.values_per_pose()),
      sampler_(*clip_, sample_mode(mode_), sample_kind(layout_.kind), layout_.velocities) {
  const std::size_t bones = clip_->skeleton.bone_count();
  const std::size_t rate_bones = layout_.velocities ? bones : 0;
  switch (sampler_.kind()) {
    case motion::SampleKind::dof_values:
      channels_.resize(clip_->skeleton.channel_count());
      channel_rates_.resize(layout_.velocities ? channels_.size() : 0);
      break;
    case motion::SampleKind::local_rotations:
      local_.resize(bones);
      local_rates_.resize(rate_bones);
      break;
    case motion::SampleKind::world_transforms:
    case motion::SampleKind::world_tips:
      world_.resize(bones);
      world_rates_.resize(rate_bones);
      break;
  }
}

void LayoutSampler::pack_pose(std::span<double> out) const {
  const bool rates = layout_.velocities;
  double* cursor = out.data();
  if (layout_.kind == protocol::PoseKind::dof_values) {
    for (const std::uint16_t bone : layout_.bones) {
      const motion::BoneConstants& constants = clip_->skeleton.bone(bone);
      for (std::size_t k = 0; k < constants.channel_count; ++k)
        *cursor++ = channels_[constants.channel_offset + k];
      if (rates)
        for (std::size_t k = 0; k < constants.channel_count; ++k)
          *cursor++ = channel_rates_[constants.channel_offset + k];
    }
    return;
  }
  if (layout_.kind == protocol::PoseKind::local_quaternions) {
    for (const std::uint16_t bone : layout_.bones) {
      put_quat(local_[bone].rotation, cursor);
      if (rates) put_quat(local_rates_[bone].rotation, cursor);
    }
    return;
  }
  for (const std::uint16_t bone : layout_.bones) {
    if (layout_.kind == protocol::PoseKind::world_transforms) {
      put_quat(world_[bone].rotation, cursor);
      put_vec(world_[bone].origin, cursor);
      if (rates) {
        put_quat(world_rates_[bone].rotation, cursor);
        put_vec(world_rates_[bone].origin, cursor);
      }
    } else {
      put_vec(world_[bone].tip, cursor);
      if (rates) put_vec(world_rates_[bone].tip, cursor);
    }
  }
}

std::size_t first_non_finite(std::span<const double> values) noexcept {
  // x - x is +0 for every finite x and NaN for an infinity or NaN, and NaN survives additions,
  // so a block is summed four lanes at a time (GCC vector extension; no fast-math here, so the
  // subtraction is not folded away) and only a block whose sum is NaN is looked at value by value.
  using Lanes = double __attribute__((vector_size(32)));
  std::size_t i = 0;
  for (; i + 16 <= values.size(); i += 16) {
    Lanes a, b, c, d;
    std::memcpy(&a, values.data() + i, sizeof a);
    std::memcpy(&b, values.data() + i + 4, sizeof b);
    std::memcpy(&c, values.data() + i + 8, sizeof c);
    std::memcpy(&d, values.data() + i + 12, sizeof d);
    const Lanes sum = ((a - a) + (b - b)) + ((c - c) + (d - d));
    if (std::isnan(sum[0] + sum[1] + sum[2] + sum[3])) break;
  }
  for (; i < values.size(); ++i)
    if (!std::isfinite(values[i])) return i;
  return values.size();
}

std::string describe_non_finite_pose(const LayoutSampler& sampler, double clip_time,
                                     std::size_t value_index, double value) {
  const protocol::PoseLayout& layout = sampler.layout();
  std::size_t bone_slot = 0;
  std::size_t first_value = 0;
  while (bone_slot + 1 < layout.bones.size() &&
         value_index >= first_value + layout.values_per_bone[bone_slot])
    first_value += layout.values_per_bone[bone_slot++];
  const std::uint16_t bone = layout.bones.empty() ? 0 : layout.bones[bone_slot];
  return fmt::format(
      "clip \"{}\" ({} mode, {}): the pose at clip time {} is not finite (bone {} \"{}\", "
      "value {} of its {}: {})",
      sampler.clip().name, protocol::query_mode_name(sampler.mode()),
      protocol::pose_kind_name(layout.kind), clip_time, bone,
      sampler.clip().skeleton.bone_name(bone), value_index - first_value,
      layout.bones.empty() ? 0 : layout.values_per_bone[bone_slot], value);
}

double LayoutSampler::sample(double time, std::span<double> out) {
  // Spans made here, not kept: a moved sampler's buffers are elsewhere.
  const double clamped = sampler_.sample(time, {.channels = channels_,
                                                .channel_rates = channel_rates_,
                                                .local = local_,
                                                .local_rates = local_rates_,
                                                .world = world_,
                                                .world_rates = world_rates_});
  pack_pose(out.first(values_per_pose_));
  return clamped;
}

std::optional<RequestError> answer_query(std::shared_ptr<const motion::Clip> clip,
                                         const protocol::Query& query, std::uint32_t request_id,
                                         std::vector<std::byte>& frame) {
  // Worker threads answer the big batches: their value buffers stay between batches (a fresh
  // multi-megabyte vector costs page faults and zero-fill each time), but no clip stays held.
  thread_local QueryScratch scratch;
  struct Release {
    QueryScratch& scratch;
    ~Release() {
      scratch.sampler.reset();
      if (scratch.values.capacity() > kKeptWorkerValues) {
        scratch.values = {};
        scratch.clip_times = {};
      }
    }
  } release{scratch};
  return answer_query(clip, query, request_id, scratch, frame);
}

std::optional<RequestError> answer_query(const std::shared_ptr<const motion::Clip>& clip,
                                         const protocol::Query& query, std::uint32_t request_id,
                                         QueryScratch& scratch, std::vector<std::byte>& frame) {
  // A repeat of the previous QUERY's clip, mode and layout request reuses its checked layout and
  // sampler (a pipelined stream of small QUERYs spends real time rebuilding them).
  const bool same_request =
      scratch.sampler && &scratch.sampler->clip() == clip.get() &&
      scratch.sampler->mode() == query.mode && scratch.layout.kind == query.kind &&
      scratch.layout.velocities == query.velocities && scratch.requested_bones == query.bones;
  if (!same_request) {
    scratch.sampler.reset();
    if (auto error =
            make_layout(*clip, query.kind, query.velocities, query.bones, "QUERY", scratch.layout))
      return error;
    scratch.requested_bones = query.bones;
    scratch.sampler = std::make_unique<LayoutSampler>(clip, scratch.layout, query.mode);
  }
  LayoutSampler& sampler = *scratch.sampler;
  const std::size_t per_pose = sampler.values_per_pose();
  const std::size_t payload =
      protocol::poses_payload_size(protocol::view_of(sampler.layout()), query.times.size());
  if (payload > protocol::kMaxPayloadSize)
    return RequestError{
        protocol::ErrorCode::invalid_argument,
        fmt::format("QUERY.times: {} time points x {} values need a {} byte "
                    "POSES payload, above the {} byte limit; split the batch",
                    query.times.size(), per_pose, payload, protocol::kMaxPayloadSize)};
  scratch.clip_times.resize(query.times.size());
  scratch.values.resize(query.times.size() * per_pose);
  for (std::size_t i = 0; i < query.times.size(); ++i)
    scratch.clip_times[i] =
        sampler.sample(query.times[i], std::span(scratch.values).subspan(i * per_pose, per_pose));
  if (const std::size_t bad = first_non_finite(scratch.values); bad != scratch.values.size()) {
    const std::size_t pose = bad / per_pose;
    std::string text = fmt::format("QUERY.times[{}]: {}; nothing sent", pose,
                                   describe_non_finite_pose(sampler, scratch.clip_times[pose],
                                                            bad % per_pose, scratch.values[bad]));
    spdlog::error("{}", text);
    return RequestError{protocol::ErrorCode::internal, std::move(text)};
  }
  // Checked values (above; clip times are finite requests or clamped into the clip) are encoded
  // as trusted. Big batches (the worker pool's) encode in one pass; a prefix would cost a
  // second encode.
  if (query.times.size() > kPrefixedTimeCount) {
    protocol::encode_poses(request_id, protocol::view_of(sampler.layout()), scratch.clip_times,
                           scratch.values, frame, protocol::ValueCheck::trusted);
    return std::nullopt;
  }
  // The layout is encoded and checked once per shape, then only copied.
  if (!same_request || scratch.prefix.time_count != query.times.size() ||
      scratch.prefix.bytes.empty())
    scratch.prefix = protocol::encode_poses_prefix(protocol::view_of(sampler.layout()),
                                                   static_cast<std::uint32_t>(query.times.size()));
  protocol::append_poses(scratch.prefix, request_id, scratch.clip_times, scratch.values, frame);
  return std::nullopt;
}

}  // namespace mocap::daemon
