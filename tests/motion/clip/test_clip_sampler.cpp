// motion::ClipSampler against the jobs it stands for, in every mode and kind, with and without
// rates (and the rates against finite differences); its time clamping; and what ClipBuilder
// records of how a clip was built.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "acclaim_fixtures.hpp"
#include "allocation_counter.hpp"
#include "mocap/motion/clip_builder.hpp"
#include "mocap/motion/clip_sampler.hpp"

namespace mocap::motion {
namespace {

constexpr SampleMode kModes[] = {SampleMode::raw, SampleMode::fit, SampleMode::loop};
constexpr SampleKind kKinds[] = {SampleKind::dof_values, SampleKind::local_rotations,
                                 SampleKind::world_transforms, SampleKind::world_tips};

// The demo as mocapd serves it: fitted, with an automatic loop.
const Clip& demo() {
  static const Clip clip = [] {
    ClipRecipe recipe;
    recipe.source.name = "demo";
    recipe.fit = FitChoice{.tolerance = 0.01, .hold_single_frame = true};
    recipe.loop.choice.kind = LoopChoice::Kind::automatic;
    return ClipBuilder(recipe).build();
  }();
  return clip;
}

// Every buffer a sample can write, sized for the demo skeleton, and a flat copy of the values
// (and rates) of one kind, so results of different samplers compare as numbers.
struct Buffers {
  explicit Buffers(const Skeleton& skeleton, SampleKind kind, bool rates) : kind_(kind) {
    const std::size_t bones = skeleton.bone_count();
    switch (kind) {
      case SampleKind::dof_values:
        channels.resize(skeleton.channel_count());
        channel_rates.resize(rates ? channels.size() : 0);
        break;
      case SampleKind::local_rotations:
        local.resize(bones);
        local_rates.resize(rates ? bones : 0);
        break;
      default:
        world.resize(bones);
        world_rates.resize(rates ? bones : 0);
    }
  }
  ClipSampleOutput output() {
    return {channels, channel_rates, local, local_rates, world, world_rates};
  }
  // The values the kind defines (tips only for world_tips), then the rates.
  std::vector<double> flat() const {
    std::vector<double> out(channels.begin(), channels.end());
    out.insert(out.end(), channel_rates.begin(), channel_rates.end());
    const auto quat = [&](const glm::dquat& q) { out.insert(out.end(), {q.x, q.y, q.z, q.w}); };
    const auto vec = [&](const glm::dvec3& v) { out.insert(out.end(), {v.x, v.y, v.z}); };
    for (const LocalPose& pose : local) quat(pose.rotation);
    for (const LocalPoseRate& rate : local_rates) quat(rate.rotation);
    for (const WorldPose& pose : world) {
      quat(pose.rotation);
      vec(pose.origin);
      if (kind_ == SampleKind::world_tips) vec(pose.tip);
    }
    for (const WorldPoseRate& rate : world_rates) {
      quat(rate.rotation);
      vec(rate.origin);
      if (kind_ == SampleKind::world_tips) vec(rate.tip);
    }
    return out;
  }
  std::vector<double> channels, channel_rates;
  std::vector<LocalPose> local;
  std::vector<LocalPoseRate> local_rates;
  std::vector<WorldPose> world;
  std::vector<WorldPoseRate> world_rates;

 private:
  SampleKind kind_;
};

// What the sampler should write: the mode's jobs run directly.
void run_reference(const Clip& clip, SampleMode mode, double time, Buffers& out, SampleKind kind) {
  const auto local_job = [&](std::span<LocalPose> local, std::span<LocalPoseRate> rates) {
    bool ok = false;
    if (mode == SampleMode::raw)
      ok = RawSampleJob{.clip = &clip.raw, .time = time, .output = local, .rates = rates}.Run();
    if (mode == SampleMode::fit)
      ok = FittedSampleJob{.clip = &*clip.fitted, .time = time, .output = local, .rates = rates}
               .Run();
    if (mode == SampleMode::loop)
      ok = LoopSampleJob{.clip = &*clip.loop, .time = time, .output = local, .rates = rates}.Run();
    ASSERT_TRUE(ok);
  };
  if (kind == SampleKind::dof_values) {
    bool ok = false;
    if (mode == SampleMode::raw)
      ok =
          RawDofSampleJob{
              .clip = &clip.raw, .time = time, .output = out.channels, .rates = out.channel_rates}
              .Run();
    if (mode == SampleMode::fit)
      ok = FittedDofSampleJob{.clip = &*clip.fitted,
                              .time = time,
                              .output = out.channels,
                              .rates = out.channel_rates}
               .Run();
    if (mode == SampleMode::loop)
      ok =
          LoopDofSampleJob{
              .clip = &*clip.loop, .time = time, .output = out.channels, .rates = out.channel_rates}
              .Run();
    ASSERT_TRUE(ok);
    return;
  }
  if (kind == SampleKind::local_rotations) {
    local_job(out.local, out.local_rates);
    return;
  }
  if (mode == SampleMode::fit && out.world_rates.empty()) {
    const FittedWorldJob job{.clip = &*clip.fitted, .time = time, .output = out.world};
    ASSERT_TRUE(job.Run());
    return;
  }
  std::vector<LocalPose> local(clip.skeleton.bone_count());
  std::vector<LocalPoseRate> local_rates(out.world_rates.empty() ? 0 : local.size());
  local_job(local, local_rates);
  const LocalToWorldJob fk{.skeleton = &clip.skeleton,
                           .input = local,
                           .output = out.world,
                           .tips = kind == SampleKind::world_tips,
                           .input_rates = local_rates,
                           .output_rates = out.world_rates};
  ASSERT_TRUE(fk.Run());
}

std::string label(SampleMode mode, SampleKind kind, bool rates) {
  return std::string(sample_mode_name(mode)) + " kind " + std::to_string(static_cast<int>(kind)) +
         (rates ? " with rates" : "");
}

TEST(ClipSampler, WritesWhatTheModesJobsWriteInEveryKind) {
  const Clip& clip = demo();
  ASSERT_TRUE(clip.fitted && clip.loop) << clip.loop_unavailable;
  const double duration = clip.raw.duration();
  for (const SampleMode mode : kModes)
    for (const SampleKind kind : kKinds)
      for (const bool rates : {false, true}) {
        SCOPED_TRACE(label(mode, kind, rates));
        ClipSampler sampler(clip, mode, kind, rates);
        Buffers got(clip.skeleton, kind, rates), want(clip.skeleton, kind, rates);
        for (const double time : {0.0, 0.3 * duration, 0.51 * duration + 0.001, duration}) {
          EXPECT_EQ(sampler.sample(time, got.output()), time);
          run_reference(clip, mode, time, want, kind);
          EXPECT_EQ(got.flat(), want.flat()) << "at t = " << time;
        }
      }
}

TEST(ClipSampler, FitWorldKindsWithoutRatesUseFittedWorldJob) {
  const Clip& clip = demo();
  for (const SampleMode mode : kModes)
    for (const SampleKind kind : kKinds)
      for (const bool rates : {false, true}) {
        const bool fast = mode == SampleMode::fit && !rates &&
                          (kind == SampleKind::world_transforms || kind == SampleKind::world_tips);
        EXPECT_EQ(ClipSampler(clip, mode, kind, rates).uses_fast_world(), fast)
            << label(mode, kind, rates);
        EXPECT_EQ(uses_fast_world(clip, mode, kind, rates), fast) << label(mode, kind, rates);
      }
}

// Central differences of the values against the rates, mid-segment (raw rates are the slope of
// the segment a time falls in).
TEST(ClipSampler, RatesAreTheTimeDerivativesOfTheValues) {
  const Clip& clip = demo();
  const double frame = 1.0 / clip.raw.fps();
  const double step = 1e-4 * frame;
  for (const SampleMode mode : kModes)
    for (const SampleKind kind : kKinds) {
      SCOPED_TRACE(label(mode, kind, true));
      // With rates throughout: the double path (fit-mode world kinds without rates are
      // single precision, too coarse for a difference quotient).
      ClipSampler sampler(clip, mode, kind, true);
      for (const double time : {40.5 * frame, 101.5 * frame}) {
        Buffers at(clip.skeleton, kind, true), before(clip.skeleton, kind, true),
            after(clip.skeleton, kind, true);
        sampler.sample(time, at.output());
        sampler.sample(time - step, before.output());
        sampler.sample(time + step, after.output());
        const std::vector<double> all = at.flat();
        const std::vector<double> low = before.flat(), high = after.flat();
        ASSERT_EQ(all.size(), low.size());
        for (std::size_t i = 0; i < low.size() / 2; ++i) {
          const double difference = (high[i] - low[i]) / (2.0 * step);
          const double rate = all[low.size() / 2 + i];
          EXPECT_NEAR(rate, difference, 1e-4 * (1.0 + std::abs(rate)))
              << "value " << i << " at t = " << time;
        }
      }
    }
}

TEST(ClipSampler, ClampsRawAndFitTimesToTheClipAndTakesAnyLoopTime) {
  const Clip& clip = demo();
  const double duration = clip.raw.duration();
  for (const SampleMode mode : {SampleMode::raw, SampleMode::fit}) {
    ClipSampler sampler(clip, mode, SampleKind::world_tips, false);
    EXPECT_EQ(sampler.begin_time(), 0.0);
    EXPECT_EQ(sampler.end_time(), duration);
    Buffers outside(clip.skeleton, SampleKind::world_tips, false);
    Buffers edge(clip.skeleton, SampleKind::world_tips, false);
    EXPECT_EQ(sampler.sample(-2.5, outside.output()), 0.0);
    sampler.sample(0.0, edge.output());
    EXPECT_EQ(outside.flat(), edge.flat());
    EXPECT_EQ(sampler.sample(duration + 7.0, outside.output()), duration);
    sampler.sample(duration, edge.output());
    EXPECT_EQ(outside.flat(), edge.flat());
  }
  ClipSampler loop(clip, SampleMode::loop, SampleKind::dof_values, false);
  EXPECT_EQ(loop.begin_time(), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(loop.end_time(), std::numeric_limits<double>::infinity());
  Buffers got(clip.skeleton, SampleKind::dof_values, false);
  Buffers want(clip.skeleton, SampleKind::dof_values, false);
  for (const double time : {-3.7, duration + 11.0}) {
    EXPECT_EQ(loop.sample(time, got.output()), time);
    run_reference(clip, SampleMode::loop, time, want, SampleKind::dof_values);
    EXPECT_EQ(got.flat(), want.flat());
  }
}

TEST(ClipSampler, SamplesWithoutAllocating) {
  const Clip& clip = demo();
  for (const SampleMode mode : kModes)
    for (const SampleKind kind : kKinds)
      for (const bool rates : {false, true}) {
        ClipSampler sampler(clip, mode, kind, rates);
        Buffers out(clip.skeleton, kind, rates);
        const ClipSampleOutput output = out.output();
        const std::size_t before = test::allocation_count();
        for (int i = 0; i < 50; ++i) sampler.sample(0.013 * i, output);
        EXPECT_EQ(test::allocation_count(), before) << label(mode, kind, rates);
      }
}

// A one-frame motion: the first frame of `full`.
AmcMotion first_frame_only(const Clip& full) {
  AmcMotion motion;
  motion.frame_count = 1;
  motion.channels_per_frame = full.raw.channel_count();
  motion.channel_offset.assign(full.skeleton.channel_offsets().begin(),
                               full.skeleton.channel_offsets().end());
  const std::span<const double> first = full.raw.frame_channels(0);
  motion.values.assign(first.begin(), first.end());
  return motion;
}

TEST(ClipSampler, RefusesAMissingFormAndMisSizedOutput) {
  ClipOrigin origin;
  origin.fps = 120.0;
  const Clip& full = demo();
  const AmcMotion motion = first_frame_only(full);
  const Clip raw_only = ClipBuilder::from_motion("still", full.asf, motion, origin);
  EXPECT_THROW(ClipSampler(raw_only, SampleMode::fit, SampleKind::dof_values, false),
               std::invalid_argument);
  EXPECT_THROW(ClipSampler(raw_only, SampleMode::loop, SampleKind::dof_values, false),
               std::invalid_argument);
  ClipSampler sampler(raw_only, SampleMode::raw, SampleKind::world_tips, true);
  Buffers no_rates(raw_only.skeleton, SampleKind::world_tips, false);
  EXPECT_THROW(sampler.sample(0.0, no_rates.output()), std::invalid_argument);
  Buffers wrong_kind(raw_only.skeleton, SampleKind::local_rotations, true);
  EXPECT_THROW(sampler.sample(0.0, wrong_kind.output()), std::invalid_argument);
}

TEST(ClipBuilder, RecordsWhereTheClipCameFromAndHowItWasBuilt) {
  const Clip& built = demo();
  EXPECT_EQ(built.name, "demo");
  EXPECT_EQ(built.origin.skeleton_file, "<demo>");
  EXPECT_EQ(built.origin.motion_file, "<demo>");
  EXPECT_EQ(built.origin.fps, 120.0);
  EXPECT_EQ(built.raw.fps(), 120.0);
  EXPECT_TRUE(built.origin.retarget_target.empty());
  EXPECT_FALSE(built.origin.retarget);
  ASSERT_TRUE(built.origin.fit_tolerance);
  EXPECT_EQ(*built.origin.fit_tolerance, 0.01);
  EXPECT_EQ(built.fitted->report().tolerance, 0.01);
  EXPECT_GT(built.fit_errors.max, 0.0);
  EXPECT_EQ(built.origin.loop.kind, LoopChoice::Kind::automatic);
  EXPECT_TRUE(built.loop_unavailable.empty());

  // From files, raw only, loop off.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "clip_builder_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "mini.asf") << test::kMiniAsf;
  std::ofstream(dir / "mini.amc") << test::kMiniAmc;
  ClipRecipe recipe;
  recipe.source.name = "mini";
  recipe.source.skeleton_file = dir / "mini.asf";
  recipe.source.motion_file = dir / "mini.amc";
  recipe.source.fps = 60.0;
  const Clip mini = ClipBuilder(recipe).build();
  EXPECT_EQ(mini.origin.skeleton_file, (dir / "mini.asf").string());
  EXPECT_EQ(mini.origin.motion_file, (dir / "mini.amc").string());
  EXPECT_EQ(mini.raw.fps(), 60.0);
  EXPECT_EQ(mini.asf.name, "mini");
  EXPECT_FALSE(mini.fitted);
  EXPECT_FALSE(mini.origin.fit_tolerance);
  EXPECT_EQ(mini.origin.loop.kind, LoopChoice::Kind::off);
  EXPECT_FALSE(mini.loop);
  EXPECT_EQ(mini.loop_unavailable, "loop = \"off\" in its configuration");

  // A window loop that cannot be built: recorded when optional, thrown when required.
  recipe.loop.choice = {.kind = LoopChoice::Kind::window, .start_frame = 0, .end_frame = 1};
  const Clip unlooped = ClipBuilder(recipe).build();
  EXPECT_EQ(unlooped.origin.loop.kind, LoopChoice::Kind::window);
  EXPECT_EQ(unlooped.origin.loop.end_frame, 1u);
  EXPECT_FALSE(unlooped.loop);
  EXPECT_FALSE(unlooped.loop_unavailable.empty());
  recipe.loop.required = true;
  EXPECT_ANY_THROW(ClipBuilder(recipe).build());
  std::filesystem::remove_all(dir);
}

TEST(ClipBuilder, HoldsAOneFrameClipForItsFitOnlyWhenAsked) {
  const Clip& full = demo();
  const AmcMotion motion = first_frame_only(full);
  ClipOrigin origin;
  origin.fps = 120.0;
  Clip still = ClipBuilder::from_motion("still", full.asf, motion, origin);
  EXPECT_THROW(ClipBuilder::add_fit(still, FitChoice{.tolerance = 0.01}), std::invalid_argument);
  ClipBuilder::add_fit(still, FitChoice{.tolerance = 0.01, .hold_single_frame = true});
  ASSERT_TRUE(still.fitted);
  EXPECT_EQ(still.fitted->frame_count(), 2u);
  ClipBuilder::add_loop(still, LoopBuild{.choice = {.kind = LoopChoice::Kind::automatic}});
  EXPECT_EQ(still.loop_unavailable, "a one-frame clip has no cycle to loop");
}

}  // namespace
}  // namespace mocap::motion
