#pragma once
// Normal equations of a cubic B-spline least-squares fit (private to mocap_motion).
//
// Every sample row touches 4 consecutive control points (mod n for periodic splines) and every
// penalty row 5, so the matrix is banded with half-width 4 (cyclic for periodic ones). Optional
// extra unknowns (the drift rate) add dense rows/columns. Accumulated in a compact band, solved
// with Eigen's sparse LDL^T (natural ordering for plain bands, AMD for cyclic ones).

#include <cstddef>
#include <span>
#include <vector>

namespace mocap::motion {

class SplineNormalEquations {
 public:
  SplineNormalEquations(std::size_t control_points, bool cyclic, std::size_t extra_unknowns = 0);

  // One sample: basis[k] multiplies control point (first + k) (mod n when cyclic);
  // extra[e] multiplies extra unknown e; y is the sample value.
  void add_sample(std::size_t first, const double (&basis)[4], double y,
                  std::span<const double> extra = {});

  // lambda * (sum_k weights[k] c_{first + k})^2, up to 5 weights (indices mod n when cyclic).
  void add_penalty_row(std::size_t first, std::span<const double> weights, double lambda);

  // trace of the control point block / n: the scale the smoothing weight is relative to.
  double mean_control_diagonal() const;

  // Control points followed by the extra unknowns. Throws std::runtime_error when the system
  // is singular (e.g. no smoothing and too few samples).
  std::vector<double> solve() const;

 private:
  void add_pair(std::size_t row, std::size_t offset, double value);

  std::size_t n_;
  bool cyclic_;
  std::size_t extra_;
  static constexpr std::size_t kBand = 5;  // diagonal + 4 super-diagonals
  std::vector<double> band_;               // band_[i * kBand + k]: element (i, (i + k) mod n)
  std::vector<double> extra_cross_;        // extra_cross_[e * n + j]: element (n + e, j)
  std::vector<double> extra_block_;        // extra_block_[e * extra + f]: element (n + e, n + f)
  std::vector<double> rhs_;
};

}  // namespace mocap::motion
