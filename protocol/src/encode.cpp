#include "mocap/protocol/encode.hpp"

#include <cstring>
#include <limits>
#include <string>

#include "message_codec.hpp"

namespace mocap::protocol {
namespace {

// Reserves the header, lets `write_payload` append the payload, then fills in the header.
// Any failure leaves `out` exactly as it was.
template <class WritePayload>
void encode_frame(MessageType type, std::uint32_t request_id, std::vector<std::byte>& out,
                  WritePayload&& write_payload, std::uint16_t version = kProtocolVersion) {
  const std::size_t start = out.size();
  try {
    out.resize(start + kHeaderSize);
    if (!is_known_version(version))
      throw detail::CodecFailure{std::string(message_type_name(type)) + ": protocol version " +
                                 std::to_string(version) + " is not one this codec speaks"};
    detail::Writer writer(out, message_type_name(type), version);
    write_payload(writer);
    const std::size_t payload_size = out.size() - start - kHeaderSize;
    if (payload_size > kMaxPayloadSize) {
      writer.fail("", "payload of " + std::to_string(payload_size) + " bytes exceeds the " +
                          std::to_string(kMaxPayloadSize) + "-byte limit");
    }
    const FrameHeader header{static_cast<std::uint32_t>(payload_size),
                             static_cast<std::uint16_t>(type), 0, request_id};
    write_header(header, std::span<std::byte, kHeaderSize>(out.data() + start, kHeaderSize));
  } catch (const detail::CodecFailure& failure) {
    out.resize(start);
    throw EncodeError(failure.reason);
  } catch (...) {
    out.resize(start);
    throw;
  }
}

}  // namespace

std::size_t poses_payload_size(const PoseLayoutView& layout, std::size_t time_count) noexcept {
  std::size_t values_per_pose = 0;
  for (const std::uint8_t count : layout.values_per_bone) values_per_pose += count;
  const std::size_t layout_bytes = 4 + 3 * layout.bones.size() + 4;  // kind..bones, time_count
  const std::size_t pose_bytes = 8 * (1 + values_per_pose);          // clip time, values
  constexpr std::size_t kMax = std::numeric_limits<std::size_t>::max();
  if (time_count > (kMax - layout_bytes) / pose_bytes) return kMax;
  return layout_bytes + time_count * pose_bytes;
}

PoseLayoutView view_of(const PoseLayout& layout) noexcept {
  return {layout.kind, layout.velocities, layout.bones, layout.values_per_bone};
}

void encode(const Message& message, std::vector<std::byte>& out, std::uint16_t version) {
  std::visit(
      [&](const auto& body) {
        encode_frame(
            message_type(message.body), message.request_id, out,
            [&](detail::Writer& writer) { detail::codec(writer, body); }, version);
      },
      message.body);
}

void encode_pose(std::uint32_t request_id, const PoseStamp& stamp, const PoseLayoutView& layout,
                 std::span<const double> values, std::vector<std::byte>& out, ValueCheck check) {
  out.reserve(out.size() + kHeaderSize + 40 + 3 * layout.bones.size() + 8 * values.size());
  encode_frame(MessageType::pose, request_id, out, [&](detail::Writer& writer) {
    detail::write_pose(writer, stamp, layout, values, detail::real_rule_for(check));
  });
}

void encode_poses(std::uint32_t request_id, const PoseLayoutView& layout,
                  std::span<const double> clip_times, std::span<const double> values,
                  std::vector<std::byte>& out, ValueCheck check) {
  out.reserve(out.size() + kHeaderSize + 8 + 3 * layout.bones.size() + 8 * clip_times.size() +
              8 * values.size());
  encode_frame(MessageType::poses, request_id, out, [&](detail::Writer& writer) {
    detail::write_poses(writer, layout, clip_times, values, detail::real_rule_for(check));
  });
}

PosesPrefix encode_poses_prefix(const PoseLayoutView& layout, std::uint32_t time_count) {
  PosesPrefix prefix;
  prefix.time_count = time_count;
  prefix.values_per_pose = 0;
  for (const std::uint8_t count : layout.values_per_bone) prefix.values_per_pose += count;
  // Encoded (and checked) once with zero poses' worth of values, then cut after time_count.
  const std::vector<double> clip_times(time_count, 0.0);
  const std::vector<double> values(clip_times.size() * prefix.values_per_pose, 0.0);
  encode_poses(0, layout, clip_times, values, prefix.bytes, ValueCheck::trusted);
  prefix.bytes.resize(kHeaderSize + poses_payload_size(layout, 0));
  return prefix;
}

void append_poses(const PosesPrefix& prefix, std::uint32_t request_id,
                  std::span<const double> clip_times, std::span<const double> values,
                  std::vector<std::byte>& out) {
  const std::size_t per_pose = prefix.values_per_pose;
  if (clip_times.size() != prefix.time_count || values.size() != clip_times.size() * per_pose)
    throw EncodeError("POSES: " + std::to_string(clip_times.size()) + " times and " +
                      std::to_string(values.size()) + " values for a shape of " +
                      std::to_string(prefix.time_count) + " poses of " + std::to_string(per_pose));
  const std::size_t start = out.size();
  out.resize(start + prefix.bytes.size() + 8 * (clip_times.size() + values.size()));
  std::byte* at = out.data() + start;
  std::memcpy(at, prefix.bytes.data(), prefix.bytes.size());
  detail::store_le(at + 12, request_id);
  at += prefix.bytes.size();
  for (std::size_t t = 0; t < clip_times.size(); ++t) {
    detail::store_le(at, clip_times[t]);
    detail::store_le_doubles(at + 8, values.data() + t * per_pose, per_pose);
    at += 8 * (1 + per_pose);
  }
}

void overwrite_pose_stamp(std::span<std::byte> pose_frame, std::uint32_t request_id,
                          const PoseStamp& stamp) {
  if (pose_frame.size() < kHeaderSize + 32)
    throw EncodeError("POSE: frame of " + std::to_string(pose_frame.size()) +
                      " bytes is too short to hold a stamp");
  std::byte* const at = pose_frame.data();
  if (!has_magic_prefix(pose_frame.first(4)) ||
      detail::load_le<std::uint16_t>(at + 8) != static_cast<std::uint16_t>(MessageType::pose))
    throw EncodeError("POSE: the frame to restamp is not a POSE frame");
  if (stamp.subscription_id == 0) throw EncodeError("POSE.subscription_id: must not be 0");
  detail::store_le(at + 12, request_id);
  std::byte* const payload = at + kHeaderSize;
  detail::store_le(payload + 0, stamp.subscription_id);
  detail::store_le(payload + 4, stamp.sequence);
  detail::store_le(payload + 12, stamp.server_time_ns);
  detail::store_le(payload + 20, stamp.clip_time);
  detail::store_le(payload + 28, stamp.dropped_frames);
}

}  // namespace mocap::protocol
