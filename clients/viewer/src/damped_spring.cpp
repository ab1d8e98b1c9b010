#include "damped_spring.hpp"

#include <cmath>
#include <numbers>

namespace mocap::viewer {

double spring_frequency_for_half_life(double half_life_s) {
  // (1 + u) e^{-u} = 1/2 has the single positive root u ~= 1.678346990016661.
  constexpr double kHalfLifeRoot = 1.678346990016661;
  return kHalfLifeRoot / half_life_s;
}

SpringState step_critically_damped(SpringState state, double target, double omega, double dt_s) {
  if (!(dt_s > 0.0)) return state;
  // x(t) = g + (c1 + c2 t) e^{-w t} with c1 = x0 - g, c2 = v0 + w c1.
  const double c1 = state.value - target;
  const double c2 = state.velocity + omega * c1;
  const double decay = std::exp(-omega * dt_s);
  return {target + (c1 + c2 * dt_s) * decay, (state.velocity - omega * c2 * dt_s) * decay};
}

double wrap_angle(double radians) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(radians + std::numbers::pi, kTwoPi);
  if (wrapped <= 0.0) wrapped += kTwoPi;
  return wrapped - std::numbers::pi;
}

}  // namespace mocap::viewer
