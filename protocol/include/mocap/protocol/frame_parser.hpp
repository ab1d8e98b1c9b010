#pragma once
// Incremental frame parser in the style of Asio's HTTP request_parser: it is fed whatever
// byte chunks the transport delivers and answers complete / need_more / bad. It does no I/O
// and never consumes bytes past the end of the frame it reports.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mocap/protocol/messages.hpp"
#include "mocap/protocol/wire.hpp"

namespace mocap::protocol {

enum class ParseStatus : std::uint8_t {
  complete,   // one message decoded; input[0, consumed) belonged to it
  need_more,  // all input consumed (buffered); feed the next chunk
  bad,        // see error; if recoverable, input[0, consumed) was the bad frame
};

struct ParseResult {
  ParseStatus status = ParseStatus::need_more;
  std::size_t consumed = 0;
  // complete, or bad once the header was read: lets a server answer ERROR with the request id.
  FrameHeader header;
  bool header_valid = false;
  ErrorCode error = ErrorCode::none;
  // bad only: true when the frame was skipped and the next byte starts a new frame. false for
  // bad_magic / frame_too_large: the stream is lost, the parser stays failed until reset().
  bool recoverable = false;
  // bad only: the payload was larger than the decode limit (set_max_decoded_size) and was
  // skipped unread; error is malformed_payload and recoverable is true.
  bool oversized = false;
  std::string reason;  // bad only: what and where, e.g. "payload size 20000000 exceeds ..."
};

class FrameParser {
 public:
  explicit FrameParser(std::uint32_t max_payload_size = kMaxPayloadSize);

  // Consumes bytes from `input` up to the end of the next frame. On complete, `out` holds the
  // message (decoded in place, reusing its storage when the type repeats); call again with
  // input.subspan(consumed) for further frames in the same chunk.
  ParseResult parse(std::span<const std::byte> input, Message& out);

  // Limits for the frames whose header has not been read yet. A payload above
  // `max_payload_size` is the fatal frame_too_large. One above `max_decoded_size` (but within
  // the first) is skipped without being stored and reported as a recoverable malformed_payload
  // with `oversized` set, so a receiver can accept a large frame while buffering little (e.g.
  // before a handshake, when only a small message is of use). max_decoded_size defaults to, and
  // is capped at, max_payload_size.
  void set_limits(std::uint32_t max_payload_size, std::uint32_t max_decoded_size) noexcept;
  std::uint32_t max_payload_size() const noexcept { return max_payload_size_; }

  // The protocol version whose layouts the following frames are decoded with (default
  // kProtocolVersion); each side sets the one HELLO/WELCOME negotiated. Throws
  // std::invalid_argument, naming the version, for one this codec does not speak: decoding on
  // in another version's layouts would misread the frames that differ (CLIPS).
  void set_version(std::uint16_t version);
  std::uint16_t version() const noexcept { return version_; }

  // Forgets any partial frame and a fatal error.
  void reset() noexcept;
  bool failed() const noexcept { return state_ == State::failed; }
  // Bytes of the current partial frame held so far (header included).
  std::size_t buffered() const noexcept;

 private:
  enum class State : std::uint8_t { header, payload, skip, failed };

  ParseResult finish_payload(std::span<const std::byte> payload, std::size_t consumed,
                             Message& out);
  ParseResult fail(ErrorCode code, std::string reason, std::size_t consumed);

  std::uint32_t max_payload_size_;
  std::uint32_t max_decoded_size_;
  std::uint16_t version_ = kProtocolVersion;
  State state_ = State::header;
  std::array<std::byte, kHeaderSize> header_bytes_{};
  std::size_t header_have_ = 0;
  FrameHeader header_;
  std::vector<std::byte> payload_;  // only used when a payload arrives split across chunks
  std::size_t payload_have_ = 0;
  std::size_t skip_left_ = 0;
  ErrorCode skip_error_ = ErrorCode::none;
  std::string skip_reason_;
  ErrorCode fatal_error_ = ErrorCode::none;
  std::string fatal_reason_;
};

}  // namespace mocap::protocol
