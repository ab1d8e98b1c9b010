#include "loop_yaw.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include <glm/geometric.hpp>

namespace mocap::motion::detail {
namespace {

using Complex = std::complex<double>;

// Ground plane as w = z + i x: a yaw by theta about +Y multiplies by e^{i theta}.
Complex horizontal(const glm::dvec3& p) noexcept { return {p.z, p.x}; }

// Root travel over the pairs' span, in body sizes: at most this is in place (heading yaw) ...
constexpr double kInPlaceTravel = 0.75;
// ... at least this travels (path yaw). Shared clips: in place <= 0.5, travelling >= 2.4.
constexpr double kTravellingTravel = 1.5;

double smoothstep(double x) noexcept {
  const double u = std::clamp(x, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

}  // namespace

double body_size(std::span<const std::vector<glm::dvec3>> joints) noexcept {
  double sum = 0.0;
  std::size_t count = 0;
  for (const std::vector<glm::dvec3>& frame : joints)
    for (std::size_t j = 1; j < frame.size(); ++j, ++count)
      sum += glm::distance(frame[j], frame[0]);
  return count > 0 ? sum / static_cast<double>(count) : 0.0;
}

CycleYaw estimate_cycle_yaw(std::span<const glm::dvec3> roots, std::span<const double> heading,
                            double body_size, std::size_t start_frame,
                            std::size_t end_frame) noexcept {
  const std::size_t n = end_frame - start_frame;
  const std::size_t frames = roots.size();
  const std::size_t lo = start_frame > n / 2 ? start_frame - n / 2 : 0;
  const std::size_t hi = std::min(frames - 1 - n, start_frame + n / 2);
  const double pairs = static_cast<double>(hi - lo + 1);

  CycleYaw out;
  double heading_sum = 0.0;
  Complex mean_first(0.0, 0.0), mean_second(0.0, 0.0);
  for (std::size_t f = lo; f <= hi; ++f) {
    heading_sum += heading[f + n] - heading[f];
    mean_first += horizontal(roots[f]);
    mean_second += horizontal(roots[f + n]);
  }
  out.heading_yaw = heading_sum / pairs;
  mean_first /= pairs;
  mean_second /= pairs;
  // Sum of second * conj(first) over centred points: its argument is the least-squares turn.
  Complex correlation(0.0, 0.0);
  for (std::size_t f = lo; f <= hi; ++f)
    correlation +=
        (horizontal(roots[f + n]) - mean_second) * std::conj(horizontal(roots[f]) - mean_first);
  out.path_yaw = std::abs(correlation) > 0.0 ? std::arg(correlation) : 0.0;

  const double travel = std::min(std::abs(horizontal(roots[hi]) - horizontal(roots[lo])),
                                 std::abs(horizontal(roots[hi + n]) - horizontal(roots[lo + n])));
  out.path_weight =
      body_size > 0.0
          ? smoothstep((travel / body_size - kInPlaceTravel) / (kTravellingTravel - kInPlaceTravel))
          : 0.0;
  // Blend on the circle: the path yaw is taken as the turn nearest to the heading yaw.
  const double turn = 2.0 * std::numbers::pi;
  const double path = out.path_yaw + turn * std::round((out.heading_yaw - out.path_yaw) / turn);
  out.yaw = out.heading_yaw + out.path_weight * (path - out.heading_yaw);
  return out;
}

}  // namespace mocap::motion::detail
