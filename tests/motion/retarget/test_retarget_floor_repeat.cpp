// The floor constraint (RetargetOptions::floor_constraint) gives the same motion however the
// retarget is reached: twice in one process, and through ClipBuilder with the recipe mocapd
// serves a `retarget =` clip with (files, fit, automatic loop) against motion::retarget on the
// same files. The lift depends on its smoothing window and the source's largest step, so a
// path that handed it other options or other inputs would show here frame by frame.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "child_process.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/clip_builder.hpp"
#include "mocap/motion/retarget.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion {
namespace {

struct Difference {
  double value = 0.0;
  std::size_t frame = 0;
  std::size_t channel = 0;
};

Difference largest_difference(const AmcMotion& a, const AmcMotion& b) {
  Difference worst;
  EXPECT_EQ(a.values.size(), b.values.size());
  for (std::size_t i = 0; i < std::min(a.values.size(), b.values.size()); ++i) {
    const double d = std::abs(a.values[i] - b.values[i]);
    if (d > worst.value) worst = {d, i / a.channels_per_frame, i % a.channels_per_frame};
  }
  return worst;
}

RetargetOptions floor_options() {
  RetargetOptions options;
  options.floor_constraint = true;
  return options;
}

// The synthetic walk on 60 % legs: the case DaemonRetarget serves.
struct ShortLegWalk {
  AsfSkeleton asf = make_synthetic_skeleton();
  AsfSkeleton short_legs = scale_leg_lengths(asf, 0.6, 0.6);
  AmcMotion walk = make_synthetic_motion(asf, SynthKind::walk, 2.0, 120.0);
};

TEST(RetargetFloorRepeat, TwiceInOneProcessGivesTheSameMotion) {
  const ShortLegWalk input;
  const RetargetResult first = retarget(input.asf, input.walk, input.short_legs, floor_options());
  const RetargetResult second = retarget(input.asf, input.walk, input.short_legs, floor_options());
  ASSERT_GT(first.lifted_frames, 0u) << "the floor constraint changed nothing";
  const Difference d = largest_difference(first.motion, second.motion);
  EXPECT_EQ(d.value, 0.0) << "frame " << d.frame << " channel " << d.channel;
}

TEST(RetargetFloorRepeat, ClipBuilderGivesTheInProcessMotion) {
  const ShortLegWalk input;
  const std::filesystem::path dir = test::make_temp_dir("mocap-floor-repeat-");
  std::ofstream(dir / "synth.asf") << write_asf(input.asf);
  std::ofstream(dir / "short.asf") << write_asf(input.short_legs);
  std::ofstream(dir / "walk.amc") << write_amc(input.walk, input.asf);

  const AsfSkeleton src = read_asf_file(dir / "synth.asf");
  const AsfSkeleton dst = read_asf_file(dir / "short.asf");
  const AmcMotion amc = read_amc_file(dir / "walk.amc", src);
  const RetargetResult expected = retarget(src, amc, dst, floor_options());
  ASSERT_GT(expected.lifted_frames, 0u) << "the floor constraint changed nothing";

  // As mocapd's served_recipe builds it (clip_store.cpp), with the floor constraint on.
  ClipRecipe recipe;
  recipe.source.name = "short";
  recipe.source.skeleton_file = dir / "synth.asf";
  recipe.source.motion_file = dir / "walk.amc";
  recipe.source.retarget_target = dir / "short.asf";
  recipe.source.retarget = floor_options();
  recipe.fit = FitChoice{.tolerance = 0.01, .hold_single_frame = true};
  recipe.loop.choice = LoopChoice{.kind = LoopChoice::Kind::automatic};
  const Clip clip = ClipBuilder(recipe).build();
  std::error_code ignored;
  std::filesystem::remove_all(dir, ignored);

  AmcMotion built = expected.motion;
  built.values.clear();
  for (std::size_t f = 0; f < clip.raw.frame_count(); ++f) {
    const auto row = clip.raw.frame_channels(f);
    built.values.insert(built.values.end(), row.begin(), row.end());
  }
  const Difference d = largest_difference(expected.motion, built);
  EXPECT_EQ(d.value, 0.0) << "frame " << d.frame << " channel " << d.channel;
}

}  // namespace
}  // namespace mocap::motion
