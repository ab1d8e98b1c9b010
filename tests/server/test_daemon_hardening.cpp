// The real mocapd under hostile clients: quoted outside input that is too long or not UTF-8,
// pipelined QUERYs whose answers are never read, one peer opening every connection, frames
// before WELCOME larger than max_frame_size, and partial frames against the timeouts. After each,
// the server must still answer everyone else.

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <memory>
#include <thread>

#include "config.hpp"
#include "daemon_harness.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/synth.hpp"
#include "mocap/protocol/text.hpp"

namespace mocap::test {
namespace {

using namespace std::chrono_literals;
using protocol::ErrorCode;
using protocol::MessageType;

std::uint16_t code_of(MessageType type) { return static_cast<std::uint16_t>(type); }

std::string repeat(const std::string& piece, std::size_t times) {
  std::string out;
  for (std::size_t i = 0; i < times; ++i) out += piece;
  return out;
}

protocol::Error expect_error(const protocol::Message& reply, ErrorCode code,
                             const std::string& what) {
  EXPECT_TRUE(std::holds_alternative<protocol::Error>(reply.body))
      << what << ": got type " << static_cast<int>(protocol::message_type(reply.body));
  const auto* error = std::get_if<protocol::Error>(&reply.body);
  if (error == nullptr) return {};
  EXPECT_EQ(error->code, code) << what << ": " << error->text;
  EXPECT_TRUE(protocol::is_valid_utf8(error->text)) << what;
  return *error;
}

// A TIME round trip: the connection is open and served.
void expect_served(Client& client, std::uint32_t request_id, const std::string& after,
                   std::chrono::milliseconds patience = 5s) {
  client.send(request_id, protocol::TimeRequest{request_id});
  const protocol::Message reply = client.expect_reply(request_id, patience);
  EXPECT_TRUE(std::holds_alternative<protocol::TimeReply>(reply.body)) << after;
}

// A size field of /proc/PID/status ("VmRSS", "VmSize"), in bytes.
std::uint64_t status_bytes(pid_t pid, const std::string& field) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line))
    if (line.starts_with(field + ":")) return std::stoull(line.substr(field.size() + 1)) * 1024;
  throw std::runtime_error("no " + field + " for pid " + std::to_string(pid));
}

std::filesystem::path write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// ------------------------------------------------------------------- quoted outside input

// An ERROR quoting "x" + "é" * 32000 that is cut at a byte limit splits an "é", and encoding it
// throws; that must neither end mocapd nor go unanswered. The two names put such a cut at both
// parities, for every request that quotes a clip name.
TEST(DaemonHardening, HugeClipNamesGetAnErrorAndEveryoneIsStillServed) {
  DaemonProcess daemon({"--listen", "127.0.0.1:0"});
  Client bystander(daemon.endpoints().at(0));
  bystander.handshake();
  Client attacker(daemon.endpoints().at(0));
  attacker.handshake();
  std::uint32_t id = 10;
  for (const std::string& name : {"x" + repeat("\xC3\xA9", 32000), repeat("\xC3\xA9", 32000)}) {
    protocol::Query query = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
    query.clip = name;
    query.times = {0.0};
    protocol::Subscribe subscribe;
    subscribe.clip = name;
    subscribe.mode = protocol::QueryMode::raw;
    for (protocol::Body body : {protocol::Body{protocol::GetSkeleton{name}}, protocol::Body{query},
                                protocol::Body{subscribe}}) {
      const std::string what(protocol::message_type_name(protocol::message_type(body)));
      attacker.send(++id, std::move(body));
      const protocol::Error error =
          expect_error(attacker.expect_reply(id), ErrorCode::unknown_clip, what);
      EXPECT_TRUE(error.text.starts_with(what + ".clip: no clip named \"")) << error.text;
      EXPECT_LT(error.text.size(), 1000u) << what << ": the name is quoted short";
      expect_served(attacker, ++id, what + " with a huge clip name");
    }
  }
  expect_served(bystander, ++id, "another client's huge clip names");
  Client newcomer(daemon.endpoints().at(0));
  newcomer.handshake();
  EXPECT_EQ(daemon.wait_exit(100ms), -1) << "mocapd exited";
}

// Clip names that are not UTF-8 are malformed frames: ERROR naming the field, session goes on.
TEST(DaemonHardening, NonUtf8ClipNamesAreMalformedAndTheSessionGoesOn) {
  DaemonProcess daemon({"--listen", "127.0.0.1:0"});
  Client client(daemon.endpoints().at(0));
  client.handshake();
  std::uint32_t id = 10;
  for (const std::string bad : {"\xFF\xFE", "x\xC3", "\xC0\xAF", "\xED\xA0\x80"}) {
    protocol::Query query = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
    query.times = {0.0};
    protocol::Subscribe subscribe;
    subscribe.mode = protocol::QueryMode::raw;
    const std::string placeholder(bad.size(), 'q');
    query.clip = subscribe.clip = placeholder;
    for (protocol::Body body : {protocol::Body{protocol::GetSkeleton{placeholder}},
                                protocol::Body{query}, protocol::Body{subscribe}}) {
      const MessageType type = protocol::message_type(body);
      const std::string what(protocol::message_type_name(type));
      std::vector<std::byte> frame;
      protocol::encode(protocol::Message{++id, std::move(body)}, frame);
      // Every one of these starts with the clip name: u16 length, then the bytes.
      for (std::size_t i = 0; i < bad.size(); ++i)
        frame[protocol::kHeaderSize + 2 + i] = static_cast<std::byte>(bad[i]);
      client.send_bytes(frame);
      const protocol::Error error =
          expect_error(client.expect_reply(id), ErrorCode::malformed_payload, what);
      EXPECT_EQ(error.failed_type, code_of(type));
      EXPECT_TRUE(error.text.starts_with(what + ".clip")) << error.text;
      expect_served(client, ++id, what + " with a clip name that is not UTF-8");
    }
  }
}

// A RELOAD error quotes file names and contents, whose bytes may be anything: it reaches the
// client as valid UTF-8, and the server goes on.
TEST(DaemonHardening, AReloadErrorQuotingNonUtf8BytesIsSentAsValidText) {
  const std::filesystem::path dir = make_temp_dir() / "clips\xFF\xFE";
  std::filesystem::create_directories(dir);
  const motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
  const motion::AmcMotion run =
      motion::make_synthetic_motion(asf, motion::SynthKind::run, 1.0, 120.0);
  const auto skeleton = write_file(dir / "synth.asf", motion::write_asf(asf));
  const auto motion_file = write_file(dir / "run.amc", motion::write_amc(run, asf));
  DaemonProcess daemon({"--listen", "127.0.0.1:0", "--clip",
                        "run=" + skeleton.string() + ":" + motion_file.string()});
  Client bystander(daemon.endpoints().at(0));
  bystander.handshake();
  Client client(daemon.endpoints().at(0));
  client.handshake();

  write_file(motion_file, ":FULLY-SPECIFIED\n:DEGREES\n1\nroot \xFF\xC3 bad\n");
  client.send(20, protocol::Reload{""});
  const protocol::Error error =
      expect_error(client.expect_reply(20, 20s), ErrorCode::invalid_argument, "RELOAD");
  EXPECT_TRUE(error.text.starts_with("RELOAD: failed, still serving the previous 1 clip(s):"))
      << error.text;
  EXPECT_NE(error.text.find("run.amc"), std::string::npos) << error.text;
  expect_served(client, 21, "a failed RELOAD");
  expect_served(bystander, 22, "another client's failed RELOAD");
  EXPECT_EQ(daemon.wait_exit(100ms), -1) << "mocapd exited";
  std::filesystem::remove_all(dir.parent_path());
}

// ----------------------------------------------------------------------------- containment

void set_address_space_limit(pid_t pid, rlim_t bytes) {
  rlimit limit{};
  ASSERT_EQ(::prlimit(pid, RLIMIT_AS, nullptr, &limit), 0);
  limit.rlim_cur = bytes;
  ASSERT_EQ(::prlimit(pid, RLIMIT_AS, &limit, nullptr), 0);
}

// Whatever a session's code throws (here std::bad_alloc: the address space is capped, then a
// client sends a 16 MiB frame the parser must buffer) ends that session with ERROR internal,
// while the server goes on serving everyone else; uncontained, it would leave io.run().
TEST(DaemonHardening, AnExceptionInOneSessionEndsOnlyThatSession) {
#if defined(__SANITIZE_ADDRESS__)
  // ASan's allocator aborts the process when the address space runs out instead of throwing
  // std::bad_alloc, so the exception this test needs cannot happen under it.
  GTEST_SKIP() << "needs std::bad_alloc on exhaustion, which AddressSanitizer never throws";
#endif
  DaemonProcess daemon({"--listen", "127.0.0.1:0"});
  const std::string& endpoint = daemon.endpoints().at(0);
  Client bystander(endpoint);
  bystander.handshake();
  expect_served(bystander, 2, "startup");
  Client victim(endpoint);
  victim.handshake();
  protocol::Query query = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
  query.times.assign((protocol::kMaxPayloadSize - 64) / 8, 0.0);
  std::vector<std::byte> frame;
  protocol::encode(protocol::Message{3, query}, frame);

  std::this_thread::sleep_for(200ms);
  // Room for small requests, none for buffering a 16 MiB payload.
  set_address_space_limit(daemon.pid(), status_bytes(daemon.pid(), "VmSize") + (12u << 20));
  ::fcntl(victim.fd(), F_SETFL, ::fcntl(victim.fd(), F_GETFL) | O_NONBLOCK);
  std::size_t sent = 0;
  std::optional<protocol::Message> answer;
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (!answer && std::chrono::steady_clock::now() < until) {
    const ssize_t n =
        ::send(victim.fd(), frame.data() + sent, std::min<std::size_t>(frame.size() - sent, 65536),
               MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) sent += static_cast<std::size_t>(n);
    if (n <= 0 || sent == frame.size()) answer = victim.receive(50ms);
  }
  set_address_space_limit(daemon.pid(), RLIM_INFINITY);
  ASSERT_TRUE(answer.has_value()) << "no answer after " << sent << " bytes";
  const protocol::Error error = expect_error(*answer, ErrorCode::internal, "bad_alloc");
  EXPECT_NE(error.text.find("closing the connection"), std::string::npos) << error.text;
  EXPECT_TRUE(victim.closed_by_server());

  expect_served(bystander, 4, "another session's exception");
  Client newcomer(endpoint);
  newcomer.handshake();
  expect_served(newcomer, 5, "another session's exception");
  EXPECT_EQ(daemon.wait_exit(100ms), -1) << "mocapd exited";
}

// ------------------------------------------------------------------------- memory bounds

// A client that pipelines QUERYs with big answers and never reads them. Non-blocking: it sends
// what the sockets take, the rest never (the server stops reading it).
class Hoarder {
 public:
  Hoarder(const std::string& endpoint, const protocol::Query& query, int queries)
      : client_(endpoint, 4096) {
    client_.handshake();
    ::fcntl(client_.fd(), F_SETFL, ::fcntl(client_.fd(), F_GETFL) | O_NONBLOCK);
    for (int i = 0; i < queries; ++i) protocol::encode(protocol::Message{100u + i, query}, bytes_);
    push();
  }
  // Sends more of the pipeline if the sockets take it.
  void push() {
    while (sent_ < bytes_.size()) {
      const ssize_t n = ::send(client_.fd(), bytes_.data() + sent_, bytes_.size() - sent_,
                               MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n <= 0) return;
      sent_ += static_cast<std::size_t>(n);
    }
  }

 private:
  Client client_;
  std::vector<std::byte> bytes_;
  std::size_t sent_ = 0;
};

protocol::Query big_query(std::size_t times) {
  protocol::Query query =
      demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_transforms);
  query.velocities = true;
  for (std::size_t i = 0; i < times; ++i) query.times.push_back(0.0005 * static_cast<double>(i));
  return query;
}

// Counting only queued bytes, a never-reading connection would grow mocapd by ~150 MB and twelve
// by ~1.8 GB: up to 8 answers evaluated at once per connection, each queued whatever waits.
TEST(DaemonHardening, PipelinedQueriesNeverReadStayWithinTheReplyBounds) {
  DaemonProcess daemon({"--listen", "127.0.0.1:0"});
  const std::string& endpoint = daemon.endpoints().at(0);
  const mocap::daemon::ServerConfig defaults = mocap::daemon::parse_config("", "defaults.toml");
  Client good(endpoint);
  good.handshake();
  // 4000 poses of 31 bones x 14 values: a POSES frame of ~13.9 MB.
  const protocol::Query query = big_query(4000);
  good.send(2, query);
  const protocol::Message first = good.expect_reply(2, 20s);
  ASSERT_TRUE(std::holds_alternative<protocol::Poses>(first.body));
  const std::size_t answer_bytes =
      std::get<protocol::Poses>(first.body).values.size() * 8 + 4000 * 8;
  ASSERT_GT(answer_bytes, 12'000'000u);
  std::this_thread::sleep_for(300ms);
  const std::uint64_t before = status_bytes(daemon.pid(), "VmRSS");

  std::uint32_t id = 10;
  std::uint64_t peak = before;
  const auto watch = [&](std::chrono::milliseconds how_long,
                         std::vector<std::unique_ptr<Hoarder>>& hoarders) {
    const auto until = std::chrono::steady_clock::now() + how_long;
    while (std::chrono::steady_clock::now() < until) {
      for (auto& hoarder : hoarders) hoarder->push();
      peak = std::max(peak, status_bytes(daemon.pid(), "VmRSS"));
      // The well-behaved client is answered promptly all along.
      const auto asked = std::chrono::steady_clock::now();
      expect_served(good, ++id, "hoarders pipelining", 2s);
      EXPECT_LT(std::chrono::steady_clock::now() - asked, 1s);
      EXPECT_LE(stats_counter(good, ++id, "reply_bytes_held"), defaults.max_reply_bytes_total);
      std::this_thread::sleep_for(100ms);
    }
  };

  // One hoarder holds at most its own share (32 MiB), so a large QUERY still gets through.
  std::vector<std::unique_ptr<Hoarder>> hoarders;
  hoarders.push_back(std::make_unique<Hoarder>(endpoint, query, 40));
  watch(1500ms, hoarders);
  EXPECT_LE(stats_counter(good, ++id, "reply_bytes_held"), defaults.max_reply_bytes_per_session);
  EXPECT_LT(peak - before, defaults.max_reply_bytes_per_session + (64u << 20))
      << "one connection that never reads grew mocapd by " << (peak - before) / 1000000 << " MB";
  good.send(++id, query);
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(good.expect_reply(id, 10s).body));

  // Twelve hoarders would hold 12 x 2 answers (~330 MB): the server-wide bound (256 MiB) caps
  // them; small requests are still answered on the spot.
  for (int i = 0; i < 11; ++i) hoarders.push_back(std::make_unique<Hoarder>(endpoint, query, 40));
  watch(3000ms, hoarders);
  EXPECT_LT(peak - before, defaults.max_reply_bytes_total + (128u << 20))
      << "twelve connections that never read grew mocapd by " << (peak - before) / 1000000 << " MB";
  protocol::Query small = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
  small.times = {0.1, 0.2};
  good.send(++id, small);
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(good.expect_reply(id, 2s).body));

  // Once the hoarders go, their memory comes back and large QUERYs are answered again.
  hoarders.clear();
  std::uint64_t held = 1;
  for (int attempt = 0; attempt < 50 && held != 0; ++attempt) {
    std::this_thread::sleep_for(100ms);
    held = stats_counter(good, ++id, "reply_bytes_held");
  }
  EXPECT_EQ(held, 0u);
  good.send(++id, query);
  EXPECT_TRUE(std::holds_alternative<protocol::Poses>(good.expect_reply(id, 20s).body));
}

// ---------------------------------------------------------------------- connection limits

std::string write_config(const std::filesystem::path& dir, const std::string& server_keys) {
  return write_file(dir / "mocapd.toml", "[server]\n" + server_keys).string();
}

// The refusal comes before any HELLO: ERROR resource_exhausted with request id 0, then close.
void expect_refused(const std::string& endpoint, const std::string& what) {
  Client refused(endpoint);
  const auto message = refused.receive(3s);
  ASSERT_TRUE(message.has_value()) << what << ": no refusal";
  EXPECT_EQ(message->request_id, 0u) << what;
  const protocol::Error error = expect_error(*message, ErrorCode::resource_exhausted, what);
  EXPECT_NE(error.text.find("max_connections_per_peer (2)"), std::string::npos) << error.text;
  EXPECT_TRUE(refused.closed_by_server()) << what;
}

TEST(DaemonHardening, OnePeerCannotTakeEveryConnection) {
  const auto dir = make_temp_dir();
  const std::string socket = (dir / "mocapd.sock").string();
  DaemonProcess daemon(
      {"--config", write_config(dir, "listen = [\"127.0.0.1:0\", \"unix:" + socket +
                                         "\"]\n"
                                         "max_connections_per_peer = 2\n")});
  const std::string tcp = daemon.endpoints().at(0);
  const std::string unix_socket = daemon.endpoints().at(1);
  std::vector<std::unique_ptr<Client>> held;
  for (const std::string& endpoint : {tcp, tcp, unix_socket, unix_socket}) {
    held.push_back(std::make_unique<Client>(endpoint));
    held.back()->handshake();
  }
  // 127.0.0.1 holds two, and so does this user over the Unix socket: each is one peer.
  expect_refused(tcp, "third TCP connection from 127.0.0.1");
  expect_refused(unix_socket, "third Unix-socket connection of this uid");
  for (std::size_t i = 0; i < held.size(); ++i)
    expect_served(*held[i], 50 + static_cast<std::uint32_t>(i), "a refused third connection");
  EXPECT_EQ(stats_counter(*held[0], 60, "connections_rejected"), 2u);

  // A slot a peer gives back is its own again.
  held[0].reset();
  bool welcomed = false;
  for (int attempt = 0; attempt < 30 && !welcomed; ++attempt) {
    Client again(tcp);
    again.send(1, protocol::Hello{{1}, "again"});
    const auto reply = again.receive(2s);
    welcomed = reply && std::holds_alternative<protocol::Welcome>(reply->body);
    if (!welcomed) std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(welcomed);
  std::filesystem::remove_all(dir);
}

TEST(DaemonHardening, TheDefaultPerPeerLimitLeavesAnEighthOfTheSlotsToOthers) {
  using mocap::daemon::connections_per_peer_limit;
  mocap::daemon::ServerConfig config = mocap::daemon::parse_config("", "defaults.toml");
  EXPECT_EQ(config.max_connections_per_peer, 0u);
  EXPECT_EQ(connections_per_peer_limit(config), 56u);  // of 64
  config.max_connections = 1200;  // scripts/bench-server.sh: 1001 streams from loopback fit
  EXPECT_EQ(connections_per_peer_limit(config), 1050u);
  config.max_connections = 1;
  EXPECT_EQ(connections_per_peer_limit(config), 1u);
  config.max_connections = 2;
  EXPECT_EQ(connections_per_peer_limit(config), 1u);
  config.max_connections_per_peer = 7;
  EXPECT_EQ(connections_per_peer_limit(config), 7u);

  // The reference config lists the new keys at their defaults.
  std::ifstream in(MOCAP_REFERENCE_CONFIG_PATH);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const auto reference = mocap::daemon::parse_config(text, MOCAP_REFERENCE_CONFIG_PATH);
  const auto defaults = mocap::daemon::parse_config("", "defaults.toml");
  EXPECT_EQ(reference.max_connections_per_peer, defaults.max_connections_per_peer);
  EXPECT_EQ(reference.max_reply_bytes_per_session, defaults.max_reply_bytes_per_session);
  EXPECT_EQ(reference.max_reply_bytes_total, defaults.max_reply_bytes_total);
  for (const char* key : {"max_connections_per_peer = ", "max_reply_bytes_per_session = ",
                          "max_reply_bytes_total = "})
    EXPECT_NE(text.find(std::string("\n") + key), std::string::npos) << key;
  EXPECT_THROW(mocap::daemon::parse_config("[server]\nmax_reply_bytes_total = 1000\n", "t.toml"),
               mocap::daemon::ConfigError);
}

// ------------------------------------------------------------------- frames before WELCOME

TEST(DaemonHardening, AHelloLargerThanMaxFrameSizeIsAcceptedBeforeWelcome) {
  const auto dir = make_temp_dir();
  DaemonProcess daemon(
      {"--config", write_config(dir, "listen = [\"127.0.0.1:0\"]\nmax_frame_size = 1024\n")});
  const std::string& tcp = daemon.endpoints().at(0);
  {
    // SPEC.md 2: up to 16 MiB before WELCOME, so a 3000-byte client name is fine...
    Client client(tcp);
    client.send(1, protocol::Hello{{1}, std::string(3000, 'n')});
    const auto reply = client.expect_reply(1);
    ASSERT_TRUE(std::holds_alternative<protocol::Welcome>(reply.body));
    EXPECT_EQ(std::get<protocol::Welcome>(reply.body).max_payload_size, 1024u);
    expect_served(client, 2, "a big HELLO");
    // ...and from WELCOME on, the announced limit holds.
    protocol::Query query = demo_query(protocol::QueryMode::raw, protocol::PoseKind::world_tips);
    query.times.assign(200, 0.0);  // 1.6 KB of times
    client.send(3, query);
    expect_error(client.expect_reply(3), ErrorCode::frame_too_large, "QUERY over 1024 bytes");
    EXPECT_TRUE(client.closed_by_server());
  }
  {
    // Larger than any HELLO can be, and a large request before HELLO: skipped unread, answered,
    // and the session goes on to its handshake.
    Client client(tcp);
    client.send_bytes(raw_frame(code_of(MessageType::hello), 0, 4,
                                std::vector<std::byte>(200'000, std::byte{0})));
    const protocol::Error big_hello =
        expect_error(client.expect_reply(4), ErrorCode::malformed_payload, "200 kB HELLO");
    EXPECT_EQ(big_hello.failed_type, code_of(MessageType::hello));
    client.send_bytes(raw_frame(code_of(MessageType::query), 0, 5,
                                std::vector<std::byte>(1'000'000, std::byte{0})));
    expect_error(client.expect_reply(5), ErrorCode::handshake_required, "1 MB QUERY before HELLO");
    client.handshake();
    expect_served(client, 6, "big frames before HELLO");
  }
  {
    // Beyond 16 MiB is beyond every limit.
    Client client(tcp);
    client.send_bytes(
        raw_frame(code_of(MessageType::hello), 0, 7, {}, protocol::kMaxPayloadSize + 1));
    expect_error(client.expect_reply(7), ErrorCode::frame_too_large, "HELLO over 16 MiB");
    EXPECT_TRUE(client.closed_by_server());
  }
  std::filesystem::remove_all(dir);
}

// -------------------------------------------------------------- partial frames and timeouts

TEST(DaemonHardening, PartialFramesAgainstTheHandshakeAndIdleTimeouts) {
  const auto dir = make_temp_dir();
  DaemonProcess daemon({"--config", write_config(dir,
                                                 "listen = [\"127.0.0.1:0\"]\n"
                                                 "handshake_timeout_ms = 500\n"
                                                 "idle_timeout_ms = 1000\n")});
  const std::string& tcp = daemon.endpoints().at(0);
  const auto one_byte_at_a_time = [](Client& client, const std::vector<std::byte>& frame,
                                     std::size_t count, std::chrono::milliseconds gap) {
    for (std::size_t i = 0; i < count; ++i) {
      client.send_bytes({frame[i]});
      std::this_thread::sleep_for(gap);
    }
  };
  std::vector<std::byte> hello;
  protocol::encode(protocol::Message{1, protocol::Hello{{1}, std::string(30, 'h')}}, hello);
  {
    // The handshake deadline counts from the connection: a HELLO still arriving does not move it.
    Client client(tcp);
    const auto start = std::chrono::steady_clock::now();
    std::optional<protocol::Message> message;
    try {
      for (std::size_t i = 0; i < hello.size() && !message; ++i) {
        client.send_bytes({hello[i]});
        message = client.receive(100ms);
      }
    } catch (const std::runtime_error&) {
      // The server closed while bytes were still being sent.
    }
    if (!message) message = client.receive(1s);
    ASSERT_TRUE(message.has_value()) << "no ERROR before the HELLO was complete";
    EXPECT_EQ(message->request_id, 0u);
    expect_error(*message, ErrorCode::handshake_required, "partial HELLO at the deadline");
    EXPECT_LT(std::chrono::steady_clock::now() - start, 2500ms);
  }
  {
    // Idle counts from the last byte: a frame trickling in for 3x the idle timeout is answered.
    Client client(tcp);
    client.handshake();
    std::vector<std::byte> time;
    protocol::encode(protocol::Message{2, protocol::TimeRequest{42}}, time);
    one_byte_at_a_time(client, time, time.size(), 150ms);  // 24 bytes over 3.6 s
    const protocol::Message reply = client.expect_reply(2);
    EXPECT_TRUE(std::holds_alternative<protocol::TimeReply>(reply.body));
    // A partial frame that stalls does not hold the connection open.
    one_byte_at_a_time(client, time, 10, 0ms);
    EXPECT_TRUE(client.closed_by_server(4s));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mocap::test
