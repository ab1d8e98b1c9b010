#include "mocap/protocol/decode.hpp"

#include "message_codec.hpp"

namespace mocap::protocol {

std::optional<std::string> decode_payload(MessageType type, std::span<const std::byte> payload,
                                          Body& out, std::uint16_t version) {
  if (!is_known_version(version))
    return std::string(message_type_name(type)) + ": protocol version " + std::to_string(version) +
           " is not one this codec speaks";
  if (out.valueless_by_exception() || message_type(out) != type) out = make_body(type);
  try {
    std::visit(
        [&](auto& body) {
          detail::Reader reader(payload, message_type_name(type), version);
          detail::codec(reader, body);
          reader.finish();
        },
        out);
  } catch (const detail::CodecFailure& failure) {
    return failure.reason;
  }
  return std::nullopt;
}

}  // namespace mocap::protocol
