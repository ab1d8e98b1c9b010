#pragma once
// Clamped cubic B-spline: the compact, immutable runtime form of one fitted channel.
//
// n control points, knot vector of n + 4 knots [t0 x4, interior..., t1 x4] (open/clamped), so
// the curve starts at the first control point at t0 and ends at the last one at t1 exactly.
// Interior knots are simple (strictly increasing), so the curve is C2 everywhere inside.
// Evaluation allocates nothing: O(1) span lookup when the knots are uniform, binary search
// (O(log n)) otherwise. See docs/splines.md for the equations.

#include <cstddef>
#include <span>
#include <vector>

namespace mocap::motion {

// Value and first/second time derivatives of a curve at one time.
struct SplineSample {
  double value = 0.0;
  double first = 0.0;   // d value / dt
  double second = 0.0;  // d^2 value / dt^2
};

class CubicBSpline {
 public:
  static constexpr int kDegree = 3;
  static constexpr std::size_t kMinControlPoints = 4;  // one Bezier segment

  // Uniform interior knots: n - 3 equal spans over [t0, t1].
  // Throws std::invalid_argument naming the bad parameter (t0/t1 order or finiteness,
  // control point count < 4, non-finite control points).
  static CubicBSpline uniform(double t0, double t1, std::vector<double> control_points);

  // Clamped knots t0 x4, `interior_knots` (strictly increasing, strictly inside (t0, t1)),
  // t1 x4; needs interior_knots.size() + 4 control points. Uniformly spaced interior knots are
  // detected and get the O(1) lookup.
  static CubicBSpline with_interior_knots(double t0, double t1,
                                          std::span<const double> interior_knots,
                                          std::vector<double> control_points);

  // Clamped to [t0, t1]: outside the domain the curve holds its end value (derivatives 0).
  // A NaN time gives NaN in every field.
  SplineSample evaluate(double t) const noexcept;
  double value(double t) const noexcept;

  double t0() const noexcept { return knots_.front(); }
  double t1() const noexcept { return knots_.back(); }
  bool has_uniform_knots() const noexcept { return uniform_; }
  std::size_t control_point_count() const noexcept { return control_.size(); }
  std::span<const double> control_points() const noexcept { return control_; }
  // Full clamped knot vector (control_point_count() + 4 entries).
  std::span<const double> knots() const noexcept { return knots_; }
  std::span<const double> interior_knots() const noexcept {
    return std::span<const double>(knots_).subspan(4, control_.size() - 4);
  }

  // Index s of the knot span [knots[s], knots[s+1]) holding t (t clamped into the domain);
  // the four control points s-3..s are the ones that influence t. Exposed for fitting.
  std::size_t span_index(double t) const noexcept;

  // The four non-zero basis function values N_{s-3..s,3}(t) for span s = span_index(t).
  // Requires t inside [t0, t1]; this is what least-squares fitting needs per sample.
  static void basis_values(std::span<const double> knots, std::size_t span, double t,
                           double (&out)[4]) noexcept;

 private:
  CubicBSpline(std::vector<double> knots, std::vector<double> control, bool uniform);

  std::vector<double> knots_;
  std::vector<double> control_;
  bool uniform_ = false;
  double inverse_span_width_ = 0.0;  // uniform only: (n - 3) / (t1 - t0)
};

}  // namespace mocap::motion
