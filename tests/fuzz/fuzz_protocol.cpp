// libFuzzer target for mocap::protocol. Two modes, chosen by the first input byte:
//  - stream: the bytes go through FrameParser in pseudo-random chunk sizes; the results must not
//    depend on the chunking, and every decoded frame must re-encode to exactly its own bytes;
//  - payload: the bytes are decoded as the payload of one message type, and whatever decodes
//    must encode and decode back to the same message.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <vector>

#include <fuzzer/FuzzedDataProvider.h>

#include "mocap/protocol/decode.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"

namespace {

using namespace mocap::protocol;

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "fuzz_protocol: %s\n", what);
  std::abort();
}

struct Outcome {
  std::vector<Message> messages;
  std::vector<std::vector<std::byte>> frames;  // the bytes each message came from
  std::vector<ErrorCode> errors;
};

Outcome parse_stream(std::span<const std::byte> bytes, const std::vector<std::size_t>& chunks) {
  Outcome outcome;
  FrameParser parser;
  Message message;
  std::vector<std::byte> frame;
  std::size_t offset = 0;
  std::size_t next_chunk = 0;
  while (offset < bytes.size()) {
    const std::size_t size = std::min(chunks[next_chunk++ % chunks.size()], bytes.size() - offset);
    auto chunk = bytes.subspan(offset, size);
    offset += size;
    while (!chunk.empty()) {
      const ParseResult result = parser.parse(chunk, message);
      if (result.consumed > chunk.size()) fail("consumed more than the chunk");
      frame.insert(frame.end(), chunk.begin(),
                   chunk.begin() + static_cast<std::ptrdiff_t>(result.consumed));
      if (result.status == ParseStatus::need_more) {
        if (result.consumed != chunk.size()) fail("need_more left input unconsumed");
        break;
      }
      if (result.status == ParseStatus::complete) {
        outcome.messages.push_back(message);
        outcome.frames.push_back(frame);
      } else {
        outcome.errors.push_back(result.error);
        if (result.recoverable == is_fatal_framing_error(result.error)) {
          fail("recoverable flag disagrees with the error code");
        }
        if (!result.recoverable) return outcome;
      }
      frame.clear();
      chunk = chunk.subspan(result.consumed);
    }
  }
  return outcome;
}

void check_reencodes(const Message& message, std::span<const std::byte> original) {
  std::vector<std::byte> again;
  try {
    encode(message, again);
  } catch (const EncodeError& error) {
    std::fprintf(stderr, "%s\n", error.what());
    fail("a decoded message failed to encode");
  }
  if (!std::equal(again.begin(), again.end(), original.begin(), original.end())) {
    fail("re-encoding a decoded frame changed its bytes");
  }
}

void fuzz_stream(FuzzedDataProvider& data) {
  std::vector<std::size_t> chunks;
  const int chunk_count = data.ConsumeIntegralInRange(1, 8);
  for (int i = 0; i < chunk_count; ++i) chunks.push_back(data.ConsumeIntegralInRange(1, 300));
  const auto rest = data.ConsumeRemainingBytes<std::uint8_t>();
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(rest.data()),
                                         rest.size());

  const Outcome chunked = parse_stream(bytes, chunks);
  const Outcome whole = parse_stream(bytes, {bytes.size() + 1});
  if (chunked.messages != whole.messages || chunked.errors != whole.errors) {
    fail("parse results depend on the chunking");
  }
  for (std::size_t i = 0; i < whole.messages.size(); ++i) {
    check_reencodes(whole.messages[i], whole.frames[i]);
  }
}

void fuzz_payload(FuzzedDataProvider& data) {
  const auto types = all_message_types();
  const MessageType type = types[data.ConsumeIntegralInRange<std::size_t>(0, types.size() - 1)];
  const auto rest = data.ConsumeRemainingBytes<std::uint8_t>();
  const std::span<const std::byte> payload(reinterpret_cast<const std::byte*>(rest.data()),
                                           rest.size());
  Message decoded;
  if (decode_payload(type, payload, decoded.body)) return;  // rejected, with a reason
  std::vector<std::byte> frame;
  try {
    encode(decoded, frame);
  } catch (const EncodeError& error) {
    std::fprintf(stderr, "%s\n", error.what());
    fail("a decoded payload failed to encode");
  }
  const auto reencoded = std::span<const std::byte>(frame).subspan(kHeaderSize);
  if (!std::equal(reencoded.begin(), reencoded.end(), payload.begin(), payload.end())) {
    fail("re-encoding a decoded payload changed its bytes");
  }
  Message again;
  if (decode_payload(type, reencoded, again.body)) fail("re-encoded payload does not decode");
  if (again.body != decoded.body) fail("decode -> encode -> decode changed the message");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider provider(data, size);
  if (provider.ConsumeBool()) {
    fuzz_payload(provider);
  } else {
    fuzz_stream(provider);
  }
  return 0;
}
