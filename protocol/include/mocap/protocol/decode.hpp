#pragma once
// Decoding one frame payload whose header has already been read (FrameParser does both).

#include <cstddef>
#include <optional>
#include <span>
#include <string>

#include "mocap/protocol/messages.hpp"

namespace mocap::protocol {

// Decodes a payload of `type` into `out` and validates every field (lengths and counts against
// the bytes present, enum ranges, finite numbers, no trailing bytes). When `out` already holds
// that alternative its strings and vectors are reused, so a steady stream of POSE or POSES of
// the same shape decodes without allocating. Returns nullopt on success, otherwise a reason
// naming the message and field ("CLIPS.clips[2].fps: must be finite and > 0, got -1"); `out`
// is then valid but unspecified. The error code for such a failure is malformed_payload.
// `version` is the negotiated protocol version, whose layout is read (CLIPS differs, 5.5); one
// this codec does not speak is refused with a reason.
std::optional<std::string> decode_payload(MessageType type, std::span<const std::byte> payload,
                                          Body& out, std::uint16_t version = kProtocolVersion);

}  // namespace mocap::protocol
