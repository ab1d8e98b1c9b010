// clip_export.hpp: the frame plan `mocap export` and `mocapctl export` share, the output files
// they resolve, and the files written from exported dof values.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bvh_write_test_skeletons.hpp"
#include "mocap/motion/bvh_writer.hpp"
#include "mocap/motion/clip_export.hpp"
#include "mocap/motion/raw_clip.hpp"
#include "mocap/motion/skeleton.hpp"
#include "mocap/motion/synth.hpp"

namespace mocap::motion {
namespace {

std::string refusal(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(not refused)";
}

ExportTiming timing(SampleMode mode, std::optional<int> cycles = std::nullopt,
                    std::optional<double> seconds = std::nullopt,
                    std::optional<double> rate = std::nullopt) {
  return ExportTiming{.mode = mode, .cycles = cycles, .seconds = seconds, .rate = rate};
}

TEST(ClipExportPlan, ARawClipAtItsOwnRateGivesEveryFrameIncludingTheLast) {
  for (const double fps : {120.0, 29.97, 23.976, 7.0, 1000.0 / 3.0}) {
    for (std::size_t frames = 1; frames < 2000; ++frames) {
      const ExportClip clip{.duration = static_cast<double>(frames - 1) / fps,
                            .fps = fps,
                            .loop_period = 0.0,
                            .bone_count = 31};
      const ExportPlan plan = plan_export(timing(SampleMode::raw), clip);
      ASSERT_EQ(plan.frames, frames) << "fps " << fps;
      ASSERT_EQ(plan.rate, fps);
    }
  }
}

TEST(ClipExportPlan, LoopsCoverTheirCyclesOrSecondsAtTheAskedRate) {
  const ExportClip clip{.duration = 2.0, .fps = 120.0, .loop_period = 0.75, .bone_count = 31};
  const ExportPlan one = plan_export(timing(SampleMode::loop), clip);
  EXPECT_EQ(one.duration, 0.75);
  EXPECT_EQ(one.frames, 91u);  // 0 .. 90 / 120 = 0.75: ends on the seam pose
  const ExportPlan three = plan_export(timing(SampleMode::loop, 3), clip);
  EXPECT_EQ(three.duration, 2.25);
  EXPECT_EQ(three.frames, 271u);
  const ExportPlan seconds = plan_export(timing(SampleMode::loop, std::nullopt, 1.0, 30.0), clip);
  EXPECT_EQ(seconds.duration, 1.0);
  EXPECT_EQ(seconds.frames, 31u);
  EXPECT_EQ(seconds.frame_time(30), 1.0);
  const ExportPlan fit =
      plan_export(timing(SampleMode::fit, std::nullopt, std::nullopt, 47.0), clip);
  EXPECT_EQ(fit.duration, 2.0);
  EXPECT_EQ(fit.frames, 95u);  // floor(94) + 1
}

TEST(ClipExportPlan, RefusesOptionsOutsideTheirModeOrRange) {
  const ExportClip clip{.duration = 2.0, .fps = 120.0, .loop_period = 0.75, .bone_count = 31};
  const auto refused = [&](const ExportTiming& asked) {
    return refusal([&] { plan_export(asked, clip); });
  };
  EXPECT_EQ(refused(timing(SampleMode::raw, 2)),
            "--cycles and --seconds apply to --mode loop only");
  EXPECT_EQ(refused(timing(SampleMode::fit, std::nullopt, 1.0)),
            "--cycles and --seconds apply to --mode loop only");
  EXPECT_EQ(refused(timing(SampleMode::loop, 0)), "--cycles must be a whole number >= 1, got 0");
  EXPECT_EQ(refused(timing(SampleMode::loop, std::nullopt, -1.0)),
            "--seconds must be a finite duration >= 0, got -1.0");
  EXPECT_EQ(refused(timing(SampleMode::raw, std::nullopt, std::nullopt, 0.0)),
            "--rate must be a positive rate (at most 100000 Hz), got 0.0");
  EXPECT_EQ(refused(timing(SampleMode::raw, std::nullopt, std::nullopt, 1e6)),
            "--rate must be a positive rate (at most 100000 Hz), got 1000000.0");
  EXPECT_EQ(refused(timing(SampleMode::loop, std::nullopt, 1e5, 100.0)),
            "export of 100000.0 s at 100.0 Hz is 10000001.0 frames of 31 bones; at most "
            "20000000.0 poses are written at once (lower --rate, --seconds or --cycles)");
  EXPECT_EQ(refusal([&] {
              plan_export(timing(SampleMode::loop),
                          {.duration = 1.0, .fps = 120.0, .loop_period = 0.0, .bone_count = 31});
            }).rfind("the loop period 0.0 s", 0),
            0u);
}

TEST(ClipExportOutputs, FormatFromTheExtensionAndTheAsfNextToTheAmc) {
  const ExportOutputs bvh = resolve_export_outputs("", "out/Run.BVH", "");
  EXPECT_EQ(bvh.format, ExportFormat::bvh);
  EXPECT_EQ(bvh.files(), std::vector<std::filesystem::path>{"out/Run.BVH"});
  const ExportOutputs amc = resolve_export_outputs("", "out/run.amc", "");
  EXPECT_EQ(amc.format, ExportFormat::amc);
  EXPECT_EQ(amc.out_asf, "out/run.asf");
  EXPECT_EQ(resolve_export_outputs("amc", "x.data", "skel.asf").out_asf, "skel.asf");
  EXPECT_EQ(resolve_export_outputs("csv", "x.data", "").format, ExportFormat::csv);
  EXPECT_EQ(refusal([] { resolve_export_outputs("", "x.txt", ""); }),
            "--format: not given, and --out x.txt does not end in .bvh, .amc or .csv");
  EXPECT_EQ(refusal([] { resolve_export_outputs("bvh", "x.bvh", "x.asf"); }),
            "--out-asf applies to --format amc only");
  EXPECT_EQ(refusal([] { resolve_export_outputs("c3d", "x.c3d", ""); }),
            "--format must be bvh, amc or csv, got 'c3d'");
}

ExportPlan raw_plan(double rate, std::size_t frames) {
  return ExportPlan{.mode = SampleMode::raw, .rate = rate, .frames = frames, .duration = 0.0};
}

// The BVH of exported dof values is the one of a raw clip's own frame poses: what sampling the
// clip's local poses at its frame times gives.
TEST(ClipExportFiles, BvhOfDofValuesIsTheBvhOfTheRawClipsFramePoses) {
  const AsfSkeleton asf = make_synthetic_skeleton();
  const AmcMotion amc = make_synthetic_motion(asf, SynthKind::run, 1.0, 120.0);
  const Skeleton skeleton(asf);
  const RawClip raw(skeleton, amc, 120.0);
  std::vector<LocalPose> poses;
  for (std::size_t f = 0; f < raw.frame_count(); ++f) {
    const auto pose = raw.frame_pose(f);
    poses.insert(poses.end(), pose.begin(), pose.end());
  }
  const ExportedFrames frames = make_exported_frames(
      asf, amc.angle, amc.values, raw_plan(120.0, amc.frame_count), "test", "synth");
  EXPECT_EQ(export_bvh(frames), write_bvh(skeleton, poses, 1.0 / 120.0));
  EXPECT_EQ(frames.motion.header_comment, "exported by test: raw mode of synth, 120.0 Hz");
}

TEST(ClipExportFiles, AsfRootIsRenamedRootAndANameClashIsRefused) {
  AsfSkeleton asf = test::dof_rich_skeleton();
  asf.bones[0].name = "Hips";
  for (AsfBone& bone : asf.bones)
    for (char& c : bone.name)
      if (c == ' ') c = '_';
  const AmcMotion motion = test::wavy_motion(asf, 3);
  ExportedFrames frames =
      make_exported_frames(asf, motion.angle, motion.values, raw_plan(30.0, 3), "test", "x");
  const AsfAmcText texts = export_asf_amc(frames);
  EXPECT_NE(texts.asf.find(":root\n"), std::string::npos);
  EXPECT_EQ(texts.asf.find("Hips"), std::string::npos);
  EXPECT_EQ(texts.amc.rfind("#exported by test: raw mode of x, 30.0 Hz\n", 0), 0u);
  EXPECT_NE(texts.amc.find("\n1\nroot "), std::string::npos);
  EXPECT_NE(export_bvh(frames).find("ROOT Hips\n"), std::string::npos) << "BVH keeps its name";

  frames.asf.bones[1].name = "root";
  EXPECT_EQ(refusal([&] { export_asf_amc(frames); }),
            "cannot write ASF/AMC: the root joint 'Hips' becomes the ASF root \"root\", but "
            "another bone has that name");
  frames.asf.bones[1].name = "left arm";
  EXPECT_EQ(refusal([&] { export_asf_amc(frames); }).rfind("cannot write ASF/AMC: ", 0), 0u);
}

TEST(ClipExportFiles, CsvHasAHeaderAndOneRowPerFrame) {
  const AsfSkeleton asf = test::dof_rich_skeleton();
  const AmcMotion motion = test::wavy_motion(asf, 4);
  const ExportedFrames frames =
      make_exported_frames(asf, motion.angle, motion.values, raw_plan(8.0, 4), "test", "x");
  std::ostringstream out;
  write_export_csv(out, frames);
  std::vector<std::string> lines;
  std::istringstream in(out.str());
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 5u);
  EXPECT_EQ(
      lines[0].rfind("frame,time,root.tx,root.ty,root.tz,root.rx,root.ry,root.rz,spine.rx,", 0),
      0u);
  EXPECT_NE(lines[0].find(",root.x,root.y,root.z,root.tip.x,"), std::string::npos);
  EXPECT_NE(lines[0].find(",left hand.tx,"), std::string::npos);
  const std::size_t columns = 2 + motion.channels_per_frame + 3 + 3 * asf.bones.size();
  for (const std::string& line : lines)
    EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1, columns);
  EXPECT_EQ(lines[3].rfind("2,0.25,", 0), 0u);  // frame 2 at 2 / 8 s
}

TEST(ClipExportFiles, ValuesThatAreNotThePlansFramesAreRefused) {
  const AsfSkeleton asf = test::dof_rich_skeleton();
  const AmcMotion motion = test::wavy_motion(asf, 3);
  std::vector<double> short_values(motion.values.begin(), motion.values.end() - 1);
  EXPECT_NE(refusal([&] {
              make_exported_frames(asf, motion.angle, short_values, raw_plan(30.0, 3), "t", "x");
            }).find("are not 3 frames of"),
            std::string::npos);
  EXPECT_NE(refusal([&] {
              make_exported_frames(asf, motion.angle, motion.values, raw_plan(30.0, 2), "t", "x");
            }).find("are not 2 frames of"),
            std::string::npos);
}

}  // namespace
}  // namespace mocap::motion
