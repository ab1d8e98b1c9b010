// mocap-bench-rr: request/response load from one thread (epoll over every connection).
// Against mocapd it sends real QUERY frames after HELLO; against mocap-bench-baseline it sends
// the very same bytes without a handshake, so both servers see identical traffic. Reports
// throughput and round-trip latency percentiles over the measured window.

#include <sys/epoll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "mocap/protocol/decode.hpp"
#include "mocap/protocol/encode.hpp"
#include "net_common.hpp"
#include "tool_cli.hpp"

namespace mocap::bench {
namespace {

struct Options {
  std::string server = kDefaultServer;
  std::string target = "mocapd";
  int connections = 1;
  int pipeline = 1;
  double seconds = 5.0;
  double warmup = 1.0;
  PoseChoice poses{.mode = "raw"};
  int times_per_query = 1;
  bool print_sizes = false;
};

struct Connection {
  int fd = -1;
  FrameSplitter in;
  Outbox out;
  std::vector<std::pair<std::uint32_t, std::int64_t>> in_flight;  // request id, send time
  std::uint32_t next_id = 2;                                      // 1 was HELLO
};

// Distinct QUERY frames (times spread over the clip) reused round-robin; ids are patched in.
std::vector<std::vector<std::byte>> make_queries(const Options& options) {
  std::vector<std::vector<std::byte>> frames;
  for (int i = 0; i < 64; ++i) {
    protocol::Query query{.clip = options.poses.clip,
                          .mode = mode_from_name(options.poses.mode),
                          .kind = kind_from_name(options.poses.kind),
                          .velocities = false,
                          .bones = {},
                          .times = {}};
    for (int t = 0; t < options.times_per_query; ++t)
      query.times.push_back(std::fmod(0.0137 * (i * options.times_per_query + t), 2.8));
    frames.push_back(encode_frame(0, query));
  }
  return frames;
}

void queue_request(Connection& c, const std::vector<std::byte>& frame) {
  const std::uint32_t id = c.next_id++;
  std::vector<std::byte>& out = c.out.bytes;
  const std::size_t at = out.size();
  out.insert(out.end(), frame.begin(), frame.end());
  std::memcpy(out.data() + at + 12, &id, 4);  // request_id, little-endian
  c.in_flight.emplace_back(id, now_ns());
}

int print_sizes(const Options& options) {
  const int fd = connect_to(options.server);
  handshake(fd, "mocap-bench-rr");
  const auto frames = make_queries(options);
  write_all(fd, frames.front());
  FrameSplitter in;
  const protocol::Message reply = read_message(fd, in);
  if (const auto* error = std::get_if<protocol::Error>(&reply.body))
    throw ToolError("QUERY refused: " + error->text);
  std::vector<std::byte> again;
  protocol::encode(reply, again);
  close_fd(fd);
  print_figure("request_bytes", static_cast<double>(frames.front().size()));
  print_figure("response_bytes", static_cast<double>(again.size()));
  print_figure("response_payload", static_cast<double>(again.size() - protocol::kHeaderSize));
  return 0;
}

int run_load(const Options& options) {
  const bool real = options.target == "mocapd";
  const auto queries = make_queries(options);
  std::vector<Connection> connections(static_cast<std::size_t>(options.connections));
  const int ep = ::epoll_create1(EPOLL_CLOEXEC);
  for (std::size_t i = 0; i < connections.size(); ++i) {
    Connection& c = connections[i];
    c.fd = connect_to(options.server);
    if (real) handshake(c.fd, "mocap-bench-rr");
    set_nonblocking(c.fd);
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u64 = i;
    ::epoll_ctl(ep, EPOLL_CTL_ADD, c.fd, &ev);
  }
  const std::int64_t start = now_ns();
  const std::int64_t window_begin = start + static_cast<std::int64_t>(options.warmup * 1e9);
  const std::int64_t window_end = window_begin + static_cast<std::int64_t>(options.seconds * 1e9);
  std::vector<double> latencies_us;
  latencies_us.reserve(1 << 20);
  std::uint64_t completed = 0, errors = 0, rotation = 0;
  std::string first_error;

  const auto pump = [&](Connection& c) {
    epoll_data_t data{};
    data.u64 = static_cast<std::uint64_t>(&c - connections.data());
    if (!flush_outbox(ep, c.fd, data, c.out))
      throw ToolError("send: " + std::string(std::strerror(errno)));
  };

  for (Connection& c : connections) {
    for (int p = 0; p < options.pipeline; ++p) queue_request(c, queries[rotation++ % 64]);
    pump(c);
  }
  std::vector<epoll_event> events(256);
  protocol::Body scratch;
  while (now_ns() < window_end) {
    const int ready = ::epoll_wait(ep, events.data(), static_cast<int>(events.size()), 100);
    if (ready < 0 && errno == EINTR) continue;
    for (int i = 0; i < ready; ++i) {
      Connection& c = connections[events[static_cast<std::size_t>(i)].data.u64];
      if (events[static_cast<std::size_t>(i)].events & EPOLLIN) {
        const auto space = c.in.space();
        const ssize_t n = ::recv(c.fd, space.data(), space.size(), 0);
        if (n == 0) throw ToolError("the server closed a connection");
        if (n < 0 && errno != EAGAIN && errno != EINTR)
          throw ToolError("recv: " + std::string(std::strerror(errno)));
        if (n > 0) c.in.commit(static_cast<std::size_t>(n));
        const std::int64_t now = now_ns();
        while (auto frame = c.in.next()) {
          const auto it = std::find_if(c.in_flight.begin(), c.in_flight.end(), [&](const auto& f) {
            return f.first == frame->header.request_id;
          });
          if (it == c.in_flight.end()) throw ToolError("reply to a request never sent");
          if (real &&
              frame->header.type_code != static_cast<std::uint16_t>(protocol::MessageType::poses)) {
            ++errors;
            if (first_error.empty() &&
                frame->header.type_code ==
                    static_cast<std::uint16_t>(protocol::MessageType::error) &&
                !protocol::decode_payload(protocol::MessageType::error, frame->payload, scratch))
              first_error = std::get<protocol::Error>(scratch).text;
          }
          if (now >= window_begin && now < window_end) {
            latencies_us.push_back(static_cast<double>(now - it->second) / 1e3);
            ++completed;
          }
          c.in_flight.erase(it);
          queue_request(c, queries[rotation++ % 64]);
        }
      }
      pump(c);
    }
  }
  for (Connection& c : connections) close_fd(c.fd);
  close_fd(ep);
  if (errors > 0)
    throw ToolError(std::to_string(errors) +
                    " requests answered with ERROR, first: " + first_error);
  std::sort(latencies_us.begin(), latencies_us.end());
  const double rate = static_cast<double>(completed) / options.seconds;
  std::printf(
      "%s: %d connection(s) x pipeline %d, %.1f s: %.0f requests/s, %.0f poses/s; "
      "latency us p50 %.1f p90 %.1f p99 %.1f p999 %.1f\n",
      options.target.c_str(), options.connections, options.pipeline, options.seconds, rate,
      rate * options.times_per_query, percentile(latencies_us, 0.5), percentile(latencies_us, 0.9),
      percentile(latencies_us, 0.99), percentile(latencies_us, 0.999));
  print_figure("requests_per_s", rate);
  print_figure("poses_per_s", rate * options.times_per_query);
  print_figure("p50_us", percentile(latencies_us, 0.5));
  print_figure("p90_us", percentile(latencies_us, 0.9));
  print_figure("p99_us", percentile(latencies_us, 0.99));
  print_figure("p999_us", percentile(latencies_us, 0.999));
  return completed > 0 ? 0 : 1;
}

int run(int argc, char** argv) {
  CLI::App app{
      "mocap-bench-rr: closed-loop QUERY load (or the same bytes against "
      "mocap-bench-baseline) from one epoll thread; throughput and latency"};
  Options o;
  add_server_option(app, o.server);
  app.add_option("--target", o.target, "mocapd (HELLO, then QUERY) or baseline (same bytes)")
      ->check(CLI::IsMember({"mocapd", "baseline"}))
      ->capture_default_str();
  app.add_option("--connections", o.connections)->check(CLI::Range(1, 4096))->capture_default_str();
  app.add_option("--pipeline", o.pipeline, "Requests in flight per connection")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  add_window_options(app, o.seconds, o.warmup, "Seconds of load before the window");
  add_pose_options(app, o.poses, "raw, fit or loop");
  app.add_option("--times-per-query", o.times_per_query)
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  app.add_flag("--print-sizes", o.print_sizes,
               "Ask mocapd once and print the QUERY and POSES frame sizes, then exit");
  CLI11_PARSE(app, argc, argv);
  return report_failure("mocap-bench-rr",
                        [&] { return o.print_sizes ? print_sizes(o) : run_load(o); });
}

}  // namespace
}  // namespace mocap::bench

int main(int argc, char** argv) { return mocap::bench::run(argc, argv); }
