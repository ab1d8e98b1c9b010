#pragma once
// Deterministic signals for the spline tests: polynomials, mocap-like sums of sinusoids with
// noise, and a minimal frame-major reader of AMC channel values (the real parser lives in
// mocap::motion, which these tests deliberately do not depend on).

#include <cmath>
#include <cstddef>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace mocap::test {

inline std::vector<double> sample(std::size_t count, double t0, double dt, auto&& function) {
  std::vector<double> values(count);
  for (std::size_t i = 0; i < count; ++i) values[i] = function(t0 + dt * static_cast<double>(i));
  return values;
}

// Sum of a few sinusoids at gait-like frequencies plus uniform noise in [-noise, noise].
inline std::vector<double> mocap_like_channel(std::size_t count, double dt, unsigned seed,
                                              double noise) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> amplitude(2.0, 30.0);
  std::uniform_real_distribution<double> frequency(0.2, 1.5);  // Hz; harmonics up to 6 Hz
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  std::uniform_real_distribution<double> jitter(-noise, noise);
  double a[4];
  double f[4];
  double p[4];
  for (int k = 0; k < 4; ++k) {
    a[k] = amplitude(rng) / ((1.0 + k) * (1.0 + k));
    f[k] = frequency(rng) * (1.0 + k);
    p[k] = phase(rng);
  }
  std::vector<double> values(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double t = dt * static_cast<double>(i);
    double v = 0.0;
    for (int k = 0; k < 4; ++k) v += a[k] * std::sin(2.0 * std::numbers::pi * f[k] * t + p[k]);
    values[i] = v + (noise > 0.0 ? jitter(rng) : 0.0);
  }
  return values;
}

// All numbers of an AMC file, frame-major, in file order (bone names and keywords skipped).
// Returns false when the file cannot be read or frames differ in length.
inline bool read_amc_numbers(const std::string& path, std::vector<double>& values,
                             std::size_t& channels_per_frame) {
  std::ifstream in(path);
  if (!in) return false;
  values.clear();
  channels_per_frame = 0;
  std::size_t in_frame = 0;
  std::size_t frames = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#' || line[0] == ':') continue;
    std::istringstream words(line);
    std::string first;
    words >> first;
    if (first.find_first_not_of("0123456789") == std::string::npos) {  // frame label
      if (frames > 0 && channels_per_frame == 0) channels_per_frame = in_frame;
      if (frames > 0 && in_frame != channels_per_frame) return false;
      ++frames;
      in_frame = 0;
      continue;
    }
    for (std::string word; words >> word;) {
      values.push_back(std::stod(word));
      ++in_frame;
    }
  }
  if (frames > 1 && in_frame != channels_per_frame) return false;
  if (frames == 1) channels_per_frame = in_frame;
  return frames > 0;
}

}  // namespace mocap::test
