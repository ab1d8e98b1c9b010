#pragma once
// Wire-level constants of the mocapd pose protocol: frame header, message type codes and
// error codes. protocol/SPEC.md is the contract; this header mirrors its tables.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace mocap::protocol {

// The newest protocol version (SPEC.md 7); every version from kOldestProtocolVersion up to it
// is spoken by this codec, which takes the negotiated one where a layout differs (CLIPS).
inline constexpr std::uint16_t kProtocolVersion = 2;
inline constexpr std::uint16_t kOldestProtocolVersion = 1;
// True for the versions this codec speaks.
constexpr bool is_known_version(std::uint16_t version) noexcept {
  return version >= kOldestProtocolVersion && version <= kProtocolVersion;
}

// "MCAP" in ASCII; lets a server reject an HTTP or TLS client on the first byte.
inline constexpr std::array<std::byte, 4> kMagic{std::byte{'M'}, std::byte{'C'}, std::byte{'A'},
                                                 std::byte{'P'}};
inline constexpr std::size_t kHeaderSize = 16;
// Largest payload (header excluded) any peer must accept.
inline constexpr std::uint32_t kMaxPayloadSize = 16u * 1024u * 1024u;

enum class MessageType : std::uint16_t {
  hello = 0x0001,
  welcome = 0x0002,
  error = 0x0003,
  list_clips = 0x0010,
  clips = 0x0011,
  get_skeleton = 0x0012,
  skeleton = 0x0013,
  query = 0x0020,
  poses = 0x0021,
  subscribe = 0x0030,
  subscribed = 0x0031,
  pose = 0x0032,
  unsubscribe = 0x0033,
  unsubscribed = 0x0034,
  time_request = 0x0040,
  time_reply = 0x0041,
  stats_request = 0x0042,
  stats_reply = 0x0043,
  reload = 0x0050,
  reloaded = 0x0051,
  rig_control = 0x0052,
  rig_status = 0x0053,
  rig_playback = 0x0054,
};

// Every type of this protocol version, in type-code order.
std::span<const MessageType> all_message_types() noexcept;
std::optional<MessageType> message_type_from_code(std::uint16_t code) noexcept;
// Upper-case wire name as in SPEC.md ("HELLO", "TIME_REPLY", ...).
std::string_view message_type_name(MessageType type) noexcept;
std::optional<MessageType> message_type_from_name(std::string_view name) noexcept;

// Codes carried by ERROR messages and reported by FrameParser. Unknown codes received from a
// newer peer are legal on the wire and must be treated as a generic failure.
enum class ErrorCode : std::uint16_t {
  none = 0,  // never sent
  // Framing (reported by FrameParser).
  bad_magic = 1,          // fatal: stream is not this protocol
  frame_too_large = 2,    // fatal: length prefix exceeds the limit
  unknown_type = 3,       // recoverable: frame skipped
  bad_flags = 4,          // recoverable: frame skipped
  malformed_payload = 5,  // recoverable: frame skipped
  // Session.
  unsupported_version = 16,  // HELLO offered no version the server speaks; then disconnect
  handshake_required = 17,   // request before HELLO/WELCOME
  unexpected_message = 18,   // a message that only the other side may send
  // Requests.
  unknown_clip = 32,
  invalid_argument = 33,  // well-formed but unusable (bone index or time out of range, ...)
  unknown_subscription = 34,
  unsupported = 35,  // capability not offered (e.g. loop mode on a clip without a loop)
  unauthorized = 48,
  rig_unavailable = 49,
  resource_exhausted = 64,  // too many subscriptions, queue limits
  internal = 65,
};

std::span<const ErrorCode> all_error_codes() noexcept;  // every named code except none
// Lower-case name ("bad_magic"); "unknown" for a code this version does not define.
std::string_view error_code_name(ErrorCode code) noexcept;
std::optional<ErrorCode> error_code_from_name(std::string_view name) noexcept;
// Framing errors after which the byte stream cannot be resynchronised.
bool is_fatal_framing_error(ErrorCode code) noexcept;

// The fixed 16-byte header in front of every payload (all fields little-endian):
// magic[4] | payload_size u32 | type u16 | flags u16 | request_id u32.
struct FrameHeader {
  std::uint32_t payload_size = 0;
  std::uint16_t type_code = 0;
  std::uint16_t flags = 0;  // no flag is defined in version 1: must be 0
  std::uint32_t request_id = 0;

  bool operator==(const FrameHeader&) const = default;
};

void write_header(const FrameHeader& header, std::span<std::byte, kHeaderSize> out) noexcept;
// Reads the fields after the magic; the caller checks the magic (see has_magic_prefix).
FrameHeader read_header(std::span<const std::byte, kHeaderSize> in) noexcept;
// True when `bytes` (up to 4 of them) agree with the start of kMagic.
bool has_magic_prefix(std::span<const std::byte> bytes) noexcept;

}  // namespace mocap::protocol
