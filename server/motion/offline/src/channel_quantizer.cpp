#include "channel_quantizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "uniform_spline.hpp"

namespace mocap::motion::detail {

namespace {

// Shares of the channel tolerance given to the spline fit; the rest is left to quantization.
// Each is tried and the cheapest encoding kept (a tighter fit needs more points, fewer bits).
constexpr double kFitShares[] = {0.55, 0.75, 0.9};

struct Fit {
  std::size_t control_points = 0;
  std::vector<double> values;
  double max_error = 0.0;
};

class ChannelSearch {
 public:
  explicit ChannelSearch(std::span<const double> samples)
      : samples_(samples), limit_(std::max<std::size_t>(4, samples.size() + 2)) {}

  std::size_t limit() const noexcept { return limit_; }

  const Fit& fit(std::size_t n) {
    for (const Fit& fit : fits_)
      if (fit.control_points == n) return fit;
    Fit fit;
    fit.control_points = n;
    fit.values = fit_uniform_cubic(samples_, n);
    for (std::size_t f = 0; f < samples_.size(); ++f)
      fit.max_error =
          std::max(fit.max_error,
                   std::abs(uniform_cubic_at_frame(fit.values, samples_.size(), f) - samples_[f]));
    fits_.push_back(std::move(fit));
    return fits_.back();
  }

  // A small (not always the smallest: error is not monotone in n) count meeting `target`.
  std::size_t smallest(double target, std::size_t hint) {
    const auto ok = [&](std::size_t n) { return fit(n).max_error <= target; };
    std::size_t n = std::clamp<std::size_t>(hint, 4, limit_);
    std::size_t pass = 0;  // known to meet the target
    std::size_t fail = 0;  // known to miss it (0: none)
    if (ok(n)) {
      pass = n;
      while (pass > 4) {
        const std::size_t down = std::max<std::size_t>(4, pass * 7 / 10);
        if (!ok(down)) {
          fail = down;
          break;
        }
        pass = down;
      }
      if (fail == 0) return pass;
    } else {
      fail = n;
      while (true) {
        if (fail == limit_) return limit_;
        const std::size_t up = std::min(limit_, fail + fail * 4 / 10 + 1);
        if (ok(up)) {
          pass = up;
          break;
        }
        fail = up;
      }
    }
    while (pass - fail > std::max<std::size_t>(1, fail / 64)) {
      const std::size_t middle = fail + (pass - fail) / 2;
      (ok(middle) ? pass : fail) = middle;
    }
    return pass;
  }

 private:
  std::span<const double> samples_;
  std::size_t limit_;
  std::vector<Fit> fits_;
};

// Max error of the quantized spline, evaluated as QuantizedChannels does.
double quantized_error(std::span<const double> samples, const QuantizedChannel& q,
                       std::span<const std::uint32_t> codes) {
  const std::size_t frames = samples.size();
  const std::size_t n = q.control_points;
  const double minimum = q.minimum;
  const double step = q.bits == 0 ? 0.0 : static_cast<double>(q.step);
  double worst = 0.0;
  for (std::size_t f = 0; f < frames; ++f) {
    const UniformSpan span = uniform_span(
        static_cast<double>(f) * static_cast<double>(n - 3) / static_cast<double>(frames - 1), n);
    const double x = span.x;
    const double x2 = x * x;
    const double x3 = x2 * x;
    const double w = 1.0 - x;
    const std::uint32_t* c = codes.data() + span.first;
    const double blend = (w * w * w * c[0] + (3.0 * x3 - 6.0 * x2 + 4.0) * c[1] +
                          (-3.0 * x3 + 3.0 * x2 + 3.0 * x + 1.0) * c[2] + x3 * c[3]) *
                         (1.0 / 6.0);
    worst = std::max(worst, std::abs(minimum + step * blend - samples[f]));
  }
  return worst;
}

// Codes of `control` at `bits` over its own range; the float range is widened (never
// narrowed) by rounding so every control point stays inside it.
void quantize(std::span<const double> control, unsigned bits, ChannelEncoding& out) {
  const auto [low_it, high_it] = std::minmax_element(control.begin(), control.end());
  const double low = *low_it;
  const double high = *high_it;
  QuantizedChannel& q = out.descriptor;
  q.control_points = static_cast<std::uint32_t>(control.size());
  q.bits = static_cast<std::uint8_t>(bits);
  out.codes.assign(control.size(), 0);
  if (bits == 0) {
    q.minimum = static_cast<float>(0.5 * (low + high));
    q.step = 0.0f;
    return;
  }
  const double top = std::ldexp(1.0, static_cast<int>(bits)) - 1.0;
  float minimum = static_cast<float>(low);
  if (static_cast<double>(minimum) > low)
    minimum = std::nextafter(minimum, -std::numeric_limits<float>::infinity());
  float step = static_cast<float>((high - static_cast<double>(minimum)) / top);
  while (static_cast<double>(minimum) + static_cast<double>(step) * top < high)
    step = std::nextafter(step, std::numeric_limits<float>::infinity());
  q.minimum = minimum;
  q.step = step;
  const double inverse = step > 0.0f ? 1.0 / static_cast<double>(step) : 0.0;
  for (std::size_t i = 0; i < control.size(); ++i) {
    const double code = std::round((control[i] - static_cast<double>(minimum)) * inverse);
    out.codes[i] = static_cast<std::uint32_t>(std::clamp(code, 0.0, top));
  }
}

// Fewest bits for `fit` within `tolerance`; false when even kMaxBits misses it.
bool quantize_fewest_bits(std::span<const double> samples, const Fit& fit, double tolerance,
                          ChannelEncoding& out) {
  const auto [low, high] = std::minmax_element(fit.values.begin(), fit.values.end());
  const double range = *high - *low;
  const auto meets = [&](unsigned bits) {
    quantize(fit.values, bits, out);
    out.max_error = quantized_error(samples, out.descriptor, out.codes);
    return out.max_error <= tolerance;
  };
  if (meets(0)) return true;
  // Rounding errors of at most step / 2 each, step = range / (2^b - 1); start one below.
  const double room = std::max(tolerance - fit.max_error, 0.25 * tolerance);
  unsigned bits =
      static_cast<unsigned>(std::clamp(std::ceil(std::log2(range / (2.0 * room) + 1.0)) - 1.0, 1.0,
                                       static_cast<double>(QuantizedChannels::kMaxBits)));
  if (meets(bits)) {
    while (bits > 1 && meets(bits - 1)) --bits;
    if (out.descriptor.bits != bits) meets(bits);
    return true;
  }
  while (bits < QuantizedChannels::kMaxBits)
    if (meets(++bits)) return true;
  return false;
}

}  // namespace

ChannelEncoding encode_channel(std::span<const double> samples, double tolerance,
                               std::size_t hint) {
  ChannelSearch search(samples);
  if (hint == 0) hint = std::max<std::size_t>(4, samples.size() / 8);
  ChannelEncoding best;
  bool have_best = false;
  for (const double share : kFitShares) {
    const std::size_t n = search.smallest(share * tolerance, hint);
    ChannelEncoding candidate;
    if (!quantize_fewest_bits(samples, search.fit(n), tolerance, candidate)) continue;
    if (!have_best || candidate.cost_bits() < best.cost_bits()) {
      best = std::move(candidate);
      have_best = true;
    }
    if (best.descriptor.bits == 0) break;  // constant: nothing cheaper
  }
  if (!have_best) {  // the most the channel can get; the caller sees the error
    quantize(search.fit(search.limit()).values, QuantizedChannels::kMaxBits, best);
    best.max_error = quantized_error(samples, best.descriptor, best.codes);
    best.exhausted = true;
  }
  return best;
}

}  // namespace mocap::motion::detail
