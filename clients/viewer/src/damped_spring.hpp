#pragma once
// Closed-form critically damped spring: the exact solution of x'' = -w^2 (x - g) - 2 w x'
// over one step, so the result does not depend on the frame rate and never overshoots a
// target it starts moving towards from rest.

namespace mocap::viewer {

struct SpringState {
  double value = 0.0;
  double velocity = 0.0;
};

// Angular frequency w for a spring that closes half the distance to a fixed target in
// `half_life_s` (from rest): solves (1 + w t) e^{-w t} = 1/2.
double spring_frequency_for_half_life(double half_life_s);

// Advances `state` by `dt_s` seconds towards `target` with angular frequency `omega` (1/s).
// dt_s <= 0 leaves the state unchanged.
SpringState step_critically_damped(SpringState state, double target, double omega, double dt_s);

// Wraps an angle into (-pi, pi].
double wrap_angle(double radians);

}  // namespace mocap::viewer
