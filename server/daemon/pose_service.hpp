#pragma once
// Evaluation of clip poses into protocol value buffers (QUERY batches and POSE frames).
//
// Velocities are central finite differences of the sampled values over +-kVelocityStep clip
// seconds (one-sided at the clip ends), i.e. the slope of the raw clip's piecewise-linear
// (slerp) interpolation; see docs/server.md.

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

inline constexpr double kVelocityStep = 1e-4;  // clip seconds, well inside one 120 fps frame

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

// How a sampled pose is encoded: raw and fit values come from finite, validated clip data at
// times clamped into the clip, so they skip the per-value finiteness check; loop times have no
// upper bound (the root's travel could overflow), so loop values stay checked.
protocol::ValueCheck value_check(protocol::QueryMode mode) noexcept;

// Which evaluator serves fit mode (docs/server.md): world_transforms and world_tips without
// velocities come from FittedWorldJob (float lanes, within 1e-4 of the double reference, the
// same numbers `mocap sample --mode fit` prints); with velocities, and for dof_values and
// local_quaternions, the double FittedSampleJob path (float noise divided by the 2e-4 s
// difference step would swamp the velocities). Also false for a skeleton FittedWorldJob refuses.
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

  // Clamps `time` to [0, duration] (loop mode: to >= 0, any number of cycles on), writes
  // values_per_pose() values, returns the time sampled.
  double sample(double time, std::span<double> out);

 private:
  // Values without velocities, bone blocks back to back.
  void sample_plain(double time, std::span<double> out);
  void sample_local(double time);
  void sample_world(double time);  // world_ from FittedWorldJob or local_ + LocalToWorldJob
  void sample_channels(double time);
  double end_time() const noexcept;  // latest time served; +inf in loop mode

  std::shared_ptr<const LoadedClip> clip_;
  protocol::PoseLayout layout_;
  protocol::QueryMode mode_;
  std::size_t values_per_pose_ = 0;
  bool fast_world_ = false;               // uses_fast_world()
  std::vector<std::size_t> plain_sizes_;  // values per bone without velocities
  std::vector<double> channels_;
  std::vector<motion::LocalPose> local_;
  std::vector<motion::WorldPose> world_;
  std::vector<double> plain_, before_, after_;
};

// Answers a QUERY (already checked by make_layout/check_mode) with an encoded POSES frame, or
// an error when the answer would exceed `max_payload`. Reuses per-thread value buffers (up to
// 8 MiB kept per thread), never a clip.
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
