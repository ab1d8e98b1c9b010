#pragma once
// CSV dumps of fitted and looped clips for plotting scripts (one header row, comma separated,
// full double precision, '.' decimal point).

#include <ostream>

#include "mocap/motion/fitted_clip.hpp"
#include "mocap/motion/loop_clip.hpp"
#include "mocap/motion/raw_clip.hpp"

namespace mocap::motion {

// One row per raw frame: frame, time, then per channel "<bone>.<dof>.raw" and
// "<bone>.<dof>.fit" (angles unwrapped the same way as the fit), then world_error (largest
// root/tip distance of the fitted pose from the raw pose at that frame).
// Throws std::invalid_argument when the clips do not have the same layout and frame count.
void write_fit_csv(std::ostream& out, const FittedClip& fitted, const RawClip& raw);

// Rows at time = i / rate for i = 0 .. floor(seconds * rate): time, cycle, phase (0..1),
// root.x/y/z, heading_deg, then "<bone>.tip.x/y/z" for every bone. Throws
// std::invalid_argument for seconds < 0 or rate <= 0 (or non-finite), or more than 10^7 rows.
void write_loop_csv(std::ostream& out, const LoopClip& loop, double seconds, double rate);

}  // namespace mocap::motion
