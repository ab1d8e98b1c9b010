#include "loop_source.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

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

std::vector<int> loop_match_phase_frames(int cycle_frames) {
  std::vector<int> out;
  constexpr int kPhases = 6;
  for (int j = 0; j < kPhases; ++j) {
    const double at = cycle_frames * (1.0 / 3.0 + (1.0 / 3.0) * j / (kPhases - 1));
    const int frame = static_cast<int>(std::lround(at));
    if (out.empty() || out.back() != frame) out.push_back(frame);
  }
  return out;
}

LoopSourceEstimate estimate_loop_start_frame(
    const std::vector<std::vector<glm::dvec3>>& raw_frames, std::span<const int> phase_frames,
    const std::vector<std::vector<glm::dvec3>>& loop_points, int cycle_frames) {
  const int frame_count = static_cast<int>(raw_frames.size());
  const int last_start = frame_count - 1 - cycle_frames;
  if (last_start < 0 || phase_frames.empty() || loop_points.size() != phase_frames.size())
    throw std::invalid_argument("loop source: a cycle of " + std::to_string(cycle_frames) +
                                " frames does not fit in " + std::to_string(frame_count) +
                                " raw frames");
  LoopSourceEstimate best{0, std::numeric_limits<double>::infinity()};
  for (int start = 0; start <= last_start; ++start) {
    double sum = 0.0;
    std::size_t count = 0;
    for (std::size_t j = 0; j < phase_frames.size(); ++j) {
      const std::vector<glm::dvec3>& raw =
          raw_frames[static_cast<std::size_t>(start + phase_frames[j])];
      const std::vector<glm::dvec3>& loop = loop_points[j];
      for (std::size_t p = 0; p < raw.size() && p < loop.size(); ++p) {
        const glm::dvec3 d = raw[p] - loop[p];
        sum += glm::dot(d, d);
        ++count;
      }
    }
    const double rms = count ? std::sqrt(sum / static_cast<double>(count))
                             : std::numeric_limits<double>::infinity();
    if (rms < best.rms) best = {start, rms};
  }
  return best;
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
