// mocap-bench-stream: many SUBSCRIBE streams read by one thread with epoll. Reports, per rate
// group, p50/p99/max inter-frame jitter |interval - period| (at arrival on this side, and in
// the server's own POSE timestamps), the frames dropped (dropped_frames and sequence gaps) and
// each frame's delivery lag (arrival minus its server stamp: one clock, as both ends share the
// host), which shows the slots a catch-up stream sent late.
// --baseline runs the same load against a bare canned-frame server (stream_baseline.hpp).

#include <poll.h>
#include <sys/epoll.h>
#include <sys/socket.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/protocol/decode.hpp"
#include "net_common.hpp"
#include "stream_baseline.hpp"
#include "tool_cli.hpp"

namespace mocap::bench {
namespace {

struct Options {
  std::string server = kDefaultServer;
  int subscribers = 1000;
  double rate = 120.0;
  int fast_subscribers = 1;
  double fast_rate = 1000.0;
  double seconds = 10.0;
  double warmup = 2.0;
  PoseChoice poses{.mode = "loop"};
  bool list_gaps = false;
  bool fast_catch_up = false;
};

// A run of dropped frames of one stream: the server stamps of the frames on either side.
struct Gap {
  std::uint64_t missing = 0;
  std::uint64_t before_ns = 0, after_ns = 0;
};

struct Group {
  const char* name;
  double period_ns;
  std::vector<double> arrival_jitter_us, server_jitter_us;
  std::uint64_t frames = 0, dropped = 0, gaps = 0, subscriptions = 0;
  std::vector<double> lag_us{};  // arrival - server stamp
  std::uint64_t late = 0;        // frames arriving more than one period after their stamp
  double rate_hz = 0.0;
  std::vector<Gap> gap_list{};  // with --list-gaps
};

struct Stream {
  int fd = -1;
  Group* group = nullptr;
  FrameSplitter in;
  std::int64_t last_arrival = 0;
  std::uint64_t last_server = 0, last_sequence = 0;
  bool have_last = false;
};

// HELLO and SUBSCRIBE in one write (the server handles them in order), so a thousand streams
// start without a thousand sequential round trips; WELCOME and SUBSCRIBED are checked as they
// arrive in the read loop.
void subscribe(Stream& s, const Options& o, double rate, const std::string& server,
               bool catch_up = false) {
  s.fd = connect_to(server);
  protocol::Subscribe request{.clip = o.poses.clip,
                              .mode = mode_from_name(o.poses.mode),
                              .kind = kind_from_name(o.poses.kind),
                              .velocities = false,
                              .repeat = true,
                              .rate_hz = rate,
                              .start_time = 0.0,
                              .speed = 1.0,
                              .bones = {},
                              .catch_up = catch_up};
  auto bytes = encode_frame(1, protocol::Hello{{protocol::kProtocolVersion}, "mocap-bench-stream"});
  const auto subscribe_frame = encode_frame(2, request);
  bytes.insert(bytes.end(), subscribe_frame.begin(), subscribe_frame.end());
  write_all(s.fd, bytes);
  set_nonblocking(s.fd);
}

// Handles a non-POSE frame during start-up; throws on anything but WELCOME / SUBSCRIBED.
void check_reply(const FrameSplitter::Frame& frame, double rate, protocol::Body& body) {
  const auto type = protocol::message_type_from_code(frame.header.type_code);
  if (!type) throw ToolError("unknown frame type " + std::to_string(frame.header.type_code));
  if (auto error = protocol::decode_payload(*type, frame.payload, body))
    throw ToolError("bad frame: " + *error);
  if (const auto* error = std::get_if<protocol::Error>(&body))
    throw ToolError("server refused HELLO/SUBSCRIBE: " + error->text);
  if (const auto* subscribed = std::get_if<protocol::Subscribed>(&body)) {
    if (subscribed->rate_hz != rate)
      throw ToolError("server delivers " + std::to_string(subscribed->rate_hz) + " Hz, asked " +
                      std::to_string(rate));
    return;
  }
  if (!std::holds_alternative<protocol::Welcome>(body))
    throw ToolError("unexpected frame type " + std::to_string(frame.header.type_code));
}

struct PoseStampView {
  std::uint64_t sequence = 0;
  std::uint64_t server_time_ns = 0;
  std::uint32_t dropped_frames = 0;
};

template <class T>
T load_le(const std::byte* at) noexcept {
  static_assert(std::endian::native == std::endian::little, "the load tools assume little-endian");
  T value;
  std::memcpy(&value, at, sizeof value);
  return value;
}

PoseStampView read_stamp(std::span<const std::byte> payload) {
  if (payload.size() < 36)
    throw ToolError("POSE payload of " + std::to_string(payload.size()) +
                    " bytes is too short for its stamp");
  return {load_le<std::uint64_t>(payload.data() + 4), load_le<std::uint64_t>(payload.data() + 12),
          load_le<std::uint32_t>(payload.data() + 28)};
}

// One real POSE frame of the requested stream from --server, for the baseline to send.
std::vector<std::byte> sample_pose_frame(const Options& o) {
  Stream s;
  subscribe(s, o, o.rate, o.server);
  protocol::Body body;
  pollfd ready{s.fd, POLLIN, 0};
  for (;;) {
    if (::poll(&ready, 1, 5000) <= 0) throw ToolError("no POSE from " + o.server + " within 5 s");
    const auto space = s.in.space();
    const ssize_t n = ::recv(s.fd, space.data(), space.size(), 0);
    if (n <= 0) throw ToolError("the server closed the sample stream");
    s.in.commit(static_cast<std::size_t>(n));
    while (auto frame = s.in.next()) {
      if (frame->header.type_code != static_cast<std::uint16_t>(protocol::MessageType::pose)) {
        check_reply(*frame, o.rate, body);
        continue;
      }
      std::vector<std::byte> bytes(protocol::kHeaderSize + frame->payload.size());
      protocol::write_header(frame->header, std::span<std::byte, protocol::kHeaderSize>(
                                                bytes.data(), protocol::kHeaderSize));
      std::memcpy(bytes.data() + protocol::kHeaderSize, frame->payload.data(),
                  frame->payload.size());
      close_fd(s.fd);
      return bytes;
    }
  }
}

void report(Group& g, double seconds) {
  std::sort(g.arrival_jitter_us.begin(), g.arrival_jitter_us.end());
  std::sort(g.server_jitter_us.begin(), g.server_jitter_us.end());
  std::sort(g.lag_us.begin(), g.lag_us.end());
  const double expected = static_cast<double>(g.subscriptions) * seconds * 1e9 / g.period_ns;
  std::printf(
      "%s: %llu subscriptions at %.0f Hz: %llu frames (%.4f of the schedule), "
      "dropped %llu (sequence gaps %llu)\n"
      "  arrival jitter us: p50 %.1f p99 %.1f max %.1f | server-stamp jitter us: p50 %.1f "
      "p99 %.1f max %.1f\n",
      g.name, static_cast<unsigned long long>(g.subscriptions), 1e9 / g.period_ns,
      static_cast<unsigned long long>(g.frames),
      expected > 0 ? static_cast<double>(g.frames) / expected : 0.0,
      static_cast<unsigned long long>(g.dropped), static_cast<unsigned long long>(g.gaps),
      percentile(g.arrival_jitter_us, 0.5), percentile(g.arrival_jitter_us, 0.99),
      g.arrival_jitter_us.empty() ? 0.0 : g.arrival_jitter_us.back(),
      percentile(g.server_jitter_us, 0.5), percentile(g.server_jitter_us, 0.99),
      g.server_jitter_us.empty() ? 0.0 : g.server_jitter_us.back());
  std::printf(
      "  delivery lag us (arrival - server stamp): p50 %.1f p99 %.1f max %.1f; %llu "
      "frames more than one period late\n",
      percentile(g.lag_us, 0.5), percentile(g.lag_us, 0.99),
      g.lag_us.empty() ? 0.0 : g.lag_us.back(), static_cast<unsigned long long>(g.late));
  const std::string prefix = g.name;
  print_figure((prefix + "_frames").c_str(), static_cast<double>(g.frames));
  print_figure((prefix + "_schedule_fraction").c_str(),
               expected > 0 ? static_cast<double>(g.frames) / expected : 0.0);
  print_figure((prefix + "_dropped").c_str(), static_cast<double>(g.dropped));
  print_figure((prefix + "_arrival_p50_us").c_str(), percentile(g.arrival_jitter_us, 0.5));
  print_figure((prefix + "_arrival_p99_us").c_str(), percentile(g.arrival_jitter_us, 0.99));
  print_figure((prefix + "_server_p99_us").c_str(), percentile(g.server_jitter_us, 0.99));
  print_figure((prefix + "_lag_max_us").c_str(), g.lag_us.empty() ? 0.0 : g.lag_us.back());
  print_figure((prefix + "_late").c_str(), static_cast<double>(g.late));
}

int run_load(const Options& o, const std::string& server) {
  Group slow{"slow", 1e9 / o.rate, {}, {}, 0, 0, 0, 0};
  Group fast{"fast", 1e9 / o.fast_rate, {}, {}, 0, 0, 0, 0};
  slow.rate_hz = o.rate;
  fast.rate_hz = o.fast_rate;
  std::vector<std::unique_ptr<Stream>> streams;
  const int ep = ::epoll_create1(EPOLL_CLOEXEC);
  // The fast streams first, so they run while the slow ones connect (warm-up covers both).
  for (int i = 0; i < o.fast_subscribers + o.subscribers; ++i) {
    auto s = std::make_unique<Stream>();
    const bool is_fast = i < o.fast_subscribers;
    s->group = is_fast ? &fast : &slow;
    subscribe(*s, o, is_fast ? o.fast_rate : o.rate, server, is_fast && o.fast_catch_up);
    ++s->group->subscriptions;
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.ptr = s.get();
    ::epoll_ctl(ep, EPOLL_CTL_ADD, s->fd, &ev);
    streams.push_back(std::move(s));
  }
  std::fprintf(stderr, "mocap-bench-stream: %zu streams subscribed\n", streams.size());
  const std::int64_t window_begin = now_ns() + static_cast<std::int64_t>(o.warmup * 1e9);
  const std::int64_t window_end = window_begin + static_cast<std::int64_t>(o.seconds * 1e9);
  std::vector<epoll_event> events(1024);
  protocol::Body body;
  for (;;) {
    const std::int64_t before = now_ns();
    if (before >= window_end) break;
    const int ready = ::epoll_wait(ep, events.data(), static_cast<int>(events.size()), 50);
    if (ready < 0 && errno == EINTR) continue;
    for (int i = 0; i < ready; ++i) {
      Stream& s = *static_cast<Stream*>(events[static_cast<std::size_t>(i)].data.ptr);
      const auto space = s.in.space();
      const ssize_t n = ::recv(s.fd, space.data(), space.size(), 0);
      if (n == 0) throw ToolError("the server closed a stream");
      if (n < 0) {
        if (errno == EAGAIN || errno == EINTR) continue;
        throw ToolError("recv: " + std::string(std::strerror(errno)));
      }
      const std::int64_t arrival = now_ns();
      s.in.commit(static_cast<std::size_t>(n));
      while (auto frame = s.in.next()) {
        if (frame->header.type_code != static_cast<std::uint16_t>(protocol::MessageType::pose)) {
          check_reply(*frame, s.group->rate_hz, body);
          continue;
        }
        // Only the stamp is read (SPEC.md 5.12 offsets 0..31), so the reader costs the same
        // for mocapd and the baseline and leaves them as much of the machine as it can.
        const PoseStampView pose = read_stamp(frame->payload);
        const bool in_window = arrival >= window_begin && arrival < window_end;
        if (s.have_last && in_window) {
          Group& g = *s.group;
          ++g.frames;
          g.dropped += pose.dropped_frames;
          g.gaps += pose.sequence - s.last_sequence - 1;
          const double lag_ns =
              static_cast<double>(arrival) - static_cast<double>(pose.server_time_ns);
          g.lag_us.push_back(lag_ns / 1e3);
          if (lag_ns > g.period_ns) ++g.late;
          if (o.list_gaps && pose.sequence != s.last_sequence + 1 && g.gap_list.size() < 10000)
            g.gap_list.push_back(
                {pose.sequence - s.last_sequence - 1, s.last_server, pose.server_time_ns});
          // A dropped frame makes one long interval; jitter is measured between neighbours.
          if (pose.sequence == s.last_sequence + 1) {
            g.arrival_jitter_us.push_back(
                std::abs(static_cast<double>(arrival - s.last_arrival) - g.period_ns) / 1e3);
            g.server_jitter_us.push_back(
                std::abs(static_cast<double>(pose.server_time_ns - s.last_server) - g.period_ns) /
                1e3);
          }
        }
        s.have_last = true;
        s.last_arrival = arrival;
        s.last_server = pose.server_time_ns;
        s.last_sequence = pose.sequence;
      }
    }
  }
  for (auto& s : streams) close_fd(s->fd);
  close_fd(ep);
  if (o.fast_subscribers > 0) report(fast, o.seconds);
  if (o.subscribers > 0) report(slow, o.seconds);
  for (const Group* g : {&fast, &slow})
    for (const Gap& gap : g->gap_list)
      std::printf("gap: %s, %llu frame(s) missing between server stamps %llu and %llu ns\n",
                  g->name, static_cast<unsigned long long>(gap.missing),
                  static_cast<unsigned long long>(gap.before_ns),
                  static_cast<unsigned long long>(gap.after_ns));
  return 0;
}

int run(int argc, char** argv) {
  CLI::App app{
      "mocap-bench-stream: N subscribers at one rate plus M at another, all read by "
      "one epoll thread; inter-frame jitter and drops"};
  Options o;
  add_server_option(app, o.server);
  app.add_option("--subscribers", o.subscribers, "Streams at --rate")
      ->check(CLI::Range(0, 20000))
      ->capture_default_str();
  app.add_option("--rate", o.rate, "Hz")->check(CLI::Range(1.0, 2000.0))->capture_default_str();
  app.add_option("--fast-subscribers", o.fast_subscribers, "Streams at --fast-rate")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--fast-rate", o.fast_rate, "Hz")
      ->check(CLI::Range(1.0, 2000.0))
      ->capture_default_str();
  add_window_options(app, o.seconds, o.warmup, "Seconds after the last SUBSCRIBE before measuring");
  add_pose_options(app, o.poses, "raw, fit or loop (raw/fit repeat)");
  app.add_flag("--list-gaps", o.list_gaps,
               "Print each run of dropped frames with the server stamps around it (steady "
               "clock: compare with a trace taken with trace_clock mono)");
  app.add_flag("--fast-catch-up", o.fast_catch_up,
               "SUBSCRIBE the --fast-rate streams with catch_up: slots the server missed arrive "
               "late instead of being dropped (capability catch-up)");
  bool baseline = false;
  app.add_flag("--baseline", baseline,
               "Measure the same-run baseline instead of --server: a bare one-thread server in "
               "this tool sends a real POSE frame taken from --server (restamped) to every "
               "subscriber at the same rates, with absolute deadlines and non-blocking sends");
  int sender_priority = 0;
  app.add_option("--sender-priority", sender_priority,
                 "With --baseline: SCHED_FIFO priority of the bare sender thread (match mocapd's "
                 "server.stream_realtime_priority); 0 = normal scheduling")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return report_failure("mocap-bench-stream", [&] {
    if (baseline) {
      CannedStreamServer canned(sample_pose_frame(o));
      canned.start(static_cast<std::size_t>(o.subscribers + o.fast_subscribers), sender_priority);
      const int rc = run_load(o, canned.endpoint());
      canned.stop();
      std::printf("baseline sender: %llu frames sent, %llu dropped at the sender\n",
                  static_cast<unsigned long long>(canned.frames_sent()),
                  static_cast<unsigned long long>(canned.frames_dropped()));
      return rc;
    }
    return run_load(o, o.server);
  });
}

}  // namespace
}  // namespace mocap::bench

int main(int argc, char** argv) { return mocap::bench::run(argc, argv); }
