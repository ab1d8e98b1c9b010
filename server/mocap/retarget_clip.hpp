#pragma once
// Retargeting a loaded clip onto another skeleton (motion/retarget.hpp), shared by
// `mocap retarget`, `mocap export` and `mocap sample --retarget`.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "clip_loading.hpp"
#include "mocap/motion/retarget.hpp"

namespace mocap::cli {

struct RetargetedClip {
  motion::Clip clip;  // the target skeleton with the corrected motion (result.motion), raw form
  motion::RetargetResult result;
};

// Throws UsageError naming both files when the skeletons do not match or the legs are
// degenerate.
RetargetedClip retarget_loaded_clip(const LoadedMotion& source, const LoadedSkeleton& target,
                                    double fps, bool correct = true, bool relax_limits = false,
                                    const motion::ProgressCallback& progress = {},
                                    bool floor_constraint = false);

// --leg-scale, --arm-scale, --spine-scale of `mocap retarget` and `mocap export`: the source
// skeleton with those parts' bones scaled (motion::scale_body_lengths); an unset flag leaves
// its part as it is.
struct BodyScaleFlags {
  std::optional<double> legs;
  std::optional<double> arms;
  std::optional<double> spine;

  bool any() const { return legs || arms || spine; }
  motion::BodyScale factors() const;
  // UsageError naming the flag unless every given factor is finite and > 0.
  void check() const;
  // The flags given, e.g. "leg-scale 0.6 arm-scale 0.7".
  std::string label() const;
};

// Registers the three flags; `excludes`, when given, is an option none of them may go with.
void add_body_scale_options(CLI::App& app, BodyScaleFlags& flags, CLI::Option* excludes = nullptr);

// The source skeleton with the flagged parts scaled, named "<source> legs x0.6 arms x0.7".
LoadedSkeleton body_scaled_skeleton(const motion::Clip& source, const BodyScaleFlags& flags);

}  // namespace mocap::cli
