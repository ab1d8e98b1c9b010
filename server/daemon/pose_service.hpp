#pragma once
// Evaluation of clip poses into protocol value buffers (QUERY batches and POSE frames).
//
// Velocities are the exact time derivatives the motion jobs write alongside the values (raw:
// the slope of the segment between two frames, the segment starting at a frame time; fit and
// loop: the splines' derivatives), through forward kinematics by the chain rule; SPEC 4.2 and
// docs/server.md.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "clip_store.hpp"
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
std::optional<RequestError> make_layout(const LoadedClip& clip, protocol::PoseKind kind,
                                        bool velocities, const std::vector<std::uint16_t>& bones,
                                        const char* message, protocol::PoseLayout& layout);

// Raw and fit are served for every clip; loop only for a clip with a loop, and not as
// dof_values (the loop library has no per-channel sampler). Errors name the field.
std::optional<RequestError> check_mode(const LoadedClip& clip, protocol::QueryMode mode,
                                       protocol::PoseKind kind, const char* message);

// Which evaluator serves fit mode (docs/server.md): world_transforms and world_tips without
// velocities come from FittedWorldJob (float lanes, within 1e-4 of the double reference, the
// same numbers `mocap sample --mode fit` prints); with velocities (FittedWorldJob has no
// derivatives), and for dof_values and local_quaternions, the double FittedSampleJob path. Also
// false for a skeleton FittedWorldJob refuses.
bool uses_fast_world(const LoadedClip& clip, protocol::QueryMode mode, protocol::PoseKind kind,
                     bool velocities);

// Samples one clip in one mode with one layout; reuses its buffers (one per thread, not
// shared). The mode must have passed check_mode.
class PoseSampler {
 public:
  PoseSampler(std::shared_ptr<const LoadedClip> clip, protocol::PoseLayout layout,
              protocol::QueryMode mode);

  const protocol::PoseLayout& layout() const noexcept { return layout_; }
  protocol::QueryMode mode() const noexcept { return mode_; }
  std::size_t values_per_pose() const noexcept { return values_per_pose_; }
  const LoadedClip& clip() const noexcept { return *clip_; }

  // Clamps `time` to [0, duration] (loop mode: any finite time, any number of cycles either
  // way), writes values_per_pose() values, returns the time sampled.
  double sample(double time, std::span<double> out);

 private:
  // One pose in the layout: each bone's values, then (with velocities) their time derivatives.
  void sample_pose(double time, std::span<double> out);
  void sample_local(double time);
  void sample_world(double time);  // world_ from FittedWorldJob or local_ + LocalToWorldJob
  void sample_channels(double time);
  double begin_time() const noexcept;  // earliest time served; -inf in loop mode
  double end_time() const noexcept;    // latest time served; +inf in loop mode

  std::shared_ptr<const LoadedClip> clip_;
  protocol::PoseLayout layout_;
  protocol::QueryMode mode_;
  std::size_t values_per_pose_ = 0;
  bool fast_world_ = false;  // uses_fast_world()
  std::vector<double> channels_;
  std::vector<motion::LocalPose> local_;
  std::vector<motion::WorldPose> world_;
  // Time derivatives, sized only with velocities (empty spans ask the jobs for none).
  std::vector<double> channel_rates_;
  std::vector<motion::LocalPoseRate> local_rates_;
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
std::string describe_non_finite_pose(const PoseSampler& sampler, double clip_time,
                                     std::size_t value_index, double value);

// Answers a QUERY (already checked by make_layout/check_mode) with an encoded POSES frame, or
// an error when the answer would exceed `max_payload`, or `internal` (logged) when a sampled
// value is not finite. Reuses per-thread value buffers (up to 8 MiB kept per thread), never a
// clip.
std::optional<RequestError> answer_query(std::shared_ptr<const LoadedClip> clip,
                                         const protocol::Query& query, std::uint32_t request_id,
                                         std::vector<std::byte>& frame);

// What answer_query needs, kept by a caller that answers many QUERYs on one thread: the sampler
// survives while clip, mode and layout repeat, so a stream of small QUERYs does not rebuild
// its buffers each time. It holds its clip until a QUERY for another one replaces it.
struct QueryScratch {
  protocol::PoseLayout layout;
  std::vector<std::uint16_t> requested_bones;  // QUERY.bones that produced `layout`
  std::unique_ptr<PoseSampler> sampler;
  std::vector<double> clip_times, values;
  protocol::PosesPrefix prefix;  // the sampler's layout for prefix.time_count poses
};

std::optional<RequestError> answer_query(const std::shared_ptr<const LoadedClip>& clip,
                                         const protocol::Query& query, std::uint32_t request_id,
                                         QueryScratch& scratch, std::vector<std::byte>& frame);

}  // namespace mocap::daemon
