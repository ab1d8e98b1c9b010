#pragma once
// Checking samplers' time derivatives (rates) against finite differences of their values:
// shared by the raw (fk), fitted (fitclip) and loop rate tests.

#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "mocap/motion/pose.hpp"
#include "mocap/motion/skeleton.hpp"

namespace mocap::motion::test {

// The 8 numbers of a local pose, and of its rate.
inline std::array<double, 8> flat(const LocalPose& p) {
  return {p.rotation.x,    p.rotation.y,    p.rotation.z,    p.rotation.w,
          p.translation.x, p.translation.y, p.translation.z, p.added_length};
}
inline std::array<double, 8> flat(const LocalPoseRate& p) {
  return {p.rotation.x,    p.rotation.y,    p.rotation.z,    p.rotation.w,
          p.translation.x, p.translation.y, p.translation.z, p.added_length};
}

// Sixth-order central difference of f (returning an indexable container) at t with step h.
template <typename F>
auto central_difference(const F& f, double t, double h) {
  const auto a = f(t - 3 * h), b = f(t - 2 * h), c = f(t - h), d = f(t + h), e = f(t + 2 * h),
             g = f(t + 3 * h);
  auto out = a;
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = (-a[i] + 9 * b[i] - 45 * c[i] + 45 * d[i] - 9 * e[i] + g[i]) / (60 * h);
  return out;
}

// At each of `times`, a sampler's local rates are the central differences (step `h`) of its
// values, and asking for rates changes no value. `sample(t, local, rates)` runs the sampler's
// job at t, without rates when `rates` is empty.
template <typename Sample>
void expect_local_rates_follow_the_chain_rule(const Skeleton& skeleton,
                                              std::span<const double> times, double h,
                                              const Sample& sample) {
  const std::size_t bones = skeleton.bone_count();
  std::vector<LocalPose> values(bones), plain(bones);
  std::vector<LocalPoseRate> rates(bones);
  for (const double t : times) {
    ASSERT_TRUE(sample(t, std::span(values), std::span(rates)));
    ASSERT_TRUE(sample(t, std::span(plain), std::span<LocalPoseRate>{}));
    for (std::size_t b = 0; b < bones; ++b) {
      EXPECT_EQ(values[b].rotation, plain[b].rotation) << b;
      EXPECT_EQ(values[b].translation, plain[b].translation) << b;
      const auto pose = [&](double at) {
        std::vector<LocalPose> local(bones);
        EXPECT_TRUE(sample(at, std::span(local), std::span<LocalPoseRate>{}));
        return flat(local[b]);
      };
      const auto expected = central_difference(pose, t, h);
      const auto got = flat(rates[b]);
      for (std::size_t k = 0; k < got.size(); ++k)
        EXPECT_NEAR(got[k], expected[k], 1e-6 * (1.0 + std::abs(expected[k])))
            << "t " << t << " bone " << skeleton.bone_name(b) << " component " << k;
    }
  }
}

}  // namespace mocap::motion::test
