// Fitted clips: fitting time, storage against raw and ACL, and world-pose evaluation speed.
//
// Run: build/bin/mocap_bench_fit. Needs ../shared/data (skips a benchmark otherwise).
// - BM_FitLambada: fit_clip on gsimchoni_mocap/lambada (2180 frames) at tolerance 0.01.
// - BM_FittedBytes/<clip>: one fit at tolerance 0.0045; counters give bytes, raw float32 bytes
//   and the ACL anchor for the clip (15,068 / 32,655 / 69,915 bytes).
// - BM_FittedWorldPose vs BM_RawWorldPose: one complete 31-bone world pose at random times
//   through motion::ClipSampler's fit and raw modes (FittedWorldJob, the decoded float SIMD
//   evaluator; RawSampleJob + LocalToWorldJob), on 09_06-run. BM_FittedWorldPoseReference:
//   FittedSampleJob + LocalToWorldJob (double).

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_builder.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/clip_sampler.hpp"
#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"

namespace {

using namespace mocap::motion;

std::filesystem::path shared_mocap(const std::string& relative) {
  const char* env = std::getenv("MOCAP_SHARED_DATA_DIR");
  const std::filesystem::path root = env && *env ? env : MOCAP_SHARED_DATA_DIR;
  return root / "mocap" / relative;
}

struct Loaded {
  AsfSkeleton asf;
  AmcMotion motion;
};

bool load(const std::string& asf, const std::string& amc, Loaded& out, benchmark::State& state) {
  if (!std::filesystem::exists(shared_mocap(amc))) {
    state.SkipWithError("shared data not found (set MOCAP_SHARED_DATA_DIR)");
    return false;
  }
  out.asf = read_asf_file(shared_mocap(asf));
  out.motion = read_amc_file(shared_mocap(amc), out.asf);
  return true;
}

void BM_FitLambada(benchmark::State& state) {
  Loaded loaded;
  if (!load("gsimchoni_mocap/lambada.asf", "gsimchoni_mocap/lambada.amc", loaded, state)) return;
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  FitReport report;
  for (auto _ : state) {
    const FittedClip fitted = fit_clip(skeleton, raw, FitSettings{0.01, 120.0});
    report = fitted.report();
    benchmark::DoNotOptimize(report.control_points);
  }
  state.counters["frames"] = static_cast<double>(report.frame_count);
  state.counters["control_points"] = static_cast<double>(report.control_points);
  state.counters["bytes"] = static_cast<double>(report.bytes);
  state.counters["raw_bytes"] = static_cast<double>(report.raw_bytes);
  state.counters["max_tip_error"] = report.max_tip_error;
  state.counters["rounds"] = static_cast<double>(report.refine_rounds);
}
BENCHMARK(BM_FitLambada)->Unit(benchmark::kMillisecond)->Iterations(3);

void fitted_bytes(benchmark::State& state, const char* asf, const char* amc, double acl_bytes) {
  Loaded loaded;
  if (!load(asf, amc, loaded, state)) return;
  const Skeleton skeleton(loaded.asf);
  FitReport report;
  for (auto _ : state) {
    const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.0045, 120.0});
    report = fitted.report();
  }
  state.counters["frames"] = static_cast<double>(report.frame_count);
  state.counters["bytes"] = static_cast<double>(report.bytes);
  state.counters["raw_bytes"] = static_cast<double>(report.raw_bytes);
  state.counters["acl_bytes"] = acl_bytes;
  state.counters["control_points"] = static_cast<double>(report.control_points);
  std::size_t bits = 0;
  for (const ChannelFitReport& channel : report.channels)
    bits += channel.control_points * channel.bits;
  state.counters["code_bits_per_point"] =
      static_cast<double>(bits) / static_cast<double>(report.control_points);
  state.counters["rounds"] = static_cast<double>(report.refine_rounds);
  state.counters["max_tip_error"] = report.max_tip_error;
  state.counters["rms_tip_error"] = report.rms_tip_error;
}
BENCHMARK_CAPTURE(fitted_bytes, run_09_06, "cmu_09/09-run.asf", "cmu_09/09_06-run.amc", 15068.0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(fitted_bytes, walk_02_01, "cmu_02/02.asf", "cmu_02/02_01.amc", 32655.0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(fitted_bytes, kick_10_01, "cmu_10/10.asf", "cmu_10/10_01.amc", 69915.0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// The loaded run as a motion::Clip (raw form; fit added by the benchmark that needs it).
Clip run_clip(const Loaded& loaded) {
  ClipOrigin origin;
  origin.fps = 120.0;
  return ClipBuilder::from_motion("09_06-run", loaded.asf, loaded.motion, origin);
}

std::vector<double> random_times(double duration) {
  std::mt19937_64 generator(42);
  std::uniform_real_distribution<double> time(0.0, duration);
  std::vector<double> times(4096);
  for (double& t : times) t = time(generator);
  return times;
}

void BM_FittedWorldPose(benchmark::State& state) {
  Loaded loaded;
  if (!load("cmu_09/09-run.asf", "cmu_09/09_06-run.amc", loaded, state)) return;
  Clip clip = run_clip(loaded);
  ClipBuilder::add_fit(clip, FitChoice{.tolerance = 0.01});
  ClipSampler sampler(clip, SampleMode::fit, SampleKind::world_tips, false);
  if (!sampler.uses_fast_world()) {
    state.SkipWithError("ClipSampler does not use FittedWorldJob here");
    return;
  }
  const std::vector<double> times = random_times(clip.fitted->duration());
  std::vector<WorldPose> world(clip.skeleton.bone_count());
  std::size_t i = 0;
  for (auto _ : state) {
    sampler.sample(times[i++ & 4095], {.world = world});
    benchmark::DoNotOptimize(world.data());
    benchmark::ClobberMemory();
  }
  state.counters["bones"] = static_cast<double>(clip.skeleton.bone_count());
  state.counters["format1_bytes"] = static_cast<double>(clip.fitted->report().bytes);
  state.counters["decoded_bytes"] = static_cast<double>(clip.fitted->decoded_bytes());
}
BENCHMARK(BM_FittedWorldPose)->Unit(benchmark::kNanosecond);

void BM_FittedWorldPoseReference(benchmark::State& state) {
  Loaded loaded;
  if (!load("cmu_09/09-run.asf", "cmu_09/09_06-run.amc", loaded, state)) return;
  const Skeleton skeleton(loaded.asf);
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0});
  const std::vector<double> times = random_times(fitted.duration());
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  std::size_t i = 0;
  for (auto _ : state) {
    FittedSampleJob{&fitted, times[i++ & 4095], local}.Run();
    LocalToWorldJob{&skeleton, local, world}.Run();
    benchmark::DoNotOptimize(world.data());
    benchmark::ClobberMemory();
  }
  state.counters["bones"] = static_cast<double>(skeleton.bone_count());
}
BENCHMARK(BM_FittedWorldPoseReference)->Unit(benchmark::kNanosecond);

// The channel evaluation alone (62 spline values), to split the world-pose cost.
void BM_FittedChannels(benchmark::State& state) {
  Loaded loaded;
  if (!load("cmu_09/09-run.asf", "cmu_09/09_06-run.amc", loaded, state)) return;
  const Skeleton skeleton(loaded.asf);
  const FittedClip fitted = fit_clip(skeleton, loaded.motion, FitSettings{0.01, 120.0});
  const std::vector<double> times = random_times(fitted.duration());
  std::vector<double> channels(fitted.channel_count());
  std::size_t i = 0;
  for (auto _ : state) {
    FittedDofSampleJob{&fitted, times[i++ & 4095], channels}.Run();
    benchmark::DoNotOptimize(channels.data());
    benchmark::ClobberMemory();
  }
  state.counters["channels"] = static_cast<double>(fitted.channel_count());
}
BENCHMARK(BM_FittedChannels)->Unit(benchmark::kNanosecond);

void BM_RawWorldPose(benchmark::State& state) {
  Loaded loaded;
  if (!load("cmu_09/09-run.asf", "cmu_09/09_06-run.amc", loaded, state)) return;
  const Clip clip = run_clip(loaded);
  ClipSampler sampler(clip, SampleMode::raw, SampleKind::world_tips, false);
  const std::vector<double> times = random_times(clip.raw.duration());
  std::vector<WorldPose> world(clip.skeleton.bone_count());
  std::size_t i = 0;
  for (auto _ : state) {
    sampler.sample(times[i++ & 4095], {.world = world});
    benchmark::DoNotOptimize(world.data());
    benchmark::ClobberMemory();
  }
  state.counters["bones"] = static_cast<double>(clip.skeleton.bone_count());
}
BENCHMARK(BM_RawWorldPose)->Unit(benchmark::kNanosecond);

}  // namespace

BENCHMARK_MAIN();
