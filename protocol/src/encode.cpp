#include "mocap/protocol/encode.hpp"

#include <string>

#include "message_codec.hpp"

namespace mocap::protocol {
namespace {

// Reserves the header, lets `write_payload` append the payload, then fills in the header.
// Any failure leaves `out` exactly as it was.
template <class WritePayload>
void encode_frame(MessageType type, std::uint32_t request_id, std::vector<std::byte>& out,
                  WritePayload&& write_payload) {
  const std::size_t start = out.size();
  try {
    out.resize(start + kHeaderSize);
    detail::Writer writer(out, message_type_name(type));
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

PoseLayoutView view_of(const PoseLayout& layout) noexcept {
  return {layout.kind, layout.velocities, layout.bones, layout.values_per_bone};
}

void encode(const Message& message, std::vector<std::byte>& out) {
  std::visit(
      [&](const auto& body) {
        encode_frame(message_type(message.body), message.request_id, out,
                     [&](detail::Writer& writer) { detail::codec(writer, body); });
      },
      message.body);
}

void encode_pose(std::uint32_t request_id, const PoseStamp& stamp, const PoseLayoutView& layout,
                 std::span<const double> values, std::vector<std::byte>& out) {
  encode_frame(MessageType::pose, request_id, out,
               [&](detail::Writer& writer) { detail::write_pose(writer, stamp, layout, values); });
}

void encode_poses(std::uint32_t request_id, const PoseLayoutView& layout,
                  std::span<const double> clip_times, std::span<const double> values,
                  std::vector<std::byte>& out) {
  encode_frame(MessageType::poses, request_id, out, [&](detail::Writer& writer) {
    detail::write_poses(writer, layout, clip_times, values);
  });
}

}  // namespace mocap::protocol
