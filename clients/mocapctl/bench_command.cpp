// `mocapctl bench --connections N --pipeline P --seconds S [--threads T]`: closed-loop QUERY
// load. Like `redis-benchmark -P`, each connection writes P requests at once and collects all P
// answers before the next batch; T threads share the connections (default 1, as
// redis-benchmark: on a small machine more client threads only take cores from the server).
// Replies are checked and counted without decoding the pose values (redis-benchmark does not
// parse its payloads either); --full-decode measures with a complete decode instead.
//
// `--redis HOST:PORT --get KEY` points the same loop, batches and timing at a redis server (a GET
// per request, resp_connection.hpp): the baseline of docs/PERFORMANCE.md, with a client exactly
// as lean as the pose one. `--server-pid PID` adds that server process's CPU time per request
// over the run (utime + stime from /proc/PID/stat), the figure that does not depend on the
// client.
//
// Both modes speak TLS to a tls:// server (or with --tls), checked with --ca, --cert, --key and
// --server-name as every mocapctl command checks it (net::TlsClient). Every connection is made,
// TLS and protocol handshakes included, before the clock starts; the timed loop is the same
// for plain and TLS connections (bench_socket.hpp).

#include <sys/epoll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <latch>
#include <memory>
#include <mutex>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "arguments.hpp"
#include "bench_connection.hpp"
#include "command.hpp"
#include "json_text.hpp"
#include "mocap/client/errors.hpp"
#include "mocap/protocol/encode.hpp"
#include "mocap/protocol/frame_parser.hpp"
#include "resp_connection.hpp"

namespace mocap::ctl {

namespace {

using Clock = std::chrono::steady_clock;

struct BenchOptions {
  int connections = 4;
  int pipeline = 8;
  int threads = 1;
  double seconds = 5.0;
  std::string clip;        // empty: the first clip listed
  bool all_clips = false;  // each request names a clip drawn at random from all listed
  std::string mode = "raw";
  std::string kind = "world_tips";
  int times_per_query = 1;
  bool full_decode = false;
  std::string redis;  // HOST:PORT: benchmark redis GETs instead of mocapd QUERYs
  std::string redis_key = "mocap-bench";
  int server_pid = 0;  // 0: no server CPU figure
};

struct WorkerResult {
  std::vector<double> latencies_us;
  std::uint64_t poses = 0;
  std::string tls_version;  // of the worker's first connection; empty: plain
  std::exception_ptr failure;
};

// Where the workers wait for one another: the clock starts once every connection is made.
struct StartLine {
  explicit StartLine(int workers) : connected(workers) {}
  std::latch connected;  // every worker has made its connections (or failed to)
  std::latch go{1};      // opened by run_bench once `stop` and `abandon` are set
  Clock::time_point stop;
  bool abandon = false;  // a worker could not connect: nobody runs
};

// The worker threads, joined however run_bench leaves: a run that has not started is
// abandoned and let go first (a thread still joinable when destroyed ends the process).
struct JoinedWorkers {
  explicit JoinedWorkers(StartLine& line) : start_line(line) {}
  JoinedWorkers(const JoinedWorkers&) = delete;
  JoinedWorkers& operator=(const JoinedWorkers&) = delete;
  ~JoinedWorkers() { join(); }
  void join() {
    if (!start_line.go.try_wait()) {
      start_line.abandon = true;
      start_line.go.count_down();
    }
    for (std::thread& thread : threads)
      if (thread.joinable()) thread.join();
  }
  StartLine& start_line;
  std::vector<std::thread> threads;
};

// One connection's closed loop: a batch of `pipeline` requests written with one send, all of
// them answered (matched by id) before the next batch.
struct ConnectionState {
  std::uint32_t first_id = 0;
  std::size_t unsent = 0;  // bytes of `batch` not yet written
  std::size_t answered_count = 0;
  std::vector<std::byte> batch;
  std::vector<bool> answered;
  Clock::time_point sent;
  std::uint32_t watched = EPOLLIN;  // the epoll events registered
  bool done = false;
};

void store_le(std::byte* at, std::uint64_t bits, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) at[i] = static_cast<std::byte>((bits >> (8 * i)) & 0xFF);
}

// One clip a request template can name: its QUERY encoded once, and the span its times cover.
struct ClipTarget {
  protocol::Query query;
  double duration_s = 1.0;
};

// The encoded QUERYs, patched per request: request id at header offset 12 (SPEC.md 2) and the
// times as the last f64[t] of the payload (SPEC.md 5.8), instead of encoding each request anew.
// With several targets each request names one drawn at random (a fixed-seed xorshift per
// worker, so runs repeat), spreading the load over every clip as a library's clients would.
class RequestTemplate {
 public:
  RequestTemplate(const std::vector<ClipTarget>& targets, std::uint64_t counter)
      : times_(targets.front().query.times.size()), counter_(counter), random_(counter | 1) {
    for (const ClipTarget& target : targets) {
      frames_.emplace_back();
      protocol::encode(protocol::Message{0, target.query}, frames_.back());
      durations_.push_back(std::max(target.duration_s, 1e-3));
      largest_ = std::max(largest_, frames_.back().size());
    }
  }
  // The largest request, for sizing batch buffers.
  std::size_t size() const noexcept { return largest_; }
  // Appends one request with the next times, spread over the clip so no two consecutive
  // queries sample one instant.
  void append(std::uint32_t request_id, std::vector<std::byte>& out) {
    const std::size_t pick = frames_.size() == 1 ? 0 : next_random() % frames_.size();
    const std::vector<std::byte>& frame_bytes = frames_[pick];
    const std::size_t at = out.size();
    out.insert(out.end(), frame_bytes.begin(), frame_bytes.end());
    std::byte* const frame = out.data() + at;
    store_le(frame + 12, request_id, 4);
    std::byte* time_at = frame + frame_bytes.size() - 8 * times_;
    for (std::size_t i = 0; i < times_; ++i, time_at += 8) {
      const double t = std::fmod(static_cast<double>(counter_++) * 0.0137, durations_[pick]);
      store_le(time_at, std::bit_cast<std::uint64_t>(t), 8);
    }
  }

 private:
  std::uint64_t next_random() noexcept {
    random_ ^= random_ << 13;
    random_ ^= random_ >> 7;
    random_ ^= random_ << 17;
    return random_;
  }

  std::vector<std::vector<std::byte>> frames_;
  std::vector<double> durations_;
  std::size_t largest_ = 0;
  std::size_t times_;
  std::uint64_t counter_;
  std::uint64_t random_;
};

// The GET of one key, the same bytes for every request (RESP has no ids).
class RespGetTemplate {
 public:
  explicit RespGetTemplate(const std::string& key) { append_resp_get(key, request_); }
  std::size_t size() const noexcept { return request_.size(); }
  void append(std::uint32_t, std::vector<std::byte>& out) const {
    out.insert(out.end(), request_.begin(), request_.end());
  }

 private:
  std::vector<std::byte> request_;
};

// Decodes one patched request to make sure the offsets above are the wire's.
// Checks a copy, so the run's draws stay the same; the request drawn must name a target.
void check_template(RequestTemplate requests, const std::vector<ClipTarget>& targets) {
  const protocol::Query& query = targets.front().query;
  std::vector<std::byte> probe;
  requests.append(12345, probe);
  protocol::FrameParser parser(protocol::kMaxPayloadSize);
  protocol::Message message;
  const protocol::ParseResult result = parser.parse(probe, message);
  const auto* decoded = std::get_if<protocol::Query>(&message.body);
  if (result.status != protocol::ParseStatus::complete || message.request_id != 12345 ||
      decoded == nullptr || decoded->times.size() != query.times.size() ||
      std::none_of(targets.begin(), targets.end(),
                   [&](const ClipTarget& target) { return target.query.clip == decoded->clip; }) ||
      decoded->mode != query.mode || decoded->kind != query.kind || decoded->bones != query.bones)
    throw std::logic_error("bench: patched QUERY does not decode as the request");
}

// One epoll loop over `connections` on the calling thread, as redis-benchmark runs: each
// connection writes a batch of `pipeline` requests at once and collects all their answers before
// the next batch, until `stop`. Connection is BenchConnection or RespConnection, Requests the
// matching template.
template <class Connection, class Requests>
class ClosedLoop {
 public:
  ~ClosedLoop() {
    if (epoll_fd_ >= 0) ::close(epoll_fd_);
  }
  void run(std::vector<Connection>& connections, Requests& requests, int pipeline, int timeout_ms,
           Clock::time_point stop, WorkerResult& result) {
    const auto depth = static_cast<std::size_t>(pipeline);
    std::vector<ConnectionState> states(connections.size());
    epoll_fd_ = ::epoll_create1(EPOLL_CLOEXEC);
    const int epoll_fd = epoll_fd_;
    if (epoll_fd < 0)
      throw client::ConnectionError(std::string("epoll_create1: ") + strerror(errno));
    const auto watch = [&](std::size_t c, int op, std::uint32_t events) {
      epoll_event event{};
      event.events = events;
      event.data.u64 = c;
      if (::epoll_ctl(epoll_fd, op, connections[c].fd(), &event) != 0)
        throw client::ConnectionError(std::string("epoll_ctl: ") + strerror(errno));
    };
    // What the reads and, with a batch unsent, the writes of connection `c` wait for
    // (bench_socket.hpp: a TLS call may wait for the other direction). Only that is watched:
    // a level-triggered event no call waits for would wake the loop at once, over and over.
    const auto receive_needs = [&](std::size_t c) -> std::uint32_t {
      return connections[c].socket().receive_waits_for_output() ? EPOLLOUT : EPOLLIN;
    };
    const auto send_needs = [&](std::size_t c) -> std::uint32_t {
      return connections[c].socket().send_waits_for_input() ? EPOLLIN : EPOLLOUT;
    };
    const auto rewatch = [&](std::size_t c) {
      ConnectionState& state = states[c];
      const std::uint32_t wanted = receive_needs(c) | (state.unsent != 0 ? send_needs(c) : 0);
      if (wanted == state.watched) return;
      watch(c, EPOLL_CTL_MOD, wanted);
      state.watched = wanted;
    };
    std::uint32_t next_id = 2;  // 1 was HELLO
    const auto write_pending = [&](std::size_t c) {
      ConnectionState& state = states[c];
      const std::size_t offset = state.batch.size() - state.unsent;
      state.unsent -= connections[c].send_some(std::span(state.batch).subspan(offset));
      rewatch(c);
    };
    const auto start_batch = [&](std::size_t c, Clock::time_point now) {
      ConnectionState& state = states[c];
      state.batch.clear();
      state.first_id = next_id;
      for (std::size_t i = 0; i < depth; ++i) requests.append(next_id++, state.batch);
      state.unsent = state.batch.size();
      state.answered.assign(depth, false);
      state.answered_count = 0;
      state.sent = now;
      write_pending(c);
    };
    result.latencies_us.reserve(1 << 20);
    std::size_t active = connections.size();
    for (std::size_t c = 0; c < connections.size(); ++c) {
      states[c].batch.reserve(depth * requests.size());
      watch(c, EPOLL_CTL_ADD, EPOLLIN);
    }
    for (std::size_t c = 0; c < connections.size(); ++c) start_batch(c, Clock::now());
    std::vector<epoll_event> events(connections.size());
    std::vector<BenchConnection::Reply> replies;
    while (active > 0) {
      const int ready =
          ::epoll_wait(epoll_fd, events.data(), static_cast<int>(events.size()), timeout_ms);
      if (ready < 0) {
        if (errno == EINTR) continue;
        throw client::ConnectionError(std::string("epoll_wait: ") + strerror(errno));
      }
      if (ready == 0)
        throw client::ConnectionError("no reply within " + std::to_string(timeout_ms) + " ms");
      // One timestamp per wake-up: every reply read in it arrived by then.
      const Clock::time_point now = Clock::now();
      for (int e = 0; e < ready; ++e) {
        const std::size_t c = events[static_cast<std::size_t>(e)].data.u64;
        const std::uint32_t ready_events = events[static_cast<std::size_t>(e)].events;
        ConnectionState& state = states[c];
        if (state.unsent != 0 && (ready_events & send_needs(c)) != 0) write_pending(c);
        if ((ready_events & (receive_needs(c) | EPOLLERR | EPOLLHUP)) == 0) continue;
        replies.clear();
        connections[c].receive(replies);
        // The read may have taken in what a TLS write waited for: it goes on now, as no new
        // input may come to wake it.
        if (state.unsent != 0 && connections[c].socket().send_waits_for_input())
          write_pending(c);
        else
          rewatch(c);
        const double latency = std::chrono::duration<double, std::micro>(now - state.sent).count();
        for (const BenchConnection::Reply& reply : replies) {
          const std::uint32_t slot = reply.request_id == BenchConnection::Reply::kInOrder
                                         ? static_cast<std::uint32_t>(state.answered_count)
                                         : reply.request_id - state.first_id;
          if (state.done || slot >= depth || state.answered[slot])
            throw client::ProtocolError("reply to unexpected request id " +
                                        std::to_string(reply.request_id));
          state.answered[slot] = true;
          ++state.answered_count;
          result.latencies_us.push_back(latency);
          result.poses += reply.poses;
        }
        if (state.done || state.answered_count < depth) continue;
        if (now >= stop) {
          state.done = true;
          --active;
        } else {
          start_batch(c, now);
        }
      }
    }
  }

 private:
  int epoll_fd_ = -1;
};

// Makes the connections first..last (indices), waits at the start line, then runs them on the
// calling thread.
void run_worker(const GlobalOptions& global, const BenchOptions& options,
                const client::Endpoint& endpoint, const std::vector<ClipTarget>& targets, int first,
                int last, StartLine& start, WorkerResult& result) {
  bool arrived = false;
  const auto arrive = [&] {  // true when the run goes ahead
    if (!arrived) {
      arrived = true;
      start.connected.count_down();
      start.go.wait();
    }
    return !start.abandon;
  };
  const auto run = [&](auto& connections, auto& requests) {
    if (!connections.empty()) result.tls_version = connections.front().socket().tls_version();
    if (!arrive()) return;
    ClosedLoop<typename std::decay_t<decltype(connections)>::value_type,
               std::decay_t<decltype(requests)>>()
        .run(connections, requests, options.pipeline, global.timeout_ms, start.stop, result);
  };
  try {
    if (!options.redis.empty()) {
      std::vector<RespConnection> connections;
      for (int c = first; c < last; ++c)
        connections.emplace_back(endpoint, global.timeout_ms, global.tls_options,
                                 options.redis_key);
      RespGetTemplate requests(options.redis_key);
      run(connections, requests);
    } else {
      std::vector<BenchConnection> connections;
      for (int c = first; c < last; ++c)
        connections.emplace_back(endpoint, global.timeout_ms, global.tls_options,
                                 options.full_decode);
      RequestTemplate requests(targets, static_cast<std::uint64_t>(first) * 7919u);
      check_template(requests, targets);
      run(connections, requests);
    }
  } catch (...) {
    result.failure = std::current_exception();
  }
  arrive();
}

double percentile(const std::vector<double>& sorted, double fraction) {
  if (sorted.empty()) return 0.0;
  const auto rank =
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank == 0 ? 0 : rank - 1)];
}

// utime + stime of process `pid` (all its threads, ended ones included), in seconds.
double process_cpu_seconds(int pid) {
  const std::string path = "/proc/" + std::to_string(pid) + "/stat";
  std::FILE* file = std::fopen(path.c_str(), "r");
  if (file == nullptr) throw UsageError("--server-pid: cannot read " + path);
  char text[1024] = {};
  const std::size_t size = std::fread(text, 1, sizeof text - 1, file);
  std::fclose(file);
  // Fields after the command name (which may hold spaces), from its closing parenthesis:
  // state is field 3, utime and stime are fields 14 and 15.
  const char* at = std::strrchr(text, ')');
  unsigned long long utime = 0, stime = 0;
  if (size == 0 || at == nullptr ||
      std::sscanf(at + 1, " %*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &utime,
                  &stime) != 2)
    throw UsageError("--server-pid: cannot parse " + path);
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

void print_report(const BenchOptions& options, const protocol::Query& base,
                  const client::Endpoint& endpoint, const std::string& tls_version,
                  int thread_count, double elapsed, const std::vector<double>& latencies,
                  std::uint64_t poses) {
  const double requests = static_cast<double>(latencies.size());
  if (!options.redis.empty())
    std::printf(
        "bench: redis %s, GET %s, %d connections x pipeline %d on %d thread(s) for %.2f s, "
        "replies checked (bulk string of the value's size; bytes not copied)\n"
        "requests %zu (%.1f/s)\n",
        options.redis.c_str(), options.redis_key.c_str(), options.connections, options.pipeline,
        thread_count, elapsed, latencies.size(), requests / elapsed);
  else
    std::printf(
        "bench: %d connections x pipeline %d on %d thread(s) for %.2f s, clip %s, mode "
        "%s, kind %s, %d time(s) per query, replies %s\n"
        "queries %zu (%.1f/s)  poses %llu (%.1f/s)\n",
        options.connections, options.pipeline, thread_count, elapsed, base.clip.c_str(),
        options.mode.c_str(), options.kind.c_str(), options.times_per_query,
        options.full_decode ? "fully decoded"
                            : "checked (type, id, layout header, size; values not decoded)",
        latencies.size(), requests / elapsed, static_cast<unsigned long long>(poses),
        static_cast<double>(poses) / elapsed);
  std::printf("connection: %s, %s\n", endpoint.to_string().c_str(),
              tls_version.empty() ? "plain (no TLS)"
                                  : (tls_version + ", handshakes before the timed run").c_str());
  std::printf("latency us: p50 %.1f  p90 %.1f  p99 %.1f  p999 %.1f  max %.1f\n",
              percentile(latencies, 0.50), percentile(latencies, 0.90), percentile(latencies, 0.99),
              percentile(latencies, 0.999), latencies.empty() ? 0.0 : latencies.back());
}

int run_bench(const GlobalOptions& global, const BenchOptions& options) {
  if (!(options.seconds > 0.0) || options.seconds > 3600.0)
    throw UsageError("--seconds must be in (0, 3600], got " + format_double(options.seconds));
  // A pid whose CPU time cannot be read is refused before any connection is made.
  if (options.server_pid) process_cpu_seconds(options.server_pid);
  protocol::Query base{
      .clip = options.clip,
      .mode = parse_mode(options.mode),
      .kind = parse_kind(options.kind),
      .velocities = false,
      .bones = {},
      .times = std::vector<double>(static_cast<std::size_t>(options.times_per_query))};
  // --tls, --ca, ... apply to the server benchmarked: mocapd, or redis with --redis.
  GlobalOptions target = global;
  if (!options.redis.empty()) target.server = options.redis;
  const client::Endpoint endpoint =
      server_endpoint(target, options.redis.empty() ? "--server" : "--redis");
  std::vector<ClipTarget> targets;
  if (options.redis.empty()) {
    client::Client probe = connect(global, "mocapctl-bench");
    const auto clips = probe.list_clips();
    if (clips.empty()) throw UsageError("the server has no clips to query");
    if (base.clip.empty() && !options.all_clips) base.clip = clips.front().name;
    const bool loop = base.mode == protocol::QueryMode::loop;
    for (const auto& clip : clips) {
      if (options.all_clips ? loop && !clip.loop.has_loop : clip.name != base.clip) continue;
      ClipTarget clip_target{.query = base,
                             .duration_s = loop ? clip.loop.period_s : clip.duration_s};
      clip_target.query.clip = clip.name;
      // Fail fast on an unusable query (e.g. loop on a clip without one) before starting
      // threads.
      probe.query(clip_target.query);
      targets.push_back(std::move(clip_target));
    }
    if (targets.empty())
      throw UsageError(options.all_clips
                           ? "--all-clips --mode loop: the server has no clip with a loop"
                           : "--clip: the server has no clip named '" + base.clip + "'");
    if (options.all_clips) base.clip = "(all " + std::to_string(targets.size()) + " at random)";
  } else {
    targets.push_back(ClipTarget{.query = base});
  }

  const int thread_count = std::min(options.threads, options.connections);
  std::vector<WorkerResult> results(static_cast<std::size_t>(thread_count));
  StartLine start_line(thread_count);
  JoinedWorkers joined(start_line);
  std::vector<std::thread>& threads = joined.threads;
  for (int w = 0; w < thread_count; ++w)
    threads.emplace_back(run_worker, std::cref(global), std::cref(options), std::cref(endpoint),
                         std::cref(targets), w * options.connections / thread_count,
                         (w + 1) * options.connections / thread_count, std::ref(start_line),
                         std::ref(results[static_cast<std::size_t>(w)]));
  start_line.connected.wait();
  for (const WorkerResult& result : results)
    if (result.failure) start_line.abandon = true;
  // After the connections, so that their handshakes are not counted. The pid was checked
  // before the threads started; should it fail now (the server exited meanwhile), `joined`
  // lets the workers go, abandoned, before the error leaves.
  const double server_cpu_before =
      options.server_pid ? process_cpu_seconds(options.server_pid) : 0.0;
  const Clock::time_point start = Clock::now();
  start_line.stop = start + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(options.seconds));
  start_line.go.count_down();
  joined.join();
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const double server_cpu_s =
      options.server_pid ? process_cpu_seconds(options.server_pid) - server_cpu_before : 0;

  std::vector<double> latencies;
  std::uint64_t poses = 0;
  for (const WorkerResult& result : results) {
    if (result.failure) std::rethrow_exception(result.failure);
    latencies.insert(latencies.end(), result.latencies_us.begin(), result.latencies_us.end());
    poses += result.poses;
  }
  std::sort(latencies.begin(), latencies.end());
  print_report(options, base, endpoint, results.front().tls_version, thread_count, elapsed,
               latencies, poses);
  if (options.server_pid)
    std::printf(
        "server cpu: pid %d, %.3f s over the run, %.3f us per request\n", options.server_pid,
        server_cpu_s,
        latencies.empty() ? 0.0 : server_cpu_s * 1e6 / static_cast<double>(latencies.size()));
  return kExitOk;
}

}  // namespace

Command add_bench_command(CLI::App& parent, const GlobalOptions& global) {
  auto options = std::make_shared<BenchOptions>();
  CLI::App* app = parent.add_subcommand("bench", "Measure QUERY throughput and latency");
  app->add_option("--connections", options->connections, "Parallel connections (threads)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app->add_option("--pipeline", options->pipeline,
                  "Requests written at once per connection; all are answered before the next "
                  "batch (as redis-benchmark -P)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app->add_option("--threads", options->threads, "Client threads sharing the connections")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app->add_option("--seconds", options->seconds, "Duration")->capture_default_str();
  CLI::Option* clip =
      app->add_option("--clip", options->clip, "Clip to query (default: the first listed)");
  app->add_flag("--all-clips", options->all_clips,
                "Name a clip drawn at random from all the server lists in each request (--mode "
                "loop: all with a loop), instead of one clip")
      ->excludes(clip);
  add_mode_option(*app, options->mode);
  add_kind_option(*app, options->kind);
  app->add_option("--times-per-query", options->times_per_query, "Time points per QUERY")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app->add_option("--redis", options->redis,
                  "Benchmark a redis server at HOST:PORT (tls://HOST:PORT or --tls for its TLS "
                  "port) instead: a GET of --get per request, with the same connections, batches "
                  "and timing (the lean baseline)");
  app->add_option("--get", options->redis_key, "--redis: the key to GET (must hold a string)")
      ->capture_default_str();
  app->add_option("--server-pid", options->server_pid,
                  "Also report this server process's CPU time per request over the run "
                  "(/proc/PID/stat)")
      ->check(CLI::PositiveNumber);
  app->add_flag("--full-decode", options->full_decode,
                "Decode and validate every POSES completely (as a real client does) instead of "
                "checking its header and size and counting its poses");
  return {app, [&global, options] { return run_bench(global, *options); }};
}

}  // namespace mocap::ctl
