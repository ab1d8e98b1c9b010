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

// Appends one complete frame. Validates every field with the same rules the decoder applies,
// so whatever encodes also decodes. On EncodeError `out` is left as it was.
void encode(const Message& message, std::vector<std::byte>& out);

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

// POSE frame; `values` holds layout's values_per_pose() doubles.
void encode_pose(std::uint32_t request_id, const PoseStamp& stamp, const PoseLayoutView& layout,
                 std::span<const double> values, std::vector<std::byte>& out);

// POSES frame; `values` holds clip_times.size() * values_per_pose() doubles, time-major.
void encode_poses(std::uint32_t request_id, const PoseLayoutView& layout,
                  std::span<const double> clip_times, std::span<const double> values,
                  std::vector<std::byte>& out);

}  // namespace mocap::protocol
