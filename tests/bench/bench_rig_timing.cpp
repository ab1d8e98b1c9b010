// mocap-bench-rig-timing: can a rig tick loop hold its rate (1 kHz, 12 actuators), measured
// against what this machine allows? In one run, in interleaved rounds, it times (a) a bare
// absolute-deadline timer loop that does nothing and (b) the rig's tick path: the calls
// mocapd's rig thread makes each period (pose -> SafetyEnvelope -> codec -> backend send,
// feedback, faults, backend service), on any backend built in (sim, SocketCAN, HID, USB).
// Both loops run on the same CyclicTimer as mocapd, so their missed periods and jitter compare
// directly; a miss of (b) after a tick whose own CPU time exceeded the period is ours, any
// other is the host not running the thread. Exit status 3 when the tick path overran a period
// on its own.
//
//   build/bin/mocap-bench-rig-timing                          # sim backend, 10 s each
//   mocap-bench-rig-timing --backend socketcan --interface vcan0   # (in the VM, sim answering)
//   mocap-bench-rig-timing --backend hid --rig config/rigs/hid-servo-board.toml --rate 1000

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mocap/rig/actuator_backend.hpp"
#include "mocap/rig/backends.hpp"
#include "mocap/rig/cyclic_timer.hpp"
#include "mocap/rig/rig_file.hpp"
#include "mocap/rig/safety_envelope.hpp"
#include "sine_trajectory.hpp"

namespace {

using namespace mocap::rig;

struct Options {
  std::string rig_file = MOCAP_SOURCE_DIR "/tests/vm/rigs/daemon-odrive-12.toml";
  std::string backend = "sim";
  std::string interface;  // socketcan: replaces the rig file's interfaces
  std::string hid_path;   // hid: this hidraw node instead of a VID/PID lookup
  double seconds = 10.0;  // per loop
  int rounds = 10;        // interleaved bare/rig rounds
  double rate_hz = 0.0;   // 0: the rig file's
  int priority = 10;      // SCHED_FIFO; 0: normal scheduling
};

const char* kUsage =
    "mocap-bench-rig-timing: the rig tick path vs a bare timer loop at the rig's rate, in one "
    "run\n"
    "  --rig FILE          rig file (default tests/vm/rigs/daemon-odrive-12.toml: 12 ODrive axes, "
    "1 kHz)\n"
    "  --backend KIND      sim (default), socketcan, hid or usb (those built in)\n"
    "  --interface NAME    socketcan: drive this CAN interface (e.g. vcan0)\n"
    "  --hid-path PATH     hid: open this hidraw node\n"
    "  --seconds S         seconds of each loop (default 10)\n"
    "  --rounds N          interleaved rounds the seconds are split into (default 10)\n"
    "  --rate HZ           tick rate (default: the rig file's)\n"
    "  --priority P        SCHED_FIFO priority (default 10; 0: normal scheduling)\n"
    "  --help              this text; Google Benchmark's own flags (--benchmark_*) also work\n";

// Takes our flags out of argv (Google Benchmark parses the rest).
Options parse(int& argc, char** argv) {
  Options options;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    auto number = [&](const std::string& text) {
      std::size_t used = 0;
      const double parsed = std::stod(text, &used);
      if (used != text.size() || !std::isfinite(parsed))
        throw std::invalid_argument(arg + ": '" + text + "' is not a number");
      return parsed;
    };
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (arg == "--rig") {
      options.rig_file = value();
    } else if (arg == "--backend") {
      options.backend = value();
    } else if (arg == "--interface") {
      options.interface = value();
    } else if (arg == "--hid-path") {
      options.hid_path = value();
    } else if (arg == "--seconds") {
      options.seconds = number(value());
    } else if (arg == "--rounds") {
      options.rounds = static_cast<int>(number(value()));
    } else if (arg == "--rate") {
      options.rate_hz = number(value());
    } else if (arg == "--priority") {
      options.priority = static_cast<int>(number(value()));
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  if (!(options.seconds > 0.0)) throw std::invalid_argument("--seconds must be > 0");
  if (options.rounds < 1) throw std::invalid_argument("--rounds must be >= 1");
  if (options.rate_hz < 0.0) throw std::invalid_argument("--rate must be > 0");
  return options;
}

// What mocapd's rig thread does each period, minus motion evaluation (a sine instead).
class TickPath {
 public:
  TickPath(const RigConfig& config, std::unique_ptr<ActuatorBackend> backend)
      : config_(config),
        backend_(std::move(backend)),
        envelope_(config),
        sine_(config, 0.5, 0.5),
        sources_(config.actuators.size()) {}

  void open_and_arm() {
    ActuatorBackend& backend = *backend_;
    backend.open();
    backend.arm();
    std::vector<ActuatorFeedback> feedback;
    const std::int64_t deadline = monotonic_ns() + 500'000'000;
    do {
      feedback = backend.read_feedback();
      if (std::all_of(feedback.begin(), feedback.end(),
                      [](const ActuatorFeedback& f) { return f.position.has_value(); }))
        break;
      backend.between_ticks(0.002, std::chrono::milliseconds(0));
      ::usleep(2000);
    } while (monotonic_ns() < deadline);
    if (!envelope_.arm(reported_positions(feedback, config_.actuators.size())))
      throw std::runtime_error("the safety envelope refused to arm (a device outside its limits)");
  }

  void tick(double dt) {
    sine_.source_values(t_, sources_);
    envelope_.submit_pose(sources_);
    const EnvelopeOutput out = envelope_.tick(dt);
    apply(out, *backend_);
    motion_ticks_ += out.command == CommandKind::motion ? 1 : 0;
    backend_->read_feedback();
    faults_ += backend_->poll_faults().size();
    backend_->between_ticks(dt, std::chrono::milliseconds(0));
    t_ += dt;
  }

  void close() {
    envelope_.disarm();
    apply(envelope_.tick(1.0 / config_.update_rate_hz), *backend_);
    backend_->close();
  }

  EnvelopeState state() const { return envelope_.state(); }
  std::uint64_t faults() const { return faults_; }
  std::uint64_t motion_ticks() const { return motion_ticks_; }
  std::string statistics() const { return backend_->statistics_text(); }

 private:
  const RigConfig& config_;
  std::unique_ptr<ActuatorBackend> backend_;
  SafetyEnvelope envelope_;
  tools::SineTrajectory sine_;
  std::vector<double> sources_;
  double t_ = 0.0;
  std::uint64_t faults_ = 0, motion_ticks_ = 0;
};

struct Result {
  CycleStatistics bare, rig;
  std::string realtime_refused, backend_statistics;
  std::uint64_t faults = 0, motion_ticks = 0;
  std::string final_state;
  double rate_hz = 0;
  std::size_t actuators = 0;
};

Result measure(const Options& options) {
  RigConfig config = load_rig_file(options.rig_file);
  if (!options.interface.empty())
    for (auto& [name, transport] : config.transports)
      if (transport.kind == TransportKind::socketcan) transport.interface = options.interface;
  if (options.rate_hz > 0.0) {
    const double timeout_s = config.watchdog_timeout_s();  // keep it in seconds
    config.update_rate_hz = options.rate_hz;
    config.watchdog_periods =
        std::max(1, static_cast<int>(std::lround(timeout_s * options.rate_hz)));
  }
  Result result;
  result.rate_hz = config.update_rate_hz;
  result.actuators = config.actuators.size();
  result.realtime_refused = prepare_realtime_thread(options.priority);

  const double period_s = 1.0 / config.update_rate_hz;
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_s * 1e9));
  const auto ticks_per_round =
      static_cast<std::int64_t>(std::llround(options.seconds / options.rounds / period_s));

  BackendOptions backend_options;
  backend_options.hid_path = options.hid_path;
  TickPath path(config, make_backend(options.backend, config, backend_options));
  path.open_and_arm();
  {  // Soft start and warm-up, not measured.
    CyclicTimer warm(period_ns, 16);
    warm.start();
    double dt = period_s;
    for (int i = 0; i < 500 || (path.state() == EnvelopeState::soft_start && i < 20000); ++i) {
      path.tick(dt);
      dt = period_s * static_cast<double>(warm.wait() + 1);
    }
  }
  const auto history = static_cast<std::size_t>(ticks_per_round * options.rounds);
  CyclicTimer bare(period_ns, history), rig(period_ns, history);
  for (int round = 0; round < options.rounds; ++round) {
    bare.start();
    for (std::int64_t i = 0; i < ticks_per_round; ++i) bare.wait();
    rig.start();
    double dt = period_s;
    for (std::int64_t i = 0; i < ticks_per_round; ++i) {
      path.tick(dt);
      dt = period_s * static_cast<double>(rig.wait() + 1);
    }
  }
  result.final_state = to_string(path.state());
  result.faults = path.faults();
  result.motion_ticks = path.motion_ticks();
  result.backend_statistics = path.statistics();
  path.close();
  result.bare = bare.statistics();
  result.rig = rig.statistics();
  return result;
}

double ratio(double a, double b) { return b > 0.0 ? a / b : (a > 0.0 ? INFINITY : 1.0); }

void print(const Options& options, const Result& r) {
  std::printf(
      "\nrig '%s' on the %s backend: %zu actuators at %.0f Hz, %.1f s per loop in %d "
      "interleaved rounds%s%s\n",
      options.rig_file.c_str(), options.backend.c_str(), r.actuators, r.rate_hz, options.seconds,
      options.rounds, r.realtime_refused.empty() ? "" : "; ", r.realtime_refused.c_str());
  std::printf("%-10s %8s %7s %9s %9s %10s %11s %9s %9s %10s %8s %8s\n", "loop", "ticks", "missed",
              "jit_p50", "jit_p99", "jit_max", "late_max", "work_p50", "work_p99", "work_max",
              "over_cpu", "over_wall");
  for (const auto& [name, s] : {std::pair{"bare", &r.bare}, std::pair{"rig-tick", &r.rig}})
    std::printf(
        "%-10s %8llu %7llu %7.1fus %7.1fus %8.1fus %9.1fus %7.1fus %7.1fus %8.1fus %8llu "
        "%8llu\n",
        name, static_cast<unsigned long long>(s->ticks),
        static_cast<unsigned long long>(s->missed_periods), s->jitter_p50_us, s->jitter_p99_us,
        s->jitter_max_us, s->late_max_us, s->work_p50_us, s->work_p99_us, s->work_max_us,
        static_cast<unsigned long long>(s->cpu_overruns),
        static_cast<unsigned long long>(s->wall_overruns));
  std::printf(
      "ratio rig/bare: missed %.2f, jitter p50 %.2f, p99 %.2f, max %.2f\n",
      ratio(static_cast<double>(r.rig.missed_periods), static_cast<double>(r.bare.missed_periods)),
      ratio(r.rig.jitter_p50_us, r.bare.jitter_p50_us),
      ratio(r.rig.jitter_p99_us, r.bare.jitter_p99_us),
      ratio(r.rig.jitter_max_us, r.bare.jitter_max_us));
  std::printf(
      "rig-tick misses after a tick whose own CPU time exceeded the period: %llu "
      "(max tick CPU %.1f us); the other %llu are host stalls\n",
      static_cast<unsigned long long>(r.rig.missed_after_cpu_overrun), r.rig.work_cpu_max_us,
      static_cast<unsigned long long>(r.rig.missed_periods - r.rig.missed_after_cpu_overrun));
  std::printf("backend: %llu motion ticks, %llu faults%s%s; final envelope state %s\n",
              static_cast<unsigned long long>(r.motion_ticks),
              static_cast<unsigned long long>(r.faults), r.backend_statistics.empty() ? "" : "; ",
              r.backend_statistics.c_str(), r.final_state.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  try {
    options = parse(argc, argv);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "mocap-bench-rig-timing: %s\n%s", error.what(), kUsage);
    return 2;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  Result result;
  std::string failure;
  benchmark::RegisterBenchmark(
      ("RigTiming/" + options.backend).c_str(),
      [&](benchmark::State& state) {
        for (auto _ : state) {
          try {
            result = measure(options);
          } catch (const std::exception& error) {
            failure = error.what();
            state.SkipWithError(failure.c_str());
            break;
          }
          state.SetIterationTime(2.0 * options.seconds);
        }
        state.counters["bare_missed"] = static_cast<double>(result.bare.missed_periods);
        state.counters["rig_missed"] = static_cast<double>(result.rig.missed_periods);
        state.counters["bare_p99_us"] = result.bare.jitter_p99_us;
        state.counters["rig_p99_us"] = result.rig.jitter_p99_us;
        state.counters["rig_cpu_overruns"] = static_cast<double>(result.rig.cpu_overruns);
      })
      ->Iterations(1)
      ->UseManualTime()
      ->Unit(benchmark::kSecond);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (!failure.empty()) {
    std::fprintf(stderr, "mocap-bench-rig-timing: %s\n", failure.c_str());
    return 1;
  }
  print(options, result);
  return result.rig.cpu_overruns == 0 && result.rig.missed_after_cpu_overrun == 0 ? 0 : 3;
}
