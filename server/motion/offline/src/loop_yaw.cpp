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

namespace {

// The least-squares turn carrying the root's horizontal path over frames first..first+count-1
// onto the same count of frames `shift` later, and the root's travel over either span.
struct PathTurn {
  double turn = 0.0;
  double travel = 0.0;
};

PathTurn path_turn(std::span<const glm::dvec3> roots, std::size_t first, std::size_t count,
                   std::size_t shift) noexcept {
  Complex mean_first(0.0, 0.0), mean_second(0.0, 0.0);
  for (std::size_t f = first; f < first + count; ++f) {
    mean_first += horizontal(roots[f]);
    mean_second += horizontal(roots[f + shift]);
  }
  mean_first /= static_cast<double>(count);
  mean_second /= static_cast<double>(count);
  // Sum of second * conj(first) over centred points: its argument is the least-squares turn.
  Complex correlation(0.0, 0.0);
  for (std::size_t f = first; f < first + count; ++f)
    correlation +=
        (horizontal(roots[f + shift]) - mean_second) * std::conj(horizontal(roots[f]) - mean_first);
  const std::size_t last = first + count - 1;
  PathTurn out;
  out.turn = std::abs(correlation) > 0.0 ? std::arg(correlation) : 0.0;
  out.travel =
      std::min(std::abs(horizontal(roots[last]) - horizontal(roots[first])),
               std::abs(horizontal(roots[last + shift]) - horizontal(roots[first + shift])));
  return out;
}

}  // namespace

CycleYaw estimate_cycle_yaw(std::span<const glm::dvec3> roots, std::span<const double> heading,
                            double body_size, std::size_t start_frame,
                            std::size_t end_frame) noexcept {
  const std::size_t n = end_frame - start_frame;
  const std::size_t frames = roots.size();
  const std::size_t lo = start_frame > n / 2 ? start_frame - n / 2 : 0;
  const std::size_t hi = std::min(frames - 1 - n, start_frame + n / 2);
  const std::size_t pairs = hi - lo + 1;

  CycleYaw out;
  double heading_sum = 0.0;
  for (std::size_t f = lo; f <= hi; ++f) heading_sum += heading[f + n] - heading[f];
  out.heading_yaw = heading_sum / static_cast<double>(pairs);

  PathTurn path;
  if (pairs >= std::max<std::size_t>(n / 4, 2) || n < 4) {
    path = path_turn(roots, lo, pairs, n);
  } else {
    // The window is (nearly) the whole clip: no recording a cycle on to compare with. The
    // first half cycle carried onto the second turns by half the cycle's turn on a path of
    // constant curvature; a stride's sway, mirrored between the halves, cancels.
    const std::size_t half = n / 2;
    path = path_turn(roots, start_frame, half + 1, half);
    path.turn *= static_cast<double>(n) / static_cast<double>(half);
    path.travel *= 2.0;
  }
  out.path_yaw = path.turn;
  out.path_weight = body_size > 0.0 ? smoothstep((path.travel / body_size - kInPlaceTravel) /
                                                 (kTravellingTravel - kInPlaceTravel))
                                    : 0.0;
  // Blend on the circle: the path yaw is taken as the turn nearest to the heading yaw.
  const double turn = 2.0 * std::numbers::pi;
  const double nearest = out.path_yaw + turn * std::round((out.heading_yaw - out.path_yaw) / turn);
  out.yaw = out.heading_yaw + out.path_weight * (nearest - out.heading_yaw);
  return out;
}

}  // namespace mocap::motion::detail
