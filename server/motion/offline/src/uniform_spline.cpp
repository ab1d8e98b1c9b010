#include "uniform_spline.hpp"

#include <stdexcept>
#include <string>

#include "spline_normal_equations.hpp"

namespace mocap::motion::detail {

namespace {

// Position of frame f in span units: f * (n - 3) / (frames - 1).
double frame_u(std::size_t frame, std::size_t frames, std::size_t control_points) noexcept {
  return static_cast<double>(frame) * static_cast<double>(control_points - 3) /
         static_cast<double>(frames - 1);
}

}  // namespace

std::vector<double> fit_uniform_cubic(std::span<const double> samples, std::size_t control_points,
                                      double smoothing) {
  const std::size_t frames = samples.size();
  if (frames < 2 || control_points < 4)
    throw std::invalid_argument("fit_uniform_cubic: needs >= 2 samples and >= 4 control points (" +
                                std::to_string(frames) + ", " + std::to_string(control_points) +
                                ")");
  SplineNormalEquations equations(control_points, /*cyclic=*/false);
  double basis[4];
  for (std::size_t f = 0; f < frames; ++f) {
    const UniformSpan span = uniform_span(frame_u(f, frames, control_points), control_points);
    uniform_cubic_basis(span.x, basis);
    equations.add_sample(span.first, basis, samples[f]);
  }
  const double lambda = smoothing * equations.mean_control_diagonal();
  if (frames >= 4) {
    static constexpr double kFourth[5] = {1.0, -4.0, 6.0, -4.0, 1.0};
    for (std::size_t i = 0; i + 4 < control_points; ++i)
      equations.add_penalty_row(i, kFourth, lambda);
  } else {  // 2 or 3 samples cannot pin a cubic; keep the line (or nearly the parabola)
    static constexpr double kSecond[3] = {1.0, -2.0, 1.0};
    for (std::size_t i = 0; i + 2 < control_points; ++i)
      equations.add_penalty_row(i, kSecond,
                                std::max(smoothing, 1e-8) * equations.mean_control_diagonal());
  }
  return equations.solve();
}

double uniform_cubic_at_frame(std::span<const double> control_points, std::size_t frames,
                              std::size_t frame) noexcept {
  const std::size_t n = control_points.size();
  const UniformSpan span = uniform_span(frame_u(frame, frames, n), n);
  double basis[4];
  uniform_cubic_basis(span.x, basis);
  const double* c = control_points.data() + span.first;
  return basis[0] * c[0] + basis[1] * c[1] + basis[2] * c[2] + basis[3] * c[3];
}

}  // namespace mocap::motion::detail
