// Run() of the fitted and looped samplers must not allocate: counted through a replaced
// global operator new (as tests/motion/fk/test_allocation.cpp does).

#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "fitclip_test_support.hpp"
#include "mocap/motion/clip_fitter.hpp"
#include "mocap/motion/loop_clip.hpp"

namespace {
std::atomic<std::size_t> g_allocations{0};

void* counted_allocation(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* memory = std::malloc(size == 0 ? 1 : size)) return memory;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t size) { return counted_allocation(size); }
void* operator new[](std::size_t size) { return counted_allocation(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void operator delete(void* memory) noexcept { std::free(memory); }
void operator delete[](void* memory) noexcept { std::free(memory); }
void operator delete(void* memory, std::size_t) noexcept { std::free(memory); }
void operator delete[](void* memory, std::size_t) noexcept { std::free(memory); }

namespace mocap::motion::test {
namespace {

TEST(FitClipAllocation, CounterSeesAllocations) {
  const std::size_t before = g_allocations.load();
  auto* vector = new std::vector<int>(100);
  const std::size_t after = g_allocations.load();
  delete vector;
  EXPECT_GE(after - before, 2u);
}

TEST(FitClipAllocation, SamplersRunWithoutAllocating) {
  const LoadedClip loaded = synthetic_clip(SynthKind::run, 2.0);
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const FittedClip fitted = fit_clip(skeleton, raw, FitSettings{0.01, 120.0});
  const LoopClip loop = build_loop_clip(skeleton, raw, 10, 96);
  std::vector<LocalPose> local(skeleton.bone_count());
  std::vector<WorldPose> world(skeleton.bone_count());
  std::vector<double> channels(skeleton.channel_count());

  const std::size_t before = g_allocations.load();
  bool all_ran = true;
  for (int step = 0; step < 200; ++step) {
    const double time = step * 0.0137;
    all_ran &= FittedSampleJob{&fitted, time, local}.Run();
    all_ran &= LocalToWorldJob{&skeleton, local, world}.Run();
    all_ran &= FittedDofSampleJob{&fitted, time, channels}.Run();
    all_ran &= LoopSampleJob{&loop, time * 50.0, local}.Run();
    all_ran &= LocalToWorldJob{&skeleton, local, world}.Run();
    all_ran &= !FittedSampleJob{&fitted, std::nan(""), local}.Run();  // failing Run too
    all_ran &= !LoopSampleJob{&loop, std::nan(""), local}.Run();
  }
  const std::size_t allocations = g_allocations.load() - before;
  EXPECT_TRUE(all_ran);
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace mocap::motion::test
