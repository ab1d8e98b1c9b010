#include "mocap/motion/clip_export.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <span>
#include <stdexcept>
#include <utility>

#include "mocap/jsontext/json_text.hpp"
#include "mocap/motion/amc.hpp"
#include "mocap/motion/asf.hpp"
#include "mocap/motion/bvh_writer.hpp"
#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion {

namespace {

using jsontext::format_double;

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument(what); }

std::optional<ExportFormat> format_from_name(std::string_view name) {
  for (const ExportFormat format : {ExportFormat::bvh, ExportFormat::amc, ExportFormat::csv})
    if (name == export_format_name(format)) return format;
  return std::nullopt;
}

ExportFormat format_from_extension(const std::filesystem::path& out) {
  std::string extension = out.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (!extension.empty())
    if (const auto format = format_from_name(std::string_view(extension).substr(1))) return *format;
  bad("--format: not given, and --out " + out.string() + " does not end in .bvh, .amc or .csv");
}

// The local poses of one frame, as RawClip makes them of its AMC frames (DofsToLocalJob).
void local_poses(const ExportedFrames& frames, const Skeleton& skeleton, std::size_t frame,
                 std::span<LocalPose> out) {
  const DofsToLocalJob job{&skeleton, frames.motion.frame(frame), frames.motion.angle, out};
  if (!job.Run())
    bad("frame " + std::to_string(frame) + " (0-based) holds a channel value that is not finite");
}

}  // namespace

const char* export_format_name(ExportFormat format) noexcept {
  switch (format) {
    case ExportFormat::bvh:
      return "bvh";
    case ExportFormat::amc:
      return "amc";
    case ExportFormat::csv:
      return "csv";
  }
  return "?";
}

std::vector<std::filesystem::path> ExportOutputs::files() const {
  std::vector<std::filesystem::path> paths{out};
  if (!out_asf.empty()) paths.push_back(out_asf);
  return paths;
}

ExportOutputs resolve_export_outputs(std::string_view format, const std::filesystem::path& out,
                                     const std::filesystem::path& out_asf) {
  ExportOutputs outputs;
  outputs.out = out;
  if (format.empty()) {
    outputs.format = format_from_extension(out);
  } else if (const auto named = format_from_name(format)) {
    outputs.format = *named;
  } else {
    bad("--format must be bvh, amc or csv, got '" + std::string(format) + "'");
  }
  if (outputs.format != ExportFormat::amc) {
    if (!out_asf.empty()) bad("--out-asf applies to --format amc only");
    return outputs;
  }
  outputs.out_asf =
      out_asf.empty() ? std::filesystem::path(out).replace_extension(".asf") : out_asf;
  return outputs;
}

void check_export_timing(const ExportTiming& timing) {
  if (timing.mode != SampleMode::loop && (timing.cycles || timing.seconds))
    bad("--cycles and --seconds apply to --mode loop only");
  if (timing.cycles && *timing.cycles < 1)
    bad("--cycles must be a whole number >= 1, got " + std::to_string(*timing.cycles));
  if (timing.seconds && (!std::isfinite(*timing.seconds) || *timing.seconds < 0.0))
    bad("--seconds must be a finite duration >= 0, got " + format_double(*timing.seconds));
  if (timing.rate &&
      (!std::isfinite(*timing.rate) || *timing.rate <= 0.0 || *timing.rate > kMaxExportRate))
    bad("--rate must be a positive rate (at most " +
        std::to_string(static_cast<long>(kMaxExportRate)) + " Hz), got " +
        format_double(*timing.rate));
}

ExportPlan plan_export(const ExportTiming& timing, const ExportClip& clip) {
  check_export_timing(timing);
  ExportPlan plan;
  plan.mode = timing.mode;
  plan.rate = timing.rate.value_or(clip.fps);
  if (!std::isfinite(plan.rate) || plan.rate <= 0.0)
    bad("the clip's frame rate " + format_double(clip.fps) + " is not a positive rate");
  if (plan.mode == SampleMode::loop) {
    if (!std::isfinite(clip.loop_period) || clip.loop_period <= 0.0)
      bad("the loop period " + format_double(clip.loop_period) + " s is not a positive duration");
    plan.duration = timing.seconds.value_or(timing.cycles.value_or(1) * clip.loop_period);
  } else {
    plan.duration = clip.duration;
  }
  // The small allowance keeps the last frame of a clip sampled at its own rate, whose
  // (n - 1) / fps * fps may round just below n - 1.
  const double frames = std::floor(plan.duration * plan.rate + 1e-9) + 1.0;
  const double poses = frames * static_cast<double>(clip.bone_count);
  if (!(poses <= kMaxExportPoses))
    bad("export of " + format_double(plan.duration) + " s at " + format_double(plan.rate) +
        " Hz is " + format_double(frames) + " frames of " + std::to_string(clip.bone_count) +
        " bones; at most " + format_double(kMaxExportPoses) +
        " poses are written at once (lower --rate, --seconds or --cycles)");
  plan.frames = static_cast<std::size_t>(frames);
  return plan;
}

ExportedFrames make_exported_frames(AsfSkeleton asf, AngleUnit angle, std::vector<double> values,
                                    const ExportPlan& plan, std::string_view program,
                                    std::string_view source) {
  ExportedFrames frames;
  AmcMotion& motion = frames.motion;
  motion.header_comment = "exported by " + std::string(program) + ": " +
                          sample_mode_name(plan.mode) + " mode of " + std::string(source) + ", " +
                          format_double(plan.rate) + " Hz";
  motion.angle = angle;
  for (const AsfBone& bone : asf.bones) {
    motion.channel_offset.push_back(motion.channels_per_frame);
    motion.channels_per_frame += bone.dofs.size();
  }
  motion.frame_count = plan.frames;
  if (plan.frames == 0 || values.size() != plan.frames * motion.channels_per_frame)
    bad(std::to_string(values.size()) + " channel values are not " + std::to_string(plan.frames) +
        " frames of " + std::to_string(motion.channels_per_frame) + " channels");
  motion.values = std::move(values);
  frames.asf = std::move(asf);
  frames.plan = plan;
  return frames;
}

std::string export_bvh(const ExportedFrames& frames) {
  const Skeleton skeleton(frames.asf);
  const std::size_t bones = skeleton.bone_count();
  std::vector<LocalPose> poses(frames.motion.frame_count * bones);
  for (std::size_t f = 0; f < frames.motion.frame_count; ++f)
    local_poses(frames, skeleton, f, std::span(poses).subspan(f * bones, bones));
  try {
    return write_bvh(skeleton, poses, 1.0 / frames.plan.rate);
  } catch (const std::invalid_argument& e) {
    bad(std::string("cannot write BVH: ") + e.what());
  }
}

AsfAmcText export_asf_amc(const ExportedFrames& frames) {
  try {
    const AsfSkeleton asf = asf_for_writing(frames.asf);
    return {.asf = write_asf(asf), .amc = write_amc(frames.motion, asf)};
  } catch (const std::invalid_argument& e) {
    bad(std::string("cannot write ASF/AMC: ") + e.what());
  }
}

void write_export_csv(std::ostream& out, const ExportedFrames& frames) {
  const Skeleton skeleton(frames.asf);
  const std::size_t bones = skeleton.bone_count();
  std::string row = "frame,time";
  for (std::size_t b = 0; b < bones; ++b)
    for (const Dof dof : skeleton.bone_dofs(b))
      row += "," + skeleton.bone_name(b) + "." + dof_name(dof);
  row += ",root.x,root.y,root.z";
  for (std::size_t b = 0; b < bones; ++b)
    for (const char* axis : {".tip.x", ".tip.y", ".tip.z"})
      row += "," + skeleton.bone_name(b) + axis;
  out << row << '\n';
  std::vector<LocalPose> local(bones);
  std::vector<WorldPose> world(bones);
  for (std::size_t f = 0; f < frames.motion.frame_count; ++f) {
    local_poses(frames, skeleton, f, local);
    LocalToWorldJob{&skeleton, local, world}.Run();
    row = std::to_string(f) + "," + format_double(frames.plan.frame_time(f));
    for (const double value : frames.motion.frame(f)) row += "," + format_double(value);
    for (int axis = 0; axis < 3; ++axis) row += "," + format_double(world[0].origin[axis]);
    for (const WorldPose& pose : world)
      for (int axis = 0; axis < 3; ++axis) row += "," + format_double(pose.tip[axis]);
    out << row << '\n';
  }
}

void write_export(const ExportedFrames& frames, const ExportOutputs& outputs,
                  const ExportFileWriter& write_file) {
  switch (outputs.format) {
    case ExportFormat::bvh: {
      const std::string text = export_bvh(frames);
      write_file(outputs.out, [&](std::ostream& out) { out << text; });
      return;
    }
    case ExportFormat::amc: {
      const AsfAmcText texts = export_asf_amc(frames);
      write_file(outputs.out_asf, [&](std::ostream& out) { out << texts.asf; });
      write_file(outputs.out, [&](std::ostream& out) { out << texts.amc; });
      return;
    }
    case ExportFormat::csv:
      write_file(outputs.out, [&](std::ostream& out) { write_export_csv(out, frames); });
      return;
  }
}

std::string export_summary(const ExportOutputs& outputs, const ExportPlan& plan) {
  return "wrote " + outputs.out.string() +
         (outputs.out_asf.empty() ? "" : " and " + outputs.out_asf.string()) + ": " +
         std::to_string(plan.frames) + " frames at " + format_double(plan.rate) + " Hz (" +
         format_double(plan.duration) + " s, " + sample_mode_name(plan.mode) + " mode)";
}

}  // namespace mocap::motion
