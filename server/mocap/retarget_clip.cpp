#include "retarget_clip.hpp"

#include <array>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "command.hpp"
#include "json_writer.hpp"

namespace mocap::cli {

RetargetedClip retarget_loaded_clip(const LoadedMotion& source, const LoadedSkeleton& target,
                                    double fps, bool correct, bool relax_limits,
                                    const motion::ProgressCallback& progress,
                                    bool floor_constraint) {
  motion::RetargetOptions options;
  options.fps = fps;
  options.correct = correct;
  options.ik.relax_limits = relax_limits;
  options.floor_constraint = floor_constraint;
  motion::RetargetResult result;
  const motion::ClipOrigin& from = source.clip.origin;
  try {
    result = motion::retarget(source.clip.asf, source.amc, target.asf, options, progress);
  } catch (const std::invalid_argument& e) {
    throw UsageError("cannot retarget " + from.motion_file + " from " + from.skeleton_file +
                     " to " + target.source + ": " + e.what());
  }
  motion::ClipOrigin origin;
  origin.skeleton_file = target.source;
  origin.motion_file = from.motion_file + " (retargeted)";
  origin.fps = fps;
  origin.retarget_target = target.source;
  motion::Clip clip = make_clip(target.asf, result.motion, std::move(origin));
  return RetargetedClip{std::move(clip), std::move(result)};
}

namespace {

// Per part: the flag, the name in labels and what it scales (help text).
struct PartFlag {
  std::optional<double> BodyScaleFlags::*factor;
  const char* flag;
  const char* part;
  const char* bones;
};
constexpr std::array<PartFlag, 3> kPartFlags{
    PartFlag{&BodyScaleFlags::legs, "--leg-scale", "legs", "femurs and tibias"},
    PartFlag{&BodyScaleFlags::arms, "--arm-scale", "arms", "humeri and radii"},
    PartFlag{&BodyScaleFlags::spine, "--spine-scale", "spine",
             "lowerback, upperback, thorax, lowerneck and upperneck"}};

}  // namespace

motion::BodyScale BodyScaleFlags::factors() const {
  return {legs.value_or(1.0), arms.value_or(1.0), spine.value_or(1.0)};
}

void BodyScaleFlags::check() const {
  for (const PartFlag& part : kPartFlags) {
    const std::optional<double>& factor = this->*part.factor;
    if (factor && (!std::isfinite(*factor) || *factor <= 0.0))
      throw UsageError(std::string(part.flag) + " must be a positive factor, got " +
                       format_double(*factor));
  }
}

std::string BodyScaleFlags::label() const {
  std::string out;
  for (const PartFlag& part : kPartFlags)
    if (const std::optional<double>& factor = this->*part.factor)
      out += (out.empty() ? "" : " ") + std::string(part.flag + 2) + " " + format_double(*factor);
  return out;
}

void add_body_scale_options(CLI::App& app, BodyScaleFlags& flags, CLI::Option* excludes) {
  for (const PartFlag& part : kPartFlags) {
    std::string others;
    for (const PartFlag& other : kPartFlags)
      if (other.flag != part.flag)
        others += (others.empty() ? "" : " and ") + std::string(other.flag);
    CLI::Option* option =
        app.add_option(part.flag, flags.*part.factor,
                       std::string("Instead of --to: the source skeleton with the ") + part.bones +
                           " scaled by F; combinable with " + others);
    if (excludes) option->excludes(excludes);
  }
}

LoadedSkeleton body_scaled_skeleton(const motion::Clip& source, const BodyScaleFlags& flags) {
  flags.check();
  const std::string& file = source.origin.skeleton_file;
  std::string name = file;
  for (const PartFlag& part : kPartFlags)
    if (const std::optional<double>& factor = flags.*part.factor)
      name += std::string(" ") + part.part + " x" + format_double(*factor);
  LoadedSkeleton scaled{name, {}, nullptr};
  try {
    scaled.asf = motion::scale_body_lengths(source.asf, flags.factors());
    scaled.skeleton = std::make_unique<motion::Skeleton>(scaled.asf);
  } catch (const std::invalid_argument& e) {
    throw UsageError(file + ": cannot scale the skeleton: " + e.what());
  }
  return scaled;
}

}  // namespace mocap::cli
