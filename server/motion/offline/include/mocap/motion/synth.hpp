#pragma once
// Procedural Acclaim data of the project's own making: a CMU-like skeleton and periodic gaits.
//
// Used as the embedded demo clip (no data files needed) and by `mocap synth` to produce ASF/AMC
// test files. Everything is deterministic: the same arguments always give identical values.

#include <optional>
#include <string_view>

#include "mocap/motion/acclaim.hpp"

namespace mocap::motion {

enum class SynthKind { run, walk };

const char* synth_kind_name(SynthKind kind) noexcept;  // "run", "walk"
std::optional<SynthKind> synth_kind_from_name(std::string_view name) noexcept;

// 30 bones with CMU names and hierarchy, `:units length 0.45`, degrees, Y up, facing +Z.
// Hips about 0.95 m above the ground at zero pose, head tip about 1.6 m.
AsfSkeleton make_synthetic_skeleton();

// Gait timing of a kind: one stride = one full left+right cycle.
double synth_stride_seconds(SynthKind kind) noexcept;

// A periodic gait on `skeleton`, meant for make_synthetic_skeleton(). On another CMU-named
// skeleton the leg lengths are taken from its bones; channels the gait does not drive (unknown
// bones or dofs) stay zero. The root travels along +Z with a vertical bob; walk keeps one foot
// roughly planted at all times, run has a ballistic flight phase. Frame f is at time f / fps;
// the clip has round(seconds * fps) frames, at least one. Throws std::invalid_argument for
// non-positive or non-finite seconds or fps, or more than 10^7 frames.
AmcMotion make_synthetic_motion(const AsfSkeleton& skeleton, SynthKind kind, double seconds,
                                double fps = 120.0);

}  // namespace mocap::motion
