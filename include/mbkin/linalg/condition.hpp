#pragma once
/// \file
/// \brief Hager's estimate of the 1-norm of a matrix inverse, shared by the linear-algebra policies.

#include <Eigen/Core>
#include <cmath>

namespace mbkin::detail {

/// \brief Estimates \f$\|J^{-1}\|_1\f$ from solves with J and with \f$J^T\f$ (Hager 1984, as LAPACK's
///        xGECON), in at most five pairs of solves and without allocating.
///
/// \param solve     solve(b, x): x = J^{-1} b
/// \param solveT    solveT(b, x): x = J^{-T} b
/// \param x,y,z     work vectors of size n
/// \return the estimate, or infinity when a solve produced a non-finite value
template <class Solve, class SolveT>
double inverseNorm1(Solve&& solve, SolveT&& solveT, Eigen::VectorXd& x, Eigen::VectorXd& y, Eigen::VectorXd& z) {
  // plain loops over the vectors: a few Eigen reductions less to compile in every unit that solves
  const Eigen::Index n = x.size();
  for (Eigen::Index i = 0; i < n; ++i) x[i] = 1.0 / static_cast<double>(n);
  double est = 0.0;
  for (int it = 0; it < 5; ++it) {
    solve(x, y);
    double n1 = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) n1 += std::abs(y[i]);
    if (!std::isfinite(n1)) return INFINITY;
    if (it > 0 && n1 <= est) break;
    est = n1;
    for (Eigen::Index i = 0; i < n; ++i) y[i] = y[i] >= 0.0 ? 1.0 : -1.0;
    solveT(y, z);
    Eigen::Index j = 0;
    double zmax = -1.0, zx = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double a = std::abs(z[i]);
      if (a > zmax) {
        zmax = a;
        j = i;
      }
      zx += z[i] * x[i];
    }
    if (!(zmax > zx)) break;
    for (Eigen::Index i = 0; i < n; ++i) x[i] = 0.0;
    x[j] = 1.0;
  }
  return est;
}

/// \brief The 1-norm of \p J (largest column sum of magnitudes).
inline double norm1(const Eigen::MatrixXd& J) {
  double m = 0.0;
  for (Eigen::Index c = 0; c < J.cols(); ++c) {
    double s = 0.0;
    for (Eigen::Index r = 0; r < J.rows(); ++r) s += std::abs(J(r, c));
    m = s > m ? s : m;
  }
  return m;
}

/// \brief 1 / (norm * inverse norm), clamped to [0, 1]; 0 for anything not finite.
inline double reciprocal(double normJ, double normInverse) {
  const double rc = 1.0 / (normJ * normInverse);
  return (std::isfinite(rc) && rc > 0.0) ? (rc < 1.0 ? rc : 1.0) : 0.0;
}

}  // namespace mbkin::detail
