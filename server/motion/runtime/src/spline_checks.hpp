#pragma once
// Argument checks shared by the spline sources: each throws std::invalid_argument whose
// message names the parameter and, for arrays, the index.

#include <cmath>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>

namespace mocap::motion::spline_checks {

inline void require_finite(double value, const std::string& name) {
  if (!std::isfinite(value))
    throw std::invalid_argument(name + " must be finite (got " + std::to_string(value) + ")");
}

inline void require_positive(double value, const std::string& name) {
  if (!(std::isfinite(value) && value > 0.0))
    throw std::invalid_argument(name + " must be finite and > 0 (got " + std::to_string(value) +
                                ")");
}

inline void require_all_finite(std::span<const double> values, const std::string& name) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw std::invalid_argument(name + "[" + std::to_string(i) + "] must be finite (got " +
                                  std::to_string(values[i]) + ")");
}

}  // namespace mocap::motion::spline_checks
