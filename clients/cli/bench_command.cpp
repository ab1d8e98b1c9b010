// `mocapctl bench --connections N --pipeline P --seconds S [--threads T]`: closed-loop QUERY
// load. Like `redis-benchmark -P`, each connection writes P requests at once and collects all P
// answers before the next batch; T threads share the connections (default 1, as
// redis-benchmark: on a small machine more client threads only take cores from the server).
// Replies are checked and counted without decoding the pose values (redis-benchmark does not
// parse its payloads either); --full-decode measures with a complete decode instead.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "arguments.hpp"
#include "bench_connection.hpp"
#include "command.hpp"
#include "json_text.hpp"
#include "mocap/client/errors.hpp"
#include "mocap/protocol/encode.hpp"

namespace mocap::ctl {

namespace {

using Clock = std::chrono::steady_clock;

struct BenchOptions {
  int connections = 4;
  int pipeline = 8;
  int threads = 1;
  double seconds = 5.0;
  std::string clip;  // empty: the first clip listed
  std::string mode = "raw";
  std::string kind = "world_tips";
  int times_per_query = 1;
  bool full_decode = false;
};

struct WorkerResult {
  std::vector<double> latencies_us;
  std::uint64_t poses = 0;
  std::exception_ptr failure;
};

// Runs the connections first..last (indices) on the calling thread.
void run_worker(const GlobalOptions& global, const protocol::Query& base, double duration_s,
                int pipeline, bool full_decode, int first, int last, Clock::time_point stop,
                WorkerResult& result) {
  try {
    const client::Endpoint endpoint = client::parse_endpoint(global.server);
    std::vector<BenchConnection> connections;
    for (int c = first; c < last; ++c)
      connections.emplace_back(endpoint, global.timeout_ms, full_decode);
    std::uint64_t counter = static_cast<std::uint64_t>(first) * 7919u;
    std::uint32_t next_id = 2;  // 1 was HELLO
    std::vector<std::byte> batch;
    std::vector<std::uint32_t> first_id(connections.size());
    std::vector<bool> answered(static_cast<std::size_t>(pipeline));
    protocol::Query query = base;
    while (Clock::now() < stop) {
      const Clock::time_point sent = Clock::now();
      for (std::size_t c = 0; c < connections.size(); ++c) {
        batch.clear();
        first_id[c] = next_id;
        for (int i = 0; i < pipeline; ++i) {
          // Spread the times over the clip so no two consecutive queries sample one instant.
          for (double& t : query.times)
            t = std::fmod(static_cast<double>(counter++) * 0.0137, std::max(duration_s, 1e-3));
          protocol::encode(protocol::Message{next_id++, query}, batch);
        }
        connections[c].send(batch);
      }
      for (std::size_t c = 0; c < connections.size(); ++c) {
        std::fill(answered.begin(), answered.end(), false);
        for (int i = 0; i < pipeline; ++i) {
          const BenchConnection::Reply reply = connections[c].receive_poses();
          const std::uint32_t slot = reply.request_id - first_id[c];
          if (slot >= answered.size() || answered[slot])
            throw client::ProtocolError("reply to unexpected request id " +
                                        std::to_string(reply.request_id));
          answered[slot] = true;
          const Clock::time_point now = Clock::now();
          result.latencies_us.push_back(
              std::chrono::duration<double, std::micro>(now - sent).count());
          result.poses += reply.poses;
        }
      }
    }
  } catch (...) {
    result.failure = std::current_exception();
  }
}

double percentile(const std::vector<double>& sorted, double fraction) {
  if (sorted.empty()) return 0.0;
  const auto rank =
      static_cast<std::size_t>(std::ceil(fraction * static_cast<double>(sorted.size())));
  return sorted[std::min(sorted.size() - 1, rank == 0 ? 0 : rank - 1)];
}

int run_bench(const GlobalOptions& global, const BenchOptions& options) {
  if (!(options.seconds > 0.0) || options.seconds > 3600.0)
    throw UsageError("--seconds must be in (0, 3600], got " + format_double(options.seconds));
  protocol::Query base{
      .clip = options.clip,
      .mode = parse_mode(options.mode),
      .kind = parse_kind(options.kind),
      .velocities = false,
      .bones = {},
      .times = std::vector<double>(static_cast<std::size_t>(options.times_per_query))};
  double duration_s = 1.0;
  {
    client::Client probe = connect(global, "mocapctl-bench");
    const auto clips = probe.list_clips();
    if (clips.empty()) throw UsageError("the server has no clips to query");
    if (base.clip.empty()) base.clip = clips.front().name;
    bool found = false;
    for (const auto& clip : clips)
      if (clip.name == base.clip) {
        found = true;
        duration_s = base.mode == protocol::QueryMode::loop ? clip.loop.period_s : clip.duration_s;
      }
    if (!found) throw UsageError("--clip: the server has no clip named '" + base.clip + "'");
    // Fail fast on an unusable query (e.g. loop on a clip without one) before starting threads.
    probe.query(base);
  }

  const int thread_count = std::min(options.threads, options.connections);
  std::vector<WorkerResult> results(static_cast<std::size_t>(thread_count));
  std::vector<std::thread> threads;
  const Clock::time_point start = Clock::now();
  const Clock::time_point stop = start + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options.seconds));
  for (int w = 0; w < thread_count; ++w)
    threads.emplace_back(run_worker, std::cref(global), std::cref(base), duration_s,
                         options.pipeline, options.full_decode,
                         w * options.connections / thread_count,
                         (w + 1) * options.connections / thread_count, stop,
                         std::ref(results[static_cast<std::size_t>(w)]));
  for (std::thread& thread : threads) thread.join();
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();

  std::vector<double> latencies;
  std::uint64_t poses = 0;
  for (const WorkerResult& result : results) {
    if (result.failure) std::rethrow_exception(result.failure);
    latencies.insert(latencies.end(), result.latencies_us.begin(), result.latencies_us.end());
    poses += result.poses;
  }
  std::sort(latencies.begin(), latencies.end());
  char text[768];
  std::snprintf(text, sizeof text,
                "bench: %d connections x pipeline %d on %d thread(s) for %.2f s, clip %s, mode "
                "%s, kind %s, %d time(s) per query, replies %s\n"
                "queries %zu (%.1f/s)  poses %llu (%.1f/s)\n"
                "latency us: p50 %.1f  p90 %.1f  p99 %.1f  p999 %.1f  max %.1f\n",
                options.connections, options.pipeline, thread_count, elapsed, base.clip.c_str(),
                options.mode.c_str(), options.kind.c_str(), options.times_per_query,
                options.full_decode ? "fully decoded"
                                    : "checked (type, id, layout header, size; values not decoded)",
                latencies.size(), static_cast<double>(latencies.size()) / elapsed,
                static_cast<unsigned long long>(poses), static_cast<double>(poses) / elapsed,
                percentile(latencies, 0.50), percentile(latencies, 0.90),
                percentile(latencies, 0.99), percentile(latencies, 0.999),
                latencies.empty() ? 0.0 : latencies.back());
  std::cout << text;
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
  app->add_option("--clip", options->clip, "Clip to query (default: the first listed)");
  app->add_option("--mode", options->mode, "raw, fit or loop")
      ->check(CLI::IsMember(kModeNames))
      ->capture_default_str();
  app->add_option("--kind", options->kind,
                  "dof_values, local_quaternions, world_transforms or world_tips")
      ->check(CLI::IsMember(kKindNames))
      ->capture_default_str();
  app->add_option("--times-per-query", options->times_per_query, "Time points per QUERY")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app->add_flag("--full-decode", options->full_decode,
                "Decode and validate every POSES completely (as a real client does) instead of "
                "checking its header and size and counting its poses");
  return {app, [&global, options] { return run_bench(global, *options); }};
}

}  // namespace mocap::ctl
