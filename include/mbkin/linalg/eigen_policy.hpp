#pragma once
/// \file
/// \brief The Eigen linear-algebra policy: Eigen's partial-pivoting LU and Eigen's products.

#include <Eigen/Core>
#include <Eigen/LU>

#include "condition.hpp"

namespace mbkin {

/// \brief Runs the linear algebra of the Newton iteration through Eigen (vectorized, cache-blocked).
///
/// Every linear-algebra policy offers the same members (see docs/design.md, "The linear-algebra
/// policy"): resize, factorize + solve (the LU step), invert + applyInverse (the paper's step,
/// inverse Jacobian times constraint vector), and the two products multiply(A, x) and multiply(A, B).
/// The solvers use nothing else, so another policy (OpenCL on a CPU or GPU) drops in unchanged.
/// (A class template only so that its member functions, and the Eigen code they use, are compiled
/// in the units that call them rather than in every unit that includes this header; use the
/// alias EigenPolicy.)
template <class = void>
class BasicEigenPolicy {
 public:
  /// \brief The policy's name, as the command-line tools and benchmarks spell it.
  static constexpr const char* kName = "eigen";

  /// \brief Prepares buffers for n x n systems; called once by the solver.
  void resize(int n) {
    lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(n);
    inverse_.resize(n, n);
    x_.resize(n);
    y_.resize(n);
    z_.resize(n);
    w_.resize(n);
  }

  /// \brief LU-factorizes \p J (kept for solve()).
  /// \return an estimate of the reciprocal 1-norm condition number of \p J (0 when singular)
  double factorize(const Eigen::MatrixXd& J) {
    lu_.compute(J);
    normJ_ = detail::norm1(J);
    return estimate();
  }

  /// \brief x = J^{-1} b with the factors of the last factorize().
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const { x.noalias() = lu_.solve(b); }

  /// \brief Computes and keeps J^{-1} (for applyInverse()).
  /// \return the reciprocal condition estimate, as factorize()
  double invert(const Eigen::MatrixXd& J) {
    const double rc = factorize(J);
    if (rc > 0.0) {
      // column by column into the kept matrix: Eigen's inverse() would allocate its result
      for (Eigen::Index j = 0; j < inverse_.cols(); ++j) {
        x_.setZero();
        x_[j] = 1.0;
        inverse_.col(j).noalias() = lu_.solve(x_);
      }
    }
    return rc;
  }

  /// \brief x = J^{-1} b by the kept inverse: the paper's product.
  void applyInverse(const Eigen::VectorXd& b, Eigen::VectorXd& x) const { x.noalias() = inverse_ * b; }

  /// \brief y = A x.
  void multiply(const Eigen::MatrixXd& A, const Eigen::VectorXd& x, Eigen::VectorXd& y) const { y.noalias() = A * x; }

  /// \brief C = A B.
  void multiply(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, Eigen::MatrixXd& C) const { C.noalias() = A * B; }

  /// \brief x = J^{-T} b with the factors of the last factorize() (the condition estimate's and the
  ///        solver's sensitivity check's transposed solves).
  // Through the triangular factors (J = P^T L U); lu_.transpose().solve() allocates. Eigen's blocked,
  // vectorized triangular solves: plain loops compiled faster but took 2.7 % more instructions over
  // the dense backhoe step (docs/performance-log.md).
  void solveTransposed(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
    w_ = b;
    lu_.matrixLU().template triangularView<Eigen::Upper>().transpose().solveInPlace(w_);
    lu_.matrixLU().template triangularView<Eigen::UnitLower>().transpose().solveInPlace(w_);
    x.noalias() = lu_.permutationP().transpose() * w_;
  }

 private:

  // Hager's estimate with the policy's own buffers (Eigen's rcond() allocates).
  double estimate() {
    const double inv = detail::inverseNorm1([&](const Eigen::VectorXd& b, Eigen::VectorXd& x) { x.noalias() = lu_.solve(b); },
                                            [&](const Eigen::VectorXd& b, Eigen::VectorXd& x) { solveTransposed(b, x); },
                                            x_, y_, z_);
    return detail::reciprocal(normJ_, inv);
  }
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
  Eigen::MatrixXd inverse_;
  Eigen::VectorXd x_, y_, z_, w_;
  double normJ_ = 0.0;
};

/// \brief The Eigen policy (see BasicEigenPolicy).
using EigenPolicy = BasicEigenPolicy<>;

}  // namespace mbkin
