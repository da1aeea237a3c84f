#pragma once
/// \file
/// \brief Watching a simulation for trouble: Euler-angle singularities (the middle angle near its
///        singular value, with the body named) and lock-up at a toggle position (the conditioning of
///        \f$\Phi_q\f$ collapsing, reported as Status::LockUp with the time and the joints involved).
///
/// The lock-up monitor costs nothing per step: it reads the reciprocal condition estimate that every
/// LU factorization in KinematicSolver already makes (SolveReport::reciprocalCondition). Only when it
/// reports a lock-up does it take one SVD of \f$\Phi_q\f$ to name the joints and bodies involved.

#include <Eigen/Core>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "../solvers/kinematic_solver.hpp"

namespace mbkin {

/// \brief The body whose Euler angles are closest to their singularity.
struct EulerSingularity {
  int body = -1;               ///< body number, -1 for a system without bodies
  std::string bodyName;        ///< the name given, or "body N"
  double measure = 1.0;        ///< \f$|\det G|\f$: \f$|\sin\phi_2|\f$ (proper) or \f$|\cos\phi_2|\f$ (Cardan); 0 is singular
  double middleAngle = 0.0;    ///< the body's \f$\phi_2\f$, rad
  double singularAngle = 0.0;  ///< the nearest singular value of \f$\phi_2\f$, rad (k pi or pi/2 + k pi)
  std::string message;         ///< the body, its sequence, the angle and the singular value, in words
};

namespace detail {
inline std::string bodyLabel(int id, const std::vector<std::string>& names) {
  std::string s = "body " + std::to_string(id);
  if (id >= 0 && static_cast<std::size_t>(id) < names.size() && !names[static_cast<std::size_t>(id)].empty())
    s += " '" + names[static_cast<std::size_t>(id)] + "'";
  return s;
}

// body id of sequence a, whose |det G| at its angles in q is m
inline void considerEuler(int id, const Eigen::VectorXd& q, const std::vector<std::string>& names,
                          EulerSingularity& worst, const EulerAxes& a, double m) {
  const Vec3 phi = q.template segment<3>(6 * id + 3);
  if (worst.body >= 0 && !(m < worst.measure)) return;
  const double pi = std::acos(-1.0);
  worst.body = id;
  worst.bodyName = bodyLabel(id, names);
  worst.measure = m;
  worst.middleAngle = phi[1];
  const bool proper = a.first == a.third;
  worst.singularAngle = proper ? pi * std::round(phi[1] / pi) : pi * std::round((phi[1] - pi / 2) / pi) + pi / 2;
  std::ostringstream s;
  s.precision(4);
  s << worst.bodyName << ": the middle angle of its " << a.first + 1 << "-" << a.second + 1 << "-" << a.third + 1
    << " sequence is phi2 = " << phi[1] << " rad, " << std::abs(phi[1] - worst.singularAngle)
    << " rad from its singular value " << worst.singularAngle << " rad (|det G| = " << m
    << "); choose a sequence whose middle axis the body does not turn about";
  worst.message = s.str();
}

}  // namespace detail

/// \brief The body of \p sys whose Euler angles in \p q are nearest their singularity (smallest
///        singularityMeasure), named with \p bodyNames when given (indexed by body number).
template <class Sys>
EulerSingularity nearestEulerSingularity(const Sys& sys, const Eigen::VectorXd& q,
                                         const std::vector<std::string>& bodyNames = {}) {
  using Facts = detail::SystemFacts<Sys>;
  EulerSingularity w;
  if (q.size() != Facts::coordinates(sys)) {
    w.message = "q has the wrong size";
    return w;
  }
  for (int b = 0; b < Facts::bodies(sys); ++b)
    detail::considerEuler(b, q, bodyNames, w, Facts::sequence(sys, b),
                          Facts::singularityMeasure(sys, b, q.template segment<3>(6 * b + 3)));
  return w;
}

/// \brief An observer for KinematicSolver::simulate() that stops the run (returns false) when a body
///        comes within \p threshold (of \f$|\det G|\f$) of its Euler singularity, and keeps the worst seen.
template <class Sys>
class EulerMonitor {
 public:
  /// \param sys the system, \param threshold stop below this measure, \param bodyNames names by body number
  explicit EulerMonitor(const Sys& sys, double threshold = 1e-3, std::vector<std::string> bodyNames = {})
      : sys_(&sys), threshold_(threshold), names_(std::move(bodyNames)) {}
  /// \brief Checks one state; false (stop) when it is near a singularity.
  bool operator()(const State& s) {
    const EulerSingularity e = nearestEulerSingularity(*sys_, s.q, names_);
    if (e.body >= 0 && (worst_.body < 0 || e.measure < worst_.measure)) {
      worst_ = e;
      worstTime_ = s.t;
    }
    if (e.body >= 0 && e.measure < threshold_) {
      triggered_ = true;
      return false;
    }
    return true;
  }
  /// \brief True when the run was stopped for a singularity.
  bool triggered() const { return triggered_; }
  /// \brief The worst state seen so far.
  const EulerSingularity& worst() const { return worst_; }
  /// \brief Its time, s.
  double worstTime() const { return worstTime_; }

 private:
  const Sys* sys_;
  double threshold_;
  std::vector<std::string> names_;
  EulerSingularity worst_;
  double worstTime_ = 0.0;
  bool triggered_ = false;
};

/// \brief Thresholds of simulateMonitored().
struct MonitorOptions {
  /// A solved step whose reciprocal condition estimate is below this is a lock-up (the pose is a toggle).
  double lockUpReciprocalCondition = 1e-9;
  /// Not read any more: a failed step is diagnosed by KinematicSolver::diagnose(), which brackets
  /// the failure in time and finds a toggle whatever the step (kept so that code setting it compiles).
  double lockUpDrop = 0.1;
  /// A body whose Euler measure \f$|\det G|\f$ falls below this stops the run.
  double eulerSingularityMeasure = 1e-3;
  /// A joint (or body) is named as involved when its share of the singular vector's squared norm is at least this.
  double involvedShare = 0.05;
  /// Names of the bodies by number, for messages (optional).
  std::vector<std::string> bodyNames;
};

/// \brief What is wrong with \p o, naming the field ("" when it is usable): lockUpReciprocalCondition in
///        [0, 1), eulerSingularityMeasure and involvedShare in [0, 1]. simulateMonitored() fails with
///        Status::InvalidInput and this text before the first step.
inline std::string checkOptions(const MonitorOptions& o) {
  const auto inRange = [](double v, double hi, bool closed, const char* name) -> std::string {
    if (v >= 0.0 && (closed ? v <= hi : v < hi)) return "";
    std::ostringstream s;
    s << "MonitorOptions::" << name << " is " << v << ": it must be in [0, " << hi << (closed ? "]" : ")");
    return s.str();
  };
  for (const std::string& e : {inRange(o.lockUpReciprocalCondition, 1.0, false, "lockUpReciprocalCondition"),
                               inRange(o.eulerSingularityMeasure, 1.0, true, "eulerSingularityMeasure"),
                               inRange(o.involvedShare, 1.0, true, "involvedShare")})
    if (!e.empty()) return e;
  return "";
}

/// \brief The joints and bodies of a lock-up.
struct LockUp {
  double t = 0.0;                     ///< time at which the lock-up was detected, s
  double reciprocalCondition = -1.0;  ///< the solver's estimate at the last solved step
  double conditionRatio = 0.0;        ///< smallest / largest singular value of \f$\Phi_q\f$ at the last solved step
  std::vector<int> constraints;       ///< joints and drivers whose equations carry the left singular vector
  std::vector<std::string> joints;    ///< their labels, largest share first
  std::vector<int> bodies;            ///< bodies that move in the right singular vector (the uncontrolled motion)
  std::string message;                ///< all of it in words
};

/// \brief What simulateMonitored() saw.
struct MonitoredRun {
  SolveReport report;                  ///< Success, LockUp, SingularJacobian (Euler), or the solver's failure
  int steps = 0;                       ///< solved steps handed to the observer
  double minReciprocalCondition = 1.0; ///< smallest estimate over the solved steps
  double maxReciprocalCondition = 0.0; ///< largest estimate over the solved steps
  double timeOfMinimum = 0.0;          ///< its time, s
  EulerSingularity worstEuler;         ///< the body nearest its Euler singularity over the run
  double timeOfWorstEuler = 0.0;       ///< its time, s
  bool lockedUp = false;               ///< true when report.status is LockUp
  LockUp lockUp;                       ///< its details when lockedUp
  bool eulerStopped = false;           ///< true when the run stopped at an Euler singularity

  /// \brief True when every point was solved.
  explicit operator bool() const { return report.status == Status::Success; }
};

/// \brief Names the joints and bodies of a (near) singular \f$\Phi_q\f$ at (q, t) from its smallest
///        singular triplet: the left vector weighs equations (grouped by joint), the right one coordinates
///        (grouped by body).
///
/// It evaluates \f$\Phi_q\f$ in a workspace of its own: the Input time functions of an input-driven
/// system read \p inputs there (a solver's KinematicSolver::inputs(); null: their fallback values).
template <class Sys>
LockUp explainSingularity(const Sys& sys, const Eigen::VectorXd& q, double t, const MonitorOptions& options = {},
                          const detail::InputFrame* inputs = nullptr) {
  using Facts = detail::SystemFacts<Sys>;
  LockUp out;
  out.t = t;
  auto data = Facts::data(sys);
  data.inputs = inputs;
  try {
    sys.evaluate(q, t, kEvalJacobian, data);
  } catch (const EvaluationError& e) {
    out.message = e.what();
    return out;
  }
  if (!data.J.allFinite()) {
    out.message = "Phi_q is not finite";
    return out;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(data.J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const Eigen::Index last = sv.size() - 1;
  out.conditionRatio = sv[0] > 0 ? sv[last] / sv[0] : 0.0;
  const Eigen::VectorXd u = svd.matrixU().col(last), v = svd.matrixV().col(last);
  std::vector<std::pair<double, int>> js, bs;
  for (int k = 0; k < Facts::constraintCount(sys); ++k) {
    const int r0 = Facts::rowOffset(sys, k), n = Facts::rowOffset(sys, k + 1) - r0;
    const double share = u.segment(r0, n).squaredNorm();
    if (share >= options.involvedShare) js.emplace_back(share, k);
  }
  for (int b = 0; b < Facts::bodies(sys); ++b) {
    const double share = v.segment(6 * b, 6).squaredNorm();
    if (share >= options.involvedShare) bs.emplace_back(share, b);
  }
  std::sort(js.begin(), js.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::sort(bs.begin(), bs.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::ostringstream m;
  m.precision(4);
  m << "lock-up at t = " << t << " s: Phi_q is (near) singular, smallest/largest singular value " << out.conditionRatio
    << "; joints involved:";
  for (std::size_t k = 0; k < js.size(); ++k) {
    out.constraints.push_back(js[k].second);
    out.joints.push_back(sys.label(js[k].second));
    m << (k ? ", " : " ") << out.joints.back();
  }
  m << "; uncontrolled motion of";
  for (std::size_t k = 0; k < bs.size(); ++k) {
    out.bodies.push_back(bs[k].second);
    m << (k ? ", " : " ") << detail::bodyLabel(bs[k].second, options.bodyNames);
  }
  out.message = m.str();
  return out;
}

/// \brief Kinematic simulation as KinematicSolver::simulate(), watched for lock-up and Euler singularities.
///
/// Each step is seeded from the last by \f$q + h\dot q + \tfrac{h^2}{2}\ddot q\f$ and solved by
/// solver.solve(); \p observer(const State&) sees every solved state (returning false stops the run).
/// The run ends with Status::LockUp (report.message names the time and the joints) when a solved
/// step's reciprocal condition estimate falls below options.lockUpReciprocalCondition, or when a step
/// fails (or is IllConditioned) and KinematicSolver::diagnose() finds a toggle: then lockUp.t is the
/// bracketed time of the toggle, lockUp names the joints at the last reachable pose, and the message
/// gives the drivers' values there. Other failures come back diagnosed as diagnose() words them. With
/// Status::SingularJacobian naming the body when a body's Euler angles come within
/// options.eulerSingularityMeasure of their singularity.
template <class Solver, class Observer>
MonitoredRun simulateMonitored(Solver& solver, const Eigen::VectorXd& guess, const TimeGrid& grid,
                               const MonitorOptions& options, Observer&& observer) {
  using Sys = typename Solver::SystemType;
  const Sys& sys = solver.system();
  MonitoredRun run;
  run.report.t = grid.t0;
  if (const std::string bad = checkOptions(options); !bad.empty()) {
    run.report.status = Status::InvalidInput;
    run.report.message = "monitored simulation refused: " + bad;
    return run;
  }
  int n = 0;
  try {
    n = grid.size();
  } catch (const ModelError& e) {
    run.report.status = Status::InvalidInput;
    run.report.message = e.what();
    return run;
  }
  State s, good;
  s.q = guess;
  s.qd.setZero(detail::SystemFacts<Sys>::coordinates(sys));
  s.qdd.setZero(detail::SystemFacts<Sys>::coordinates(sys));
  double lastRc = -1.0;
  bool haveGood = false;
  const auto lockUpAt = [&](double t, const State& at) {
    run.lockedUp = true;
    run.lockUp = explainSingularity(sys, at.q, at.t, options, solver.inputs());  // the solver's input values
    run.lockUp.t = t;
    run.lockUp.reciprocalCondition = lastRc;
    std::ostringstream m;
    m.precision(6);
    m << "lock-up (toggle position) at t = " << t << " s";
    if (at.t != t) m << " (last solved step t = " << at.t << " s)";
    m << ", reciprocal condition estimate " << lastRc << " (best in the run " << run.maxReciprocalCondition
      << "): " << run.lockUp.message;
    run.lockUp.message = m.str();
    run.report.status = Status::LockUp;
    run.report.t = t;
    run.report.message = run.lockUp.message;
  };
  for (int k = 0; k < n; ++k) {
    const double t = grid.time(k);
    if (k > 0) {
      const double h = t - s.t;
      s.q += h * s.qd + (0.5 * h * h) * s.qdd;
    }
    const SolveReport rep = solver.solve(s, t);
    if (!rep) {
      run.report = rep;
      if (!haveGood || rep.status == Status::InvalidInput) return run;
      // why it failed, independent of the step (KinematicSolver::diagnose): a toggle is bracketed in
      // time and named at the last pose the drivers can reach
      State limit;
      const SolveReport d = solver.diagnose(rep.status == Status::IllConditioned ? s : good, t, rep,
                                            grid.time(n - 1), grid.dt, &limit);
      run.report = d;
      if (d.status == Status::LockUp) {
        lastRc = d.reciprocalCondition;
        lockUpAt(d.limitTime, limit);
        const std::size_t at = d.message.find("; at the limit: ");
        if (at != std::string::npos) run.lockUp.message += d.message.substr(at);
        run.report.message = run.lockUp.message;
      }
      return run;
    }
    if (rep.reciprocalCondition >= 0) lastRc = rep.reciprocalCondition;
    if (lastRc >= 0) {
      if (lastRc < run.minReciprocalCondition) {
        run.minReciprocalCondition = lastRc;
        run.timeOfMinimum = t;
      }
      run.maxReciprocalCondition = std::max(run.maxReciprocalCondition, lastRc);
    }
    run.report = rep;
    good = s;
    haveGood = true;
    const EulerSingularity e = nearestEulerSingularity(sys, s.q, options.bodyNames);
    if (e.body >= 0 && (run.worstEuler.body < 0 || e.measure < run.worstEuler.measure)) {
      run.worstEuler = e;
      run.timeOfWorstEuler = t;
    }
    if (e.body >= 0 && e.measure < options.eulerSingularityMeasure) {
      run.eulerStopped = true;
      run.report.status = Status::SingularJacobian;
      std::ostringstream m;
      m.precision(6);
      m << "Euler-angle singularity at t = " << t << " s: " << e.message;
      run.report.message = m.str();
      return run;
    }
    if (lastRc >= 0 && lastRc < options.lockUpReciprocalCondition) {
      lockUpAt(t, s);
      return run;
    }
    ++run.steps;
    if constexpr (std::is_same_v<decltype(observer(s)), bool>) {
      if (!observer(s)) return run;
    } else {
      observer(s);
    }
  }
  return run;
}

/// \brief simulateMonitored() without an observer.
template <class Solver>
MonitoredRun simulateMonitored(Solver& solver, const Eigen::VectorXd& guess, const TimeGrid& grid,
                               const MonitorOptions& options = {}) {
  return simulateMonitored(solver, guess, grid, options, [](const State&) {});
}

}  // namespace mbkin
