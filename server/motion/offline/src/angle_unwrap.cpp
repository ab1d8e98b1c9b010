#include "mocap/motion/angle_unwrap.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "spline_checks.hpp"

namespace mocap::motion {

void unwrap_angles_in_place(std::span<double> values, double turn) {
  spline_checks::require_positive(turn, "turn");
  spline_checks::require_all_finite(values, "values");
  for (std::size_t i = 1; i < values.size(); ++i) {
    // Whole turns only, computed from the already unwrapped neighbour, so no rounding error
    // accumulates along the sequence.
    const double turns = std::round((values[i - 1] - values[i]) / turn);
    values[i] += turns * turn;
  }
}

std::vector<double> unwrap_angles(std::span<const double> values, double turn) {
  std::vector<double> out(values.begin(), values.end());
  unwrap_angles_in_place(out, turn);
  return out;
}

}  // namespace mocap::motion
