#pragma once
// Evaluation of clip poses into protocol value buffers (QUERY batches and POSE frames).
//
// The values and velocities are motion::ClipSampler's (mocap/motion/clip_sampler.hpp): exact
// time derivatives of what the motion jobs write, SPEC 4.2 and docs/server.md. This file adds
// the protocol's rules: which bones, in which order, how each bone's values are laid out.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "clip_store.hpp"
#include "mocap/motion/clip_sampler.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/messages.hpp"

namespace mocap::daemon {

// A request that cannot be served: the ERROR code and a text naming the field.
struct RequestError {
  protocol::ErrorCode code = protocol::ErrorCode::invalid_argument;
  std::string text;
};

// Builds the output layout for `bones` (empty: all bones in ASF order). Checks that every index
// exists and none repeats; `message` names the request in the error text ("QUERY").
std::optional<RequestError> make_layout(const motion::Clip& clip, protocol::PoseKind kind,
                                        bool velocities, const std::vector<std::uint16_t>& bones,
                                        const char* message, protocol::PoseLayout& layout);

// Raw and fit are served for every clip; loop only for a clip with a loop, and not as
// dof_values (the loop library has no per-channel sampler). Errors name the field.
std::optional<RequestError> check_mode(const motion::Clip& clip, protocol::QueryMode mode,
                                       protocol::PoseKind kind, const char* message);

// The motion-level mode and kind of a protocol request (the same names; local_quaternions is
// motion::SampleKind::local_rotations).
motion::SampleMode sample_mode(protocol::QueryMode mode) noexcept;
motion::SampleKind sample_kind(protocol::PoseKind kind) noexcept;

// Samples one clip in one mode with one layout: one motion::ClipSampler (which picks the
// evaluator, docs/server.md: fit-mode world kinds without velocities from FittedWorldJob, the
// same numbers `mocap sample --mode fit` prints) and the packing of its whole-skeleton result
// into the layout's bones and value order. Reuses its buffers (one per thread, not shared). The
// mode must have passed check_mode.
class LayoutSampler {
 public:
  LayoutSampler(std::shared_ptr<const motion::Clip> clip, protocol::PoseLayout layout,
                protocol::QueryMode mode);

  const protocol::PoseLayout& layout() const noexcept { return layout_; }
  protocol::QueryMode mode() const noexcept { return mode_; }
  std::size_t values_per_pose() const noexcept { return values_per_pose_; }
  const motion::Clip& clip() const noexcept { return *clip_; }

  // Clamps `time` to [0, duration] (loop mode: any finite time, any number of cycles either
  // way), writes values_per_pose() values, returns the time sampled.
  double sample(double time, std::span<double> out);

 private:
  // One pose in the layout: each bone's values, then (with velocities) their time derivatives.
  void pack_pose(std::span<double> out) const;

  std::shared_ptr<const motion::Clip> clip_;
  protocol::PoseLayout layout_;
  protocol::QueryMode mode_;
  std::size_t values_per_pose_ = 0;
  motion::ClipSampler sampler_;
  // The whole skeleton's result of the layout's kind; rates sized only with velocities.
  std::vector<double> channels_, channel_rates_;
  std::vector<motion::LocalPose> local_;
  std::vector<motion::LocalPoseRate> local_rates_;
  std::vector<motion::WorldPose> world_;
  std::vector<motion::WorldPoseRate> world_rates_;
};

// Every pose the server sends is checked finite as it is sampled, so it is encoded with
// ValueCheck::trusted. Finite, bounded clip data is not enough: the loop cannot be evaluated at
// every finite time (its pose is NaN near 1e308 s), and fit-mode world kinds are computed in
// single precision. Returns the index of the first value that is not finite, or values.size()
// when every one is; whole blocks are tested without a branch, so the check costs little next
// to sampling.
std::size_t first_non_finite(std::span<const double> values) noexcept;

// Names what a non-finite pose is: clip, mode, kind, clip time, and the bone and value within
// the pose (`value_index` into the sampler's values_per_pose()).
std::string describe_non_finite_pose(const LayoutSampler& sampler, double clip_time,
                                     std::size_t value_index, double value);

// Answers a QUERY (already checked by make_layout/check_mode) with an encoded POSES frame, or
// an error when the answer would exceed `max_payload`, or `internal` (logged) when a sampled
// value is not finite. Reuses per-thread value buffers (up to 8 MiB kept per thread), never a
// clip.
std::optional<RequestError> answer_query(std::shared_ptr<const motion::Clip> clip,
                                         const protocol::Query& query, std::uint32_t request_id,
                                         std::vector<std::byte>& frame);

// What answer_query needs, kept by a caller that answers many QUERYs on one thread: the sampler
// survives while clip, mode and layout repeat, so a stream of small QUERYs does not rebuild
// its buffers each time. It holds its clip until a QUERY for another one replaces it.
struct QueryScratch {
  protocol::PoseLayout layout;
  std::vector<std::uint16_t> requested_bones;  // QUERY.bones that produced `layout`
  std::unique_ptr<LayoutSampler> sampler;
  std::vector<double> clip_times, values;
  protocol::PosesPrefix prefix;  // the sampler's layout for prefix.time_count poses
};

std::optional<RequestError> answer_query(const std::shared_ptr<const motion::Clip>& clip,
                                         const protocol::Query& query, std::uint32_t request_id,
                                         QueryScratch& scratch, std::vector<std::byte>& frame);

}  // namespace mocap::daemon
