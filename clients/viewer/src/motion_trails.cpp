#include "motion_trails.hpp"

#include <cmath>
#include <utility>

namespace mocap::viewer {

TrailHistory::TrailHistory(double window_s, double rate_hz)
    : window_s_(window_s), rate_hz_(rate_hz) {}

std::vector<double> TrailHistory::missing_times(double now, double earliest) {
  std::vector<double> out;
  if (!enabled() || !std::isfinite(now)) return out;
  const double from = std::max(now - window_s_, earliest);
  const long first = static_cast<long>(std::ceil(from * rate_hz_ - 1e-9));
  const long last = static_cast<long>(std::floor(now * rate_hz_ + 1e-9));
  // A seek far away: nothing held is of use.
  samples_.erase(samples_.begin(), samples_.lower_bound(first));
  samples_.erase(samples_.upper_bound(last), samples_.end());
  for (long i = first; i <= last; ++i)
    if (!samples_.count(i)) out.push_back(static_cast<double>(i) / rate_hz_);
  return out;
}

void TrailHistory::add(double time, std::vector<glm::dvec3> points) {
  samples_[std::lround(time * rate_hz_)] = std::move(points);
}

std::vector<std::vector<glm::vec3>> TrailHistory::paths(
    const std::vector<glm::dvec3>& now_points) const {
  std::vector<std::vector<glm::vec3>> out(now_points.size());
  for (const auto& [index, points] : samples_)
    for (std::size_t p = 0; p < out.size() && p < points.size(); ++p)
      out[p].emplace_back(points[p]);
  for (std::size_t p = 0; p < out.size(); ++p) out[p].emplace_back(now_points[p]);
  return out;
}

}  // namespace mocap::viewer
