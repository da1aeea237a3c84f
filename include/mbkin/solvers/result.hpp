#pragma once
/// \file
/// \brief What the solvers return: a status, the numbers behind it, and a message naming the cause.

#include <limits>
#include <string>

namespace mbkin {

/// \brief Outcome of a solve, after Eigen's ComputationInfo.
enum class Status {
  Success,           ///< converged to the requested tolerances
  NoConvergence,     ///< Newton-Raphson did not reach the tolerances within the iteration limit
  SingularJacobian,  ///< \f$\Phi_q\f$ is numerically singular (a lock-up or toggle position, or a redundant joint set)
  InvalidInput,      ///< non-finite input, or a constraint that cannot be evaluated (e.g. a time outside a spline)
  LockUp,            ///< the mechanism reached a toggle position (mbkin/analysis/monitor.hpp names the joints)
  IllConditioned     ///< solved, but \f$\Phi_q\f$ is so near singular that the velocities or accelerations are not
                     ///< determined to SolverOptions::resultTolerance by a position within its tolerance
};

/// \brief The name of a status: "success", "no convergence", "singular Jacobian", "invalid input", "lock-up",
///        "ill-conditioned".
inline const char* toString(Status s) {
  switch (s) {
    case Status::Success: return "success";
    case Status::NoConvergence: return "no convergence";
    case Status::SingularJacobian: return "singular Jacobian";
    case Status::InvalidInput: return "invalid input";
    case Status::LockUp: return "lock-up";
    case Status::IllConditioned: return "ill-conditioned";
  }
  return "unknown";
}

/// \brief The analysis a report is about.
enum class Analysis { Position, Velocity, Acceleration };

/// \brief The report of one position, velocity or acceleration solve.
///
/// On failure, message says what failed in words: the analysis, the time, the residual and the
/// joint or driver equation with the largest residual, or the reciprocal condition number.
struct SolveReport {
  Status status = Status::Success;        ///< outcome
  Analysis analysis = Analysis::Position;  ///< which analysis this report is about
  double t = 0.0;                          ///< time of the solve, s
  int iterations = 0;                      ///< Newton corrections taken (0 for velocity and acceleration)
  int factorizations = 0;                  ///< LU factorizations or inversions of \f$\Phi_q\f$ performed
  double residual = 0.0;                   ///< max-norm of the residual at return
  int worstEquation = -1;                  ///< row of \f$\Phi\f$ with the largest residual, or -1
  double reciprocalCondition = -1.0;       ///< estimate for the last factorization, or -1 if none was made
  /// The sensitivity check of an ill-conditioned \f$\Phi_q\f$ (SolverOptions::conditionCheck): the largest
  /// relative change of the velocities or accelerations when the position moves within its
  /// tolerance; -1 when the check did not run.
  double sensitivity = -1.0;
  /// A diagnosed simulation failure (KinematicSolver::diagnose): the last time the drivers could be
  /// followed, s; NaN otherwise.
  double limitTime = std::numeric_limits<double>::quiet_NaN();
  std::string message;                     ///< empty on success; otherwise the cause, in words

  /// \brief True on success.
  explicit operator bool() const { return status == Status::Success; }
};

}  // namespace mbkin
