#include "mocap/motion/loop_seam.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mocap::motion {

double seam_blend_beta(double k, SeamBlendSpan span) noexcept {
  if (span.width() == 0) return k < 0.0 ? 0.0 : 1.0;
  const double u = std::clamp(
      (k + static_cast<double>(span.before)) / static_cast<double>(span.width()), 0.0, 1.0);
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

long seam_blend_offset(std::size_t i, std::size_t n, SeamBlendSpan span) noexcept {
  if (i <= span.after) return static_cast<long>(i);
  if (i + span.before >= n) return static_cast<long>(i) - static_cast<long>(n);
  return 0;
}

double seam_blend_deviation_weight(std::size_t i, std::size_t n, SeamBlendSpan span) noexcept {
  if (span.width() == 0) return 0.0;
  const double k = static_cast<double>(seam_blend_offset(i, n, span));
  if (i <= span.after) return 1.0 - seam_blend_beta(k, span);
  if (i + span.before >= n) return seam_blend_beta(k, span);
  return 0.0;
}

std::vector<double> crossfade_seam(std::span<const double> extended, std::size_t n,
                                   SeamBlendSpan span) {
  if (n < 2) throw std::invalid_argument("crossfade_seam: the cycle needs n >= 2 steps");
  if (span.width() > n)
    throw std::invalid_argument("crossfade_seam: the blend (" + std::to_string(span.before) +
                                " + " + std::to_string(span.after) +
                                " samples) is longer than the cycle (" + std::to_string(n) + ")");
  if (extended.size() != n + 1 + span.width())
    throw std::invalid_argument("crossfade_seam: expected " + std::to_string(n + 1 + span.width()) +
                                " samples, got " + std::to_string(extended.size()));
  for (std::size_t i = 0; i < extended.size(); ++i)
    if (!std::isfinite(extended[i]))
      throw std::invalid_argument("crossfade_seam: sample " + std::to_string(i) + " is not finite");
  // q(k) = frame A + k.
  const auto q = [&](long k) {
    return extended[static_cast<std::size_t>(k + static_cast<long>(span.before))];
  };
  const long cycle = static_cast<long>(n);
  std::vector<double> out(n + 1);
  for (std::size_t i = 0; i <= n; ++i) out[i] = q(static_cast<long>(i));
  const auto blended = [&](long k) {
    const double beta = seam_blend_beta(static_cast<double>(k), span);
    return (1.0 - beta) * q(cycle + k) + beta * q(k);
  };
  for (long k = 0; k <= static_cast<long>(span.after); ++k)
    out[static_cast<std::size_t>(k)] = blended(k);
  for (long k = -static_cast<long>(span.before); k <= 0; ++k)
    out[static_cast<std::size_t>(cycle + k)] = blended(k);
  out[n] = out[0];  // exactly closed, not just to rounding
  return out;
}

SeamBlendSpan choose_seam_blend(std::size_t start_frame, std::size_t end_frame, std::size_t frames,
                                std::size_t wanted) noexcept {
  if (end_frame <= start_frame || end_frame >= frames) return {};
  const std::size_t n = end_frame - start_frame;
  const std::size_t total = std::min(2 * wanted, 2 * n / 3);
  const std::size_t room_before = start_frame;            // frames before A (so before B too)
  const std::size_t room_after = frames - 1 - end_frame;  // frames after B (so after A too)
  SeamBlendSpan span;
  span.before = std::min(room_before, total / 2);
  span.after = std::min(room_after, total - span.before);
  span.before = std::min(room_before, total - span.after);
  return span;
}

}  // namespace mocap::motion
