#pragma once
// Text for `str` fields (SPEC.md section 3: at most 65535 bytes of valid UTF-8). A server that
// quotes outside input in a message it builds (a client's clip name in an ERROR, a clip file's
// bytes in a reload error) passes the text through wire_safe_text, so the message always encodes.

#include <cstddef>
#include <string>
#include <string_view>

namespace mocap::protocol {

// Largest `str` field: its length prefix is a u16.
inline constexpr std::size_t kMaxStrBytes = 0xFFFF;

// True when `text` is valid UTF-8 as SPEC.md section 3 requires: no overlong forms, no UTF-16
// surrogates, nothing above U+10FFFF.
bool is_valid_utf8(std::string_view text) noexcept;

// Byte length of the valid UTF-8 sequence at text[at] (at < text.size()), or 0 when the bytes
// there do not begin one.
std::size_t utf8_sequence_length(std::string_view text, std::size_t at) noexcept;

// `text` as valid UTF-8 of at most `max_bytes` bytes. Every byte that does not begin a valid
// sequence becomes U+FFFD. Text that does not fit is cut at a code point boundary and ends with
// U+2026 "…" (counted within `max_bytes`; omitted when max_bytes < 3). Valid text that fits comes
// back unchanged.
std::string wire_safe_text(std::string_view text, std::size_t max_bytes = kMaxStrBytes);

}  // namespace mocap::protocol
