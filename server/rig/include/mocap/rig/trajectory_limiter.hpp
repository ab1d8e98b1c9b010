#pragma once
// One axis of bounded-velocity, bounded-acceleration tracking inside fixed position limits.
//
// Invariant kept every step: the braking point p + v|v|/(2 a_max) lies inside [min, max], so
// the axis can always stop before a limit. Each step picks the fastest velocity towards the
// target that (a) changes by at most a_max·dt, (b) stays within ±v_max, and (c) still lets the
// axis stop at the target: v·dt + v²/(2a) <= |error|. Positions advance by v·dt, so
// |Δpos| <= v_max·dt and |Δv| <= a_max·dt hold for any sequence of dt.

namespace mocap::rig {

struct AxisLimits {
  double min_position = 0.0;
  double max_position = 0.0;
  double max_velocity = 0.0;
  double max_acceleration = 0.0;
};

struct AxisState {
  double position = 0.0;
  double velocity = 0.0;
};

class TrajectoryLimiter {
 public:
  explicit TrajectoryLimiter(AxisLimits limits);

  // Resets to rest at `position` (clamped into the limits).
  void reset(double position);
  // Advances one step of dt seconds towards `target` (clamped into the limits) with the given
  // fraction of the velocity/acceleration limits (soft start uses < 1). Returns the new state.
  AxisState step(double target, double dt, double speed_scale = 1.0);

  // Where the axis would come to rest braking at full deceleration from now.
  double stopping_position() const;
  const AxisState& state() const { return state_; }
  const AxisLimits& limits() const { return limits_; }

 private:
  AxisLimits limits_;
  AxisState state_;
};

}  // namespace mocap::rig
