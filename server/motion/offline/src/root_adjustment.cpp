#include "root_adjustment.hpp"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace mocap::motion::detail {

namespace {

// Offset nearest to `offset` (by alternating projections) inside every ball of one frame; for
// balls without a common point it settles between them.
glm::dvec3 project(const std::vector<ReachBall>& balls, glm::dvec3 offset) {
  for (int pass = 0; pass < 32; ++pass) {
    bool moved = false;
    for (const ReachBall& ball : balls) {
      const glm::dvec3 v = ball.hip + offset - ball.ankle;
      const double d = glm::length(v);
      if (d > ball.reach && d > 0.0) {
        offset -= v * (1.0 - ball.reach / d);
        moved = true;
      }
    }
    if (!moved) break;
  }
  return offset;
}

double shortfall(const std::vector<ReachBall>& balls, const glm::dvec3& offset) {
  double worst = 0.0;
  for (const ReachBall& ball : balls)
    worst = std::max(worst, glm::length(ball.hip + offset - ball.ankle) - ball.reach);
  return worst;
}

}  // namespace

RootAdjustment adjust_root(const std::vector<std::vector<ReachBall>>& balls,
                           const RootAdjustmentOptions& options) {
  const std::size_t n = balls.size();
  RootAdjustment out;
  out.offsets.assign(n, glm::dvec3(0.0));
  const double sigma = std::max(options.window_frames, 1e-3);
  const auto half = static_cast<std::ptrdiff_t>(std::ceil(3.0 * sigma));
  std::vector<double> kernel(static_cast<std::size_t>(2 * half + 1));
  for (std::ptrdiff_t k = -half; k <= half; ++k)
    kernel[static_cast<std::size_t>(k + half)] =
        std::exp(-0.5 * static_cast<double>(k * k) / (sigma * sigma));
  std::vector<glm::dvec3> need(n);
  for (out.iterations = 0; out.iterations < options.max_iterations; ++out.iterations) {
    double worst = 0.0;
    for (std::size_t f = 0; f < n; ++f) {
      need[f] =
          balls[f].empty() ? glm::dvec3(0.0) : project(balls[f], out.offsets[f]) - out.offsets[f];
      worst = std::max(worst, glm::length(need[f]));
    }
    if (worst <= options.tolerance) break;
    // Normalised window: a lone frame's need is spread, so it takes a few rounds to be met.
    std::vector<glm::dvec3> spread(n, glm::dvec3(0.0));
    for (std::size_t f = 0; f < n; ++f) {
      glm::dvec3 sum(0.0);
      double weight = 0.0;
      for (std::ptrdiff_t k = -half; k <= half; ++k) {
        const auto g = static_cast<std::ptrdiff_t>(f) + k;
        if (g < 0 || g >= static_cast<std::ptrdiff_t>(n)) continue;
        const double w = kernel[static_cast<std::size_t>(k + half)];
        sum += w * need[static_cast<std::size_t>(g)];
        weight += w;
      }
      spread[f] = sum / weight;
    }
    for (std::size_t f = 0; f < n; ++f) {
      out.offsets[f] += spread[f];
      const double length = glm::length(out.offsets[f]);
      if (length > options.max_shift) out.offsets[f] *= options.max_shift / length;
    }
  }
  for (std::size_t f = 0; f < n; ++f)
    if (!balls[f].empty())
      out.max_violation = std::max(out.max_violation, shortfall(balls[f], out.offsets[f]));
  return out;
}

}  // namespace mocap::motion::detail
