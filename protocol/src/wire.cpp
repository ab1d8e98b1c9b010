#include "mocap/protocol/wire.hpp"

#include <algorithm>
#include <cstring>

#include "byte_order.hpp"

namespace mocap::protocol {
namespace {

struct TypeName {
  MessageType type;
  std::string_view name;
};

constexpr std::array kTypeNames{
    TypeName{MessageType::hello, "HELLO"},
    TypeName{MessageType::welcome, "WELCOME"},
    TypeName{MessageType::error, "ERROR"},
    TypeName{MessageType::list_clips, "LIST_CLIPS"},
    TypeName{MessageType::clips, "CLIPS"},
    TypeName{MessageType::get_skeleton, "GET_SKELETON"},
    TypeName{MessageType::skeleton, "SKELETON"},
    TypeName{MessageType::query, "QUERY"},
    TypeName{MessageType::poses, "POSES"},
    TypeName{MessageType::subscribe, "SUBSCRIBE"},
    TypeName{MessageType::subscribed, "SUBSCRIBED"},
    TypeName{MessageType::pose, "POSE"},
    TypeName{MessageType::unsubscribe, "UNSUBSCRIBE"},
    TypeName{MessageType::unsubscribed, "UNSUBSCRIBED"},
    TypeName{MessageType::time_request, "TIME"},
    TypeName{MessageType::time_reply, "TIME_REPLY"},
    TypeName{MessageType::stats_request, "STATS"},
    TypeName{MessageType::stats_reply, "STATS_REPLY"},
    TypeName{MessageType::reload, "RELOAD"},
    TypeName{MessageType::reloaded, "RELOADED"},
    TypeName{MessageType::rig_control, "RIG_CONTROL"},
    TypeName{MessageType::rig_status, "RIG_STATUS"},
    TypeName{MessageType::rig_playback, "RIG_PLAYBACK"},
};

constexpr std::array<MessageType, kTypeNames.size()> kAllTypes = [] {
  std::array<MessageType, kTypeNames.size()> types{};
  for (std::size_t i = 0; i < kTypeNames.size(); ++i) types[i] = kTypeNames[i].type;
  return types;
}();

struct CodeName {
  ErrorCode code;
  std::string_view name;
};

constexpr std::array kCodeNames{
    CodeName{ErrorCode::bad_magic, "bad_magic"},
    CodeName{ErrorCode::frame_too_large, "frame_too_large"},
    CodeName{ErrorCode::unknown_type, "unknown_type"},
    CodeName{ErrorCode::bad_flags, "bad_flags"},
    CodeName{ErrorCode::malformed_payload, "malformed_payload"},
    CodeName{ErrorCode::unsupported_version, "unsupported_version"},
    CodeName{ErrorCode::handshake_required, "handshake_required"},
    CodeName{ErrorCode::unexpected_message, "unexpected_message"},
    CodeName{ErrorCode::unknown_clip, "unknown_clip"},
    CodeName{ErrorCode::invalid_argument, "invalid_argument"},
    CodeName{ErrorCode::unknown_subscription, "unknown_subscription"},
    CodeName{ErrorCode::unsupported, "unsupported"},
    CodeName{ErrorCode::unauthorized, "unauthorized"},
    CodeName{ErrorCode::rig_unavailable, "rig_unavailable"},
    CodeName{ErrorCode::resource_exhausted, "resource_exhausted"},
    CodeName{ErrorCode::internal, "internal"},
};

constexpr std::array<ErrorCode, kCodeNames.size()> kAllCodes = [] {
  std::array<ErrorCode, kCodeNames.size()> codes{};
  for (std::size_t i = 0; i < kCodeNames.size(); ++i) codes[i] = kCodeNames[i].code;
  return codes;
}();

}  // namespace

std::span<const MessageType> all_message_types() noexcept { return kAllTypes; }

// Every frame header is looked up, twice: a table indexed by code instead of a search.
constexpr std::size_t kTypeCodeLimit = 0x60;  // above every version-1 code
constexpr std::array<std::optional<MessageType>, kTypeCodeLimit> kTypeByCode = [] {
  std::array<std::optional<MessageType>, kTypeCodeLimit> table{};
  for (const auto& entry : kTypeNames)
    table.at(static_cast<std::uint16_t>(entry.type)) = entry.type;
  return table;
}();

std::optional<MessageType> message_type_from_code(std::uint16_t code) noexcept {
  return code < kTypeCodeLimit ? kTypeByCode[code] : std::nullopt;
}

std::string_view message_type_name(MessageType type) noexcept {
  for (const auto& entry : kTypeNames) {
    if (entry.type == type) return entry.name;
  }
  return "UNKNOWN";
}

std::optional<MessageType> message_type_from_name(std::string_view name) noexcept {
  for (const auto& entry : kTypeNames) {
    if (entry.name == name) return entry.type;
  }
  return std::nullopt;
}

std::span<const ErrorCode> all_error_codes() noexcept { return kAllCodes; }

std::string_view error_code_name(ErrorCode code) noexcept {
  if (code == ErrorCode::none) return "none";
  for (const auto& entry : kCodeNames) {
    if (entry.code == code) return entry.name;
  }
  return "unknown";
}

std::optional<ErrorCode> error_code_from_name(std::string_view name) noexcept {
  for (const auto& entry : kCodeNames) {
    if (entry.name == name) return entry.code;
  }
  return std::nullopt;
}

bool is_fatal_framing_error(ErrorCode code) noexcept {
  return code == ErrorCode::bad_magic || code == ErrorCode::frame_too_large;
}

void write_header(const FrameHeader& header, std::span<std::byte, kHeaderSize> out) noexcept {
  std::copy(kMagic.begin(), kMagic.end(), out.begin());
  detail::store_le(out.data() + 4, header.payload_size);
  detail::store_le(out.data() + 8, header.type_code);
  detail::store_le(out.data() + 10, header.flags);
  detail::store_le(out.data() + 12, header.request_id);
}

FrameHeader read_header(std::span<const std::byte, kHeaderSize> in) noexcept {
  FrameHeader header;
  header.payload_size = detail::load_le<std::uint32_t>(in.data() + 4);
  header.type_code = detail::load_le<std::uint16_t>(in.data() + 8);
  header.flags = detail::load_le<std::uint16_t>(in.data() + 10);
  header.request_id = detail::load_le<std::uint32_t>(in.data() + 12);
  return header;
}

bool has_magic_prefix(std::span<const std::byte> bytes) noexcept {
  const std::size_t n = std::min(bytes.size(), kMagic.size());
  return std::equal(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n), kMagic.begin());
}

}  // namespace mocap::protocol
