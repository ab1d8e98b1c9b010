// mocap-bench-soak: N clients issuing random valid and invalid requests (one in flight each)
// for a while, from one epoll thread, while mocapd's VmRSS is sampled from /proc. Every
// request must be answered (POSES, ERROR, ...) within --reply-timeout; fatal framing errors
// must end in ERROR then EOF, after which the client reconnects. At the end a fresh
// connection must still get a correct QUERY answer.

#include <sys/epoll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/protocol/decode.hpp"
#include "mocap/protocol/encode.hpp"
#include "net_common.hpp"
#include "tool_cli.hpp"

namespace mocap::bench {
namespace {

using protocol::MessageType;

struct Options {
  std::string server = kDefaultServer;
  int pid = 0;
  int clients = 200;
  double seconds = 60.0;
  double sample_s = 1.0;
  double reply_timeout_s = 10.0;
  std::string clip = "demo";
  std::uint64_t seed = 1;
};

enum class Expect : std::uint8_t { reply, fatal };

struct Client {
  int fd = -1;
  FrameSplitter in;
  std::uint32_t next_id = 2;
  std::uint32_t waiting_for = 0;  // 0: nothing in flight
  Expect expect = Expect::reply;
  std::int64_t sent_at = 0;
  std::uint32_t subscription = 0;  // active stream, 0: none
  bool pending_unsubscribe = false;
};

struct Tally {
  std::uint64_t requests = 0, replies = 0, errors = 0, poses = 0, pose_frames = 0, reconnects = 0,
                fatal_closes = 0, abrupt_closes = 0;
  std::map<std::string, std::uint64_t> by_action;
  std::map<std::string, std::uint64_t> error_codes;
};

std::vector<std::byte> raw_frame(std::uint16_t type, std::uint16_t flags, std::uint32_t id,
                                 std::span<const std::byte> payload, std::uint32_t claimed_size) {
  std::vector<std::byte> frame(protocol::kHeaderSize);
  protocol::write_header(
      {claimed_size, type, flags, id},
      std::span<std::byte, protocol::kHeaderSize>(frame.data(), protocol::kHeaderSize));
  frame.insert(frame.end(), payload.begin(), payload.end());
  return frame;
}

// One request to send: what it tests (tallied by name) and its bytes.
struct Request {
  std::string action;
  std::vector<std::byte> frame;
};

// RSS samples over the run: seconds since the start, KiB.
using RssSamples = std::vector<std::pair<double, std::uint64_t>>;

class Soak {
 public:
  explicit Soak(const Options& o) : o_(o), random_(o.seed) {}

  int run();

 private:
  void connect(Client& c);
  void disconnect(Client& c);
  void next_request(Client& c);
  std::optional<Request> valid_request(Client& c, std::uint32_t id, double roll);
  std::optional<Request> recoverable_bad_request(std::uint32_t id, double roll);
  std::optional<Request> fatal_request(Client& c, std::uint32_t id, double roll);
  void close_abruptly_and_reconnect(Client& c, std::uint32_t id);
  void send_request(Client& c, const std::vector<std::byte>& frame);
  void on_frame(Client& c, const FrameSplitter::Frame& frame);
  void start_clients();
  void sample_rss_and_reap_hung(std::int64_t now, std::int64_t start);
  void on_readable(Client& c);
  bool still_answers() const;
  void print_report(bool answers) const;
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(random_); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(random_); }
  protocol::Query random_query();

  const Options& o_;
  std::mt19937_64 random_;
  int ep_ = -1;
  std::vector<std::unique_ptr<Client>> clients_;
  Tally tally_;
  protocol::Body scratch_;
  RssSamples rss_;
  std::uint64_t hung_ = 0;  // requests unanswered within --reply-timeout
};

void Soak::connect(Client& c) {
  c = Client{};
  c.fd = connect_to(o_.server);
  handshake(c.fd, "mocap-bench-soak");
  set_nonblocking(c.fd);
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.ptr = &c;
  ::epoll_ctl(ep_, EPOLL_CTL_ADD, c.fd, &ev);
}

void Soak::disconnect(Client& c) {
  ::epoll_ctl(ep_, EPOLL_CTL_DEL, c.fd, nullptr);
  close_fd(c.fd);
  c.fd = -1;
}

protocol::Query Soak::random_query() {
  protocol::Query q{.clip = o_.clip,
                    .mode = static_cast<protocol::QueryMode>(pick(3)),
                    .kind = static_cast<protocol::PoseKind>(pick(4)),
                    .velocities = uniform() < 0.3,
                    .bones = {},
                    .times = {}};
  const int times = 1 + pick(uniform() < 0.05 ? 2000 : 20);
  for (int i = 0; i < times; ++i) q.times.push_back(uniform() * 6.0 - 1.0);
  if (uniform() < 0.3)
    for (int b = 0; b < 1 + pick(10); ++b) {
      const auto bone = static_cast<std::uint16_t>(pick(31));
      if (std::find(q.bones.begin(), q.bones.end(), bone) == q.bones.end()) q.bones.push_back(bone);
    }
  return q;
}

// The request mix is one roll in [0, 1) walked through thresholds in order: valid requests,
// then recoverable bad ones, then fatal ones, then an abrupt close. A step that does not take
// the roll (nullopt) leaves it to the next, so a roll a condition refuses (unsubscribe with no
// stream, subscribe with one) falls to the next threshold.
void Soak::next_request(Client& c) {
  const std::uint32_t id = c.next_id++;
  c.expect = Expect::reply;
  const double roll = uniform();
  std::optional<Request> request = valid_request(c, id, roll);
  if (!request) request = recoverable_bad_request(id, roll);
  if (!request) request = fatal_request(c, id, roll);
  if (!request && roll < 0.98) {
    close_abruptly_and_reconnect(c, id);
    return;
  }
  if (!request)
    request = Request{
        "time", encode_frame(id, protocol::TimeRequest{static_cast<std::uint64_t>(now_ns())})};
  ++tally_.by_action[request->action];
  ++tally_.requests;
  c.waiting_for = id;
  c.sent_at = now_ns();
  send_request(c, request->frame);
}

// Rolls below 0.66: requests a server answers normally.
std::optional<Request> Soak::valid_request(Client& c, std::uint32_t id, double roll) {
  if (c.subscription != 0 && roll < 0.15) {
    c.pending_unsubscribe = true;
    return Request{"unsubscribe", encode_frame(id, protocol::Unsubscribe{c.subscription})};
  }
  if (roll < 0.45) return Request{"query", encode_frame(id, random_query())};
  if (roll < 0.50) return Request{"list_clips", encode_frame(id, protocol::ListClips{})};
  if (roll < 0.53) return Request{"get_skeleton", encode_frame(id, protocol::GetSkeleton{o_.clip})};
  if (roll < 0.58)
    return Request{"time",
                   encode_frame(id, protocol::TimeRequest{static_cast<std::uint64_t>(now_ns())})};
  if (roll < 0.61) return Request{"stats", encode_frame(id, protocol::StatsRequest{})};
  if (roll < 0.66 && c.subscription == 0)
    return Request{
        "subscribe",
        encode_frame(id, protocol::Subscribe{.clip = o_.clip,
                                             .mode = static_cast<protocol::QueryMode>(pick(3)),
                                             .kind = protocol::PoseKind::world_tips,
                                             .velocities = false,
                                             .repeat = true,
                                             .rate_hz = 1.0 + pick(240),
                                             .start_time = 0.0,
                                             .speed = 1.0,
                                             .bones = {}})};
  return std::nullopt;
}

// Rolls below 0.94: requests the server must answer with ERROR and then carry on.
std::optional<Request> Soak::recoverable_bad_request(std::uint32_t id, double roll) {
  if (roll < 0.70) {
    auto q = random_query();
    q.clip = "no-such-clip-" + std::to_string(pick(1000));
    return Request{"bad_unknown_clip", encode_frame(id, q)};
  }
  if (roll < 0.74) {
    auto q = random_query();
    q.bones = {static_cast<std::uint16_t>(31 + pick(500))};
    return Request{"bad_bone_index", encode_frame(id, q)};
  }
  if (roll < 0.77)
    return Request{
        "bad_unsubscribe",
        encode_frame(id, protocol::Unsubscribe{100000u + static_cast<std::uint32_t>(pick(9))})};
  if (roll < 0.81) {
    const std::vector<std::byte> junk(static_cast<std::size_t>(pick(300)), std::byte{0x5a});
    return Request{"bad_unknown_type",
                   raw_frame(0x7700 + static_cast<std::uint16_t>(pick(200)), 0, id, junk,
                             static_cast<std::uint32_t>(junk.size()))};
  }
  if (roll < 0.84) {
    auto valid = encode_frame(id, protocol::ListClips{});
    valid[10] = std::byte{0x01};
    return Request{"bad_flags", std::move(valid)};
  }
  if (roll < 0.89) {
    // A QUERY cut short: its header claims exactly the bytes that follow.
    auto valid = encode_frame(id, random_query());
    const std::size_t keep =
        protocol::kHeaderSize + 1 +
        static_cast<std::size_t>(pick(static_cast<int>(valid.size() - protocol::kHeaderSize - 1)));
    valid.resize(keep);
    const auto payload = static_cast<std::uint32_t>(keep - protocol::kHeaderSize);
    std::memcpy(valid.data() + 4, &payload, 4);
    return Request{"bad_malformed", std::move(valid)};
  }
  if (roll < 0.92) return Request{"bad_server_message", encode_frame(id, protocol::Welcome{})};
  if (roll < 0.94)
    return Request{"bad_second_hello",
                   encode_frame(id, protocol::Hello{{protocol::kProtocolVersion}, "again"})};
  return std::nullopt;
}

// Rolls below 0.97: framing errors after which the server sends ERROR and closes.
std::optional<Request> Soak::fatal_request(Client& c, std::uint32_t id, double roll) {
  if (roll < 0.955) {
    auto frame = encode_frame(id, protocol::ListClips{});
    frame[0] = std::byte{'X'};
    c.expect = Expect::fatal;
    return Request{"fatal_bad_magic", std::move(frame)};
  }
  if (roll < 0.97) {
    c.expect = Expect::fatal;
    return Request{"fatal_too_large", raw_frame(static_cast<std::uint16_t>(MessageType::query), 0,
                                                id, {}, protocol::kMaxPayloadSize + 1)};
  }
  return std::nullopt;
}

// Hang up mid-conversation (maybe with a stream running) and come back.
void Soak::close_abruptly_and_reconnect(Client& c, std::uint32_t id) {
  auto q = encode_frame(id, random_query());
  write_all(c.fd, q);
  disconnect(c);
  ++tally_.abrupt_closes;
  ++tally_.by_action["abrupt_close"];
  connect(c);
  ++tally_.reconnects;
  next_request(c);
}

void Soak::send_request(Client& c, const std::vector<std::byte>& frame) {
  // Requests are small and one is in flight per client: a blocking write cannot stall long.
  std::size_t sent = 0;
  while (sent < frame.size()) {
    const ssize_t n = ::send(c.fd, frame.data() + sent, frame.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EAGAIN) continue;
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw ToolError("send: " + std::string(std::strerror(errno)));
    sent += static_cast<std::size_t>(n);
  }
}

void Soak::on_frame(Client& c, const FrameSplitter::Frame& frame) {
  const auto type = protocol::message_type_from_code(frame.header.type_code);
  if (!type) throw ToolError("server sent unknown type " + std::to_string(frame.header.type_code));
  if (auto error = protocol::decode_payload(*type, frame.payload, scratch_))
    throw ToolError("server sent a bad frame: " + *error);
  if (*type == MessageType::pose) {
    ++tally_.pose_frames;
    return;
  }
  if (*type == MessageType::unsubscribed &&
      std::get<protocol::Unsubscribed>(scratch_).subscription_id == c.subscription) {
    c.subscription = 0;
    c.pending_unsubscribe = false;
  }
  if (frame.header.request_id != c.waiting_for) return;  // e.g. UNSUBSCRIBED of an old stream
  if (*type == MessageType::error) {
    ++tally_.errors;
    ++tally_.error_codes[std::string(
        protocol::error_code_name(std::get<protocol::Error>(scratch_).code))];
  } else {
    ++tally_.replies;
    if (*type == MessageType::poses)
      tally_.poses += std::get<protocol::Poses>(scratch_).clip_times.size();
    if (*type == MessageType::subscribed)
      c.subscription = std::get<protocol::Subscribed>(scratch_).subscription_id;
  }
  if (c.expect == Expect::fatal) return;  // now the server closes; EOF triggers the reconnect
  c.waiting_for = 0;
}

void Soak::start_clients() {
  ep_ = ::epoll_create1(EPOLL_CLOEXEC);
  for (int i = 0; i < o_.clients; ++i) {
    clients_.push_back(std::make_unique<Client>());
    connect(*clients_.back());
  }
  for (auto& c : clients_) next_request(*c);
}

// Once per --sample-s: mocapd's RSS, and a reconnect for every client whose request has gone
// unanswered for --reply-timeout.
void Soak::sample_rss_and_reap_hung(std::int64_t now, std::int64_t start) {
  if (auto kib = resident_kib(o_.pid))
    rss_.emplace_back(static_cast<double>(now - start) / 1e9, *kib);
  else
    throw ToolError("mocapd (pid " + std::to_string(o_.pid) + ") is gone");
  for (auto& c : clients_)
    if (c->waiting_for != 0 &&
        now - c->sent_at > static_cast<std::int64_t>(o_.reply_timeout_s * 1e9)) {
      ++hung_;
      std::fprintf(stderr, "mocap-bench-soak: request %u unanswered for %.0f s; reconnecting\n",
                   c->waiting_for, o_.reply_timeout_s);
      disconnect(*c);
      connect(*c);
      next_request(*c);
    }
}

void Soak::on_readable(Client& c) {
  const auto space = c.in.space();
  const ssize_t n = ::recv(c.fd, space.data(), space.size(), 0);
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
  if (n <= 0) {
    if (c.expect != Expect::fatal)
      throw ToolError("the server closed a connection that sent no fatal frame");
    ++tally_.fatal_closes;
    disconnect(c);
    connect(c);
    ++tally_.reconnects;
    next_request(c);
    return;
  }
  c.in.commit(static_cast<std::size_t>(n));
  while (auto frame = c.in.next()) on_frame(c, *frame);
  if (c.waiting_for == 0) next_request(c);
}

// Still answering? A fresh connection and one QUERY checked for shape.
bool Soak::still_answers() const {
  bool answers = false;
  const int fd = connect_to(o_.server);
  handshake(fd, "mocap-bench-soak-check");
  protocol::Query q{.clip = o_.clip,
                    .mode = protocol::QueryMode::raw,
                    .kind = protocol::PoseKind::world_tips,
                    .velocities = false,
                    .bones = {},
                    .times = {0.5}};
  write_all(fd, encode_frame(7, q));
  FrameSplitter in;
  const protocol::Message reply = read_message(fd, in);
  if (const auto* poses = std::get_if<protocol::Poses>(&reply.body))
    answers = reply.request_id == 7 && poses->clip_times.size() == 1 &&
              poses->values.size() == poses->layout.values_per_pose();
  close_fd(fd);
  return answers;
}

void Soak::print_report(bool answers) const {
  const RssSamples& rss = rss_;
  std::printf(
      "soak: %d clients for %.0f s: %llu requests, %llu answered, %llu ERROR replies, "
      "%llu poses in POSES, %llu POSE frames, %llu reconnects (%llu after fatal "
      "framing errors, %llu abrupt closes), %llu unanswered\n",
      o_.clients, o_.seconds, static_cast<unsigned long long>(tally_.requests),
      static_cast<unsigned long long>(tally_.replies + tally_.errors),
      static_cast<unsigned long long>(tally_.errors), static_cast<unsigned long long>(tally_.poses),
      static_cast<unsigned long long>(tally_.pose_frames),
      static_cast<unsigned long long>(tally_.reconnects),
      static_cast<unsigned long long>(tally_.fatal_closes),
      static_cast<unsigned long long>(tally_.abrupt_closes),
      static_cast<unsigned long long>(hung_));
  std::printf("error codes:");
  for (const auto& [code, count] : tally_.error_codes)
    std::printf(" %s=%llu", code.c_str(), static_cast<unsigned long long>(count));
  std::printf("\nRSS KiB over time:");
  for (std::size_t i = 0; i < rss.size(); i += std::max<std::size_t>(1, rss.size() / 12))
    std::printf(" %.0fs:%llu", rss[i].first, static_cast<unsigned long long>(rss[i].second));
  // Growth after the first tenth (allocator pools and buffers fill up in the first seconds).
  const std::size_t settled = rss.size() / 10;
  const std::uint64_t early = rss.empty() ? 0 : rss[settled].second;
  const std::uint64_t last = rss.empty() ? 0 : rss.back().second;
  std::uint64_t peak = 0;
  for (const auto& sample : rss) peak = std::max(peak, sample.second);
  std::printf(
      "\nRSS after %.0f s %llu KiB, at end %llu KiB (growth %+lld KiB, %+.1f%%), peak %llu "
      "KiB; answers afterwards: %s\n",
      rss.empty() ? 0.0 : rss[settled].first, static_cast<unsigned long long>(early),
      static_cast<unsigned long long>(last),
      static_cast<long long>(last) - static_cast<long long>(early),
      early ? 100.0 * (static_cast<double>(last) - static_cast<double>(early)) /
                  static_cast<double>(early)
            : 0.0,
      static_cast<unsigned long long>(peak), answers ? "yes" : "NO");
  print_figure("requests", static_cast<double>(tally_.requests));
  print_figure("unanswered", static_cast<double>(hung_));
  print_figure("rss_settled_kib", static_cast<double>(early));
  print_figure("rss_end_kib", static_cast<double>(last));
  print_figure("rss_peak_kib", static_cast<double>(peak));
  print_figure("rss_growth_kib", static_cast<double>(last) - static_cast<double>(early));
  print_figure("answers_after", answers ? 1 : 0);
}

int Soak::run() {
  start_clients();
  const std::int64_t start = now_ns();
  const std::int64_t end = start + static_cast<std::int64_t>(o_.seconds * 1e9);
  std::int64_t next_sample = start;
  std::vector<epoll_event> events(512);
  while (now_ns() < end) {
    const std::int64_t now = now_ns();
    if (now >= next_sample) {
      sample_rss_and_reap_hung(now, start);
      next_sample += static_cast<std::int64_t>(o_.sample_s * 1e9);
    }
    const int ready = ::epoll_wait(ep_, events.data(), static_cast<int>(events.size()), 100);
    if (ready < 0 && errno == EINTR) continue;
    for (int i = 0; i < ready; ++i) {
      Client& c = *static_cast<Client*>(events[static_cast<std::size_t>(i)].data.ptr);
      if (c.fd >= 0) on_readable(c);
    }
  }
  for (auto& c : clients_) disconnect(*c);
  const bool answers = still_answers();
  print_report(answers);
  return answers && hung_ == 0 ? 0 : 1;
}

int run(int argc, char** argv) {
  CLI::App app{
      "mocap-bench-soak: clients sending random valid and invalid requests while "
      "mocapd's RSS is sampled; checks it still answers at the end"};
  Options o;
  add_server_option(app, o.server);
  app.add_option("--pid", o.pid, "mocapd's process id (for /proc/PID/status VmRSS)")
      ->required()
      ->check(CLI::PositiveNumber);
  app.add_option("--clients", o.clients)->check(CLI::Range(1, 10000))->capture_default_str();
  app.add_option("--seconds", o.seconds)->check(CLI::Range(1.0, 86400.0))->capture_default_str();
  app.add_option("--sample-s", o.sample_s, "RSS sampling period")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
  app.add_option("--reply-timeout", o.reply_timeout_s, "Seconds before a request counts unanswered")
      ->check(CLI::Range(0.1, 600.0))
      ->capture_default_str();
  app.add_option("--clip", o.clip, "A clip with 31 bones and a loop")->capture_default_str();
  app.add_option("--seed", o.seed)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return report_failure("mocap-bench-soak", [&] {
    Soak soak(o);
    return soak.run();
  });
}

}  // namespace
}  // namespace mocap::bench

int main(int argc, char** argv) { return mocap::bench::run(argc, argv); }
