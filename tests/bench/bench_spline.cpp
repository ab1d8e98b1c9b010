// Spline fitting and evaluation cost. Fit target: the longest shared clip (2180 frames x 62
// channels) in well under 1 s; evaluation: nanoseconds per channel value.

#include <cstddef>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "../motion/spline/spline_test_signals.hpp"
#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/periodic_fit.hpp"
#include "mocap/motion/spline_refine.hpp"
#include "shared_data.hpp"

namespace {

using namespace mocap::motion;

constexpr double kDt = 1.0 / 120.0;
constexpr std::size_t kFrames = 2180;
constexpr std::size_t kChannels = 62;

const std::vector<std::vector<double>>& synthetic_clip() {
  static const std::vector<std::vector<double>> clip = [] {
    std::vector<std::vector<double>> channels;
    for (unsigned c = 0; c < kChannels; ++c)
      channels.push_back(mocap::test::mocap_like_channel(kFrames, kDt, 100 + c, 0.02));
    return channels;
  }();
  return clip;
}

ChannelGrid grid_of(const std::vector<std::vector<double>>& channels) {
  ChannelGrid grid{0.0, kDt, {}};
  for (const auto& channel : channels) grid.channels.emplace_back(channel);
  return grid;
}

void BM_FitClipToTolerance(benchmark::State& state) {
  const ChannelGrid grid = grid_of(synthetic_clip());
  const std::vector<double> tolerances(kChannels, 0.1);
  std::size_t control_points = 0;
  for (auto _ : state) {
    RefineResult result = fit_to_tolerances(grid, tolerances);
    control_points = result.total_control_points();
    benchmark::DoNotOptimize(result);
  }
  state.counters["control_points_per_sample"] =
      static_cast<double>(control_points) / static_cast<double>(kFrames * kChannels);
}
BENCHMARK(BM_FitClipToTolerance)->Unit(benchmark::kMillisecond);

void BM_FitClipUniform(benchmark::State& state) {
  const ChannelGrid grid = grid_of(synthetic_clip());
  const auto control_points = static_cast<std::size_t>(state.range(0));
  for (auto _ : state)
    for (std::size_t c = 0; c < kChannels; ++c)
      benchmark::DoNotOptimize(fit_uniform(grid.channel(c), control_points));
}
BENCHMARK(BM_FitClipUniform)->Arg(140)->Arg(550)->Unit(benchmark::kMillisecond);

// The real longest clip, when ../shared/data is present.
void BM_FitLambadaToTolerance(benchmark::State& state) {
  std::vector<double> values;
  std::size_t per_frame = 0;
  const std::string path = mocap::test::shared_mocap("gsimchoni_mocap/lambada.amc").string();
  if (!mocap::test::read_amc_numbers(path, values, per_frame) || per_frame == 0) {
    state.SkipWithError("shared data not found (set MOCAP_SHARED_DATA_DIR)");
    return;
  }
  const std::size_t frames = values.size() / per_frame;
  std::vector<std::vector<double>> channels(per_frame, std::vector<double>(frames));
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t c = 0; c < per_frame; ++c) channels[c][f] = values[f * per_frame + c];
  for (std::size_t c = 3; c < per_frame; ++c) unwrap_angles_in_place(channels[c]);
  const ChannelGrid grid = grid_of(channels);
  std::vector<double> tolerances(per_frame, 0.1);
  for (std::size_t c = 0; c < 3; ++c) tolerances[c] = 0.02;
  std::size_t control_points = 0;
  for (auto _ : state) {
    RefineResult result = fit_to_tolerances(grid, tolerances);
    control_points = result.total_control_points();
    benchmark::DoNotOptimize(result);
  }
  state.counters["channels"] = static_cast<double>(per_frame);
  state.counters["frames"] = static_cast<double>(frames);
  state.counters["control_points_per_sample"] =
      static_cast<double>(control_points) / static_cast<double>(frames * per_frame);
}
BENCHMARK(BM_FitLambadaToTolerance)->Unit(benchmark::kMillisecond);

std::vector<double> random_times(double t0, double t1) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> time(t0, t1);
  std::vector<double> times(4096);
  for (double& t : times) t = time(rng);
  return times;
}

template <typename Spline>
void evaluate_loop(benchmark::State& state, const Spline& spline, double t0, double t1) {
  const std::vector<double> times = random_times(t0, t1);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(spline.evaluate(times[i]));
    i = (i + 1) & (times.size() - 1);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_EvaluateUniform(benchmark::State& state) {
  const std::vector<double>& channel = synthetic_clip()[0];
  const CubicBSpline spline = fit_uniform({0.0, kDt, channel}, 550);
  evaluate_loop(state, spline, spline.t0(), spline.t1());
}
BENCHMARK(BM_EvaluateUniform);

void BM_EvaluateNonUniform(benchmark::State& state) {
  const std::vector<double>& channel = synthetic_clip()[0];
  const ToleranceFit fit = fit_to_tolerance({0.0, kDt, channel}, 0.05);
  state.counters["control_points"] = static_cast<double>(fit.spline.control_point_count());
  evaluate_loop(state, fit.spline, fit.spline.t0(), fit.spline.t1());
}
BENCHMARK(BM_EvaluateNonUniform);

void BM_EvaluatePeriodic(benchmark::State& state) {
  const std::vector<double>& channel = synthetic_clip()[0];
  const PeriodicCubicBSpline spline =
      fit_periodic_with_drift({0.0, kDt, std::span(channel).first(121)}, 1.0, 30);
  evaluate_loop(state, spline, -5.0, 5.0);
}
BENCHMARK(BM_EvaluatePeriodic);

}  // namespace

BENCHMARK_MAIN();
