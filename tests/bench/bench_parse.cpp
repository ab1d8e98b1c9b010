// ASF/AMC parsing speed on the largest shared clip (gsimchoni_mocap/lambada.amc, 1.6 MB),
// against just reading the file into memory in the same run. Bytes/s is reported for all.
//
// Run: build/bin/mocap_bench_parse

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/parse_error.hpp"

namespace {

using namespace mocap::motion;

std::filesystem::path clip_dir() {
  const char* env = std::getenv("MOCAP_SHARED_DATA_DIR");
  const std::filesystem::path root = env && *env ? env : MOCAP_SHARED_DATA_DIR;
  return root / "mocap" / "gsimchoni_mocap";
}

const std::filesystem::path kAmcPath = clip_dir() / "lambada.amc";
const std::filesystem::path kAsfPath = clip_dir() / "lambada.asf";

// Plain fread of the whole file: the floor any parser that reads files pays.
std::string slurp(const std::filesystem::path& path) {
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"),
                                                             &std::fclose);
  if (!file) return {};
  std::string text(static_cast<std::size_t>(std::filesystem::file_size(path)), '\0');
  text.resize(std::fread(text.data(), 1, text.size(), file.get()));
  return text;
}

bool require_data(benchmark::State& state) {
  if (std::filesystem::exists(kAmcPath) && std::filesystem::exists(kAsfPath)) return true;
  state.SkipWithError(
      ("shared data not found at " + clip_dir().string() + " (set MOCAP_SHARED_DATA_DIR)").c_str());
  return false;
}

void BM_ReadFileOnly(benchmark::State& state) {
  if (!require_data(state)) return;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = slurp(kAmcPath);
    benchmark::DoNotOptimize(text.data());
    bytes += text.size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}

void BM_ParseAmcInMemory(benchmark::State& state) {
  if (!require_data(state)) return;
  const AsfSkeleton skeleton = read_asf_file(kAsfPath);
  const std::string text = slurp(kAmcPath);
  for (auto _ : state) {
    const AmcMotion motion = parse_amc(text, skeleton);
    benchmark::DoNotOptimize(motion.values.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
  state.counters["frames"] = static_cast<double>(parse_amc(text, skeleton).frame_count);
}

void BM_ReadAmcFile(benchmark::State& state) {
  if (!require_data(state)) return;
  const AsfSkeleton skeleton = read_asf_file(kAsfPath);
  const auto size = std::filesystem::file_size(kAmcPath);
  for (auto _ : state) {
    const AmcMotion motion = read_amc_file(kAmcPath, skeleton);
    benchmark::DoNotOptimize(motion.values.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * size));
}

void BM_WriteAmc(benchmark::State& state) {
  if (!require_data(state)) return;
  const AsfSkeleton skeleton = read_asf_file(kAsfPath);
  const AmcMotion motion = read_amc_file(kAmcPath, skeleton);
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string text = write_amc(motion, skeleton);
    benchmark::DoNotOptimize(text.data());
    bytes += text.size();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
}

void BM_ParseAsfInMemory(benchmark::State& state) {
  if (!require_data(state)) return;
  const std::string text = slurp(kAsfPath);
  for (auto _ : state) {
    const AsfSkeleton skeleton = parse_asf(text);
    benchmark::DoNotOptimize(skeleton.bones.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * text.size()));
}

}  // namespace

BENCHMARK(BM_ReadFileOnly)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ParseAmcInMemory)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadAmcFile)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteAmc)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseAsfInMemory)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
