#include "spline_normal_equations.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace mocap::motion {

SplineNormalEquations::SplineNormalEquations(std::size_t control_points, bool cyclic,
                                             std::size_t extra_unknowns)
    : n_(control_points),
      cyclic_(cyclic),
      extra_(extra_unknowns),
      band_(control_points * kBand, 0.0),
      extra_cross_(extra_unknowns * control_points, 0.0),
      extra_block_(extra_unknowns * extra_unknowns, 0.0),
      rhs_(control_points + extra_unknowns, 0.0) {}

void SplineNormalEquations::add_pair(std::size_t row, std::size_t offset, double value) {
  band_[(row % n_) * kBand + offset] += value;
}

void SplineNormalEquations::add_sample(std::size_t first, const double (&basis)[4], double y,
                                       std::span<const double> extra) {
  for (std::size_t a = 0; a < 4; ++a) {
    const std::size_t row = first + a;
    for (std::size_t b = a; b < 4; ++b) add_pair(row, b - a, basis[a] * basis[b]);
    rhs_[row % n_] += basis[a] * y;
  }
  for (std::size_t e = 0; e < extra_; ++e) {
    for (std::size_t a = 0; a < 4; ++a)
      extra_cross_[e * n_ + (first + a) % n_] += extra[e] * basis[a];
    for (std::size_t f = 0; f < extra_; ++f) extra_block_[e * extra_ + f] += extra[e] * extra[f];
    rhs_[n_ + e] += extra[e] * y;
  }
}

void SplineNormalEquations::add_penalty_row(std::size_t first, std::span<const double> weights,
                                            double lambda) {
  if (lambda == 0.0) return;
  for (std::size_t a = 0; a < weights.size(); ++a)
    for (std::size_t b = a; b < weights.size(); ++b)
      add_pair(first + a, b - a, lambda * weights[a] * weights[b]);
}

double SplineNormalEquations::mean_control_diagonal() const {
  double trace = 0.0;
  for (std::size_t i = 0; i < n_; ++i) trace += band_[i * kBand];
  return trace / static_cast<double>(n_);
}

namespace {

template <typename Ordering>
bool factor_and_solve(const Eigen::SparseMatrix<double>& lower, const Eigen::VectorXd& rhs,
                      Eigen::VectorXd& solution) {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Ordering> solver;
  solver.compute(lower);
  if (solver.info() != Eigen::Success) return false;
  // LDL^T needs no pivot to be zero; a tiny pivot relative to the diagonal scale means the
  // data left some control point undetermined.
  const Eigen::VectorXd pivots = solver.vectorD();
  const double scale = lower.diagonal().cwiseAbs().maxCoeff();
  if (!(pivots.cwiseAbs().minCoeff() > 1e-14 * scale)) return false;
  solution = solver.solve(rhs);
  return solver.info() == Eigen::Success && solution.allFinite();
}

}  // namespace

std::vector<double> SplineNormalEquations::solve() const {
  const std::size_t size = n_ + extra_;
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(n_ * kBand + extra_ * (n_ + extra_));
  for (std::size_t i = 0; i < n_; ++i)
    for (std::size_t k = 0; k < kBand; ++k) {
      double value = band_[i * kBand + k];
      if (value == 0.0 && k != 0) continue;
      const std::size_t j = (i + k) % n_;
      // A pair of distinct rows that wraps onto the diagonal (cyclic, n <= 4) stands for both
      // (a, b) and (b, a).
      if (k != 0 && j == i) value *= 2.0;
      entries.emplace_back(static_cast<int>(std::max(i, j)), static_cast<int>(std::min(i, j)),
                           value);
    }
  for (std::size_t e = 0; e < extra_; ++e) {
    for (std::size_t j = 0; j < n_; ++j)
      if (extra_cross_[e * n_ + j] != 0.0)
        entries.emplace_back(static_cast<int>(n_ + e), static_cast<int>(j),
                             extra_cross_[e * n_ + j]);
    for (std::size_t f = 0; f <= e; ++f)
      entries.emplace_back(static_cast<int>(n_ + e), static_cast<int>(n_ + f),
                           extra_block_[e * extra_ + f]);
  }
  Eigen::SparseMatrix<double> lower(static_cast<Eigen::Index>(size),
                                    static_cast<Eigen::Index>(size));
  lower.setFromTriplets(entries.begin(), entries.end());  // sums wrapped duplicates

  Eigen::VectorXd rhs(static_cast<Eigen::Index>(size));
  for (std::size_t i = 0; i < size; ++i) rhs[static_cast<Eigen::Index>(i)] = rhs_[i];
  Eigen::VectorXd solution;
  const bool ok = cyclic_ || extra_ > 0
                      ? factor_and_solve<Eigen::AMDOrdering<int>>(lower, rhs, solution)
                      : factor_and_solve<Eigen::NaturalOrdering<int>>(lower, rhs, solution);
  if (!ok)
    throw std::runtime_error("spline fit: normal equations are singular (" + std::to_string(n_) +
                             " control points; too few samples for them and no smoothing?)");
  return {solution.data(), solution.data() + solution.size()};
}

}  // namespace mocap::motion
