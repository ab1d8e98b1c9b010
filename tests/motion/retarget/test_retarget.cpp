// Retargeting without foot skate: synthetic gaits always, the shared CMU runs and walks when
// present. Targets: slide during every plant < 1 mm (CMU: 1 unit = 25.4 / 0.45 mm) on legs
// scaled to 60 % and 10 %, and no frame-to-frame joint-angle step larger than the source's.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/retarget.hpp"
#include "mocap/motion/synth.hpp"
#include "shared_data.hpp"

namespace mocap::motion::test {
namespace {

double mm_per_unit(const AsfSkeleton& asf) { return 25.4 / asf.units.length; }

struct Expectation {
  bool all_reachable = true;  // no unreachable frames (every pin met to 1e-4 leg lengths)
  bool all_under_1mm = true;  // every plant slides < 1 mm (reachable ones always must)
  double step_factor = 1.0;   // result max step <= factor * source max step (0: not checked)
};

// Reachable plants (no unreachable frame) always slide < 1 mm; unreachable ones are reported
// with frames and a finite best effort, and never make anything non-finite.
void expect_retarget(const AsfSkeleton& src, const AmcMotion& motion, double factor,
                     const std::string& what, const Expectation& expect) {
  SCOPED_TRACE(what + " legs x" + std::to_string(factor));
  const AsfSkeleton dst = scale_leg_lengths(src, factor, factor);
  const RetargetResult result = retarget(src, motion, dst);
  RetargetOptions naive_options;
  naive_options.correct = false;
  const RetargetResult naive = retarget(src, motion, dst, naive_options);
  ASSERT_FALSE(result.reports.empty()) << "no contacts detected";
  const double mm = mm_per_unit(dst);
  double worst_before = 0.0, worst_reachable_after = 0.0;
  std::size_t unreachable = 0;
  for (const ContactReport& report : result.reports) {
    worst_before = std::max(worst_before, report.slide_before);
    EXPECT_TRUE(std::isfinite(report.slide_after));
    EXPECT_TRUE(std::isfinite(report.max_pin_error));
    unreachable += report.unreachable_frames.size();
    if (expect.all_under_1mm) {
      EXPECT_LT(report.slide_after * mm, 1.0)
          << "foot " << report.contact.foot << " frames " << report.contact.first_frame << "-"
          << report.contact.last_frame << " slides " << report.slide_after * mm << " mm";
    }
    if (!report.unreachable_frames.empty()) continue;
    worst_reachable_after = std::max(worst_reachable_after, report.slide_after);
    EXPECT_LT(report.slide_after * mm, 1.0)
        << "foot " << report.contact.foot << " frames " << report.contact.first_frame << "-"
        << report.contact.last_frame << " slides " << report.slide_after * mm << " mm (before "
        << report.slide_before * mm << " mm)";
  }
  if (expect.all_reachable) {
    EXPECT_EQ(unreachable, 0u);
  }
  // The naive retarget really skates (the test can fail), the corrected one does not.
  EXPECT_GT(worst_before * mm, 3.0);
  EXPECT_LT(worst_reachable_after, 0.01 * worst_before);
  if (expect.step_factor > 0.0) {
    EXPECT_LE(result.result_max_step, expect.step_factor * result.source_max_step)
        << "a frame-to-frame joint step larger than the source's";
  }
  EXPECT_DOUBLE_EQ(naive.result_max_step, naive.source_max_step);  // naive copies the angles
  for (const double v : result.motion.values) ASSERT_TRUE(std::isfinite(v));
  EXPECT_GT(result.max_angle_change, 0.0);
  // The written AMC reads back on the target skeleton.
  const AmcMotion back = parse_amc(write_amc(result.motion, dst), dst);
  EXPECT_EQ(back.frame_count, motion.frame_count);
}

TEST(Retarget, SyntheticWalkKeepsFeetPlantedOnSixtyPercentLegs) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 3.0);
  // Steps: the source's own (rfoot rx in swing) to within the displacement map's 1e-4 degree
  // tolerance (docs/retargeting.md); before the weighted gap fill 3.84 vs 3.78.
  expect_retarget(asf, motion, 0.6, "synthetic walk", {true, true, 1.001});
}

TEST(Retarget, SyntheticWalkOnTenPercentLegsKeepsFeetPlanted) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 3.0);
  // Every pin is met (the foot turns about it at toe-off, inside the ASF limits), and no step
  // exceeds the source's (to the displacement map's 1e-4 degree tolerance): the smoothed IK
  // spreads the hand-over where the foot reaches its rx limit (5.60 vs 3.78 degrees without
  // it, ltibia frame 64) and the weighted gap fill keeps the swing's fastest frames as they are.
  expect_retarget(asf, motion, 0.1, "synthetic walk", {true, true, 1.001});
}

TEST(Retarget, UnreachablePlantsAreReportedWithinTheirContact) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  // 1.75 s holds the left foot's second plant (frames 151-199) whole: with the root held where
  // step 1 puts it, 5 % legs cannot reach its pin at the toe-off (frames 197-199).
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 1.75);
  RetargetOptions options;
  options.max_root_shift = 0.0;
  // A held root makes every further round repeat the first: one strict round, then (relaxed)
  // the last round that relaxes the limits.
  options.root_rounds = 1;
  const RetargetResult result = retarget(asf, motion, scale_leg_lengths(asf, 0.05, 0.05), options);
  std::size_t unreachable = 0;
  for (const ContactReport& report : result.reports) {
    unreachable += report.unreachable_frames.size();
    EXPECT_TRUE(std::isfinite(report.max_pin_error));
    for (const std::size_t f : report.unreachable_frames) {
      EXPECT_GE(f, report.contact.first_frame);
      EXPECT_LE(f, report.contact.last_frame);
    }
  }
  EXPECT_GT(unreachable, 0u);
  for (const double v : result.motion.values) ASSERT_TRUE(std::isfinite(v));
  EXPECT_EQ(result.relaxed_frames, 0u);  // the limits are kept by default
  // Relaxed, the femur and foot limits give way where they stop a pin, and say by how much.
  options.ik.relax_limits = true;
  const RetargetResult relaxed = retarget(asf, motion, scale_leg_lengths(asf, 0.05, 0.05), options);
  EXPECT_GT(relaxed.relaxed_frames, 0u);
  EXPECT_GT(std::max(relaxed.femur_limit_excess, relaxed.foot_limit_excess), 0.0);
  double strict_error = 0.0, relaxed_error = 0.0;
  for (const ContactReport& report : result.reports)
    strict_error = std::max(strict_error, report.max_ik_error);
  for (const ContactReport& report : relaxed.reports)
    relaxed_error = std::max(relaxed_error, report.max_ik_error);
  EXPECT_LT(relaxed_error, strict_error);
  for (const double v : relaxed.motion.values) ASSERT_TRUE(std::isfinite(v));
}

TEST(Retarget, SameSkeletonChangesNothingButSkate) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::walk, 2.0);
  const RetargetResult result = retarget(asf, motion, asf);
  EXPECT_DOUBLE_EQ(result.root_scale, 1.0);
  // Only what the source itself slid is corrected.
  for (const ContactReport& report : result.reports)
    EXPECT_LE(report.slide_after, report.slide_before + 1e-9);
}

TEST(Retarget, RootScalesByHipHeight) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const Skeleton src(asf);
  const Skeleton dst(scale_leg_lengths(asf, 0.6, 0.6));
  const auto legs = find_leg_bones(src, cmu_leg_bone_names());
  const RestHeights h_src = rest_heights(src, legs);
  const RestHeights h_dst = rest_heights(dst, legs);
  // Only femur + tibia shrink: the heights drop by 40 % of their vertical extent.
  EXPECT_NEAR(h_src.hip - h_dst.hip, 0.4 * (7.40 + 7.20) * 0.9962, 0.01);
  EXPECT_NEAR(h_src.root - h_dst.root, h_src.hip - h_dst.hip, 1e-9);
  EXPECT_GT(h_src.root, h_src.hip);
  const AmcMotion motion = make_synthetic_motion(asf, SynthKind::run, 1.0);
  const AmcMotion scaled = scale_root_motion(asf, motion, scale_leg_lengths(asf, 0.6, 0.6), 0.5);
  for (std::size_t f = 0; f < motion.frame_count; ++f)
    for (std::size_t c = 0; c < 3; ++c)
      EXPECT_DOUBLE_EQ(scaled.frame(f)[c], 0.5 * motion.frame(f)[c]);
}

TEST(Retarget, IncompatibleSkeletonsAreListed) {
  const AsfSkeleton src = make_synthetic_skeleton();
  AsfSkeleton dst = src;
  dst.bones[static_cast<std::size_t>(dst.find_bone("lhumerus"))].name = "lupperarm";
  dst.bones[static_cast<std::size_t>(dst.find_bone("head"))].dofs.pop_back();
  dst.bones[static_cast<std::size_t>(dst.find_bone("head"))].limits.pop_back();
  const AmcMotion motion = make_synthetic_motion(src, SynthKind::walk, 0.5);
  try {
    retarget(src, motion, dst);
    FAIL() << "incompatible target accepted";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("lacks bone(s): lhumerus"), std::string::npos) << message;
    EXPECT_NE(message.find("lupperarm"), std::string::npos) << message;
    EXPECT_NE(message.find("head has dofs"), std::string::npos) << message;
  }
}

TEST(Retarget, DegenerateLegsAreRejected) {
  const AsfSkeleton src = make_synthetic_skeleton();
  const AmcMotion motion = make_synthetic_motion(src, SynthKind::walk, 0.5);
  try {
    retarget(src, motion, scale_leg_lengths(src, 1.0, 0.0));
    FAIL() << "zero-length tibias accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("degenerate leg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tibia"), std::string::npos) << e.what();
  }
}

TEST(Retarget, DisplacementMapIsContinuousAcrossConstraintBoundaries) {
  std::vector<double> values(200, 0.0);
  std::vector<char> constrained(200, 0);
  for (std::size_t f = 40; f < 80; ++f) {
    constrained[f] = 1;
    values[f] = 2.0 + 0.01 * static_cast<double>(f - 40);
  }
  for (std::size_t f = 130; f < 170; ++f) {
    constrained[f] = 1;
    values[f] = -1.0;
  }
  const DisplacementMap map = smooth_displacement(values, constrained, 1.0 / 120.0, {1e-5, 4, 12});
  EXPECT_GT(map.levels, 1u);
  EXPECT_LE(map.max_error, 1e-5);
  for (std::size_t f = 0; f < 200; ++f)
    if (constrained[f]) {
      EXPECT_NEAR(map.values[f], values[f], 1e-5) << f;
    }
  double worst_step = 0.0;
  for (std::size_t f = 1; f < 200; ++f)
    worst_step = std::max(worst_step, std::abs(map.values[f] - map.values[f - 1]));
  // From 2.39 at frame 79 to -1 at 130 over 50 frames: a smoothstep's steepest step is
  // 1.5 * 3.39 / 51; nothing jumps at the boundaries.
  EXPECT_LT(worst_step, 1.5 * 3.39 / 51.0 + 1e-3);
  EXPECT_THROW(smooth_displacement(values, constrained, 0.0), std::invalid_argument);
}

TEST(Retarget, DisplacementMapGapFollowsStepWeights) {
  // One gap from 0 to 10 between two constrained runs; the frames 20-29 of the gap get weight
  // 1e-3, the rest 1: nearly the whole change happens outside 20-29.
  std::vector<double> values(60, 0.0);
  std::vector<char> constrained(60, 0);
  for (std::size_t f = 0; f < 5; ++f) constrained[f] = 1;
  for (std::size_t f = 55; f < 60; ++f) {
    constrained[f] = 1;
    values[f] = 10.0;
  }
  std::vector<double> weights(60, 1.0);
  for (std::size_t f = 20; f < 30; ++f) weights[f] = 1e-3;
  const std::vector<double> uniform = fill_displacement(values, constrained);
  const std::vector<double> weighted = fill_displacement(values, constrained, weights);
  double uniform_change = 0.0, weighted_change = 0.0, worst_step = 0.0;
  for (std::size_t f = 20; f < 30; ++f) {
    uniform_change += std::abs(uniform[f] - uniform[f - 1]);
    weighted_change += std::abs(weighted[f] - weighted[f - 1]);
  }
  for (std::size_t f = 1; f < 60; ++f) {
    worst_step = std::max(worst_step, std::abs(weighted[f] - weighted[f - 1]));
    EXPECT_GE(weighted[f], weighted[f - 1]) << f;  // still monotone
  }
  EXPECT_GT(uniform_change, 1.0);
  EXPECT_LT(weighted_change, 0.01 * uniform_change);
  EXPECT_NEAR(weighted[4], 0.0, 1e-12);
  EXPECT_NEAR(weighted[55], 10.0, 1e-12);
  // The weighted fill still has zero slope at both run boundaries.
  EXPECT_LT(std::abs(weighted[5] - weighted[4]), 0.05);
  EXPECT_LT(std::abs(weighted[55] - weighted[54]), 0.05);
  EXPECT_LT(worst_step, 1.5 * 10.0 / 40.0 + 1e-3);
  // Empty weights are the uniform fill; bad ones are rejected.
  EXPECT_EQ(fill_displacement(values, constrained, {}), uniform);
  weights[7] = 0.0;
  EXPECT_THROW(fill_displacement(values, constrained, weights), std::invalid_argument);
  weights.pop_back();
  EXPECT_THROW(smooth_displacement(values, constrained, 1.0 / 120.0, {}, weights),
               std::invalid_argument);
}

struct SharedClip {
  const char* asf;
  const char* amc;
  Expectation at_10;
};

TEST(RetargetShared, CmuRunsAndWalksKeepFeetPlanted) {
  MOCAP_REQUIRE_SHARED_DATA();
  // At 10 %: every pin of every clip is met within the ASF limits (the toe-offs of 02_01 and
  // 07_05 by the active-set least squares and the held-foot root rounds), and every clip keeps
  // its steps to the source's own (02_01 stepped 21.1 vs 7.34 degrees, lfemur rz at the toe-off
  // of plant 11-85, before the IK corrections were smoothed across plants).
  for (const SharedClip clip :
       {SharedClip{"cmu_09/09-run.asf", "cmu_09/09_06-run.amc", {true, true, 1.0}},
        SharedClip{"cmu_02/02.asf", "cmu_02/02_01.amc", {true, true, 1.0}},
        SharedClip{"cmu_07/07-walk.asf", "cmu_07/07_05-walk.amc", {true, true, 1.0}}}) {
    const AsfSkeleton asf = read_asf_file(mocap::test::shared_mocap(clip.asf));
    const AmcMotion motion = read_amc_file(mocap::test::shared_mocap(clip.amc), asf);
    // 60 %: every plant < 1 mm, no step larger than the source's (the root adjustment keeps
    // the knees out of their soft zone, so 02_01 no longer steps at toe-off).
    expect_retarget(asf, motion, 0.6, clip.amc, {true, true, 1.0});
    // 10 %: what each clip meets (docs/retargeting.md, "Limits").
    expect_retarget(asf, motion, 0.1, clip.amc, clip.at_10);
  }
}

TEST(RetargetShared, HeldFeetMoveTheRootInsteadOfSliding) {
  MOCAP_REQUIRE_SHARED_DATA();
  // 02_01 on 10 % legs: at the toe-offs the foot's rx limit (-45 degrees) and the femur's hold
  // the toe short of its pin with the root where the reach balls alone put it. The later
  // rounds move the root (smoothly, within max_root_shift) so that the hip reaches where that
  // held foot puts the ankle; the limits stay as they are.
  const AsfSkeleton asf = read_asf_file(mocap::test::shared_mocap("cmu_02/02.asf"));
  const AmcMotion motion = read_amc_file(mocap::test::shared_mocap("cmu_02/02_01.amc"), asf);
  const AsfSkeleton dst = scale_leg_lengths(asf, 0.1, 0.1);
  const double mm = mm_per_unit(dst);
  RetargetOptions one_round;
  one_round.root_rounds = 1;
  const RetargetResult single = retarget(asf, motion, dst, one_round);
  const RetargetResult rounds = retarget(asf, motion, dst);
  std::size_t single_unreachable = 0, unreachable = 0;
  double single_slide = 0.0, slide = 0.0;
  for (const ContactReport& report : single.reports) {
    single_unreachable += report.unreachable_frames.size();
    single_slide = std::max(single_slide, report.slide_after);
  }
  for (const ContactReport& report : rounds.reports) {
    unreachable += report.unreachable_frames.size();
    slide = std::max(slide, report.slide_after);
  }
  EXPECT_EQ(single.rounds, 1);
  EXPECT_GT(single_unreachable, 0u) << "one round already meets every pin: the test is moot";
  EXPECT_GT(single_slide * mm, 1.0);
  EXPECT_GT(rounds.rounds, 1);
  EXPECT_LE(rounds.rounds, RetargetOptions{}.root_rounds);
  EXPECT_EQ(unreachable, 0u);
  EXPECT_LT(slide * mm, 1.0);
  EXPECT_EQ(rounds.relaxed_frames, 0u);  // limits kept
  EXPECT_LE(rounds.max_root_shift,
            RetargetOptions{}.max_root_shift * rounds.target_leg_length * (1.0 + 1e-12));
  // The extra root motion is smooth: its largest frame-to-frame change is a small fraction
  // of the largest extra offset (a Gaussian window of root_window = 0.05 s, 6 frames, spreads
  // it; a per-frame offset would jump by the whole offset where a foot plants or lifts).
  double extra = 0.0, extra_step = 0.0;
  for (std::size_t f = 0; f < motion.frame_count; ++f)
    for (std::size_t c = 0; c < 3; ++c) {
      const double d = rounds.motion.frame(f)[c] - single.motion.frame(f)[c];
      extra = std::max(extra, std::abs(d));
      if (f > 0)
        extra_step =
            std::max(extra_step,
                     std::abs(d - (rounds.motion.frame(f - 1)[c] - single.motion.frame(f - 1)[c])));
    }
  std::printf("extra root offset %.4f, largest step of it %.4f (units)\n", extra, extra_step);
  EXPECT_GT(extra, 0.0);
  EXPECT_LT(extra_step, 0.25 * extra);
}

TEST(RetargetShared, SmoothedIkSpreadsTheHandOverAtALimit) {
  MOCAP_REQUIRE_SHARED_DATA();
  // 02_01 on 10 % legs: at the toe-off of plant 11-85 the foot reaches its rx limit and the
  // rest of the turn about the pin passes to femur and knee. Solved frame by frame that
  // hand-over happens in one frame (lfemur rz 21 degrees, frame 79 -> 80); the smoothed IK
  // corrections spread it so that no step exceeds the source's, with every pin still met.
  const AsfSkeleton asf = read_asf_file(mocap::test::shared_mocap("cmu_02/02.asf"));
  const AmcMotion motion = read_amc_file(mocap::test::shared_mocap("cmu_02/02_01.amc"), asf);
  const AsfSkeleton dst = scale_leg_lengths(asf, 0.1, 0.1);
  RetargetOptions unsmoothed;
  unsmoothed.ik_smoothing_sweeps = 0;
  const RetargetResult before = retarget(asf, motion, dst, unsmoothed);
  const RetargetResult after = retarget(asf, motion, dst);
  std::printf("max step unsmoothed %.3f (%s), smoothed %.3f (%s), source %.3f degrees\n",
              before.result_max_step, before.max_step_bone.c_str(), after.result_max_step,
              after.max_step_bone.c_str(), after.source_max_step);
  EXPECT_GT(before.result_max_step, 2.0 * before.source_max_step)
      << "the unsmoothed solve no longer steps at the limit: the test is moot";
  EXPECT_LE(after.result_max_step, after.source_max_step);
  const double mm = mm_per_unit(dst);
  for (const ContactReport& report : after.reports) {
    EXPECT_TRUE(report.unreachable_frames.empty());
    EXPECT_LT(report.slide_after * mm, 1e-3);
  }
  EXPECT_EQ(after.relaxed_frames, 0u);  // limits kept
}

// One row of docs/retargeting.md's floor table: the worst of every foot point (units and mm).
void print_ground_row(const char* what, const RetargetResult& r, double mm) {
  std::printf(
      "%-22s pen %7.3f (%6.1f mm)  clearance short %7.3f (%6.1f mm)  plant slide %6.3f "
      "(source %6.3f)  deviation %7.3f  step %.2f/%.2f  unreachable %zu\n",
      what, r.ground.penetration, r.ground.penetration * mm, r.ground.clearance_deficit,
      r.ground.clearance_deficit * mm, r.ground.plant_slide, r.ground.source_plant_slide,
      r.ground.deviation, r.result_max_step, r.source_max_step, [&] {
        std::size_t n = 0;
        for (const ContactReport& c : r.reports) n += c.unreachable_frames.size();
        return n;
      }());
}

TEST(RetargetShared, FloorFiguresAtEveryLegScale) {
  MOCAP_REQUIRE_SHARED_DATA();
  // 09_06 on legs at 10-150 %, and 02_01 onto subject 09's skeleton: every foot point against
  // the source's floor, before (steps 1-5) and after (with the floor constraint). The figures are
  // the table of docs/retargeting.md ("Floor").
  const AsfSkeleton run = read_asf_file(mocap::test::shared_mocap("cmu_09/09-run.asf"));
  const AmcMotion run_motion =
      read_amc_file(mocap::test::shared_mocap("cmu_09/09_06-run.amc"), run);
  const AsfSkeleton walker = read_asf_file(mocap::test::shared_mocap("cmu_02/02.asf"));
  const AmcMotion walk = read_amc_file(mocap::test::shared_mocap("cmu_02/02_01.amc"), walker);
  RetargetOptions with_floor;
  with_floor.floor_constraint = true;
  const double mm = mm_per_unit(run);
  const double one_mm = 1.0 / mm;
  const auto check = [&](const AsfSkeleton& src, const AmcMotion& motion, const AsfSkeleton& dst,
                         const std::string& what, bool floor_met) {
    SCOPED_TRACE(what);
    const RetargetResult before = retarget(src, motion, dst);
    const RetargetResult after = retarget(src, motion, dst, with_floor);
    print_ground_row((what + " before").c_str(), before, mm);
    print_ground_row((what + " after").c_str(), after, mm);
    // Never deeper, never a larger step than the source's, plants held as before.
    EXPECT_LE(after.ground.penetration, before.ground.penetration + 1e-9);
    EXPECT_LE(after.ground.clearance_deficit, before.ground.clearance_deficit + 1e-9);
    EXPECT_LE(after.result_max_step, after.source_max_step * (1.0 + 1e-9));
    for (std::size_t i = 0; i < after.reports.size(); ++i) {
      EXPECT_LE(after.reports[i].slide_after, before.reports[i].slide_after + 1e-9);
      EXPECT_EQ(after.reports[i].unreachable_frames.size(),
                before.reports[i].unreachable_frames.size());
    }
    if (floor_met) {
      EXPECT_LE(after.ground.penetration, one_mm);
    }
    return after;
  };
  for (const double scale : {0.1, 0.3, 0.6, 1.0, 1.5}) {
    const RetargetResult r = check(run, run_motion, scale_leg_lengths(run, scale, scale),
                                   "09_06 x" + std::to_string(scale), scale >= 1.0);
    if (scale == 1.0) {
      // Nothing was rescaled: the feet move by at most the lift that repairs the clearance the
      // pins' correction takes away (docs/retargeting.md), a few source slides.
      EXPECT_LT(r.ground.deviation, 3.0 * r.ground.source_plant_slide);
    }
  }
  check(walker, walk, run, "02_01 onto 09", true);
}

}  // namespace
}  // namespace mocap::motion::test
