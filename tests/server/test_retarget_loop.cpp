// Loops stay loops: a travelling gait mocapd serves retargeted (`retarget = "DST.asf"`) loops
// over a cycle as long as its source's, so the period is the source's, the stride is the
// source's times the retarget's root scale, and the seam stays as calm as an ordinary frame of
// the retargeted recording. Synthetic walk and run, legs at 10 % and 60 %, built by
// build_clip_set: the clips mocapd serves.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "clip_store.hpp"
#include "config.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/retarget.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::test {
namespace {

constexpr double kFps = 120.0;
constexpr double kLegFactors[] = {0.1, 0.6};

// Every gait kind for four cycles on the synthetic skeleton, and that skeleton with each leg
// factor, as files in a folder; one source clip per gait ("walk") and one retargeted clip per
// factor ("walk@0.1").
struct GaitClips {
  std::filesystem::path dir = make_temp_dir("mocap-retarget-loop-");
  std::vector<daemon::ClipSpec> specs;
  GaitClips() {
    const motion::AsfSkeleton asf = motion::make_synthetic_skeleton();
    std::ofstream(dir / "synth.asf") << motion::write_asf(asf);
    for (const double factor : kLegFactors)
      std::ofstream(dir / target_file(factor))
          << motion::write_asf(motion::scale_leg_lengths(asf, factor, factor));
    for (const motion::SynthKind kind : {motion::SynthKind::walk, motion::SynthKind::run}) {
      const std::string name = motion::synth_kind_name(kind);
      std::ofstream(dir / (name + ".amc")) << motion::write_amc(
          motion::make_synthetic_motion(asf, kind, 4.0 * motion::synth_stride_seconds(kind), kFps),
          asf);
      daemon::ClipSpec source{.name = name,
                              .skeleton = dir / "synth.asf",
                              .motion = dir / (name + ".amc"),
                              .fps = kFps,
                              .origin = "test"};
      specs.push_back(source);
      for (const double factor : kLegFactors) {
        daemon::ClipSpec retargeted = source;
        retargeted.name = clip_name(name, factor);
        retargeted.retarget = dir / target_file(factor);
        retargeted.retarget_origin = "test: retarget";
        specs.push_back(retargeted);
      }
    }
  }
  ~GaitClips() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }
  static std::string target_file(double factor) {
    return "legs" + std::to_string(static_cast<int>(std::lround(factor * 100))) + ".asf";
  }
  static std::string clip_name(const std::string& gait, double factor) {
    return gait + "@" + std::to_string(static_cast<int>(std::lround(factor * 100)));
  }
};

// The root's horizontal (tx, tz) channels at a frame: the synthetic root's dofs are tx ty tz rx
// ry rz and it carries no rest offset, so these are its world position.
struct Horizontal {
  double x = 0.0, z = 0.0;
};
Horizontal root_at(const motion::Clip& clip, std::size_t frame) {
  const auto channels = clip.raw.frame_channels(frame);
  return {channels[0], channels[2]};
}

// Spread of the root's horizontal velocity over the clip (length units / s): the most that
// ground covered in a time dt can differ between two phases of the gait is dt times this.
double horizontal_speed_spread(const motion::Clip& clip) {
  double min_x = INFINITY, max_x = -INFINITY, min_z = INFINITY, max_z = -INFINITY;
  for (std::size_t f = 0; f + 1 < clip.raw.frame_count(); ++f) {
    const Horizontal a = root_at(clip, f), b = root_at(clip, f + 1);
    const double vx = (b.x - a.x) * clip.raw.fps(), vz = (b.z - a.z) * clip.raw.fps();
    min_x = std::min(min_x, vx);
    max_x = std::max(max_x, vx);
    min_z = std::min(min_z, vz);
    max_z = std::max(max_z, vz);
  }
  return std::hypot(max_x - min_x, max_z - min_z);
}

TEST(RetargetLoop, ServedRetargetedLoopKeepsPeriodScalesStrideAndSeam) {
  const GaitClips files;
  const std::shared_ptr<const daemon::ClipSet> set = daemon::build_clip_set(files.specs);
  for (const char* gait : {"walk", "run"}) {
    const auto source = set->find(gait);
    ASSERT_TRUE(source && source->loop) << gait << ": the source does not loop";
    const motion::LoopReport& s = source->loop->report();
    // The gait's own cycle is P frames (86.4 for the run); the window holds n of them and r
    // frames more, r = L - n P.
    const double cycle_frames =
        motion::synth_stride_seconds(*motion::synth_kind_from_name(gait)) * kFps;
    const double window_frames = static_cast<double>(s.end_frame - s.start_frame);
    const double extra_frames =
        std::abs(window_frames - std::round(window_frames / cycle_frames) * cycle_frames);
    for (const double factor : kLegFactors) {
      const std::string name = GaitClips::clip_name(gait, factor);
      SCOPED_TRACE(name);
      const auto clip = set->find(name);
      ASSERT_TRUE(clip && clip->loop) << "the retargeted clip does not loop";
      ASSERT_TRUE(clip->origin.retarget.has_value());
      const double k = clip->origin.retarget->root_scale;
      const motion::LoopReport& r = clip->loop->report();
      std::printf(
          "%s: k %.6f, source %zu..%zu stride (%.6f, %.6f), retargeted %zu..%zu stride "
          "(%.6f, %.6f); seam position %.3g/%.3g velocity %.3g/%.3g acceleration %.3g/%.3g\n",
          name.c_str(), k, s.start_frame, s.end_frame, s.stride.x, s.stride.z, r.start_frame,
          r.end_frame, r.stride.x, r.stride.z, r.position.loop, r.position.raw_median,
          r.velocity.loop, r.velocity.raw_median, r.acceleration.loop, r.acceleration.raw_median);

      // The same cycle length, so the same period to the bit.
      EXPECT_EQ(r.end_frame - r.start_frame, s.end_frame - s.start_frame);
      EXPECT_EQ(r.period_s, s.period_s);
      EXPECT_FALSE(r.transition.synthesized);

      // The retarget maps the root's horizontal position to k times the source's plus the root
      // adjustment (retarget.hpp, steps 1 and 3), and the stride is the root's displacement over
      // the window (loop_clip.hpp). Over windows of equal length L = n P + r the source covers
      // n strides plus the ground of r frames at the window's phase, so the retargeted stride
      // is k times the source's up to k r / fps times the source's horizontal speed spread
      // (the two windows start at other phases), plus what the root adjustment changed over
      // the retargeted window.
      const Horizontal a = root_at(*clip, r.start_frame), b = root_at(*clip, r.end_frame);
      const Horizontal sa = root_at(*source, r.start_frame), sb = root_at(*source, r.end_frame);
      const double adjustment_change =
          std::hypot((b.x - a.x) - k * (sb.x - sa.x), (b.z - a.z) - k * (sb.z - sa.z));
      const double phase_bound = k * extra_frames / kFps * horizontal_speed_spread(*source);
      const double expected_length = k * std::hypot(s.stride.x, s.stride.z);
      const double bound = phase_bound + adjustment_change + 1e-6 * expected_length;
      const double off = std::hypot(r.stride.x - k * s.stride.x, r.stride.z - k * s.stride.z);
      std::printf("%s: stride off k x source's by %.4g (bound %.4g: phase %.4g, root %.4g)\n",
                  name.c_str(), off, bound, phase_bound, adjustment_change);
      EXPECT_LE(off, bound);
      // Both terms are small: the stride is the source's scaled to within 1 %.
      EXPECT_LT(bound, 0.01 * expected_length);
      EXPECT_EQ(r.stride.y, 0.0);

      // C2 at the seam, by the loop's own measure: the seam changes position, velocity and
      // acceleration no more than the retargeted recording does from frame to frame (median).
      EXPECT_LE(r.position.loop, r.position.raw_median);
      EXPECT_LE(r.velocity.loop, r.velocity.raw_median);
      EXPECT_LE(r.acceleration.loop, r.acceleration.raw_median);
    }
  }
}

}  // namespace
}  // namespace mocap::test
