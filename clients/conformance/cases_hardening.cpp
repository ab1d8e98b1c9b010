// Cases for input a hostile or careless client can send that a server must survive: clip names
// too long to quote whole or not UTF-8 (the ERROR it answers must still be a valid frame, and it
// must go on serving), and frames before WELCOME larger than the limit WELCOME announces
// (SPEC.md 2: up to 16 MiB until WELCOME).

#include <algorithm>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::ErrorCode;
using protocol::MessageType;

// Largest valid HELLO payload: 64 versions and a 65535-byte client name (SPEC 5.1).
constexpr std::size_t kLargestHello = 2 + 64 * 2 + 2 + 65535;

std::string repeat(const std::string& piece, std::size_t times) {
  std::string out;
  out.reserve(piece.size() * times);
  for (std::size_t i = 0; i < times; ++i) out += piece;
  return out;
}

std::string name_of(const protocol::Body& body) {
  return std::string(protocol::message_type_name(protocol::message_type(body)));
}

// 64 000 bytes of two-byte characters, with and without a leading ASCII byte, so that a server
// cutting its ERROR text at some byte count would split a character with one of them. The
// answer must be a valid frame (the connection's parser checks) with ERROR unknown_clip.
void huge_clip_names_case(Context& context) {
  const std::uint32_t limit = context.welcome().max_payload_size;
  const std::vector<std::string> names{"x" + repeat("\xC3\xA9", 32000), repeat("\xC3\xA9", 32000)};
  if (limit < 2 + names.front().size() + 64)
    throw CaseSkipped("WELCOME.max_payload_size " + std::to_string(limit) +
                      " is too small for a 64 KB clip name");
  Connection connection = context.session();
  for (const std::string& name : names) {
    for (protocol::Body& body : requests_naming(context, name)) {
      const std::string what = name_of(body) + " naming a " + std::to_string(name.size()) +
                               "-byte clip that does not exist";
      const MessageType type = protocol::message_type(body);
      const std::uint32_t id = connection.send(std::move(body));
      require_error(connection.reply_to(id, what), id, ErrorCode::unknown_clip, code_of(type), "",
                    what + " (SPEC 3, 6)");
      require_alive(connection, what);
    }
  }
  Connection other = context.session();
  require_alive(other, "huge clip names on another connection");
}

// Clip names that are not UTF-8 (a stray 0xFF, a sequence cut short, an overlong form, a UTF-16
// surrogate) fail payload validation: malformed_payload naming the field.
void non_utf8_clip_names_case(Context& context) {
  Connection connection = context.session();
  for (const std::string bad : {"\xFF\xFE", "x\xC3", "\xC0\xAF", "\xED\xA0\x80"}) {
    for (protocol::Body& body : requests_naming(context, std::string(bad.size(), 'q'))) {
      const std::string field = name_of(body) + ".clip";
      const MessageType type = protocol::message_type(body);
      const std::uint32_t id = connection.next_id();
      auto frame = Connection::encode(id, std::move(body));
      for (std::size_t i = 0; i < bad.size(); ++i)
        frame[protocol::kHeaderSize + 2 + i] = static_cast<std::byte>(bad[i]);
      connection.send_bytes(frame);
      const std::string what = field + " that is not valid UTF-8";
      require_error(connection.reply_to(id, what), id, ErrorCode::malformed_payload, code_of(type),
                    field, what + " (SPEC 3)");
      require_alive(connection, what);
    }
  }
  Connection other = context.session();
  require_alive(other, "clip names that are not UTF-8 on another connection");
}

// Until WELCOME a client may send up to 16 MiB (SPEC 2), whatever max_payload_size the server
// will announce: a HELLO larger than it is answered with WELCOME, and a larger frame before
// HELLO is not a fatal frame_too_large.
void hello_above_max_payload_case(Context& context) {
  const std::uint32_t limit = context.welcome().max_payload_size;
  if (limit >= kLargestHello)
    throw CaseSkipped("WELCOME.max_payload_size " + std::to_string(limit) +
                      " admits every valid HELLO (run the server with a limit below 65667)");
  const std::size_t name_bytes = std::min<std::size_t>(limit + 1000, 65535);
  {
    Connection connection = context.connect();
    const std::uint32_t id = connection.send(protocol::Hello{{1}, std::string(name_bytes, 'n')});
    const std::string what = "HELLO with a " + std::to_string(name_bytes + 6) +
                             "-byte payload, above WELCOME.max_payload_size " +
                             std::to_string(limit);
    const protocol::Message reply = connection.reply_to(id, what);
    const auto& welcome = require_body<protocol::Welcome>(
        reply, what + " must be answered with WELCOME (SPEC 2, 5.1)");
    require(welcome.max_payload_size == limit, what + ": WELCOME.max_payload_size changed to " +
                                                   std::to_string(welcome.max_payload_size));
    require_alive(connection, what);
  }
  {
    Connection connection = context.connect();
    const std::uint32_t id = connection.next_id();
    const std::size_t size = std::max<std::size_t>(limit + 1, 100'000);
    connection.send_bytes(raw_frame(code_of(MessageType::get_skeleton), 0, id,
                                    std::vector<std::byte>(size, std::byte{0})));
    const std::string what =
        "a " + std::to_string(size) + "-byte GET_SKELETON before HELLO, above max_payload_size";
    const protocol::Message reply = connection.reply_to(id, what);
    const auto* error = std::get_if<protocol::Error>(&reply.body);
    require(error != nullptr && error->code != ErrorCode::frame_too_large,
            what + ": expected ERROR handshake_required or malformed_payload, got " +
                describe(reply) + " (SPEC 2: 16 MiB until WELCOME)");
    connection.handshake();
    require_alive(connection, what);
  }
}

}  // namespace

std::vector<Case> hardening_cases() {
  return {
      {"huge_clip_names",
       "64 KB clip names in GET_SKELETON / QUERY / SUBSCRIBE: unknown_clip in a valid frame, "
       "server still serving",
       huge_clip_names_case},
      {"non_utf8_clip_names",
       "clip names that are not UTF-8: malformed_payload naming .clip, server still serving",
       non_utf8_clip_names_case},
      {"hello_above_max_payload",
       "before WELCOME, frames above max_payload_size (up to 16 MiB) are accepted: a big HELLO "
       "gets WELCOME",
       hello_above_max_payload_case},
  };
}

}  // namespace mocap::conformance
