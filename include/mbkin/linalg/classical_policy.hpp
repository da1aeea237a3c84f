#pragma once
/// \file
/// \brief The classical-loop linear-algebra policy: plain triple loops, the paper's baseline.

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "condition.hpp"

namespace mbkin {

/// \brief Runs the linear algebra of the Newton iteration as plain loops over the matrix entries:
///        Doolittle LU with partial pivoting, Gauss-Jordan inverse, row-times-column products.
///
/// This is the "classical" method of the paper mbkin grew from, the baseline every other policy is
/// measured against. It uses Eigen's matrices only as storage. Same members as EigenPolicy.
/// (A class template only so that its member functions, and the Eigen code they use, are compiled
/// in the units that call them rather than in every unit that includes this header; use the
/// alias ClassicalPolicy.)
template <class = void>
class BasicClassicalPolicy {
 public:
  /// \brief The policy's name, as the command-line tools and benchmarks spell it.
  static constexpr const char* kName = "classical";

  /// \brief Prepares buffers for n x n systems; called once by the solver.
  void resize(int n) {
    n_ = n;
    lu_.resize(n, n);
    inverse_.resize(n, n);
    perm_.assign(static_cast<std::size_t>(n), 0);
    work_.resize(n);
    work2_.resize(n);
    x_.resize(n);
    y_.resize(n);
    z_.resize(n);
    gj_.resize(n, n);
  }

  /// \brief LU-factorizes \p J (kept for solve()).
  /// \return an estimate of the reciprocal 1-norm condition number of \p J (0 when singular)
  double factorize(const Eigen::MatrixXd& J) {
    if (!decompose(J)) return 0.0;
    return reciprocalCondition(J);
  }

  /// \brief x = J^{-1} b with the factors of the last factorize().
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
    x.resize(n_);
    for (int i = 0; i < n_; ++i) x[i] = b[perm_[static_cast<std::size_t>(i)]];
    forwardBack(x);
  }

  /// \brief Computes and keeps J^{-1} by Gauss-Jordan elimination with partial pivoting.
  /// \return the reciprocal condition estimate, as factorize()
  double invert(const Eigen::MatrixXd& J) {
    const double rc = factorize(J);
    if (rc <= 0.0) return rc;
    // Gauss-Jordan on [J | I], the textbook inverse
    Eigen::MatrixXd& a = gj_;
    a = J;
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j) inverse_(i, j) = (i == j) ? 1.0 : 0.0;
    for (int k = 0; k < n_; ++k) {
      int p = k;
      for (int i = k + 1; i < n_; ++i)
        if (std::abs(a(i, k)) > std::abs(a(p, k))) p = i;
      if (p != k)
        for (int j = 0; j < n_; ++j) {
          std::swap(a(k, j), a(p, j));
          std::swap(inverse_(k, j), inverse_(p, j));
        }
      const double d = a(k, k);
      for (int j = 0; j < n_; ++j) {
        a(k, j) /= d;
        inverse_(k, j) /= d;
      }
      for (int i = 0; i < n_; ++i) {
        if (i == k) continue;
        const double f = a(i, k);
        if (f == 0.0) continue;
        for (int j = 0; j < n_; ++j) {
          a(i, j) -= f * a(k, j);
          inverse_(i, j) -= f * inverse_(k, j);
        }
      }
    }
    return rc;
  }

  /// \brief x = J^{-1} b by the kept inverse: the paper's product, one dot product per row.
  void applyInverse(const Eigen::VectorXd& b, Eigen::VectorXd& x) const { multiply(inverse_, b, x); }

  /// \brief y = A x, row times vector.
  void multiply(const Eigen::MatrixXd& A, const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
    const Eigen::Index m = A.rows(), n = A.cols();
    y.resize(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      double s = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) s += A(i, j) * x[j];
      y[i] = s;
    }
  }

  /// \brief C = A B, the classical i-j-k triple loop.
  void multiply(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, Eigen::MatrixXd& C) const {
    const Eigen::Index m = A.rows(), n = B.cols(), l = A.cols();
    C.resize(m, n);
    for (Eigen::Index i = 0; i < m; ++i)
      for (Eigen::Index j = 0; j < n; ++j) {
        double s = 0.0;
        for (Eigen::Index k = 0; k < l; ++k) s += A(i, k) * B(k, j);
        C(i, j) = s;
      }
  }

  /// \brief x = (P^T L U)^{-T} b with the factors of the last factorize() (the condition estimate's
  ///        and the solver's sensitivity check's transposed solves).
  void solveTransposed(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
    work2_ = b;
    for (int i = 0; i < n_; ++i) {  // U^T y = b
      for (int j = 0; j < i; ++j) work2_[i] -= lu_(j, i) * work2_[j];
      work2_[i] /= lu_(i, i);
    }
    for (int i = n_ - 1; i >= 0; --i)  // L^T z = y
      for (int j = i + 1; j < n_; ++j) work2_[i] -= lu_(j, i) * work2_[j];
    x.resize(n_);
    for (int i = 0; i < n_; ++i) x[perm_[static_cast<std::size_t>(i)]] = work2_[i];
  }

 private:
  // Doolittle LU with partial pivoting into lu_ (unit L below, U on and above the diagonal).
  bool decompose(const Eigen::MatrixXd& J) {
    lu_ = J;
    for (int i = 0; i < n_; ++i) perm_[static_cast<std::size_t>(i)] = i;
    for (int k = 0; k < n_; ++k) {
      int p = k;
      for (int i = k + 1; i < n_; ++i)
        if (std::abs(lu_(i, k)) > std::abs(lu_(p, k))) p = i;
      if (!(std::abs(lu_(p, k)) > 0.0)) return false;  // exactly singular, or NaN
      if (p != k) {
        for (int j = 0; j < n_; ++j) std::swap(lu_(k, j), lu_(p, j));
        std::swap(perm_[static_cast<std::size_t>(k)], perm_[static_cast<std::size_t>(p)]);
      }
      for (int i = k + 1; i < n_; ++i) {
        const double f = (lu_(i, k) /= lu_(k, k));
        if (f == 0.0) continue;
        for (int j = k + 1; j < n_; ++j) lu_(i, j) -= f * lu_(k, j);
      }
    }
    return true;
  }

  // In place: x <- U^{-1} L^{-1} x.
  void forwardBack(Eigen::VectorXd& x) const {
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < i; ++j) x[i] -= lu_(i, j) * x[j];
    for (int i = n_ - 1; i >= 0; --i) {
      for (int j = i + 1; j < n_; ++j) x[i] -= lu_(i, j) * x[j];
      x[i] /= lu_(i, i);
    }
  }

  // Hager's estimate of ||J^{-1}||_1 (as LAPACK's xGECON), divided into ||J||_1.
  double reciprocalCondition(const Eigen::MatrixXd& J) {
    const double inv = detail::inverseNorm1([&](const Eigen::VectorXd& b, Eigen::VectorXd& x) { solve(b, x); },
                                            [&](const Eigen::VectorXd& b, Eigen::VectorXd& x) { solveTransposed(b, x); },
                                            x_, y_, z_);
    return detail::reciprocal(detail::norm1(J), inv);
  }

  int n_ = 0;
  Eigen::MatrixXd lu_, inverse_;
  std::vector<int> perm_;
  Eigen::VectorXd work_, x_, y_, z_;
  mutable Eigen::VectorXd work2_;
  Eigen::MatrixXd gj_;
};

/// \brief The classical policy (see BasicClassicalPolicy).
using ClassicalPolicy = BasicClassicalPolicy<>;

}  // namespace mbkin
