#pragma once
// Encoding messages into frames (header + payload). No I/O: frames are appended to a buffer.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "mocap/protocol/messages.hpp"

namespace mocap::protocol {

// A message that cannot be put on the wire (non-finite value, string over 65535 bytes, too many
// elements, payload over kMaxPayloadSize, ...). what() names the message and field.
class EncodeError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Appends one complete frame in the layout of protocol `version` (only CLIPS differs between
// versions: SPEC.md 5.5). Validates every field with the same rules the decoder applies, so
// whatever encodes also decodes. On EncodeError (also for a version outside
// kOldestProtocolVersion..kProtocolVersion) `out` is left as it was.
void encode(const Message& message, std::vector<std::byte>& out,
            std::uint16_t version = kProtocolVersion);

// Hot-path encoders for the server: the pose values come straight from the caller's spans.
struct PoseLayoutView {
  PoseKind kind = PoseKind::dof_values;
  bool velocities = false;
  std::span<const std::uint16_t> bones;
  std::span<const std::uint8_t> values_per_bone;  // same length as bones
};

PoseLayoutView view_of(const PoseLayout& layout) noexcept;

struct PoseStamp {
  std::uint32_t subscription_id = 0;
  std::uint64_t sequence = 0;
  std::uint64_t server_time_ns = 0;
  double clip_time = 0.0;
  std::uint32_t dropped_frames = 0;
};

// How the hot-path encoders treat the doubles (clip times and pose values). `trusted` is for
// values the caller has already checked finite itself (finite inputs are not enough: forward
// kinematics can overflow; mocapd checks every sampled pose): they are copied without the
// per-value check. Layout, counts and sizes are checked either way; a non-finite value encoded
// as trusted is the caller's bug and makes the peer reject the frame as malformed_payload.
enum class ValueCheck : std::uint8_t { finite, trusted };

// POSE frame; `values` holds layout's values_per_pose() doubles.
void encode_pose(std::uint32_t request_id, const PoseStamp& stamp, const PoseLayoutView& layout,
                 std::span<const double> values, std::vector<std::byte>& out,
                 ValueCheck check = ValueCheck::finite);

// POSES frame; `values` holds clip_times.size() * values_per_pose() doubles, time-major.
void encode_poses(std::uint32_t request_id, const PoseLayoutView& layout,
                  std::span<const double> clip_times, std::span<const double> values,
                  std::vector<std::byte>& out, ValueCheck check = ValueCheck::finite);

// Payload bytes of the POSES frame carrying `time_count` poses of `layout` (SPEC.md 5.9: the
// layout, time_count, then per pose its clip time and values), so a server can refuse an
// answer above kMaxPayloadSize before sampling it. Saturates at SIZE_MAX instead of wrapping.
std::size_t poses_payload_size(const PoseLayoutView& layout, std::size_t time_count) noexcept;

// The bytes of a POSES frame before its first pose (header with the payload size, layout,
// time_count) for `time_count` poses of `layout`, checked as encode_poses checks them, so a
// server answering many QUERYs of one shape encodes and checks the layout once. EncodeError as
// encode_poses.
struct PosesPrefix {
  std::vector<std::byte> bytes;
  std::uint32_t time_count = 0;
  std::size_t values_per_pose = 0;
};
PosesPrefix encode_poses_prefix(const PoseLayoutView& layout, std::uint32_t time_count);

// Appends the POSES frame `prefix` describes with `request_id`: the same bytes encode_poses
// gives for trusted values (ValueCheck::trusted), doubles copied as whole arrays. EncodeError
// (and `out` unchanged) when clip_times or values do not have the prefix's counts.
void append_poses(const PosesPrefix& prefix, std::uint32_t request_id,
                  std::span<const double> clip_times, std::span<const double> values,
                  std::vector<std::byte>& out);

// Rewrites the request id and the stamp fields (SPEC.md 5.12: subscription_id, sequence,
// server_time_ns, clip_time, dropped_frames) of one encoded POSE frame in place, so a server
// can encode a pose once and send it to every stream that wants the same one. EncodeError when
// `pose_frame` does not start with a POSE frame or the subscription id is 0.
void overwrite_pose_stamp(std::span<std::byte> pose_frame, std::uint32_t request_id,
                          const PoseStamp& stamp);

}  // namespace mocap::protocol
