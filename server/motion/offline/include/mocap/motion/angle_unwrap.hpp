#pragma once
// Unwrapping Euler angle channels before spline fitting.
//
// Mocap files store each angle wrapped into some range (often (-180, 180]), so a yaw that keeps
// turning jumps by ~360 between frames. A spline fitted across such a jump swings through every
// angle in between. Unwrapping adds whole turns so that consecutive samples differ by at most
// half a turn; the value mod a turn (the rotation) is unchanged.

#include <span>
#include <vector>

namespace mocap::motion {

// In place: values[i] += k_i * turn with integer k_i chosen so that
// |values[i] - values[i-1]| <= turn / 2. values[0] is kept as is.
// Throws std::invalid_argument if turn is not finite and > 0, or a value is not finite
// (the message names the index).
void unwrap_angles_in_place(std::span<double> values, double turn = 360.0);

std::vector<double> unwrap_angles(std::span<const double> values, double turn = 360.0);

}  // namespace mocap::motion
