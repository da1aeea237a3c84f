#pragma once
/// \file
/// \brief Redundant constraints: the Gruebler count against the numerical rank of \f$\Phi_q\f$, a
///        report that names every redundant equation, and least-squares solves for consistent
///        redundant systems (which KinematicSolver, needing a square \f$\Phi_q\f$, cannot take).
///
/// A redundant system is built with makeRedundantSystem(AllowRedundant{}, ...) (system.hpp); the
/// functions here also accept ordinary square systems. They evaluate in workspaces of their own, with
/// no input values: the Input time functions of an input-driven system give their fallbacks there.

#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "../solvers/result.hpp"
#include "../system/system.hpp"

namespace mbkin {

/// \brief How the numerical rank is decided.
struct RedundancyOptions {
  /// A singular value (or the part of a row independent of the rows before it) counts as zero when it
  /// is at most this times the largest singular value of \f$\Phi_q\f$. Exact poses give about 1e-15;
  /// the default leaves room for poses assembled to a residual of 1e-10.
  double relativeTolerance = 1e-9;
  /// Equations named as what a redundant equation depends on: at most this many, the largest first.
  int dependencies = 3;
};

/// \brief One redundant equation: a row of \f$\Phi_q\f$ that is a combination of the rows before it.
struct RedundantEquation {
  int row = -1;                         ///< row of \f$\Phi\f$
  int constraint = -1;                  ///< index of its joint or driver in the system
  std::string description;              ///< System::describeEquation(row)
  std::vector<int> dependsOn;           ///< earlier independent rows it is a combination of, largest weight first
  std::string message;                  ///< the equation and what it depends on, in words
};

/// \brief The redundancy check at one pose: counts, ranks and the redundant equations by name.
struct RedundancyReport {
  int coordinates = 0;                  ///< 6 per moving body
  int jointEquations = 0;               ///< equations of the joints
  int driverEquations = 0;              ///< equations of the drivers
  int grueblerDegreesOfFreedom = 0;     ///< coordinates - joint equations (the count, ignoring geometry)
  int jointRank = 0;                    ///< numerical rank of the joints' rows of \f$\Phi_q\f$
  int rank = 0;                         ///< numerical rank of the whole \f$\Phi_q\f$ (SVD)
  int degreesOfFreedom = 0;             ///< coordinates - jointRank: the mobility the geometry really leaves
  double largestSingularValue = 0.0;    ///< of \f$\Phi_q\f$
  double smallestNonzeroSingularValue = 0.0;  ///< the smallest singular value counted as non-zero
  double residual = 0.0;                ///< max-norm of \f$\Phi\f$ at the pose (a large one makes the ranks moot)
  std::vector<RedundantEquation> redundant;  ///< the redundant equations, in row order
  std::string message;                  ///< the whole report in words (one line per redundant equation)

  /// \brief Number of redundant equations: rows minus rank.
  int redundantCount() const { return static_cast<int>(redundant.size()); }
  /// \brief True when no equation is redundant.
  bool independent() const { return redundant.empty(); }
};

namespace detail {
inline std::string numberText(double v, int precision = 3) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

/// \brief Rows of \p J that depend on the rows before them: Gram-Schmidt (twice, for orthogonality)
///        in row order, so that the first of a dependent set is kept and the later ones are named.
inline std::vector<int> dependentRows(const Eigen::MatrixXd& J, int rows, double absoluteTolerance,
                                      std::vector<int>* independent) {
  std::vector<int> dependent;
  Eigen::MatrixXd Q(J.cols(), std::min<Eigen::Index>(rows, J.cols()));
  int k = 0;
  for (int i = 0; i < rows; ++i) {
    Eigen::VectorXd r = J.row(i).transpose();
    for (int pass = 0; pass < 2; ++pass)
      if (k > 0) r -= Q.leftCols(k) * (Q.leftCols(k).transpose() * r);
    const double n = r.norm();
    if (!(n > absoluteTolerance) || k == Q.cols()) {
      dependent.push_back(i);
    } else {
      Q.col(k++) = r / n;
      if (independent) independent->push_back(i);
    }
  }
  return dependent;
}
}  // namespace detail

/// \brief The redundancy check of \p sys at (q, t): the Gruebler count, the numerical rank of
///        \f$\Phi_q\f$ by SVD, and each redundant equation named by its joint and row.
///
/// An equation is redundant when its row of \f$\Phi_q\f$ is a combination of the rows before it
/// (row order = the order of makeSystem's arguments), so reordering the joints changes which ones
/// are named but not how many. The count of named rows is checked against the SVD rank; when they
/// disagree (a singular value close to the tolerance) the report says so.
///
/// \throws EvaluationError when the system cannot be evaluated at (q, t)
template <class Sys>
RedundancyReport checkRedundancy(const Sys& sys, const Eigen::VectorXd& q, double t,
                                 const RedundancyOptions& options = {}) {
  using Facts = detail::SystemFacts<Sys>;
  const int n = Facts::coordinates(sys), m = Facts::equations(sys);
  RedundancyReport rep;
  rep.coordinates = n;
  rep.driverEquations = Facts::driverEquations(sys);
  rep.jointEquations = m - rep.driverEquations;
  rep.grueblerDegreesOfFreedom = n - rep.jointEquations;
  if (q.size() != n || !q.allFinite()) {
    rep.message = "redundancy check: q must be finite with " + std::to_string(n) + " entries";
    rep.residual = std::numeric_limits<double>::quiet_NaN();
    return rep;
  }
  auto data = Facts::data(sys);
  sys.evaluate(q, t, kEvalPhi | kEvalJacobian, data);
  rep.residual = data.phi.template lpNorm<Eigen::Infinity>();
  if (!data.J.allFinite()) {
    rep.message = "redundancy check: Phi_q is not finite at this pose (check the model's parameters)";
    return rep;
  }

  // Joint rows first: the drivers are at the end only by convention, so pick the rows by kind.
  Eigen::MatrixXd ordered(m, n);
  std::vector<int> rowOf;
  for (int pass = 0; pass < 2; ++pass)
    for (int k = 0; k < Facts::constraintCount(sys); ++k) {
      if (Facts::isDriver(sys, k) != (pass == 1)) continue;
      for (int r = Facts::rowOffset(sys, k); r < Facts::rowOffset(sys, k + 1); ++r) {
        ordered.row(static_cast<Eigen::Index>(rowOf.size())) = data.J.row(r);
        rowOf.push_back(r);
      }
    }

  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(data.J);
  const Eigen::VectorXd& sv = svd.singularValues();
  rep.largestSingularValue = sv.size() > 0 ? sv[0] : 0.0;
  const double tol = options.relativeTolerance * std::max(rep.largestSingularValue, 1e-300);
  rep.rank = 0;
  for (Eigen::Index i = 0; i < sv.size(); ++i)
    if (sv[i] > tol) {
      ++rep.rank;
      rep.smallestNonzeroSingularValue = sv[i];
    }
  {
    const Eigen::JacobiSVD<Eigen::MatrixXd> jsvd(ordered.topRows(rep.jointEquations));
    rep.jointRank = 0;
    for (Eigen::Index i = 0; i < jsvd.singularValues().size(); ++i)
      if (jsvd.singularValues()[i] > tol) ++rep.jointRank;
  }
  rep.degreesOfFreedom = rep.coordinates - rep.jointRank;

  std::vector<int> independent;
  const std::vector<int> dep = detail::dependentRows(ordered, m, tol, &independent);
  Eigen::MatrixXd basis(n, static_cast<Eigen::Index>(independent.size()));
  for (std::size_t k = 0; k < independent.size(); ++k) basis.col(static_cast<Eigen::Index>(k)) = ordered.row(independent[k]).transpose();
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(basis);
  for (int d : dep) {
    RedundantEquation e;
    e.row = rowOf[static_cast<std::size_t>(d)];
    e.constraint = Facts::constraintOfRow(sys, e.row);
    e.description = sys.describeEquation(e.row);
    // its weights on the earlier independent rows, to name what it repeats
    std::vector<std::pair<double, int>> w;
    if (!independent.empty()) {
      const Eigen::VectorXd c = qr.solve(Eigen::VectorXd(ordered.row(d).transpose()));
      for (Eigen::Index k = 0; k < c.size(); ++k)
        if (independent[static_cast<std::size_t>(k)] < d && std::abs(c[k]) > 1e-6 * c.cwiseAbs().maxCoeff())
          w.emplace_back(std::abs(c[k]), rowOf[static_cast<std::size_t>(independent[static_cast<std::size_t>(k)])]);
      std::sort(w.begin(), w.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    }
    for (std::size_t k = 0; k < w.size() && static_cast<int>(k) < options.dependencies; ++k)
      e.dependsOn.push_back(w[k].second);
    const bool zero = ordered.row(d).norm() <= tol;
    e.message = e.description + (zero ? ": its row of Phi_q is zero here (a degenerate constraint, e.g. "
                                        "coincident points of a distance constraint)"
                                      : " is a combination of");
    if (!zero) {
      for (std::size_t k = 0; k < e.dependsOn.size(); ++k)
        e.message += (k == 0 ? " " : "; ") + sys.describeEquation(e.dependsOn[k]);
      if (w.size() > e.dependsOn.size()) e.message += " and " + std::to_string(w.size() - e.dependsOn.size()) + " more";
    }
    rep.redundant.push_back(std::move(e));
  }
  std::sort(rep.redundant.begin(), rep.redundant.end(), [](const auto& a, const auto& b) { return a.row < b.row; });

  std::ostringstream msg;
  msg << Facts::bodies(sys) << " bodies, " << rep.coordinates << " coordinates, " << rep.jointEquations
    << " joint equations and " << rep.driverEquations << " driver equations. Gruebler count: " << rep.coordinates
    << " - " << rep.jointEquations << " = " << rep.grueblerDegreesOfFreedom
    << " degrees of freedom; numerical rank of the joints' Phi_q " << rep.jointRank << ", so "
    << rep.degreesOfFreedom << " degrees of freedom; rank of Phi_q " << rep.rank << " of " << m
    << " equations: " << (m - rep.rank) << " redundant";
  if (rep.residual > 1e-8)
    msg << " (the pose is not assembled: residual " << detail::numberText(rep.residual) << ", ranks may differ at the solution)";
  if (static_cast<int>(dep.size()) != m - rep.rank)
    msg << " (" << dep.size() << " named in row order: a singular value lies near the tolerance "
      << detail::numberText(tol) << ")";
  msg << (rep.redundant.empty() ? "." : ":");
  for (const RedundantEquation& e : rep.redundant) msg << "\n  " << e.message;
  rep.message = msg.str();
  return rep;
}

/// \brief Tolerances of the least-squares solves.
struct LeastSquaresOptions {
  double residualTolerance = 1e-12;  ///< converged when max |Phi| is at most this ...
  double stepTolerance = 1e-8;       ///< ... and the last correction at most this (m or rad)
  int maxIterations = 30;            ///< Gauss-Newton corrections allowed
  double relativeRankTolerance = 1e-9;  ///< singular values below this times the largest count as zero
};

namespace detail {
inline SolveReport& lsFail(SolveReport& rep, Status st, const std::string& why) {
  rep.status = st;
  std::ostringstream s;
  s.precision(12);
  s << (rep.analysis == Analysis::Position ? "position" : rep.analysis == Analysis::Velocity ? "velocity" : "acceleration")
    << " analysis (least squares) failed at t = " << rep.t << " s: " << why;
  rep.message = s.str();
  return rep;
}
inline bool lsCheck(const Eigen::VectorXd& v, int n, const char* what, SolveReport& rep) {
  if (v.size() != n) {
    lsFail(rep, Status::InvalidInput, std::string(what) + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(n));
    return false;
  }
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) {
      lsFail(rep, Status::InvalidInput, std::string(what) + " is not finite at entry " + std::to_string(i));
      return false;
    }
  return true;
}
// The reciprocal condition number, in the 1-norm, of the part of Phi_q that a least-squares solve
// inverts: the r x r triangle T of the complete orthogonal decomposition J = Q [T 0; 0 0] Z^T
// (r = the numerical rank), which has J's r nonzero singular values. 1 / (||T||_1 ||T^-1||_1), with
// T^-1 formed (O(r^3), as the decomposition itself); 0 when the rank is 0.
inline double codReciprocalCondition(const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>& cod) {
  const Eigen::Index r = cod.rank();
  if (r == 0) return 0.0;
  const Eigen::MatrixXd t = cod.matrixT().topLeftCorner(r, r).triangularView<Eigen::Upper>();
  Eigen::MatrixXd inverse = Eigen::MatrixXd::Identity(r, r);
  t.triangularView<Eigen::Upper>().solveInPlace(inverse);
  const double norm = t.cwiseAbs().colwise().sum().maxCoeff();
  const double inverseNorm = inverse.cwiseAbs().colwise().sum().maxCoeff();
  const double rc = 1.0 / (norm * inverseNorm);
  return std::isfinite(rc) ? rc : 0.0;
}
}  // namespace detail

/// \brief Position analysis of a (possibly redundant) system by Gauss-Newton with minimum-norm
///        corrections \f$\Delta q = -\Phi_q^+\Phi\f$ (complete orthogonal decomposition).
///
/// A consistent redundant system (the redundant equations hold wherever the others do, as for a
/// planar loop built of spatial joints) converges like Newton. An inconsistent one (a mis-sized
/// link) stalls with a residual above tolerance and is reported as NoConvergence naming the worst
/// equation: never Success with a residual above tolerance. SolveReport::reciprocalCondition is the
/// reciprocal condition number (1-norm) of the rank-r part of \f$\Phi_q\f$ at the last correction
/// (the velocity and acceleration solves report it for theirs).
template <class Sys>
SolveReport solvePositionLeastSquares(const Sys& sys, Eigen::VectorXd& q, double t,
                                      const LeastSquaresOptions& options = {}) {
  SolveReport rep;
  rep.analysis = Analysis::Position;
  rep.t = t;
  if (!std::isfinite(t)) return detail::lsFail(rep, Status::InvalidInput, "the time is not finite");
  using Facts = detail::SystemFacts<Sys>;
  if (!detail::lsCheck(q, Facts::coordinates(sys), "the position guess q", rep)) return rep;
  auto data = Facts::data(sys);
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(Facts::equations(sys), Facts::coordinates(sys));
  double lastStep = std::numeric_limits<double>::infinity();
  for (int k = 0;; ++k) {
    try {
      sys.evaluate(q, t, kEvalPhi | kEvalJacobian, data);
    } catch (const EvaluationError& e) {
      return detail::lsFail(rep, Status::InvalidInput, e.what());
    }
    rep.residual = data.phi.cwiseAbs().maxCoeff(&rep.worstEquation);
    if (!data.phi.allFinite() || !data.J.allFinite())
      return detail::lsFail(rep, Status::InvalidInput, "non-finite residual or Jacobian near " + sys.describeEquation(rep.worstEquation));
    if (rep.residual <= options.residualTolerance && lastStep <= options.stepTolerance) {
      rep.reciprocalCondition = detail::codReciprocalCondition(cod);  // k > 0: lastStep is finite
      return rep;
    }
    if (k == options.maxIterations)
      return detail::lsFail(rep, Status::NoConvergence,
                            "no convergence after " + std::to_string(k) + " iterations: residual " +
                                detail::numberText(rep.residual) + " in " + sys.describeEquation(rep.worstEquation) +
                                " (inconsistent redundant equations leave a residual that no correction removes)");
    cod.setThreshold(options.relativeRankTolerance);
    cod.compute(data.J);
    ++rep.factorizations;
    if (cod.rank() == 0) return detail::lsFail(rep, Status::SingularJacobian, "Phi_q is zero");
    const Eigen::VectorXd dq = cod.solve(data.phi);
    if (!dq.allFinite()) return detail::lsFail(rep, Status::InvalidInput, "non-finite Newton correction");
    q -= dq;
    lastStep = dq.template lpNorm<Eigen::Infinity>();
    ++rep.iterations;
  }
}

namespace detail {
template <class Sys>
SolveReport lsLinear(const Sys& sys, const Eigen::MatrixXd& J, const Eigen::VectorXd& b, Eigen::VectorXd& x,
                     SolveReport& rep, const LeastSquaresOptions& options, const char* what) {
  if (!J.allFinite() || !b.allFinite()) return lsFail(rep, Status::InvalidInput, std::string("non-finite Phi_q or ") + what);
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J.rows(), J.cols());
  cod.setThreshold(options.relativeRankTolerance);
  cod.compute(J);
  rep.factorizations = 1;
  rep.reciprocalCondition = codReciprocalCondition(cod);
  x = cod.solve(b);
  const Eigen::VectorXd r = J * x - b;
  rep.residual = r.cwiseAbs().maxCoeff(&rep.worstEquation);
  const double scale = std::max(1.0, b.template lpNorm<Eigen::Infinity>());
  if (!(rep.residual <= 1e-9 * scale))
    return lsFail(rep, Status::NoConvergence,
                  std::string(what) + " is not in the range of Phi_q (residual " + numberText(rep.residual) + " in " +
                      sys.describeEquation(rep.worstEquation) + "): the redundant equations are inconsistent");
  return rep;
}
}  // namespace detail

/// \brief Velocity analysis of a (possibly redundant) system: the minimum-norm \f$\dot q\f$ with
///        \f$\Phi_q\dot q = \nu\f$; fails unless \f$\nu\f$ lies in the range of \f$\Phi_q\f$.
template <class Sys>
SolveReport solveVelocityLeastSquares(const Sys& sys, const Eigen::VectorXd& q, double t, Eigen::VectorXd& qd,
                                      const LeastSquaresOptions& options = {}) {
  SolveReport rep;
  rep.analysis = Analysis::Velocity;
  rep.t = t;
  if (!detail::lsCheck(q, detail::SystemFacts<Sys>::coordinates(sys), "the position q", rep)) return rep;
  auto data = detail::SystemFacts<Sys>::data(sys);
  try {
    sys.evaluate(q, t, kEvalJacobian | kEvalNu, data);
  } catch (const EvaluationError& e) {
    return detail::lsFail(rep, Status::InvalidInput, e.what());
  }
  return detail::lsLinear(sys, data.J, data.nu, qd, rep, options, "nu");
}

/// \brief Acceleration analysis of a (possibly redundant) system, as solveVelocityLeastSquares.
template <class Sys>
SolveReport solveAccelerationLeastSquares(const Sys& sys, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t,
                                          Eigen::VectorXd& qdd, const LeastSquaresOptions& options = {}) {
  SolveReport rep;
  rep.analysis = Analysis::Acceleration;
  rep.t = t;
  const int n = detail::SystemFacts<Sys>::coordinates(sys);
  if (!detail::lsCheck(q, n, "the position q", rep) || !detail::lsCheck(qd, n, "the velocity qd", rep)) return rep;
  auto data = detail::SystemFacts<Sys>::data(sys);
  try {
    sys.evaluate(q, qd, t, kEvalJacobian | kEvalGamma, data);
  } catch (const EvaluationError& e) {
    return detail::lsFail(rep, Status::InvalidInput, e.what());
  }
  return detail::lsLinear(sys, data.J, data.gamma, qdd, rep, options, "gamma");
}

}  // namespace mbkin
