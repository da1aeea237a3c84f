#pragma once
/// \file
/// \brief Assembly from a rough guess: damped (Levenberg-Marquardt) Newton with per-iteration limits
///        on every body's translation and rotation, and a check that names the bodies whose
///        orientation in a solution is flipped (a joint axis reversed by 180 degrees) against a reference.
///
/// KinematicSolver::solvePosition takes full Newton steps, which from a guess tens of degrees off can
/// jump to another assembly branch or diverge. assemble() takes steps no longer than the limits, and
/// only steps that reduce \f$\|\Phi\|_2\f$; close to the solution the damping vanishes and the
/// iteration is Gauss-Newton (quadratic, the same solution as Newton-Raphson). It also accepts
/// redundant systems (makeRedundantSystem): the damped step is a least-squares step.
///
/// assemble() evaluates in a workspace of its own, with no input values: the Input time functions of
/// an input-driven system give their fallbacks there (build the system with input(k, value) to
/// assemble it at those values).

#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "../body/kinematics.hpp"
#include "../solvers/result.hpp"
#include "../system/system.hpp"

namespace mbkin {

/// \brief Limits and tolerances of assemble().
struct AssemblyOptions {
  double residualTolerance = 1e-12;  ///< converged when max |Phi| is at most this ...
  double stepTolerance = 1e-8;       ///< ... and the last correction at most this (m or rad)
  int maxIterations = 200;           ///< corrections (accepted or not) allowed
  double maxTranslationStep = 0.05;  ///< largest change of any body position coordinate per iteration, m
  double maxRotationStep = 0.15;     ///< largest change of any Euler angle per iteration, rad
  double initialDamping = 1e-3;      ///< Levenberg-Marquardt parameter, relative to each diagonal entry of J^T J
};

/// \brief What is wrong with \p o, naming the field ("" when it is usable): every tolerance, step
///        limit and the damping finite and positive, maxIterations 0 or more. assemble() fails with
///        Status::InvalidInput and this text rather than iterate with them.
inline std::string checkOptions(const AssemblyOptions& o) {
  const auto positive = [](double v, const char* name) -> std::string {
    if (std::isfinite(v) && v > 0.0) return "";
    std::ostringstream s;
    s << "AssemblyOptions::" << name << " is " << v << ": it must be a finite number > 0";
    return s.str();
  };
  for (const std::string& e : {positive(o.residualTolerance, "residualTolerance"), positive(o.stepTolerance, "stepTolerance"),
                               positive(o.maxTranslationStep, "maxTranslationStep"),
                               positive(o.maxRotationStep, "maxRotationStep"), positive(o.initialDamping, "initialDamping")})
    if (!e.empty()) return e;
  if (o.maxIterations < 0)
    return "AssemblyOptions::maxIterations is " + std::to_string(o.maxIterations) + ": it must be 0 or more";
  return "";
}

/// \brief The outcome of assemble(): a SolveReport plus how far the bodies moved from the guess.
struct AssemblyReport {
  SolveReport report;              ///< status, iterations, residual, worst equation, message
  int rejectedSteps = 0;           ///< trial steps that did not reduce the residual (damping raised)
  int limitedSteps = 0;            ///< steps shortened by the translation or rotation limit
  double largestTranslation = 0.0; ///< max over bodies of |r_solution - r_guess|, m
  double largestRotation = 0.0;    ///< max over bodies of the rotation angle from guess to solution, rad

  /// \brief True on success.
  explicit operator bool() const { return static_cast<bool>(report); }
};

namespace detail {
inline SolveReport& assemblyFail(SolveReport& rep, Status st, const std::string& why) {
  rep.status = st;
  std::ostringstream s;
  s.precision(12);
  s << "assembly failed at t = " << rep.t << " s: " << why;
  rep.message = s.str();
  return rep;
}

/// \brief The angle of the rotation \p R, rad (0 .. pi).
inline double rotationAngle(const Mat3& R) {
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  return std::acos(c);
}
}  // namespace detail

/// \brief Assembles \p sys at time \p t from the guess in \p q by damped, step-limited Newton.
///
/// Each iteration solves the damped least-squares problem
/// \f$\min \|\Phi_q\Delta q - \Phi\|^2 + \lambda\|D\Delta q\|^2\f$ (D the column norms of \f$\Phi_q\f$),
/// shortens \f$\Delta q\f$ until no body moves more than options.maxTranslationStep or turns any angle by
/// more than options.maxRotationStep, and accepts it only if it reduces \f$\|\Phi\|_2\f$ (else it raises
/// \f$\lambda\f$ and tries again). On success \p q holds the assembled pose; on failure the best
/// iterate, and the report names the worst equation. Success always means max |Phi| <= tolerance.
template <class Sys>
AssemblyReport assemble(const Sys& sys, Eigen::VectorXd& q, double t, const AssemblyOptions& options = {}) {
  using Facts = detail::SystemFacts<Sys>;
  const int n = Facts::coordinates(sys), m = Facts::equations(sys);
  AssemblyReport out;
  SolveReport& rep = out.report;
  rep.analysis = Analysis::Position;
  rep.t = t;
  if (!std::isfinite(t)) {
    detail::assemblyFail(rep, Status::InvalidInput, "the time is not finite");
    return out;
  }
  if (const std::string bad = checkOptions(options); !bad.empty()) {
    detail::assemblyFail(rep, Status::InvalidInput, bad);
    return out;
  }
  if (q.size() != n) {
    detail::assemblyFail(rep, Status::InvalidInput,
                         "the guess has " + std::to_string(q.size()) + " entries, the system " + std::to_string(n));
    return out;
  }
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(q[i])) {
      detail::assemblyFail(rep, Status::InvalidInput, "the guess is not finite at " + Facts::describeCoordinate(sys, i));
      return out;
    }
  if (!(options.maxTranslationStep > 0.0) || !(options.maxRotationStep > 0.0) || !(options.initialDamping >= 0.0)) {
    detail::assemblyFail(rep, Status::InvalidInput, "the step limits must be positive and the damping non-negative");
    return out;
  }
  const Eigen::VectorXd guess = q;
  auto data = Facts::data(sys);
  const auto eval = [&](const Eigen::VectorXd& x, unsigned flags) -> bool {
    try {
      sys.evaluate(x, t, flags, data);
    } catch (const EvaluationError& e) {
      detail::assemblyFail(rep, Status::InvalidInput, e.what());
      return false;
    }
    if (!data.phi.allFinite() || ((flags & kEvalJacobian) && !data.J.allFinite())) {
      detail::assemblyFail(rep, Status::InvalidInput, "non-finite residual or Jacobian (check the model's parameters)");
      return false;
    }
    return true;
  };
  if (!eval(q, kEvalPhi | kEvalJacobian)) return out;
  double merit = data.phi.squaredNorm();
  double lambda = -1.0, lastStep = std::numeric_limits<double>::infinity();
  bool forceDamping = false;
  Eigen::MatrixXd A(m + n, n);
  Eigen::VectorXd b(m + n), trial(n);
  Eigen::MatrixXd J = data.J;
  Eigen::VectorXd phi = data.phi;
  for (int k = 0;; ++k) {
    rep.residual = phi.cwiseAbs().maxCoeff(&rep.worstEquation);
    if (rep.residual <= options.residualTolerance && lastStep <= options.stepTolerance) break;
    if (k == options.maxIterations) {
      detail::assemblyFail(rep, Status::NoConvergence,
                           "no convergence after " + std::to_string(k) + " iterations: residual " +
                               std::to_string(rep.residual) + " in " + sys.describeEquation(rep.worstEquation) +
                               " (the guess may be too far from any assembly, or the constraints admit none)");
      return out;
    }
    // column scaling D: the damping acts alike on metres and radians of differently sized bodies
    Eigen::VectorXd D = J.colwise().norm().transpose();
    const double dmax = std::max(D.maxCoeff(), 1e-300);
    for (int i = 0; i < n; ++i) D[i] = std::max(D[i], 1e-8 * dmax);
    if (lambda < 0.0) lambda = options.initialDamping;
    // near the solution take undamped steps: Gauss-Newton converges quadratically there
    const double lam = (rep.residual < 1e-6 && !forceDamping) ? 0.0 : lambda;
    A.topRows(m) = J;
    A.bottomRows(n) = (std::sqrt(lam) * D).asDiagonal();
    b.head(m) = phi;
    b.tail(n).setZero();
    Eigen::VectorXd dq;
    if (lam > 0.0) {
      dq = A.colPivHouseholderQr().solve(b);
    } else {
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J);
      dq = cod.solve(phi);
    }
    ++rep.factorizations;
    if (!dq.allFinite()) {
      detail::assemblyFail(rep, Status::SingularJacobian, "the damped Newton correction is not finite");
      return out;
    }
    double trans = 0.0, rot = 0.0;
    for (int i = 0; i < n; ++i) {
      double& largest = (i % 6 < 3) ? trans : rot;
      largest = std::max(largest, std::abs(dq[i]));
    }
    const double scale = std::min({1.0, options.maxTranslationStep / std::max(trans, 1e-300),
                                   options.maxRotationStep / std::max(rot, 1e-300)});
    if (scale < 1.0) {
      dq *= scale;
      ++out.limitedSteps;
    }
    trial = q - dq;
    if (!eval(trial, kEvalPhi | kEvalJacobian)) return out;
    const double tm = data.phi.squaredNorm();
    ++rep.iterations;
    if (tm < merit) {
      q = trial;
      merit = tm;
      J = data.J;
      phi = data.phi;
      lastStep = dq.template lpNorm<Eigen::Infinity>();
      lambda = std::max(lambda / 3.0, 1e-12);
      forceDamping = false;
    } else if (rep.residual <= options.residualTolerance) {
      break;  // at round-off: no step reduces the residual any further
    } else {
      ++out.rejectedSteps;
      if (lam > 0.0) lambda = std::max(lambda * 4.0, 1e-8);
      forceDamping = true;
      lastStep = std::numeric_limits<double>::infinity();
    }
  }
  // how far the bodies moved
  const std::vector<Mat3> a0 = Facts::rotations(sys, guess);
  const std::vector<Mat3> a1 = Facts::rotations(sys, q);
  for (int bdy = 0; bdy < Facts::bodies(sys); ++bdy) {
    out.largestTranslation = std::max(out.largestTranslation, (q.segment<3>(6 * bdy) - guess.segment<3>(6 * bdy)).norm());
    out.largestRotation = std::max(out.largestRotation,
                                   detail::rotationAngle(a0[static_cast<std::size_t>(bdy)].transpose() * a1[static_cast<std::size_t>(bdy)]));
  }
  return out;
}

/// \brief One body whose orientation in a solution is flipped against a reference.
struct AxisFlip {
  int body = -1;               ///< body number
  double angle = 0.0;          ///< rotation from reference to solution, rad (near pi for a flip)
  Vec3 rotationAxis;           ///< its axis, in the body's reference frame
  std::vector<int> reversed;   ///< body axes (0 = x, 1 = y, 2 = z) that point the other way
  std::string message;         ///< in words
};

/// \brief Bodies whose orientation in \p solution differs from \p reference by more than
///        \p thresholdAngle (default 90 degrees): a joint axis fixed along a reversed body axis points the
///        other way, a mirror assembly that satisfies every revolute joint (which holds the axes parallel,
///        not equally directed). \p bodyNames (optional) names the bodies.
template <class Sys>
std::vector<AxisFlip> detectAxisFlips(const Sys& sys, const Eigen::VectorXd& reference, const Eigen::VectorXd& solution,
                                      double thresholdAngle = 0.5 * std::acos(-1.0),
                                      const std::vector<std::string>& bodyNames = {}) {
  using Facts = detail::SystemFacts<Sys>;
  std::vector<AxisFlip> flips;
  const int n = Facts::coordinates(sys);
  if (reference.size() != n || solution.size() != n || !reference.allFinite() || !solution.allFinite()) return flips;
  const std::vector<Mat3> a0 = Facts::rotations(sys, reference);
  const std::vector<Mat3> a1 = Facts::rotations(sys, solution);
  static const char* const axisName[] = {"x", "y", "z"};
  for (int b = 0; b < Facts::bodies(sys); ++b) {
    const Mat3 R = a0[static_cast<std::size_t>(b)].transpose() * a1[static_cast<std::size_t>(b)];
    const double angle = detail::rotationAngle(R);
    if (!(angle > thresholdAngle)) continue;
    AxisFlip f;
    f.body = b;
    f.angle = angle;
    // axis of R: the eigenvector of the symmetric part for eigenvalue 1 (robust near pi)
    const Mat3 S = 0.5 * (R + R.transpose()) - Mat3::Identity() * std::cos(angle);
    int best = 0;
    for (int c = 1; c < 3; ++c)
      if (S.col(c).norm() > S.col(best).norm()) best = c;
    f.rotationAxis = S.col(best).normalized();
    for (int k = 0; k < 3; ++k)
      if (R(k, k) < 0.0) f.reversed.push_back(k);
    std::ostringstream m;
    m.precision(4);
    m << "body " << b;
    if (static_cast<std::size_t>(b) < bodyNames.size() && !bodyNames[static_cast<std::size_t>(b)].empty())
      m << " '" << bodyNames[static_cast<std::size_t>(b)] << "'";
    m << " is turned " << angle * 180.0 / std::acos(-1.0) << " deg from the reference about its axis ("
      << f.rotationAxis.x() << ", " << f.rotationAxis.y() << ", " << f.rotationAxis.z() << "); its";
    for (std::size_t k = 0; k < f.reversed.size(); ++k) m << (k ? " and " : " ") << axisName[f.reversed[k]];
    m << " axis" << (f.reversed.size() > 1 ? "es point" : " points")
      << " the other way: a joint axis fixed along it is flipped (a mirror assembly)";
    f.message = m.str();
    flips.push_back(std::move(f));
  }
  return flips;
}

}  // namespace mbkin
