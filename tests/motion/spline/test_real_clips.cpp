// Fitting real CMU clips from ../shared/data (skipped when absent).

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/angle_unwrap.hpp"
#include "mocap/motion/periodic_fit.hpp"
#include "mocap/motion/spline_refine.hpp"
#include "shared_data.hpp"
#include "spline_test_signals.hpp"

namespace mocap::motion {
namespace {

constexpr double kDt = 1.0 / 120.0;  // CMU clips are 120 fps

// Channel-major copy of an AMC clip; rotation channels (all but the root's 3 translations,
// which come first in CMU files) unwrapped.
std::vector<std::vector<double>> load_channels(const std::string& relative) {
  std::vector<double> values;
  std::size_t per_frame = 0;
  if (!test::read_amc_numbers(test::shared_mocap(relative).string(), values, per_frame) ||
      per_frame == 0)
    return {};
  const std::size_t frames = values.size() / per_frame;
  std::vector<std::vector<double>> channels(per_frame, std::vector<double>(frames));
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t c = 0; c < per_frame; ++c) channels[c][f] = values[f * per_frame + c];
  for (std::size_t c = 3; c < per_frame; ++c) unwrap_angles_in_place(channels[c]);
  return channels;
}

TEST(RealClips, LongDanceFitsToToleranceWithFewControlPoints) {
  MOCAP_REQUIRE_SHARED_DATA();
  const auto channels = load_channels("gsimchoni_mocap/lambada.amc");
  ASSERT_EQ(channels.size(), 62u);
  ASSERT_EQ(channels[0].size(), 2180u);
  ChannelGrid grid{0.0, kDt, {}};
  for (const auto& channel : channels) grid.channels.emplace_back(channel);
  // 0.1 degree, 0.02 length units (~1 mm) for the root translation.
  std::vector<double> tolerances(62, 0.1);
  std::fill_n(tolerances.begin(), 3, 0.02);
  const RefineResult result = fit_to_tolerances(grid, tolerances);
  ASSERT_TRUE(result.satisfied());
  for (std::size_t c = 0; c < 62; ++c) {
    EXPECT_LE(max_abs_error(result.splines[c], grid.channel(c)), tolerances[c]) << c;
    EXPECT_FALSE(result.interpolated[c]) << c;
  }
  const double ratio = static_cast<double>(result.total_control_points()) / (62.0 * 2180.0);
  RecordProperty("control_point_ratio", std::to_string(ratio));
  EXPECT_LT(ratio, 0.6);  // measured 0.48 (CMU data carries ~0.1 degree noise)
}

TEST(RealClips, RunCycleFitsSeamlessly) {
  MOCAP_REQUIRE_SHARED_DATA();
  const auto channels = load_channels("cmu_09/run_cyclic.amc");
  ASSERT_FALSE(channels.empty());
  const std::size_t frames = channels[0].size();
  ASSERT_GT(frames, 20u);
  const double period = kDt * static_cast<double>(frames - 1);  // last frame = first pose
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const bool travels = c < 3;  // root translation drifts; everything else should close
    const std::vector<double> values = travels ? channels[c] : spread_seam_mismatch(channels[c]);
    const UniformSamples samples{0.0, kDt, values};
    const double tolerance = travels ? 0.05 : 0.2;
    const PeriodicToleranceFit fit = fit_periodic_to_tolerance(samples, period, tolerance, travels);
    EXPECT_LE(fit.max_error, tolerance) << "channel " << c;
    const SplineSample start = fit.spline.evaluate(0.0);
    const SplineSample end = fit.spline.evaluate(period);
    EXPECT_NEAR(end.value - fit.spline.drift_per_period(), start.value, 1e-9) << c;
    EXPECT_NEAR(end.first, start.first, 1e-9 * (1.0 + std::abs(start.first))) << c;
    EXPECT_NEAR(end.second, start.second, 1e-9 * (1.0 + std::abs(start.second))) << c;
  }
}

}  // namespace
}  // namespace mocap::motion
