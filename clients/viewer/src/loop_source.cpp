#include "loop_source.hpp"

#include <cmath>

#include <glm/gtc/quaternion.hpp>

namespace mocap::viewer {

LoopPhase loop_phase(double time_s, double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(time_s)) return {0, 0.0};
  const double cycle = std::floor(time_s / period_s);
  double phase = time_s - cycle * period_s;
  if (phase < 0.0) phase = 0.0;
  if (phase >= period_s) phase = 0.0;
  return {static_cast<long>(cycle), phase};
}

std::optional<double> loop_source_time(const LoopSourceWindow& window, double fps, double phase_s) {
  if (!(fps > 0.0) || window.last_frame <= window.first_frame) return std::nullopt;
  const double recorded_s = (window.last_frame - window.first_frame) / fps;
  // A recorded window's phases all come from it (its last frame is the next cycle's first);
  // half a frame of slack absorbs the rounding of the period.
  if (window.transition_s > 0.0 && phase_s > recorded_s + 0.5 / fps) return std::nullopt;
  return window.first_frame / fps + phase_s;
}

std::optional<int> loop_source_frame(const LoopSourceWindow& window, double fps, double phase_s) {
  const std::optional<double> time = loop_source_time(window, fps, phase_s);
  if (!time) return std::nullopt;
  return static_cast<int>(std::lround(*time * fps));
}

PoseFrame move_onto_cycle(const PoseFrame& raw, const glm::dvec3& loop_origin,
                          const glm::dvec3& cycle_origin, long cycle, double yaw_per_cycle_rad) {
  const glm::dquat turn =
      glm::angleAxis(static_cast<double>(cycle) * yaw_per_cycle_rad, glm::dvec3(0.0, 1.0, 0.0));
  const auto move = [&](const glm::dvec3& x) { return cycle_origin + turn * (x - loop_origin); };
  PoseFrame out = raw;
  for (glm::dvec3& origin : out.origins) origin = move(origin);
  for (glm::dvec3& tip : out.tips) tip = move(tip);
  for (glm::dquat& rotation : out.rotations) rotation = turn * rotation;
  return out;
}

}  // namespace mocap::viewer
