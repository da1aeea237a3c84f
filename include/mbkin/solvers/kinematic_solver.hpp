#pragma once
/// \file
/// \brief Position, velocity and acceleration analysis and kinematic simulation (Haug 1989, Sect. 3.6
///        and 4.5; spatial: Sect. 9.6), with the linear algebra delegated to a policy.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "../body/kinematics.hpp"
#include "../core/config.hpp"
#include "../core/error.hpp"
#include "../core/resources.hpp"
#include "../linalg/sparse_policy.hpp"
#include "../system/system.hpp"
#include "../time/input.hpp"
#include "result.hpp"

namespace mbkin {

namespace detail {
/// \brief Detects a policy that takes the block pattern of \f$\Phi_q\f$ (a sparse one).
template <class P, class = void>
struct TakesPattern : std::false_type {};
template <class P>
struct TakesPattern<P, std::void_t<decltype(std::declval<P&>().setPattern(0, std::declval<const PatternSpan&>()))>>
    : std::true_type {};
/// \brief A policy whose factorization costs about as little as a solve (a sparse one) says so with
///        `static constexpr bool kCheapFactorization = true;`: the solver then refactorizes at the
///        converged position rather than refining against stale factors.
template <class P, class = void>
struct CheapFactorization : std::false_type {};
template <class P>
struct CheapFactorization<P, std::enable_if_t<P::kCheapFactorization>> : std::true_type {};

/// \brief A policy that factorizes \f$\Phi_q\f$ where the evaluation wrote it (a sparse one) says so
///        with `static constexpr bool kFactorsInPlace = true;` and offers jacobianSlots() and
///        factorizeInPlace() (see SparseLUPolicy): then the solver's evaluations of \f$\Phi_q\f$ in
///        full Newton go straight into the policy's factor storage.
template <class P, class = void>
struct FactorsInPlace : std::false_type {};
template <class P>
struct FactorsInPlace<P, std::enable_if_t<P::kFactorsInPlace>> : std::true_type {};

/// \brief Detects a policy with `solveTransposed(b, x)`, x = \f$\Phi_q^{-T}\f$ b with its factors: the
///        sensitivity check then names the equations of the weakest direction.
template <class P, class = void>
struct HasTransposedSolve : std::false_type {};
template <class P>
struct HasTransposedSolve<P, std::void_t<decltype(std::declval<P&>().solveTransposed(
                                 std::declval<const Eigen::VectorXd&>(), std::declval<Eigen::VectorXd&>()))>>
    : std::true_type {};

/// \brief True when every entry of \p v is finite: a sum (Eigen's, vectorized in independent
///        chains), which NaN and inf propagate into. It can also overflow on finite entries near the
///        largest double, so false only means "look closer" (a caller that names the bad entry
///        searches for it anyway).
inline bool probablyAllFinite(const Eigen::VectorXd& v) { return std::isfinite(v.sum()); }
inline bool allFinite(const Eigen::VectorXd& v) { return probablyAllFinite(v) || v.allFinite(); }
}  // namespace detail

/// \brief How the Newton correction is computed.
enum class NewtonStep {
  /// Factorize \f$\Phi_q\f$ by LU at every iteration and solve: full Newton, quadratic convergence.
  LUSolve,
  /// The paper's step: \f$\Delta q = -\Phi_q^{-1}\Phi\f$ with the inverse kept across iterations and
  /// time steps while convergence stays fast (modified Newton); refreshed when it slows down.
  InverseJacobian
};

/// \brief Tolerances and choices of the solver.
struct SolverOptions {
  /// Converged when the max-norm of \f$\Phi\f$ is at most this (units of the equations: m, m^2 or 1).
  double residualTolerance = 1e-12;
  /// ... and the max-norm of the last Newton correction is at most this (m or rad). With quadratic
  /// convergence the error left after a correction of 1e-6 is of order 1e-12 times the curvature.
  double stepTolerance = 1e-6;
  /// Newton corrections allowed per position solve.
  int maxIterations = 25;
  /// LU solve (default) or the kept inverse Jacobian.
  NewtonStep step = NewtonStep::LUSolve;
  /// InverseJacobian: the kept inverse is refreshed when a correction is not at least this much
  /// smaller than the one before (a contraction factor; 0.25 keeps convergence close to quadratic).
  double refreshRatio = 0.25;
  /// \f$\Phi_q\f$ counts as singular when the reciprocal condition estimate of its factorization is below this.
  double singularTolerance = 1e-13;
  /// Where the reciprocal condition estimate of \f$\Phi_q\f$ is below this, a solve checks how much its
  /// velocities and accelerations depend on where the position solve stopped: it solves them again
  /// at a pose moved within residualTolerance along \f$\Phi_q\f$'s weakest direction (about one more
  /// step's work, only there). 0 turns the check off.
  double conditionCheck = 1e-2;
  /// ... and reports Status::IllConditioned when they change by more than this, relative to the
  /// largest velocity \f$\|\dot q\|_\infty\f$ (for the accelerations: \f$\max(\|\ddot q\|_\infty,
  /// \|\dot q\|_\infty^2)\f$, docs/robustness.md).
  double resultTolerance = 1e-6;
  /// The most memory, in bytes, the storing simulate(guess, grid) may keep: it estimates its states
  /// (grid.size() times sizeof(State) and three vectors of the coordinates) before solving and,
  /// above this, returns Status::InvalidInput stating the estimate, solving nothing. The observer
  /// overload stores nothing and is not limited. 0 means no limit; the default is 4 GiB.
  double maxStoredBytes = 4.0 * kGiB;
};

/// \brief What is wrong with \p o, naming the field ("" when every field is usable): the tolerances
///        finite and positive (singularTolerance below 1), maxIterations 0 or more, refreshRatio in
///        (0, 1], conditionCheck in [0, 1], maxStoredBytes 0 or more (not NaN). Every solve checks its options first and fails with Status::InvalidInput and this
///        text rather than iterate with them.
inline std::string checkOptions(const SolverOptions& o) {
  const auto number = [](double x) {
    std::ostringstream s;
    s << x;
    return s.str();
  };
  if (!(std::isfinite(o.residualTolerance) && o.residualTolerance > 0.0))
    return "SolverOptions::residualTolerance is " + number(o.residualTolerance) + ": it must be a finite number > 0";
  if (!(std::isfinite(o.stepTolerance) && o.stepTolerance > 0.0))
    return "SolverOptions::stepTolerance is " + number(o.stepTolerance) + ": it must be a finite number > 0";
  if (o.maxIterations < 0)
    return "SolverOptions::maxIterations is " + std::to_string(o.maxIterations) + ": it must be 0 or more";
  if (!(o.refreshRatio > 0.0 && o.refreshRatio <= 1.0))
    return "SolverOptions::refreshRatio is " + number(o.refreshRatio) + ": it must be in (0, 1]";
  if (!(o.singularTolerance >= 0.0 && o.singularTolerance < 1.0))
    return "SolverOptions::singularTolerance is " + number(o.singularTolerance) + ": it must be in [0, 1)";
  if (!(o.conditionCheck >= 0.0 && o.conditionCheck <= 1.0))
    return "SolverOptions::conditionCheck is " + number(o.conditionCheck) + ": it must be in [0, 1]";
  if (!(std::isfinite(o.resultTolerance) && o.resultTolerance > 0.0))
    return "SolverOptions::resultTolerance is " + number(o.resultTolerance) + ": it must be a finite number > 0";
  if (!(o.maxStoredBytes >= 0.0))
    return "SolverOptions::maxStoredBytes is " + number(o.maxStoredBytes) + ": it must be 0 (no limit) or more bytes";
  return "";
}

/// \brief Times t0, t0 + dt, ..., up to t1 (the last point is t1 when dt divides the span, within round-off).
struct TimeGrid {
  double t0 = 0.0;   ///< first time, s
  double t1 = 0.0;   ///< last time, s
  double dt = 1e-3;  ///< step, s

  /// \brief Number of points.
  /// \throws ModelError for a non-finite or non-positive step, t1 < t0, or more points than an int
  ///         counts (simulate() and simulateMonitored() catch it and return Status::InvalidInput)
  int size() const {
    if (!(std::isfinite(t0) && std::isfinite(t1) && std::isfinite(dt)) || !(dt > 0.0) || t1 < t0)
      throw ModelError("mbkin::TimeGrid: needs finite t0 <= t1 and dt > 0");
    const double points = std::floor((t1 - t0) / dt + 1e-9);
    // converting a count beyond int to int would be undefined behaviour (found by the fuzzer)
    if (!(points < static_cast<double>(std::numeric_limits<int>::max())))
      throw ModelError("mbkin::TimeGrid: (t1 - t0) / dt gives more points than an int can count");
    return static_cast<int>(points) + 1;
  }
  /// \brief Time of point \p k.
  double time(int k) const { return t0 + k * dt; }
};

/// \brief Positions, velocities and accelerations of the whole system at one time.
struct State {
  double t = 0.0;           ///< time, s
  Eigen::VectorXd q;        ///< coordinates
  Eigen::VectorXd qd;       ///< velocities
  Eigen::VectorXd qdd;      ///< accelerations
  int iterations = 0;       ///< Newton corrections this step took
  double residual = 0.0;    ///< max-norm of \f$\Phi\f$ at the solution

  /// \brief The kinematics of body \p b (Body<...> or Ground) in this state.
  template <class B>
  BodyKinematics body(B b) const {
    return bodyKinematics(b, q, qd, qdd);
  }
};

/// \brief The outcome of a kinematic simulation: every step solved, or the steps up to the failure.
struct SimulationResult {
  std::vector<State> steps;  ///< one state per time point that was solved
  SolveReport report;        ///< the failing step's report, or the last step's on success
  int totalIterations = 0;   ///< Newton corrections over all steps
  int maxIterations = 0;     ///< most Newton corrections in one step
  double maxResidual = 0.0;  ///< largest final residual over all steps

  /// \brief True when every time point was solved.
  explicit operator bool() const { return report.status == Status::Success; }
  /// \brief The failure message ("" on success).
  const std::string& error() const { return report.message; }
};

namespace detail {

/// \brief The SystemTable of system type \p Sys (its workspace is a Sys::Data).
template <class Sys>
struct SystemTableOf {
  static void evaluate(const void* sys, const Eigen::VectorXd& q, const Eigen::VectorXd* qd, double t, unsigned flags,
                       bool near, SystemBuffers& d) {
    const Sys& s = *static_cast<const Sys*>(sys);
    auto& data = static_cast<typename Sys::Data&>(d);
    if (qd)
      s.evaluate(q, *qd, t, flags, data);
    else if (near)
      s.evaluateNear(q, t, flags, data);
    else
      s.evaluate(q, t, flags, data);
  }
  static void evaluateAt(const void* sys, double t, unsigned flags, SystemBuffers& d) {
    static_cast<const Sys*>(sys)->evaluateAt(t, flags, static_cast<typename Sys::Data&>(d));
  }
  static void setVelocities(const void*, const Eigen::VectorXd& qd, SystemBuffers& d) {
    Sys::setVelocities(qd, static_cast<typename Sys::Data&>(d));
  }
  static std::string describeEquation(const void* sys, int row) {
    return static_cast<const Sys*>(sys)->describeEquation(row);
  }
  static std::string describeCoordinate(const void*, int index) { return Sys::describeCoordinate(index); }
  static std::string wrongRoot(const void* sys, const SystemBuffers& d, double t) {
    return static_cast<const Sys*>(sys)->wrongRoot(static_cast<const typename Sys::Data&>(d), t);
  }
  static double drivenValue(const void* sys, int row, double t, const InputFrame* inputs) {
    double v = std::numeric_limits<double>::quiet_NaN();
    if (row < 0 || row >= Sys::kEquations) return v;
    static_cast<const Sys*>(sys)->visit(Sys::constraintOfRow(row),
                                        [&](const auto& c, int) { v = drivenValueOf(c, t, inputs); });
    return v;
  }
  static constexpr SystemTable kTable{Sys::kCoordinates,
                                      PatternSpan{Sys::kJacobianEntries.data(), Sys::kJacobianEntries.size()},
                                      &evaluate,
                                      &evaluateAt,
                                      &setVelocities,
                                      &describeEquation,
                                      &describeCoordinate,
                                      Sys::kHasSecondRoots ? &wrongRoot : nullptr,
                                      &drivenValue};
};

/// \brief How KinematicSolver reaches a system type: a compile-time System through its static
///        SystemTableOf and default-constructed workspace; a system with a table of its own
///        (RuntimeSystem: `const SystemTable& table() const`, a `Data(const Sys&)` workspace) through those.
template <class Sys, class = void>
struct SystemAccess {
  static constexpr int kSize = Sys::kCoordinates;
  static constexpr bool kDetermined = Sys::kDetermined;
  static const SystemTable* table(const Sys&) { return &SystemTableOf<Sys>::kTable; }
  static typename Sys::Data data(const Sys&) { return typename Sys::Data(); }
};
template <class Sys>
struct SystemAccess<Sys, std::void_t<decltype(std::declval<const Sys&>().table())>> {
  static constexpr int kSize = -1;
  static constexpr bool kDetermined = true;  // checked at run time, by table()
  static const SystemTable* table(const Sys& s) { return &s.table(); }
  static typename Sys::Data data(const Sys& s) { return typename Sys::Data(s); }
};

/// \brief Everything of KinematicSolver that does not depend on the system type: the Newton
///        iteration, the linear solves, the simulation loop and the messages, compiled once per
///        policy rather than once per system and policy (docs/design.md, "Compile time").
///
/// It works on the system through a SystemTable and on a workspace (SystemBuffers) that the
/// derived KinematicSolver owns and binds.
template <class Policy>
class SolverCore {
 public:
  /// \brief The policy type.
  using PolicyType = Policy;

  SolverCore(const void* system, const SystemTable* table, SolverOptions options, Policy policy)
      : system_(system), table_(table), opt_(options), policy_(std::move(policy)) {
    const int n = table_->size;
    if constexpr (TakesPattern<Policy>::value)
      policy_.setPattern(n, table_->pattern);
    else
      policy_.resize(n);
    dq_.setZero(n);
    tmp_.setZero(n);
    rhs_.setZero(n);
  }

  /// \brief Position analysis: solves \f$\Phi(q, t) = 0\f$ by Newton-Raphson from the guess in \p q.
  ///
  /// On success \p q holds the solution. On failure \p q holds the last iterate and the report names
  /// the cause.
  SolveReport solvePosition(Eigen::VectorXd& q, double t) {
    SolveReport rep = begin(Analysis::Position, t);
    if (!optionsUsable(rep)) return rep;
    if (!checkVector(q, "the position guess q", rep)) return rep;
    double lastStep = 0.0, lastResidual = std::numeric_limits<double>::infinity();
    double earlier[3] = {lastResidual, lastResidual, lastResidual};  // the residuals of the last three iterates
    // Full Newton needs Phi_q at every iterate, and the velocity solve needs it at the last one:
    // evaluating both together shares the point and vector terms. nu comes along (the drivers' rows
    // only, a few operations with the time functions' values at hand), so that the last iterate's
    // evaluation also holds the velocity solve's right-hand side.
    const unsigned flags =
        opt_.step == NewtonStep::LUSolve ? (kEvalPhi | kJacobianFlag | kEvalNu) : unsigned(kEvalPhi);
    for (int k = 0;; ++k) {
      // every iterate is close to the pose of the last evaluation (the previous step's, for the
      // predicted pose of a simulation step; the last iterate's after that): its trigonometry is an
      // update of the last one's where the angles moved little (System::evaluateNear)
      if (!evaluate(q, nullptr, t, flags, rep, true)) return rep;
      rep.residual = maxAbs(data_->phi, rep.worstEquation);
      if (!std::isfinite(rep.residual)) return failNonFinite(rep, "residual");
      if (rep.residual <= opt_.residualTolerance && lastStep <= opt_.stepTolerance) {
        // a root of Phi that is not the pose asked for (a rotation driver at its angle + pi) is no success
        if (table_->wrongRoot) {
          const std::string why = table_->wrongRoot(system_, *data_, t);
          if (!why.empty()) return fail(rep, Status::NoConvergence, why);
        }
        return rep;
      }
      // diagnose()'s bisection gives up on an iteration that stalls: beyond a toggle there is no root,
      // and the iterates wander until maxIterations. Newton converging to a root, even to the double
      // root at a toggle (linear, ratio 1/2), cuts the residual far below 0.9 in three iterations.
      if (stallStop_) {
        if (k >= 3 && rep.residual > 0.9 * earlier[k % 3])
          return fail(rep, Status::NoConvergence, "the iteration stalls: residual " + num(rep.residual));
        earlier[k % 3] = rep.residual;
      }
      if (k == opt_.maxIterations) {
        return fail(rep, Status::NoConvergence,
                    "no convergence after " + std::to_string(k) + " iterations: residual " + num(rep.residual) +
                        " in " + describeEquation(rep.worstEquation));
      }
      // A kept inverse that stopped contracting the residual is refreshed before it is used again.
      if (opt_.step == NewtonStep::InverseJacobian && k > 0 && rep.residual > lastResidual) inverseStale_ = true;
      lastResidual = rep.residual;
      if (!newtonCorrection(t, rep)) return rep;
      const double step = dq_.template lpNorm<Eigen::Infinity>();
      if (opt_.step == NewtonStep::InverseJacobian && k > 0 && step > opt_.refreshRatio * lastStep)
        inverseStale_ = true;
      q -= dq_;
      lastStep = step;
      ++rep.iterations;
    }
  }

  /// \brief Velocity analysis: solves \f$\Phi_q\dot q = \nu = -\Phi_t\f$ at a solved position q.
  SolveReport solveVelocity(const Eigen::VectorXd& q, double t, Eigen::VectorXd& qd) {
    SolveReport rep = begin(Analysis::Velocity, t);
    if (!optionsUsable(rep)) return rep;
    if (!checkVector(q, "the position q", rep)) return rep;
    if (!evaluate(q, nullptr, t, kEvalJacobian | kEvalNu, rep)) return rep;
    if (!linearSolve(data_->nu, qd, "nu", rep)) return rep;
    sensitivityCheck(q, t, qd, nullptr, false, rep);
    return rep;
  }

  /// \brief Acceleration analysis: solves \f$\Phi_q\ddot q = \gamma\f$ at a solved position and velocity.
  SolveReport solveAcceleration(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t, Eigen::VectorXd& qdd) {
    SolveReport rep = begin(Analysis::Acceleration, t);
    if (!optionsUsable(rep)) return rep;
    if (!checkVector(q, "the position q", rep) || !checkVector(qd, "the velocity qd", rep)) return rep;
    if (!evaluate(q, &qd, t, kEvalJacobian | kEvalGamma, rep)) return rep;
    if (!linearSolve(data_->gamma, qdd, "gamma", rep)) return rep;
    sensitivityCheck(q, t, qd, &qdd, true, rep);  // at the given velocities
    return rep;
  }

  /// \brief Position, velocity and acceleration at time \p t, from the guess in \p s.q; sets s.t.
  ///
  /// The Jacobian of the velocity solve is reused by the acceleration solve.
  SolveReport solve(State& s, double t) {
    s.t = t;
    SolveReport rep = solvePosition(s.q, t);
    s.iterations = rep.iterations;
    s.residual = rep.residual;
    if (!rep) return rep;
    // The body states in data_ are those of the converged q, and with full Newton the last
    // evaluation there made Phi_q and nu; otherwise they are added without redoing the trigonometry.
    SolveReport v = begin(Analysis::Velocity, t);
    if (opt_.step != NewtonStep::LUSolve && !evaluateAt(t, kEvalJacobian | kEvalNu, v)) return v;
    // Cheap factorizations are redone at the converged q: one refactorization instead of a refinement
    // step (a solve and a product) in each of the velocity and acceleration solves.
    if constexpr (CheapFactorization<Policy>::value)
      if (opt_.step == NewtonStep::LUSolve && !factorsFresh_ && !refresh(v)) return v;
    v = linearSolve(data_->nu, s.qd, "nu", v);
    if (!v) return v;
    SolveReport a = begin(Analysis::Acceleration, t);
    table_->setVelocities(system_, s.qd, *data_);  // qd is the velocity solve's, checked finite there
    if (!evaluateAt(t, kEvalGamma, a)) return a;  // Phi_q is the one the velocity solve used
    a = linearSolve(data_->gamma, s.qdd, "gamma", a);
    if (!a) return a;
    rep.factorizations += v.factorizations + a.factorizations;
    // the estimate of the factors the velocities and accelerations were solved with
    rep.reciprocalCondition = lastRc_;
    sensitivityCheck(s.q, t, s.qd, &s.qdd, false, rep);  // fails rep as the velocity or acceleration analysis
    return rep;
  }

  /// \brief Kinematic simulation: solves every point of \p grid, each step seeded from the last by
  ///        \f$q + h\dot q + \tfrac{h^2}{2}\ddot q\f$, and hands each state to \p observer.
  ///
  /// \p observer is called as observer(const State&); if it returns bool, false stops the run
  /// (reported as success up to that step). Nothing is stored: use this for long runs.
  /// \return the failing step's report, or the last step's
  template <class Observer>
  SolveReport simulate(const Eigen::VectorXd& guess, const TimeGrid& grid, Observer&& observer) {
    int n = 0;
    SolveReport rep = begin(Analysis::Position, grid.t0);
    try {
      n = grid.size();
    } catch (const ModelError& e) {
      return fail(rep, Status::InvalidInput, e.what());
    }
    State s;
    s.q = guess;
    s.qd.setZero(table_->size);
    s.qdd.setZero(table_->size);
    for (int k = 0; k < n; ++k) {
      const double t = grid.time(k);
      const double tLast = s.t;
      if (k > 0) {
        const double h = t - s.t;
        lastQ_.swap(s.q);  // the solved pose, kept for diagnose() if this step fails
        s.q = lastQ_ + (h * s.qd + (0.5 * h * h) * s.qdd);  // summed as q += (...) would: the same bits
      }
      rep = solve(s, t);
      if (!rep) {
        if (k == 0 || rep.status == Status::InvalidInput) return rep;
        const double tEnd = grid.time(n - 1);
        if (rep.status == Status::IllConditioned) return diagnose(s, t, rep, tEnd, grid.dt);
        State good;
        good.t = tLast;
        good.q = lastQ_;
        if (rep.analysis == Analysis::Position) good.qd = s.qd;  // the velocities of the solved step, unchanged
        return diagnose(good, t, rep, tEnd, grid.dt);
      }
      if constexpr (std::is_same_v<decltype(observer(s)), bool>) {
        if (!observer(s)) return rep;
      } else {
        observer(s);
      }
    }
    return rep;
  }

  /// \brief Kinematic simulation that keeps every state (see the observer overload).
  ///
  /// The states are estimated first: grid.size() times (sizeof(State) and three vectors of the
  /// coordinates, each with its heap block's bookkeeping), storedBytes(). Above
  /// SolverOptions::maxStoredBytes (4 GiB by default; 0: no limit) nothing is solved or allocated and
  /// the report is Status::InvalidInput, stating the estimate, the steps and the coordinates, and
  /// the ways on: the observer overload (which stores nothing), a coarser grid, or a larger limit.
  /// Within it the steps are reserved up front; with no limit they grow as the run goes, as the
  /// estimate may be beyond what the machine has.
  SimulationResult simulate(const Eigen::VectorXd& guess, const TimeGrid& grid) {
    SimulationResult out;
    int points = 0;
    try {
      points = grid.size();
    } catch (const ModelError&) {
      points = 0;  // the observer overload reports the grid
    }
    if (points > 0) {
      const double bytes = storedBytes(points);
      if (opt_.maxStoredBytes > 0.0 && bytes > opt_.maxStoredBytes) {
        out.report = begin(Analysis::Position, grid.t0);
        std::ostringstream m;
        m << "simulate(guess, grid) would keep about " << formatBytes(bytes) << " (" << points << " steps of "
          << table_->size << " coordinates, their positions, velocities and accelerations), more than "
          << "SolverOptions::maxStoredBytes = " << formatBytes(opt_.maxStoredBytes)
          << ": use simulate(guess, grid, observer), which stores nothing, a coarser grid, or raise "
             "SolverOptions::maxStoredBytes (0: no limit)";
        fail(out.report, Status::InvalidInput, m.str());
        return out;
      }
      if (opt_.maxStoredBytes > 0.0) out.steps.reserve(static_cast<std::size_t>(points));  // checked above
    }
    out.report = simulate(guess, grid, [&](const State& s) {
      out.steps.push_back(s);
      out.totalIterations += s.iterations;
      out.maxIterations = std::max(out.maxIterations, s.iterations);
      out.maxResidual = std::max(out.maxResidual, s.residual);
    });
    return out;
  }

  /// \brief The memory, in bytes, the storing simulate() keeps for \p steps states of this system:
  ///        each a State and its three vectors of coordinates (q, qd, qdd), with about 16 bytes of
  ///        heap bookkeeping per vector (what SolverOptions::maxStoredBytes is compared with).
  double storedBytes(double steps) const {
    const double perVector = 8.0 * table_->size + 16.0;
    return steps * (static_cast<double>(sizeof(State)) + 3.0 * perVector);
  }

  /// \brief Why a simulation failed (the monitor's and simulate()'s diagnosis): brackets the failure
  ///        in time and tells a toggle from a plain convergence failure, independent of the step size.
  ///
  /// \p solved is the last solved state (its q, and qd when known, for the predictor) and \p failure the
  /// report of the step to \p tFailed. Bisection between solved.t and tFailed, with position solves
  /// continued from the last one that converged, finds the last time t* the drivers can be followed
  /// (to 1e-12 s relative). If \f$\Phi_q\f$ has become singular there (its reciprocal condition estimate
  /// below 1e-3 of the one at solved.t or a step before it, or below 1e-9), it is a toggle: Status::LockUp, naming the
  /// equations of the weakest direction and the drivers' values at t* and at tFailed (the value
  /// asked for beyond their reach). Otherwise Status::NoConvergence says that it is not a toggle,
  /// where the failure begins and whether smaller steps reach tFailed. An IllConditioned failure
  /// (\p solved is then the flagged state itself) is first followed forward in steps of \p step up to
  /// \p tEnd, positions only, to the first time that cannot be solved; if there is none, it stands.
  /// InvalidInput failures are returned as they are. SolveReport::limitTime is t*; \p limit, when
  /// given, gets the pose there.
  MBKIN_NOINLINE SolveReport diagnose(const State& solved, double tFailed, const SolveReport& failure, double tEnd,
                                      double step, State* limit = nullptr) {
    if (failure.status == Status::InvalidInput || failure.status == Status::Success) return failure;
    const SolverOptions saved = opt_;
    struct Restore {
      SolverOptions& o;
      const SolverOptions& v;
      ~Restore() { o = v; }
    } restore{opt_, saved};
    opt_.conditionCheck = 0.0;  // positions and the predictor's velocities only
    opt_.maxIterations = std::max(opt_.maxIterations, 50);
    opt_.step = NewtonStep::LUSolve;
    struct StallRestore {
      bool& on;
      ~StallRestore() { on = false; }
    } stallRestore{stallStop_};
    const int n = table_->size;
    State lo;
    lo.t = solved.t;
    lo.q = solved.q;
    if (solved.qd.size() == n && allFinite(solved.qd)) lo.qd = solved.qd;
    // the conditioning to compare with: at the last solved pose, or one step before it when that is
    // better (the last solved pose may itself be the toggle: a grid time that hits it)
    double rcFrom = conditionAt(lo.q, lo.t), tFrom = lo.t;
    {
      State back = lo;
      back.qd.resize(0);
      const double span = std::max(tFailed - lo.t, step > 0.0 ? step : 0.0);
      if (span > 0.0 && reach(back, lo.t - span)) {
        const double rcBack = conditionAt(back.q, back.t);
        if (rcBack > rcFrom) {
          rcFrom = rcBack;
          tFrom = back.t;
        }
      }
    }
    double hi = tFailed;
    if (failure.status == Status::IllConditioned) {
      // follow the drivers forward to the first time they cannot be followed
      hi = std::numeric_limits<double>::quiet_NaN();
      const double h = step > 0.0 ? step : 1e-3;
      for (int k = 1; k <= 100000; ++k) {
        const double t = std::min(solved.t + k * h, tEnd);
        if (!(t > lo.t)) break;
        State trial = lo;
        if (!reach(trial, t)) {
          hi = t;
          break;
        }
        lo = trial;
        if (t >= tEnd) break;
      }
      if (!std::isfinite(hi)) return failure;  // solvable all the way: the ill-conditioning is the finding
    }
    // the bisection's solves that fail (all those beyond the toggle) stop as soon as they stall; the
    // step back above needs every iteration, from a pose that may be the toggle itself
    stallStop_ = true;
    const double tBeyond = hi;  // the first time found that cannot be reached: what was asked there
    const double tol = 1e-12 * std::max(1.0, std::abs(hi));
    for (int k = 0; k < 200 && hi - lo.t > tol; ++k) {
      const double mid = lo.t + 0.5 * (hi - lo.t);
      State trial = lo;
      if (reach(trial, mid))
        lo = trial;
      else
        hi = mid;
    }
    const double rcLimit = conditionAt(lo.q, lo.t);
    std::vector<int> rows;
    if (rcLimit > 0.0) rows = weakestRows();
    if (limit) {
      *limit = lo;
      limit->qdd.resize(0);
    }
    SolveReport out = failure;
    out.t = tFailed;
    out.limitTime = lo.t;
    out.reciprocalCondition = rcLimit;
    std::ostringstream m;
    m.precision(8);
    const bool singular = rcLimit < 1e-3 * rcFrom || rcLimit < 1e-9;
    if (singular) {
      out.status = Status::LockUp;
      m << "lock-up at t = " << lo.t << " s: the mechanism reaches a toggle (limit position) there and cannot follow "
        << "its drivers further: Phi_q becomes singular (reciprocal condition estimate " << num(rcLimit) << ", against "
        << num(rcFrom) << " at t = " << tFrom << " s); nearest to singular: " << describeRows(rows)
        << "; at the limit: " << driverValues(rows, lo.t, tBeyond);
    } else {
      out.status = Status::NoConvergence;
      State again = lo;
      const bool smaller = failure.status != Status::IllConditioned && reach(again, tBeyond);
      m << "not a toggle: Phi_q stays regular (reciprocal condition estimate " << num(rcLimit) << ") up to t = " << lo.t
        << " s, ";
      if (smaller)
        m << "and the pose at t = " << tFailed << " s is reached in smaller steps: the step of the simulation is too "
          << "large for the drivers' motion here (use a smaller dt)";
      else
        m << "where the failure begins (located to " << num(tol) << " s): a driver or time function that jumps there, "
          << "or a pose that does not exist beyond it";
      m << "; the failed solve: " << failure.message;
    }
    out.message.clear();
    out.analysis = Analysis::Position;
    fail(out, out.status, m.str());
    if (!singular) out.analysis = failure.analysis;
    return out;
  }

  /// \brief The options.
  const SolverOptions& options() const { return opt_; }
  /// \brief Changes the options (the kept factors stay valid).
  void setOptions(const SolverOptions& o) {
    opt_ = o;
    checkedMove_ = -1.0;  // the next check runs with the new tolerances
  }
  /// \brief The policy (for example to query an OpenCL device).
  Policy& policy() { return policy_; }
  /// \brief Makes \p values (\p count slots, with their \p rates and second rates \p accelerations,
  ///        or null for zero) the input values that the Input time functions of the system's drivers
  ///        read in this solver's solves, until setInputs() or clearInputs() is called again.
  ///
  /// The values travel with this solver's workspace (SystemData::inputs), not with the thread or the
  /// system: solvers of one system on different threads each solve with their own. The arrays are
  /// not copied and must outlive the solves that read them (and a data() call that evaluates the
  /// dense \f$\Phi_q\f$ on demand, which reads the inputs set at that call). Without inputs an Input
  /// gives its fallback.
  void setInputs(const double* values, int count, const double* rates = nullptr,
                 const double* accelerations = nullptr) {
    inputs_ = InputFrame{values, rates, accelerations, count};
    haveInputs_ = true;
    pointInputs();
  }
  /// \brief Solves without input values again: every Input gives its fallback.
  void clearInputs() {
    inputs_ = InputFrame{};
    haveInputs_ = false;
    pointInputs();
  }
  /// \brief The input values set by setInputs(), or null when none are set.
  const InputFrame* inputs() const { return haveInputs_ ? &inputs_ : nullptr; }

  /// \brief Forgets kept factors and the kept inverse (the next solve factorizes afresh).
  void reset() {
    checkedMove_ = -1.0;
    haveFactors_ = false;
    inverseStale_ = true;
    factorsFresh_ = false;
  }

 protected:
  /// \brief Points the core at its workspace (the derived solver's, after construction and copies).
  void bind(SystemBuffers& data) {
    data_ = &data;
    pointInputs();
  }

  /// \brief With a policy that takes \f$\Phi_q\f$ into its factors (SparseLUPolicy), the Newton
  ///        iterations write no dense \f$\Phi_q\f$: this evaluates it, at the body states of the
  ///        last evaluation, when the dense one is asked for.
  void refreshDenseJacobian() const {
    if (denseJacobianStale_) {
      denseJacobianStale_ = false;
      pointInputs();
      try {
        table_->evaluateAt(system_, jacobianTime_, kEvalJacobian, *data_);
      } catch (const EvaluationError&) {  // cannot happen where the same evaluation just succeeded
      }
    }
  }

 private:
  std::string describeEquation(int row) const { return table_->describeEquation(system_, row); }

  // False, with the report failed as InvalidInput naming the field, for options no solve can use.
  bool optionsUsable(SolveReport& rep) const {
    // the common case in two comparisons; checkOptions() words the fault
    if (opt_.residualTolerance > 0.0 && opt_.stepTolerance > 0.0 && opt_.maxIterations >= 0 &&
        opt_.residualTolerance < std::numeric_limits<double>::infinity() &&
        opt_.stepTolerance < std::numeric_limits<double>::infinity() && opt_.refreshRatio > 0.0 &&
        opt_.refreshRatio <= 1.0 && opt_.singularTolerance >= 0.0 && opt_.singularTolerance < 1.0 &&
        opt_.conditionCheck >= 0.0 && opt_.conditionCheck <= 1.0 && opt_.resultTolerance > 0.0 &&
        opt_.resultTolerance < std::numeric_limits<double>::infinity() && opt_.maxStoredBytes >= 0.0)
      return true;
    fail(rep, Status::InvalidInput, checkOptions(opt_));
    return false;
  }

  SolveReport begin(Analysis a, double t) const {
    SolveReport r;
    r.analysis = a;
    r.t = t;
    return r;
  }

  static const char* analysisName(Analysis a) {
    switch (a) {
      case Analysis::Position: return "position analysis";
      case Analysis::Velocity: return "velocity analysis";
      case Analysis::Acceleration: return "acceleration analysis";
    }
    return "analysis";
  }

  static std::string num(double v) {
    std::ostringstream s;
    s.precision(3);
    s << v;
    return s.str();
  }

  SolveReport& fail(SolveReport& rep, Status st, const std::string& why) const {
    rep.status = st;
    std::ostringstream s;
    s.precision(12);
    s << analysisName(rep.analysis) << " failed at t = " << rep.t << " s: " << why;
    rep.message = s.str();
    return rep;
  }

  SolveReport& failNonFinite(SolveReport& rep, const char* what) const {
    int row = -1;
    for (int i = 0; i < data_->phi.size() && row < 0; ++i)
      if (!std::isfinite(what[0] == 'r' ? data_->phi[i] : tmp_[i])) row = i;
    rep.worstEquation = row;
    return fail(rep, Status::InvalidInput,
                std::string("non-finite ") + what + " in " + describeEquation(row) +
                    " (check the model's parameters and the drivers' values)");
  }

  bool checkVector(const Eigen::VectorXd& v, const char* what, SolveReport& rep) const {
    const int n = table_->size;
    if (v.size() != n) {
      fail(rep, Status::InvalidInput,
           std::string(what) + " has " + std::to_string(v.size()) + " entries, the system has " +
               std::to_string(n) + " coordinates");
      return false;
    }
    if (probablyAllFinite(v)) return true;
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(v[i])) {
        fail(rep, Status::InvalidInput, std::string(what) + " is not finite at " + table_->describeCoordinate(system_, i));
        return false;
      }
    return true;
  }

  bool evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd* qd, double t, unsigned flags, SolveReport& rep,
                bool near = false) {
    prepareTargets(flags);
    pointInputs();
    try {
      table_->evaluate(system_, q, qd, t, flags, near, *data_);
    } catch (const EvaluationError& e) {
      fail(rep, Status::InvalidInput, e.what());
      return false;
    }
    jacobianEvaluated(flags, t);
    return true;
  }

  // Bookkeeping after an evaluation with \p flags: new Phi_q means the factors are not fresh, and
  // Phi_q written into the policy's factor storage means there are no factors at all.
  void jacobianEvaluated(unsigned flags, double t) {
    if (flags & (kEvalJacobian | kEvalJacobianTargets)) factorsFresh_ = false;
    if (flags & kEvalJacobian) {
      jacobianInTargets_ = false;
      denseJacobianStale_ = false;
    }
    if (flags & kEvalJacobianTargets) {
      jacobianInTargets_ = true;
      denseJacobianStale_ = true;
      jacobianTime_ = t;
      haveFactors_ = false;
    }
  }

  // Points the workspace at this solver's input values (again before each evaluation, so that a copy
  // of the solver reads its own frame, not the original's).
  void pointInputs() const {
    if (data_) data_->inputs = haveInputs_ ? &inputs_ : nullptr;
  }

  // Points the next evaluation's Phi_q at the policy's factor storage, when \p flags writes it there.
  void prepareTargets(unsigned flags) {
    if constexpr (FactorsInPlace<Policy>::value) {
      if (flags & kEvalJacobianTargets) {
        const auto slots = policy_.jacobianSlots();
        data_->jacobianTargets = JacobianTargets{slots.first, slots.second};
      }
    } else {
      (void)flags;
    }
  }

  bool evaluateAt(double t, unsigned flags, SolveReport& rep) {
    prepareTargets(flags);
    pointInputs();
    try {
      table_->evaluateAt(system_, t, flags, *data_);
    } catch (const EvaluationError& e) {
      fail(rep, Status::InvalidInput, e.what());
      return false;
    }
    jacobianEvaluated(flags, t);
    return true;
  }

  static double maxAbs(const Eigen::VectorXd& v, int& where) {
    double m = 0.0;
    where = -1;
    for (int i = 0; i < v.size(); ++i) {
      const double a = std::abs(v[i]);
      if (!(a <= m)) {  // also catches NaN
        m = a;
        where = i;
        if (!std::isfinite(a)) return a;
      }
    }
    return m;
  }

  // Factorizes (or inverts) the Jacobian in data_->J; reports a singular one.
  bool refresh(SolveReport& rep) {
    double rc = 0.0;
    if (opt_.step != NewtonStep::LUSolve) {
      rc = policy_.invert(data_->J);
    } else if (jacobianInTargets_) {
      if constexpr (FactorsInPlace<Policy>::value) {
        jacobianInTargets_ = false;  // from here on the storage holds factors, not Phi_q
        rc = policy_.factorizeInPlace();
        if (rc == Policy::kNeedsMatrix) {  // the policy needs the dense Phi_q: at the same body states
          if (!evaluateAt(jacobianTime_, kEvalJacobian, rep)) return false;
          rc = policy_.factorize(data_->J);
        }
      }
    } else {
      // a Phi_q that went into the factors and was factorized already: the dense one, to refactorize
      if (denseJacobianStale_ && !evaluateAt(jacobianTime_, kEvalJacobian, rep)) return false;
      rc = policy_.factorize(data_->J);
    }
    ++rep.factorizations;
    rep.reciprocalCondition = rc;
    lastRc_ = rc;
    if (!(rc >= opt_.singularTolerance)) {
      haveFactors_ = false;
      fail(rep, Status::SingularJacobian,
           "the Jacobian Phi_q is singular (reciprocal condition estimate " + num(rc) +
               "): a lock-up or toggle position, a driver value at the edge of its reach, or a redundant joint set");
      return false;
    }
    haveFactors_ = true;
    inverseStale_ = false;
    factorsFresh_ = true;
    return true;
  }

  void applyKept(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
    if (opt_.step == NewtonStep::LUSolve)
      policy_.solve(b, x);
    else
      policy_.applyInverse(b, x);
  }

  // dq_ = Phi_q^{-1} Phi at q, by a fresh LU (LUSolve) or the kept inverse (InverseJacobian).
  bool newtonCorrection(double t, SolveReport& rep) {
    if (opt_.step == NewtonStep::LUSolve) {
      if (!refresh(rep)) return false;  // Phi_q was evaluated with Phi at this q
    } else if (!haveFactors_ || inverseStale_) {
      if (!evaluateAt(t, kEvalJacobian, rep)) return false;  // the body states are those of q
      if (!refresh(rep)) return false;
    }
    applyKept(data_->phi, dq_);
    if (!allFinite(dq_)) {
      tmp_ = dq_;
      failNonFinite(rep, "Newton correction");
      return false;
    }
    return true;
  }

  // Solves Phi_q x = b for the Jacobian now in data_->J. The kept factors (or inverse) may belong to a
  // nearby q; iterative refinement against the exact Jacobian removes that error. Refinement stops
  // at round-off: when the residual is below kRefineTolerance |b|, or when it no longer halves. A
  // stall with stale factors refreshes them at this q; a stall with fresh ones is round-off itself.
  SolveReport& linearSolve(const Eigen::VectorXd& b, Eigen::VectorXd& x, const char* what, SolveReport& rep) {
    if (!allFinite(b)) {
      int row = 0;
      while (row < b.size() && std::isfinite(b[row])) ++row;
      rep.worstEquation = row;
      return fail(rep, Status::InvalidInput,
                  std::string("non-finite ") + what + " in " + describeEquation(row));
    }
    double target = -1.0;  // the refinement's goal, kRefineTolerance |b|: needed only with stale factors
    for (int attempt = 0; attempt < 2; ++attempt) {
      bool fresh = factorsFresh_;
      if (!haveFactors_ || attempt > 0) {
        if (!refresh(rep)) return rep;
        fresh = true;
      }
      applyKept(b, x);
      rep.reciprocalCondition = lastRc_;  // the estimate of the factors used, made now or before
      // Fresh LU factors of this very Phi_q (threshold pivoting, growth checked) give a backward-stable
      // solution: refinement would only redo the same arithmetic. Only a non-finite result is caught.
      if (fresh && opt_.step == NewtonStep::LUSolve) {
        if (allFinite(x)) return rep;
        break;
      }
      if (target < 0.0) target = kRefineTolerance * b.template lpNorm<Eigen::Infinity>();
      double last = std::numeric_limits<double>::infinity();
      for (int m = 0; m <= kMaxRefinements; ++m) {
        policy_.multiply(data_->J, x, tmp_);
        rhs_ = b - tmp_;
        const double r = rhs_.template lpNorm<Eigen::Infinity>();
        rep.residual = r;
        if (!std::isfinite(r)) break;
        if (r <= target) return rep;
        if (r > 0.5 * last) {
          if (fresh) return rep;  // round-off of an exact factorization: nothing left to gain
          break;
        }
        last = r;
        applyKept(rhs_, dq_);
        x += dq_;
      }
    }
    return fail(rep, Status::SingularJacobian,
                std::string("the linear solve for ") + what + " did not converge (residual " + num(rep.residual) +
                    "): Phi_q is too ill-conditioned here");
  }

  // diagnose(): from \p st (solved at st.t, its qd for the predictor when it has one) to the pose at
  // t, positions and velocities; false, st unchanged, when the position solve fails.
  bool reach(State& st, double t) {
    const int n = table_->size;
    trialQ_ = st.q;
    const bool predicted = st.qd.size() == n;
    if (predicted) trialQ_ += (t - st.t) * st.qd;
    SolveReport r = solvePosition(trialQ_, t);
    if (!r && predicted) {
      trialQ_ = st.q;
      r = solvePosition(trialQ_, t);
    }
    if (!r) return false;
    st.t = t;
    st.q = trialQ_;
    if (!solveVelocity(st.q, t, st.qd)) st.qd.resize(0);
    return true;
  }

  // The reciprocal condition estimate of Phi_q at (q, t), factorized now (0 when singular or not
  // evaluable).
  double conditionAt(const Eigen::VectorXd& q, double t) {
    SolveReport scratch = begin(Analysis::Position, t);
    if (!evaluate(q, nullptr, t, kEvalJacobian | kEvalNu, scratch)) return 0.0;
    refresh(scratch);
    return std::max(0.0, scratch.reciprocalCondition);
  }

  // The rows that carry Phi_q's weakest left direction, largest first (one inverse iteration with the
  // transposed factors from a vector of ones, where the policy has them; none otherwise).
  std::vector<int> weakestRows() {
    std::vector<int> out;
    if constexpr (HasTransposedSolve<Policy>::value) {
      const int n = table_->size;
      tmp_.setOnes(n);
      policy_.solveTransposed(tmp_, rhs_);
      const double top = rhs_.template lpNorm<Eigen::Infinity>();
      if (!(top > 0.0) || !std::isfinite(top)) return out;
      std::vector<std::pair<double, int>> rows;
      for (int i = 0; i < n; ++i)
        if (std::abs(rhs_[i]) >= 0.3 * top) rows.emplace_back(std::abs(rhs_[i]), i);
      std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      for (std::size_t k = 0; k < rows.size() && k < 8; ++k) out.push_back(rows[k].second);
    }
    return out;
  }

  // The constraint's part of an equation's description: describeEquation() words a row as "<constraint>"
  // or "<constraint>, equation k of m (...)" (System::describeEquation, RuntimeSystem's alike).
  static std::string constraintLabel(const std::string& equation) { return equation.substr(0, equation.find(", equation")); }

  std::string describeRows(const std::vector<int>& rows) const {
    if (rows.empty()) return "(the policy has no transposed solve: mbkin::explainSingularity names the joints)";
    // each constraint once, by its label ("Revolute 'crank pin' (ground - body 0)")
    std::vector<std::string> seen;
    std::string out;
    for (int r : rows) {
      const std::string label = constraintLabel(describeEquation(r));
      if (std::find(seen.begin(), seen.end(), label) != seen.end()) continue;
      seen.push_back(label);
      out += (out.empty() ? "" : ", ") + label;
    }
    return out;
  }

  // "RotationDriver 'crank drive' (...) = 1.6374 (asked 1.75 at t = 0.1 s, beyond its reach)" for the
  // drivers among \p rows; where none is, for the drivers whose values move between tLimit and tAsked.
  std::string driverValues(const std::vector<int>& rows, double tLimit, double tAsked) const {
    std::vector<int> drivers;
    for (int r : rows)
      if (std::isfinite(drivenValue(r, tLimit))) drivers.push_back(r);
    if (drivers.empty())
      for (int r = 0; r < table_->size; ++r) {
        const double v = drivenValue(r, tLimit), w = drivenValue(r, tAsked);
        if (std::isfinite(v) && !(v == w)) drivers.push_back(r);
      }
    if (drivers.empty()) return "no driver moves between these times";
    std::ostringstream m;
    m.precision(8);
    std::string lastLabel;
    bool first = true;
    for (int r : drivers) {
      const std::string name = constraintLabel(table_->describeEquation(system_, r));
      if (name == lastLabel) continue;
      lastLabel = name;
      m << (first ? "" : "; ") << name << " = " << drivenValue(r, tLimit) << " (asked " << drivenValue(r, tAsked)
        << " at t = " << tAsked << " s, beyond its reach)";
      first = false;
    }
    return m.str();
  }

  double drivenValue(int row, double t) const {
    if (!table_->drivenValue) return std::numeric_limits<double>::quiet_NaN();
    try {
      return table_->drivenValue(system_, row, t, inputs());
    } catch (...) {
      return std::numeric_limits<double>::quiet_NaN();
    }
  }

  // The sensitivity check (SolverOptions::conditionCheck). Where the factors in use have a reciprocal
  // condition estimate below conditionCheck, solves the velocities (and, with qdd, the accelerations)
  // again at q + dq, where Phi_q dq = tau e: a pose whose residual is within the position tolerance
  // tau (e: a fixed pattern of signs), that the position solve could as well have returned. When
  // they change by more than resultTolerance, the solve cannot vouch for them: false, with rep failed
  // as IllConditioned (the analysis whose results changed most, the equations near singularity named)
  // and rep.sensitivity the change. \p fixedVelocity: the accelerations of the given qd
  // (solveAcceleration), not of the velocities solved at q + dq. Leaves the workspace evaluated at
  // q (and qd) again; the factors are those of q + dq, which the next solve refines or refreshes.
  bool sensitivityCheck(const Eigen::VectorXd& q, double t, const Eigen::VectorXd& qd, const Eigen::VectorXd* qdd,
                        bool fixedVelocity, SolveReport& rep) {
    if (!(lastRc_ < opt_.conditionCheck) || !haveFactors_) return true;
    // No solve at all where the estimate itself says that the conditioning is not much worse than
    // at the last check (the same cube law as the move's, below, on the estimate's ratio)
    if (checkedMove_ > 0.0) {
      const double r = std::max(1.0, checkedRc_ / lastRc_);
      if (std::max(checkedChange_, kChangeFloor) * r * r * r < kCheckMargin * opt_.resultTolerance) return true;
    }
    return checkSensitivity(q, t, qd, qdd, fixedVelocity, rep);
  }
  // The check itself, out of line: it runs at few steps, and inlined it would crowd the step's code.
  MBKIN_NOINLINE bool checkSensitivity(const Eigen::VectorXd& q, double t, const Eigen::VectorXd& qd,
                                       const Eigen::VectorXd* qdd, bool fixedVelocity, SolveReport& rep) {
    const int n = table_->size;
    const double tau = opt_.residualTolerance;
    probe_.resize(n);
    for (int i = 0; i < n; ++i)  // signs from a multiplicative hash: no mechanism's rows line up with them
      probe_[i] = ((static_cast<unsigned>(i) * 2654435761u) >> 11) & 1u ? tau : -tau;
    applyKept(probe_, dq_);
    // The move's size measures the amplification. The rates' change grows like its cube (one factor
    // from the position, one from each rate solve): where the last check's change, scaled so, stays a
    // hundred times below the tolerance, the check is skipped; a simulation checks again only where
    // its conditioning worsens.
    const double move = dq_.template lpNorm<Eigen::Infinity>() / tau;
    if (checkedMove_ > 0.0 && std::isfinite(move)) {
      const double r = std::max(1.0, move / checkedMove_);
      if (std::max(checkedChange_, kChangeFloor) * r * r * r < kCheckMargin * opt_.resultTolerance) return true;
    }
    const std::vector<int> weakest = weakestRows();  // with the factors of q, before those of q + dq
    shifted_ = q + dq_;
    SolveReport scratch = begin(rep.analysis, t);
    bool solved = evaluate(shifted_, fixedVelocity ? &qd : nullptr, t,
                           kEvalJacobian | (fixedVelocity ? unsigned(kEvalGamma) : unsigned(kEvalNu)), scratch) &&
                  refresh(scratch);
    const double inf = std::numeric_limits<double>::infinity();
    double dv = fixedVelocity ? 0.0 : inf, da = qdd ? inf : 0.0;
    if (solved && !fixedVelocity) {
      applyKept(data_->nu, shiftedQd_);
      dv = relativeChange(shiftedQd_, qd, qd.template lpNorm<Eigen::Infinity>());
      if (qdd) {
        table_->setVelocities(system_, shiftedQd_, *data_);
        solved = evaluateAt(t, kEvalGamma, scratch);
      }
    }
    if (solved && qdd) {
      applyKept(data_->gamma, shiftedQdd_);
      const double v = qd.template lpNorm<Eigen::Infinity>();
      da = relativeChange(shiftedQdd_, *qdd, std::max(qdd->template lpNorm<Eigen::Infinity>(), v * v));
    }
    // the workspace back at (q, qd); with the factors of q + dq it stays usable (not fresh)
    SolveReport back = begin(rep.analysis, t);
    if (qdd)
      evaluate(q, &qd, t, kEvalJacobian | kEvalNu | kEvalGamma, back);
    else
      evaluate(q, nullptr, t, kEvalJacobian | kEvalNu, back);
    rep.sensitivity = std::max(dv, da);
    // A change measured at rest is no basis for skipping later checks: rates that are zero stay zero
    // at any conditioning (nu = 0, gamma = 0), so the change is 0 whatever the amplification, and a
    // later pose in motion at the same conditioning may change by much more.
    const double vScale = qd.template lpNorm<Eigen::Infinity>();
    const bool atRest = !(vScale > 0.0) && !(qdd && qdd->template lpNorm<Eigen::Infinity>() > 0.0);
    if (!atRest) {
      checkedMove_ = move;
      checkedRc_ = lastRc_;
      checkedChange_ = rep.sensitivity;
    }
    if (rep.sensitivity <= opt_.resultTolerance) return true;
    const bool velocities = dv >= da;
    std::ostringstream m;
    m.precision(3);
    m << "Phi_q is ill-conditioned (reciprocal condition estimate " << lastRc_ << "): moving the position within its "
      << "tolerance (a residual of " << tau << ") changes the " << (velocities ? "velocities" : "accelerations") << " by ";
    if (std::isfinite(rep.sensitivity))
      m << rep.sensitivity << " of their size";
    else
      m << "more than they can be solved";
    m << " (resultTolerance " << opt_.resultTolerance << "), so they are not trusted; nearest to singular: "
      << describeRows(weakest) << " (a toggle or dead centre, a driven distance near 0, or joints that leave a direction free)";
    rep.analysis = velocities ? Analysis::Velocity : Analysis::Acceleration;
    fail(rep, Status::IllConditioned, m.str());
    return false;
  }

  // ||a - b||_inf / scale; 0 when equal, infinite when a is not finite.
  static double relativeChange(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double scale) {
    double d = 0.0;
    for (int i = 0; i < a.size(); ++i) {
      const double e = std::abs(a[i] - b[i]);
      if (!(e <= d)) d = e;  // NaN becomes the change
    }
    if (!std::isfinite(d)) return std::numeric_limits<double>::infinity();
    if (d == 0.0) return 0.0;
    return scale > 0.0 ? d / scale : std::numeric_limits<double>::infinity();
  }

  // How full Newton asks for Phi_q: into the policy's factors when it takes them there.
  static constexpr unsigned kJacobianFlag =
      FactorsInPlace<Policy>::value ? unsigned(kEvalJacobianTargets) : unsigned(kEvalJacobian);
  static constexpr int kMaxRefinements = 6;
  static constexpr double kRefineTolerance = 1e-14;

  const void* system_;        // the system (a Sys, as table_ knows)
  const SystemTable* table_;  // its evaluations
  SolverOptions opt_;
  Policy policy_;
  SystemBuffers* data_ = nullptr;  // the workspace, bound by the derived solver
  Eigen::VectorXd dq_, tmp_, rhs_;
  bool haveFactors_ = false;
  bool inverseStale_ = true;
  bool factorsFresh_ = false;  // the kept factors are those of the Phi_q now in data_
  bool jacobianInTargets_ = false;           // the last Phi_q went into the policy's factor storage
  mutable bool denseJacobianStale_ = false;  // ... and data_->J is not that Phi_q
  double jacobianTime_ = 0.0;                // the time of that evaluation
  double lastRc_ = -1.0;                      // the reciprocal condition estimate of the factors in use
  bool stallStop_ = false;                    // diagnose(): solvePosition() stops a stalled iteration
  Eigen::VectorXd lastQ_, trialQ_;            // simulate(): the last solved pose; diagnose(): a trial pose
  Eigen::VectorXd probe_, shifted_, shiftedQd_, shiftedQdd_;  // the sensitivity check's pose and results
  double checkedMove_ = -1.0, checkedChange_ = 0.0;  // the move (per unit tolerance) and the change of the last check
  double checkedRc_ = 0.0;                           // ... and the estimate there
  static constexpr double kCheckMargin = 0.01;     // a skipped check's predicted change: below this * resultTolerance
  static constexpr double kChangeFloor = 1e-14;    // a measured change counts as at least this (round-off)
  InputFrame inputs_{};                      // the input values of setInputs() (the arrays are the caller's)
  bool haveInputs_ = false;                  // setInputs() was called (and not clearInputs())
};

}  // namespace detail

/// \brief Kinematic analysis of a System: position analysis by Newton-Raphson, velocity analysis
///        \f$\Phi_q\dot q = \nu\f$, acceleration analysis \f$\Phi_q\ddot q = \gamma\f$, and
///        simulation over a time grid.
///
/// All linear algebra goes through the policy (SparseLUPolicy by default, EigenPolicy, ClassicalPolicy, ...). The solver owns
/// its workspace; it is cheap to construct and not meant to be shared between threads (make one
/// per thread). The library never prints: results carry status and messages. The analyses
/// themselves (solvePosition, solveVelocity, solveAcceleration, solve, simulate, the options, the
/// policy and the inputs) come from detail::SolverCore, which does not depend on the system type.
///
/// \tparam Sys a System<...>, or a RuntimeSystem (mbkin/system/runtime_system.hpp)
/// \tparam Policy a linear-algebra policy
template <class Sys, class Policy = SparseLUPolicy>
class KinematicSolver : public detail::SolverCore<Policy> {
  using Core = detail::SolverCore<Policy>;
  using Access = detail::SystemAccess<Sys>;

 public:
  /// \brief The system type.
  using SystemType = Sys;
  /// \brief Number of coordinates (and equations); Eigen::Dynamic (-1) for a RuntimeSystem.
  static constexpr int kSize = Access::kSize;
  static_assert(Access::kDetermined, "mbkin: KinematicSolver needs a square (kinematically determined) system; "
                                     "solve a redundant one with mbkin::solvePositionLeastSquares");

  /// \brief A solver for \p system (kept by reference: it must outlive the solver, and a RuntimeSystem
  ///        must not get bodies or constraints while a solver uses it).
  /// \throws ModelError for a RuntimeSystem that is not kinematically determined
  explicit KinematicSolver(const Sys& system, SolverOptions options = {})
      : Core(&system, Access::table(system), options, Policy()), sys_(system), data_(Access::data(system)) {
    this->bind(data_);
  }
  /// \brief A solver with a policy object that is already set up (an OpenCL device, say).
  KinematicSolver(const Sys& system, Policy policy, SolverOptions options = {})
      : Core(&system, Access::table(system), options, std::move(policy)), sys_(system), data_(Access::data(system)) {
    this->bind(data_);
  }
  /// \brief A copy solves with its own workspace (and the same system).
  KinematicSolver(const KinematicSolver& o) : Core(o), sys_(o.sys_), data_(o.data_) { this->bind(data_); }
  KinematicSolver(KinematicSolver&& o) noexcept(std::is_nothrow_move_constructible_v<Policy>)
      : Core(std::move(o)), sys_(o.sys_), data_(std::move(o.data_)) {
    this->bind(data_);
  }
  KinematicSolver& operator=(const KinematicSolver&) = delete;  // the system is held by reference
  KinematicSolver& operator=(KinematicSolver&&) = delete;

  /// \brief The system.
  const Sys& system() const { return sys_; }
  /// \brief The buffers of the last evaluation: \f$\Phi\f$, \f$\Phi_q\f$, \f$\nu\f$, \f$\gamma\f$.
  ///
  /// With a policy that takes \f$\Phi_q\f$ into its factors (SparseLUPolicy), the Newton
  /// iterations write no dense \f$\Phi_q\f$; the dense J here is then evaluated when asked for,
  /// at the body states of the last evaluation.
  const typename Sys::Data& data() const {
    this->refreshDenseJacobian();
    return data_;
  }

 private:
  const Sys& sys_;
  mutable typename Sys::Data data_;  // mutable: data() evaluates a dense Phi_q when asked for it
};

}  // namespace mbkin
