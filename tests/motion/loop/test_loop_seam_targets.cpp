// The seam target of every shared clip that has an automatic loop window: the loop's
// position, velocity and acceleration jumps at the seam are no larger than the clip's own
// median frame-to-frame change of each (LoopReport, SeamJump). Prints the table of
// docs/looping.md.

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>
#include "mocap/motion/loop_builder.hpp"

#include <gtest/gtest.h>

#include "loop_test_support.hpp"

namespace mocap::motion::test {
namespace {

struct ClipFile {
  const char* asf;
  const char* amc;
};

// Every shared clip that loads (MANIFEST.tsv), without the truncated, 1-frame and
// hand-written test files.
const std::vector<ClipFile>& shared_clips() {
  static const std::vector<ClipFile> clips{
      {"cmu_09/09-run.asf", "cmu_09/09_06-run.amc"},
      {"cmu_09/09-run.asf", "cmu_09/run_cyclic.amc"},
      {"cmu_02/02.asf", "cmu_02/02_01.amc"},
      {"cmu_02/02.asf", "cmu_02/jumpbalance.amc"},
      {"cmu_02/02.asf", "cmu_02/punchstrike.amc"},
      {"cmu_07/07-walk.asf", "cmu_07/07_05-walk.amc"},
      {"cmu_10/10.asf", "cmu_10/10_01.amc"},
      {"cmu_10/10.asf", "cmu_10/10_02.amc"},
      {"cmu_10/10.asf", "cmu_10/10_03.amc"},
      {"cmu_64/64.asf", "cmu_64/64_01.amc"},
      {"cmu_118/118.asf", "cmu_118/118_01.amc"},
      {"cmu_118/118.asf", "cmu_118/118_10.amc"},
      {"cmu_124/124.asf", "cmu_124/124_01.amc"},
      {"cmu_124/124.asf", "cmu_124/124_03.amc"},
      {"cmu_131/131-dance.asf", "cmu_131/131_04-dance.amc"},
      {"cmu_131/131-dance.asf", "cmu_131/131_04-dance-be-N20.amc"},
      {"gsimchoni_mocap/lambada.asf", "gsimchoni_mocap/lambada.amc"},
      {"gsimchoni_mocap/backflip.asf", "gsimchoni_mocap/backflip.amc"},
      {"encadyma_motion-out/walk.asf", "encadyma_motion-out/walk_03.amc"},
      {"encadyma_motion-out/moderndance.asf", "encadyma_motion-out/md_walk.amc"},
      {"encadyma_motion-out/moderndance.asf", "encadyma_motion-out/md_02.amc"},
      {"hdm05/HDM_dg.asf", "hdm05/HDM_dg_06-03_03_120.amc"},
  };
  return clips;
}

struct Row {
  LoopReport report;
  CycleDeviation deviation;
};

Row measure(const LoadedClip& loaded, const LoopSettings& settings, bool automatic,
            std::size_t a = 0, std::size_t b = 0) {
  const Skeleton skeleton(loaded.asf);
  const RawClip raw(skeleton, loaded.motion);
  const LoopClip loop = automatic ? build_loop_clip(skeleton, raw, settings)
                                  : build_loop_clip(skeleton, raw, a, b, settings);
  return {loop.report(), measure_cycle_deviation(skeleton, raw, loop, settings, 1.25)};
}

void print_row(const char* name, const Row& row) {
  const LoopReport& r = row.report;
  std::printf(
      "| %s | %zu:%zu | %.3f | %.3f | %.1f / %.1f | %.2f / %.2f | %.1f / %.1f | %.0f / %.0f | %.2f "
      "| %s |\n",
      name, r.start_frame, r.end_frame, r.period_s, r.score, r.yaw_per_cycle_deg,
      r.seam_heading_yaw_deg, r.position.loop, r.position.raw_median, r.velocity.loop,
      r.velocity.raw_median, r.acceleration.loop, r.acceleration.raw_median, row.deviation.worst,
      r.seam_crossfade ? "cross-fade" : "spread");
}

void expect_seam_target(const char* name, const LoopReport& r) {
  EXPECT_LE(r.position.loop, r.position.raw_median) << name;
  EXPECT_LE(r.velocity.loop, r.velocity.raw_median) << name;
  EXPECT_LE(r.acceleration.loop, r.acceleration.raw_median) << name;
}

TEST(LoopSeamTargets, EverySharedClipWithAnAutomaticWindow) {
  MOCAP_REQUIRE_SHARED_DATA();
  std::size_t looped = 0;
  for (const ClipFile& file : shared_clips()) {
    const LoadedClip loaded = load_shared_clip(file.asf, file.amc);
    try {
      const Row row = measure(loaded, LoopSettings{}, true);
      print_row(file.amc, row);
      // A clip that is one cycle and nothing more (run_cyclic) leaves no recorded motion to
      // cross-fade; its spread seam is reported, not held to the target (docs/looping.md).
      if (!row.report.seam_crossfade) continue;
      expect_seam_target(file.amc, row.report);
      ++looped;
    } catch (const std::runtime_error& e) {
      std::printf("| %s | no automatic window: %s |\n", file.amc, e.what());
    }
  }
  EXPECT_GE(looped, 10u);
}

TEST(LoopSeamTargets, RunAndKicks) {
  MOCAP_REQUIRE_SHARED_DATA();
  for (const char* amc : {"cmu_09/09_06-run.amc", "cmu_10/10_01.amc", "cmu_10/10_02.amc"}) {
    const std::string asf =
        std::string(amc).starts_with("cmu_09") ? "cmu_09/09-run.asf" : "cmu_10/10.asf";
    const Row row = measure(load_shared_clip(asf, amc), LoopSettings{}, true);
    print_row(amc, row);
    expect_seam_target(amc, row.report);
    EXPECT_TRUE(row.report.seam_crossfade) << amc;
  }
  // 10_03 has no automatic window (its best scores above max_score): forced.
  LoopSettings forced;
  forced.search.max_score = 10.0;
  const Row row = measure(load_shared_clip("cmu_10/10.asf", "cmu_10/10_03.amc"), forced, true);
  print_row("cmu_10/10_03.amc (forced)", row);
  expect_seam_target("10_03 forced", row.report);
}

}  // namespace
}  // namespace mocap::motion::test
