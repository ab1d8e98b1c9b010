// Cases for SPEC.md sections 1, 2 and 5.1/5.2: handshake, framing errors, how frames may be cut
// or batched on the byte stream, pipelining and concurrent sessions.

#include <algorithm>
#include <map>
#include <mutex>
#include <thread>

#include "suite.hpp"

namespace mocap::conformance {
namespace {

using protocol::ErrorCode;
using protocol::MessageType;

constexpr std::uint16_t kUnassignedType = 0x7e57;  // not in the SPEC 4 table
constexpr std::uint16_t kUnspokenVersion = 0xfffe;

std::vector<std::byte> text_bytes(std::string_view text) {
  std::vector<std::byte> bytes;
  for (const char c : text) bytes.push_back(static_cast<std::byte>(c));
  return bytes;
}

void check_welcome(const protocol::Welcome& welcome, const std::string& what) {
  require(welcome.version == protocol::kProtocolVersion,
          what + ": WELCOME.version " + std::to_string(welcome.version) + ", expected " +
              std::to_string(protocol::kProtocolVersion) +
              ", the first offered version the server speaks (SPEC 5.1)");
  require(welcome.max_payload_size >= 1024 && welcome.max_payload_size <= protocol::kMaxPayloadSize,
          what + ": WELCOME.max_payload_size " + std::to_string(welcome.max_payload_size) +
              " outside 1024 ... 16777216 (SPEC 5.2)");
}

void handshake_case(Context& context) {
  {
    Connection connection = context.connect();
    connection.send(7, protocol::Hello{{protocol::kProtocolVersion}, "mocap-conformance"});
    const auto welcome = require_body<protocol::Welcome>(connection.reply_to(7, "HELLO"),
                                                         "HELLO must be answered with WELCOME");
    check_welcome(welcome, "HELLO [" + std::to_string(protocol::kProtocolVersion) + "]");
    require_alive(connection, "the handshake");
  }
  {
    // The server picks the first offered version it speaks; request id 0 is legal (SPEC 2.1).
    Connection connection = context.connect();
    connection.send(0, protocol::Hello{{kUnspokenVersion, protocol::kProtocolVersion}, ""});
    const auto welcome =
        require_body<protocol::Welcome>(connection.reply_to(0, "HELLO [65534, 2] with id 0"),
                                        "HELLO [65534, 2] must be answered with WELCOME");
    check_welcome(welcome, "HELLO [65534, 2]");
  }
}

void handshake_required_case(Context& context) {
  Connection connection = context.connect();
  const std::uint32_t id = connection.send(protocol::ListClips{});
  require_error(connection.reply_to(id, "LIST_CLIPS before HELLO"), id,
                ErrorCode::handshake_required, code_of(MessageType::list_clips), "",
                "LIST_CLIPS before HELLO (SPEC 5.1)");
  const auto welcome = connection.handshake();  // handshake_required is recoverable (SPEC 6)
  check_welcome(welcome, "HELLO after handshake_required");
}

void version_mismatch_case(Context& context) {
  Connection connection = context.connect();
  const std::uint32_t id = connection.send(protocol::Hello{{kUnspokenVersion, 9999}, "old"});
  const auto error = require_error(connection.reply_to(id, "HELLO [65534, 9999]"), id,
                                   ErrorCode::unsupported_version, code_of(MessageType::hello), "",
                                   "HELLO offering only unknown versions (SPEC 5.1)");
  require(error.text.find('1') != std::string::npos,
          "unsupported_version text \"" + error.text +
              "\" must list the versions the server speaks (SPEC 5.1)");
  require(connection.closed_within(connection.timeout()),
          "the server must close the connection after unsupported_version (SPEC 5.1, 6)");
}

void second_hello_case(Context& context) {
  Connection connection = context.session();
  const std::uint32_t id = connection.send(protocol::Hello{{protocol::kProtocolVersion}, "again"});
  require_error(connection.reply_to(id, "second HELLO"), id, ErrorCode::unexpected_message,
                code_of(MessageType::hello), "", "a second HELLO (SPEC 5.1)");
  require_alive(connection, "a second HELLO");
}

void wrong_direction_case(Context& context) {
  Connection connection = context.session();
  const std::vector<protocol::Body> server_messages{
      protocol::Welcome{1, 65536, "peer", {"query"}},
      protocol::Clips{},
      protocol::TimeReply{1, 2, 3},
      protocol::Subscribed{1, 60.0},
      protocol::Unsubscribed{1, 0, 0},
  };
  for (const protocol::Body& body : server_messages) {
    const MessageType type = protocol::message_type(body);
    const std::string name(protocol::message_type_name(type));
    const std::uint32_t id = connection.send(body);
    require_error(connection.reply_to(id, name + " sent by a client"), id,
                  ErrorCode::unexpected_message, code_of(type), "",
                  name + " sent by a client (SPEC 4)");
  }
  require_alive(connection, "server-only messages");
}

void unknown_type_case(Context& context) {
  Connection connection = context.session();
  const std::vector<std::byte> payload{std::byte{1}, std::byte{2}, std::byte{3}, std::byte{4},
                                       std::byte{5}};
  const std::uint32_t id = connection.next_id();
  connection.send_bytes(raw_frame(kUnassignedType, 0, id, payload));
  require_error(connection.reply_to(id, "a frame of type 0x7e57"), id, ErrorCode::unknown_type,
                kUnassignedType, "", "a frame of an unknown type (SPEC 2.2)");
  require_alive(connection, "unknown_type (its payload must be skipped)");
}

void bad_flags_case(Context& context) {
  Connection connection = context.session();
  const std::uint32_t id = connection.next_id();
  std::vector<std::byte> frame = Connection::encode(id, protocol::TimeRequest{5});
  frame[10] = std::byte{0x01};  // header flags, little-endian u16 at offset 10
  connection.send_bytes(frame);
  require_error(connection.reply_to(id, "TIME with flags 1"), id, ErrorCode::bad_flags,
                code_of(MessageType::time_request), "", "a frame with header flags set (SPEC 2.2)");
  require_alive(connection, "bad_flags");
}

void bad_magic_case(Context& context) {
  Connection connection = context.session();
  connection.send_bytes(text_bytes("GET / HTTP/1.1\r\nHost: x\r\n\r\n"));
  require_error(connection.reply_to(0, "an HTTP request"), 0, ErrorCode::bad_magic, std::nullopt,
                "", "bytes that do not start with MCAP (SPEC 2.2)");
  require(connection.closed_within(connection.timeout()),
          "the server must close the connection after bad_magic (SPEC 2.2)");
}

void oversized_frame_case(Context& context) {
  Connection connection = context.connect();
  const protocol::Welcome welcome = connection.handshake();
  const std::uint32_t id = connection.next_id();
  // Only the header: the size alone must be refused, without waiting for (or buffering) a body.
  connection.send_bytes(
      raw_frame(code_of(MessageType::get_skeleton), 0, id, {}, welcome.max_payload_size + 1u));
  require_error(connection.reply_to(id, "a header claiming max_payload_size + 1 bytes"), id,
                ErrorCode::frame_too_large, std::nullopt, "",
                "payload_size above WELCOME.max_payload_size (SPEC 2.2)");
  require(connection.closed_within(connection.timeout()),
          "the server must close the connection after frame_too_large (SPEC 2.2)");
}

void truncated_then_close_case(Context& context) {
  const auto frame = Connection::encode(9, protocol::GetSkeleton{"some-clip-name"});
  for (const std::size_t cut : {std::size_t{10}, protocol::kHeaderSize, frame.size() - 1}) {
    Connection connection = context.session();
    connection.send_bytes(std::span(frame).first(cut));
    connection.shutdown_write();
    // Nothing may be answered for an incomplete frame; the server just ends the session.
    auto message = connection.receive(Millis(300));
    require(!message, "a frame cut after " + std::to_string(cut) + " bytes was answered with " +
                          (message ? describe(*message) : std::string()));
  }
  // The server survived the abandoned sessions.
  Connection connection = context.session();
  require_alive(connection, "sessions that ended inside a frame");
}

void truncated_idle_case(Context& context) {
  Connection connection = context.session();
  const std::uint32_t id = connection.next_id();
  const auto frame = Connection::encode(id, protocol::TimeRequest{77});
  const std::span<const std::byte> bytes(frame);
  connection.send_bytes(bytes.first(10));  // part of the header
  auto early = connection.receive(Millis(300));
  require(!early && !connection.eof(), "after 10 header bytes the server answered or closed");
  connection.send_bytes(bytes.subspan(10, 10));  // rest of the header, half the payload
  early = connection.receive(Millis(700));
  require(!early && !connection.eof(),
          "with the payload incomplete for 0.7 s the server answered or closed (SPEC 2.2: a "
          "receiver buffers a partial frame)");
  connection.send_bytes(bytes.subspan(20));
  const auto reply = require_body<protocol::TimeReply>(
      connection.reply_to(id, "TIME completed after a pause"), "TIME answered with");
  require(reply.client_send_ns == 77, "TIME_REPLY.client_send_ns not echoed (SPEC 5.16)");
}

void split_writes_case(Context& context) {
  const auto& clip = context.any_clip();
  std::vector<std::byte> stream =
      Connection::encode(1, protocol::Hello{{protocol::kProtocolVersion}, "split"});
  const auto list = Connection::encode(2, protocol::ListClips{});
  const auto skeleton = Connection::encode(3, protocol::GetSkeleton{clip.name});
  const auto time = Connection::encode(4, protocol::TimeRequest{123456789});
  for (const auto* frame : {&list, &skeleton, &time})
    stream.insert(stream.end(), frame->begin(), frame->end());
  Connection connection = context.connect();
  connection.send_byte_by_byte(stream);
  std::map<std::uint32_t, protocol::Message> replies;
  for (int i = 0; i < 4; ++i) {
    protocol::Message reply = connection.next_reply("frames sent one byte per write");
    replies[reply.request_id] = std::move(reply);
  }
  require(replies.size() == 4 && replies.begin()->first == 1 && replies.rbegin()->first == 4,
          "expected one reply for each of request ids 1..4");
  check_welcome(require_body<protocol::Welcome>(replies[1], "HELLO"), "HELLO in 1-byte writes");
  require(require_body<protocol::Clips>(replies[2], "LIST_CLIPS").clips == context.clips(),
          "CLIPS sent for byte-by-byte LIST_CLIPS differs from a normal LIST_CLIPS");
  require(
      require_body<protocol::Skeleton>(replies[3], "GET_SKELETON") == context.skeleton(clip.name),
      "SKELETON for byte-by-byte GET_SKELETON differs from a normal one");
  require(require_body<protocol::TimeReply>(replies[4], "TIME").client_send_ns == 123456789,
          "TIME_REPLY.client_send_ns not echoed");
}

void many_frames_case(Context& context) {
  Connection connection = context.session();
  constexpr int kFrames = 300;
  std::vector<std::byte> batch;
  std::map<std::uint32_t, MessageType> expected;
  for (int i = 0; i < kFrames; ++i) {
    const std::uint32_t id = connection.next_id();
    protocol::Body body;
    if (i % 3 == 0) {
      body = protocol::TimeRequest{id};
      expected[id] = MessageType::time_reply;
    } else if (i % 3 == 1) {
      body = protocol::ListClips{};
      expected[id] = MessageType::clips;
    } else {
      body = protocol::TimeRequest{id};
      expected[id] = MessageType::time_reply;
    }
    const auto frame = Connection::encode(id, std::move(body));
    batch.insert(batch.end(), frame.begin(), frame.end());
  }
  connection.send_bytes(batch);  // one write, many frames (and frames across segment ends)
  for (int i = 0; i < kFrames; ++i) {
    const protocol::Message reply = connection.next_reply(
        "frame " + std::to_string(i) + " of " + std::to_string(kFrames) + " sent in one write");
    const auto it = expected.find(reply.request_id);
    require(it != expected.end(),
            "reply " + describe(reply) + " answers no outstanding request (or answers one twice)");
    require(protocol::message_type(reply.body) == it->second,
            "request " + std::to_string(reply.request_id) + " answered with " + describe(reply));
    if (const auto* time = std::get_if<protocol::TimeReply>(&reply.body))
      require(time->client_send_ns == reply.request_id, "TIME_REPLY for request " +
                                                            std::to_string(reply.request_id) +
                                                            " echoes the t0 of another request");
    expected.erase(it);
  }
}

struct Pending {
  MessageType answer;
  std::size_t time_count = 0;
  std::vector<double> times;
};

void pipelining_case(Context& context) {
  const auto& clip = context.any_clip();
  Connection connection = context.session();
  // Ids deliberately not consecutive; big queries first so a server with a worker pool is likely
  // to answer later small requests before them (any order is allowed, SPEC 2.1).
  std::map<std::uint32_t, Pending> pending;
  std::vector<std::byte> batch;
  const std::string missing = context.missing_clip_name();
  std::uint32_t id = 0x5000;
  const auto add = [&](protocol::Body body, Pending expect) {
    id += 7;
    const auto frame = Connection::encode(id, std::move(body));
    batch.insert(batch.end(), frame.begin(), frame.end());
    pending[id] = std::move(expect);
  };
  const std::vector<std::size_t> counts{4000, 1, 2500, 3, 1000, 17, 2, 500};
  for (std::size_t round = 0; round < counts.size(); ++round) {
    const std::size_t count = counts[round];
    std::vector<double> times(count);
    for (std::size_t i = 0; i < count; ++i)
      times[i] = clip.duration_s * static_cast<double>(i) / static_cast<double>(count);
    add(
        protocol::Query{
            clip.name, protocol::QueryMode::raw, protocol::PoseKind::world_tips, false, {}, times},
        {MessageType::poses, count, times});
    add(protocol::TimeRequest{round}, {MessageType::time_reply, 0, {}});
    add(protocol::ListClips{}, {MessageType::clips, 0, {}});
    add(
        protocol::Query{
            missing, protocol::QueryMode::raw, protocol::PoseKind::world_tips, false, {}, {0.0}},
        {MessageType::error, 0, {}});
    add(protocol::GetSkeleton{clip.name}, {MessageType::skeleton, 0, {}});
  }
  connection.send_bytes(batch);
  const std::size_t total = pending.size();
  for (std::size_t n = 0; n < total; ++n) {
    const protocol::Message reply = connection.next_reply(
        "pipelined request " + std::to_string(n + 1) + " of " + std::to_string(total));
    const auto it = pending.find(reply.request_id);
    require(it != pending.end(), "reply " + describe(reply) +
                                     " matches no outstanding request id (or answers one twice)");
    require(protocol::message_type(reply.body) == it->second.answer,
            "request " + std::to_string(reply.request_id) + " expected " +
                std::string(protocol::message_type_name(it->second.answer)) + ", got " +
                describe(reply));
    if (const auto* poses = std::get_if<protocol::Poses>(&reply.body)) {
      require(poses->clip_times.size() == it->second.time_count,
              "POSES for request " + std::to_string(reply.request_id) + " has " +
                  std::to_string(poses->clip_times.size()) + " time points, its QUERY asked for " +
                  std::to_string(it->second.time_count) + ": answers mixed up (SPEC 2.1, 5.9)");
      for (std::size_t i = 0; i < poses->clip_times.size(); ++i)
        require(std::abs(poses->clip_times[i] - it->second.times[i]) < 1e-9,
                "POSES for request " + std::to_string(reply.request_id) +
                    " has clip times of another QUERY");
    }
    pending.erase(it);
  }
}

void concurrent_clients_case(Context& context) {
  const auto& clip = context.any_clip();
  constexpr int kClients = 16;
  constexpr int kQueriesEach = 20;
  const auto query_for = [&](int client, int n) {
    const double t = clip.duration_s * static_cast<double>((client * 31 + n * 7) % 97) / 97.0;
    return protocol::Query{
        clip.name, protocol::QueryMode::raw, protocol::PoseKind::world_tips, false,
        {},        {t, clip.duration_s - t}};
  };
  // Reference answers from one quiet connection.
  std::map<std::pair<int, int>, protocol::Poses> reference;
  {
    Connection connection = context.session();
    for (int c = 0; c < kClients; ++c)
      for (int n = 0; n < kQueriesEach; ++n) {
        const std::uint32_t id = connection.send(query_for(c, n));
        reference[{c, n}] =
            require_body<protocol::Poses>(connection.reply_to(id, "QUERY"), "QUERY answered with");
      }
  }
  std::mutex mutex;
  std::vector<std::string> failures;
  std::vector<std::thread> threads;
  for (int c = 0; c < kClients; ++c)
    threads.emplace_back([&, c] {
      try {
        Connection connection = context.session();
        std::vector<std::uint32_t> ids;
        for (int n = 0; n < kQueriesEach; ++n) ids.push_back(connection.send(query_for(c, n)));
        for (int n = 0; n < kQueriesEach; ++n) {
          const protocol::Message reply = connection.next_reply("concurrent QUERY");
          const auto at = std::find(ids.begin(), ids.end(), reply.request_id);
          require(at != ids.end(),
                  "client " + std::to_string(c) + ": unexpected " + describe(reply));
          const int query = static_cast<int>(at - ids.begin());
          require(
              require_body<protocol::Poses>(reply, "QUERY answered with") == reference[{c, query}],
              "client " + std::to_string(c) + " query " + std::to_string(query) +
                  ": POSES differs from the same QUERY on a quiet connection");
          *at = 0;
        }
      } catch (const std::exception& e) {
        std::scoped_lock lock(mutex);
        failures.push_back(e.what());
      }
    });
  for (auto& thread : threads) thread.join();
  require(failures.empty(), std::to_string(failures.size()) + " of " + std::to_string(kClients) +
                                " concurrent clients failed, first: " +
                                (failures.empty() ? std::string() : failures.front()));
}

}  // namespace

std::vector<Case> framing_cases() {
  return {
      {"handshake", "HELLO -> WELCOME with version 2, first spoken version picked, id 0 legal",
       handshake_case},
      {"handshake_required", "a request before HELLO gets handshake_required, then HELLO works",
       handshake_required_case},
      {"version_mismatch", "HELLO with no spoken version: unsupported_version, then disconnect",
       version_mismatch_case},
      {"second_hello", "a second HELLO gets unexpected_message and the session goes on",
       second_hello_case},
      {"wrong_direction", "server-only messages from a client get unexpected_message",
       wrong_direction_case},
      {"unknown_type", "an unknown type code gets unknown_type, its payload is skipped",
       unknown_type_case},
      {"bad_flags", "header flags set: bad_flags, the session goes on", bad_flags_case},
      {"bad_magic", "a stream not starting with MCAP: bad_magic with id 0, then disconnect",
       bad_magic_case},
      {"oversized_frame", "payload_size > max_payload_size: frame_too_large, then disconnect",
       oversized_frame_case},
      {"truncated_close", "a frame cut short by the client closing is never answered",
       truncated_then_close_case},
      {"truncated_idle", "a frame completed after pauses mid-header and mid-payload is answered",
       truncated_idle_case},
      {"split_writes", "HELLO and requests sent one byte per write", split_writes_case},
      {"many_frames_one_write", "300 requests in one write, each answered once by id",
       many_frames_case},
      {"pipelining", "40 mixed pipelined requests answered once each, matched by id",
       pipelining_case},
      {"concurrent_clients", "16 clients querying at once get the same poses as one alone",
       concurrent_clients_case},
  };
}

}  // namespace mocap::conformance
