#include "mocap/protocol/frame_parser.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "mocap/protocol/decode.hpp"

namespace mocap::protocol {
namespace {

// A split payload buffer larger than this is released after use instead of kept for reuse,
// so one big frame does not pin memory for the life of a connection.
constexpr std::size_t kRetainedPayloadCapacity = 1u << 20;

std::string hex_byte(std::byte value) {
  constexpr char kDigits[] = "0123456789abcdef";
  const auto bits = std::to_integer<unsigned>(value);
  return std::string("0x") + kDigits[bits >> 4] + kDigits[bits & 0xF];
}

}  // namespace

FrameParser::FrameParser(std::uint32_t max_payload_size)
    : max_payload_size_(max_payload_size), max_decoded_size_(max_payload_size) {}

void FrameParser::set_limits(std::uint32_t max_payload_size,
                             std::uint32_t max_decoded_size) noexcept {
  max_payload_size_ = max_payload_size;
  max_decoded_size_ = std::min(max_decoded_size, max_payload_size);
}

void FrameParser::set_version(std::uint16_t version) {
  if (!is_known_version(version))
    throw std::invalid_argument("FrameParser::set_version: protocol version " +
                                std::to_string(version) + " is not one this codec speaks (" +
                                std::to_string(kOldestProtocolVersion) + " to " +
                                std::to_string(kProtocolVersion) + ")");
  version_ = version;
}

void FrameParser::reset() noexcept {
  state_ = State::header;
  header_have_ = 0;
  header_ = {};
  payload_.clear();
  payload_have_ = 0;
  skip_left_ = 0;
  skip_error_ = ErrorCode::none;
  skip_reason_.clear();
  fatal_error_ = ErrorCode::none;
  fatal_reason_.clear();
}

std::size_t FrameParser::buffered() const noexcept {
  switch (state_) {
    case State::header:
      return header_have_;
    case State::payload:
      return kHeaderSize + payload_have_;
    case State::skip:
      return kHeaderSize + (header_.payload_size - skip_left_);
    case State::failed:
      return 0;
  }
  return 0;
}

ParseResult FrameParser::fail(ErrorCode code, std::string reason, std::size_t consumed) {
  state_ = State::failed;
  fatal_error_ = code;
  fatal_reason_ = reason;
  ParseResult result;
  result.status = ParseStatus::bad;
  result.consumed = consumed;
  result.header = header_;
  result.header_valid = header_have_ == kHeaderSize;
  result.error = code;
  result.recoverable = false;
  result.reason = std::move(reason);
  return result;
}

ParseResult FrameParser::finish_payload(std::span<const std::byte> payload, std::size_t consumed,
                                        Message& out) {
  state_ = State::header;
  header_have_ = 0;
  ParseResult result;
  result.consumed = consumed;
  result.header = header_;
  result.header_valid = true;
  // The type was checked when the header arrived.
  const MessageType type = *message_type_from_code(header_.type_code);
  if (auto problem = decode_payload(type, payload, out.body, version_)) {
    result.status = ParseStatus::bad;
    result.error = ErrorCode::malformed_payload;
    result.recoverable = true;
    result.reason = std::move(*problem);
  } else {
    out.request_id = header_.request_id;
    result.status = ParseStatus::complete;
  }
  payload_.clear();
  payload_have_ = 0;
  if (payload_.capacity() > kRetainedPayloadCapacity) payload_ = {};
  return result;
}

ParseResult FrameParser::parse(std::span<const std::byte> input, Message& out) {
  std::size_t consumed = 0;
  for (;;) {
    const std::size_t available = input.size() - consumed;
    switch (state_) {
      case State::failed: {
        ParseResult result;
        result.status = ParseStatus::bad;
        result.error = fatal_error_;
        result.reason = fatal_reason_;
        return result;
      }

      case State::header: {
        const std::size_t take = std::min(kHeaderSize - header_have_, available);
        // Check the magic byte by byte so a stray HTTP or TLS client is refused at the first
        // wrong byte, and nothing after it counts as consumed.
        for (std::size_t i = header_have_; i < std::min(header_have_ + take, kMagic.size()); ++i) {
          const std::byte got = input[consumed + (i - header_have_)];
          if (got != kMagic[i]) {
            const std::size_t through = consumed + (i - header_have_) + 1;
            header_have_ = i + 1;
            return fail(ErrorCode::bad_magic,
                        "frame header byte " + std::to_string(i) + " is " + hex_byte(got) +
                            ", expected " + hex_byte(kMagic[i]) + " of magic \"MCAP\"",
                        through);
          }
        }
        std::copy_n(input.begin() + static_cast<std::ptrdiff_t>(consumed), take,
                    header_bytes_.begin() + static_cast<std::ptrdiff_t>(header_have_));
        header_have_ += take;
        consumed += take;
        if (header_have_ < kHeaderSize) {
          ParseResult result;
          result.consumed = consumed;
          return result;
        }
        header_ = read_header(header_bytes_);
        if (header_.payload_size > max_payload_size_) {
          return fail(ErrorCode::frame_too_large,
                      "frame header payload_size " + std::to_string(header_.payload_size) +
                          " exceeds the limit of " + std::to_string(max_payload_size_) + " bytes",
                      consumed);
        }
        if (!message_type_from_code(header_.type_code)) {
          skip_error_ = ErrorCode::unknown_type;
          skip_reason_ = "frame header type " + std::to_string(header_.type_code) +
                         " is not a message type of protocol version 1";
        } else if (header_.flags != 0) {
          skip_error_ = ErrorCode::bad_flags;
          skip_reason_ = "frame header flags " + std::to_string(header_.flags) +
                         " has bits set that version 1 does not define";
        } else if (header_.payload_size > max_decoded_size_) {
          skip_error_ = ErrorCode::malformed_payload;
          skip_reason_ = "frame header payload_size " + std::to_string(header_.payload_size) +
                         " is above the " + std::to_string(max_decoded_size_) +
                         " bytes decoded here; the frame was skipped unread";
        } else {
          skip_error_ = ErrorCode::none;
        }
        if (skip_error_ != ErrorCode::none) {
          state_ = State::skip;
          skip_left_ = header_.payload_size;
        } else {
          state_ = State::payload;
          payload_have_ = 0;
        }
        break;
      }

      case State::payload: {
        const std::size_t size = header_.payload_size;
        if (payload_have_ == 0 && available >= size) {
          // Whole payload in this chunk: decode in place, no copy.
          const auto payload = input.subspan(consumed, size);
          return finish_payload(payload, consumed + size, out);
        }
        const std::size_t take = std::min(size - payload_have_, available);
        // Grow with the bytes that actually arrive rather than trusting the length up front.
        payload_.insert(payload_.end(), input.begin() + static_cast<std::ptrdiff_t>(consumed),
                        input.begin() + static_cast<std::ptrdiff_t>(consumed + take));
        payload_have_ += take;
        consumed += take;
        if (payload_have_ < size) {
          ParseResult result;
          result.consumed = consumed;
          return result;
        }
        return finish_payload(payload_, consumed, out);
      }

      case State::skip: {
        const std::size_t take = std::min(skip_left_, available);
        skip_left_ -= take;
        consumed += take;
        if (skip_left_ > 0) {
          ParseResult result;
          result.consumed = consumed;
          return result;
        }
        state_ = State::header;
        header_have_ = 0;
        ParseResult result;
        result.status = ParseStatus::bad;
        result.consumed = consumed;
        result.header = header_;
        result.header_valid = true;
        result.error = skip_error_;
        result.recoverable = true;
        result.oversized = skip_error_ == ErrorCode::malformed_payload;
        result.reason = std::move(skip_reason_);
        skip_reason_.clear();
        return result;
      }
    }
  }
}

}  // namespace mocap::protocol
