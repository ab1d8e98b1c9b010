#pragma once
// sin and cos of one angle without libm calls, for the fitted-clip evaluator (one per Euler
// angle per pose). x = a + d with a on a 256-step table of the turn and |d| <= pi / 256, then
// short polynomials for sin d and cos d and the angle-sum formulas: absolute error ~1e-16
// for |x| < 2e4 (beyond that, or NaN, the libm functions).

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace mocap::motion::detail {

struct SinCos {
  double sin = 0.0;
  double cos = 1.0;
};

inline constexpr int kSinCosTableSteps = 256;

// {sin, cos} of i * 2 pi / 256.
inline const std::array<SinCos, kSinCosTableSteps> kSinCosTable = [] {
  std::array<SinCos, kSinCosTableSteps> table{};
  for (int i = 0; i < kSinCosTableSteps; ++i) {
    const double a = 2.0 * std::numbers::pi * i / kSinCosTableSteps;
    table[static_cast<std::size_t>(i)] = {std::sin(a), std::cos(a)};
  }
  return table;
}();

inline SinCos fast_sincos(double x) noexcept {
  if (!(std::abs(x) < 2e4)) return {std::sin(x), std::cos(x)};
  constexpr double kStepsPerRadian = kSinCosTableSteps / (2.0 * std::numbers::pi);
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
  // 2 pi / 256 split so that k * kStepHi is exact for |k| < 2^20.
  constexpr double kStep = 2.0 * std::numbers::pi / kSinCosTableSteps;
  constexpr double kStepHi = 0.024543692605220713;  // 33 significant bits
  constexpr double kStepLo = kStep - kStepHi;
  const double k = (x * kStepsPerRadian + kRound) - kRound;
  const double d = (x - k * kStepHi) - k * kStepLo;
  const double z = d * d;
  const double sin_d = d + d * z * (-1.0 / 6 + z * (1.0 / 120));
  const double cos_d = 1.0 + z * (-0.5 + z * (1.0 / 24 - z * (1.0 / 720)));
  const SinCos& a = kSinCosTable[static_cast<std::size_t>(static_cast<std::int64_t>(k) &
                                                          (kSinCosTableSteps - 1))];
  return {a.sin * cos_d + a.cos * sin_d, a.cos * cos_d - a.sin * sin_d};
}

}  // namespace mocap::motion::detail
