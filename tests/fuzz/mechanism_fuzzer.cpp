// libFuzzer target: builds small mechanisms from the input bytes (one of five topologies, with random
// geometry, axes, lengths, driver functions, guesses and times, NaN and infinities included) and drives
// every solver over them. Built only with clang and -DMBKIN_BUILD_FUZZERS=ON (tests/CMakeLists.txt).
//
// Properties, checked on every input (a violation aborts, which libFuzzer reports with the input):
//   - nothing escapes but the documented construction error, ModelError;
//   - no Success is ever reported with a residual above the tolerance (recomputed independently);
//   - under -fsanitize=address,undefined: no memory error and no undefined behaviour.
#include <mbkin/analysis.hpp>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

namespace {

using namespace mbkin;

/// Reads the input as a stream of numbers; an exhausted input reads zeros.
class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  std::uint8_t byte() { return k_ < n_ ? p_[k_++] : 0; }
  /// A number of the kind a model has, now and then a hostile one: mostly byte / 64 - 2 (so -2 .. 2),
  /// sometimes a raw 8-byte double (NaN, infinities, denormals, huge values), sometimes zero.
  double number() {
    const std::uint8_t tag = byte();
    if (tag < 200) return static_cast<double>(byte()) / 64.0 - 2.0 + static_cast<double>(tag) / 12800.0;
    if (tag < 215) return 0.0;
    if (tag < 230) {
      double d = 0.0;
      std::uint8_t b[8];
      for (auto& x : b) x = byte();
      std::memcpy(&d, b, sizeof d);
      return d;
    }
    static const double special[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                     -std::numeric_limits<double>::infinity(), 1e300, -1e-300, 1e-12};
    return special[tag % 6];
  }
  Vec3 vector() {
    const double x = number(), y = number(), z = number();
    return {x, y, z};
  }
  Eigen::VectorXd coordinates(int n) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) q[i] = number();
    return q;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, k_ = 0;
};

[[noreturn]] void violated(const char* what) {
  (void)what;
  std::abort();
}

template <class Sys>
double residualAt(const Sys& sys, const Eigen::VectorXd& q, double t) {
  typename Sys::Data data;
  sys.evaluate(q, t, kEvalPhi, data);
  return data.phi.template lpNorm<Eigen::Infinity>();
}

// A Success must mean a residual within tolerance at the returned q (recomputed here).
template <class Sys>
void checkSuccess(const Sys& sys, const SolveReport& rep, const Eigen::VectorXd& q, double t, double tol) {
  if (rep.status != Status::Success) {
    if (rep.message.empty()) violated("a failure without a message");
    return;
  }
  double r = 0.0;
  try {
    r = residualAt(sys, q, t);
  } catch (const EvaluationError&) {
    violated("Success at a point where the system cannot be evaluated");
  }
  if (!(r <= tol)) violated("Success with a residual above the tolerance");
}

template <class Sys>
void drive(const Sys& sys, FuzzInput& in) {
  constexpr int n = Sys::kCoordinates;
  const Eigen::VectorXd guess = in.coordinates(n);
  const double t = in.number();
  const std::uint8_t what = in.byte();
  if constexpr (Sys::kDetermined) {
    SolverOptions opt;
    opt.step = (what & 1) ? NewtonStep::InverseJacobian : NewtonStep::LUSolve;
    opt.maxIterations = 5 + (what >> 4);
    KinematicSolver<Sys> solver(sys, opt);
    Eigen::VectorXd q = guess;
    const SolveReport p = solver.solvePosition(q, t);
    checkSuccess(sys, p, q, t, opt.residualTolerance);
    Eigen::VectorXd qd(n), qdd(n);
    (void)solver.solveVelocity(q, t, qd);
    qd = in.coordinates(n);
    (void)solver.solveAcceleration(q, qd, t, qdd);
    if (what & 2) {
      const TimeGrid grid{t, t + std::abs(in.number()), 0.05 + std::abs(in.number())};
      int steps = 0;
      const SolveReport s = solver.simulate(guess, grid, [&](const State& st) {
        if (!(st.residual <= opt.residualTolerance)) violated("a simulated step above the tolerance");
        return ++steps < 40;
      });
      if (s.status == Status::Success && !(s.residual <= opt.residualTolerance)) violated("simulate: Success above tolerance");
    }
    if (what & 4) {
      KinematicSolver<Sys> fresh(sys, opt);
      const TimeGrid grid{t, t + 0.2, 0.02};
      const MonitoredRun run = simulateMonitored(fresh, guess, grid);
      if (run && !(run.report.residual <= opt.residualTolerance)) violated("monitored run: Success above tolerance");
    }
  }
  if (what & 8) {
    AssemblyOptions ao;
    ao.maxIterations = 40;
    ao.maxRotationStep = std::abs(in.number());
    ao.maxTranslationStep = std::abs(in.number());
    Eigen::VectorXd q = guess;
    const AssemblyReport a = assemble(sys, q, t, ao);
    checkSuccess(sys, a.report, q, t, ao.residualTolerance);
    (void)detectAxisFlips(sys, guess, q);
  }
  if (what & 32) {
    LeastSquaresOptions lo;
    lo.maxIterations = 15;
    Eigen::VectorXd q = guess;
    const SolveReport l = solvePositionLeastSquares(sys, q, t, lo);
    checkSuccess(sys, l, q, t, lo.residualTolerance);
    Eigen::VectorXd qd(n), qdd(n);
    (void)solveVelocityLeastSquares(sys, q, t, qd, lo);
    (void)solveAccelerationLeastSquares(sys, q, in.coordinates(n), t, qdd, lo);
  }
  if (what & 64) {
    try {
      (void)checkRedundancy(sys, guess, t);
      (void)nearestEulerSingularity(sys, guess);
      (void)explainSingularity(sys, guess, t);
    } catch (const EvaluationError&) {
      // documented: the system cannot be evaluated there
    }
  }
}

constexpr Ground ground;

template <class F>
void fuzzBoom(FuzzInput& in, F length) {
  constexpr Body<0, Cardan123> arm;
  const auto sys = makeSystem(Revolute(ground, arm, in.vector(), in.vector(), in.vector(), in.vector()).named("pin"),
                              DistanceDriver(ground, arm, in.vector(), in.vector(), std::move(length)).named("cylinder"));
  drive(sys, in);
}

void fuzzSliderCrank(FuzzInput& in) {
  constexpr Body<0, Cardan123> crank;
  constexpr Body<1, Cardan123> rod;
  constexpr Body<2, Cardan123> slider;
  const double r = in.number(), l = in.number();
  const auto sys = makeSystem(
      Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, in.vector(), axisZ).named("crank pin"),
      Spherical(crank, rod, {r, 0, 0}, {0, 0, 0}).named("crank ball"),
      Universal(rod, slider, {l, 0, 0}, {0, 0, 0}, axisY, in.vector()).named("rod cross"),
      Translational(ground, slider, in.vector(), {0, 0, 0}, axisX, in.vector()).named("slider guide"),
      RotationDriver(ground, crank, axisZ, harmonic(in.number(), in.number(), in.number(), in.number())).named("crank drive"));
  drive(sys, in);
}

void fuzzFourBar(FuzzInput& in, bool redundant) {
  constexpr Body<0, Cardan123> crank;
  constexpr Body<1, Cardan123> coupler;
  constexpr Body<2, Euler313> rocker;
  const double a = in.number(), b = in.number(), c = in.number(), d = in.number();
  const auto drive_ = RotationDriver(ground, crank, axisZ, linear(in.number(), in.number())).named("crank drive");
  if (redundant) {
    const auto sys = makeRedundantSystem(
        AllowRedundant{}, Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
        Revolute(crank, coupler, {a, 0, 0}, {0, 0, 0}, axisZ, in.vector()).named("coupler pin"),
        Revolute(coupler, rocker, {b, 0, 0}, {c, 0, 0}, axisZ, axisZ).named("rocker coupler pin"),
        Revolute(ground, rocker, {d, 0, in.number()}, {0, 0, 0}, axisZ, axisZ).named("rocker pin"), drive_);
    drive(sys, in);
  } else {
    const auto sys = makeSystem(Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
                                Spherical(crank, coupler, {a, 0, 0}, {0, 0, 0}).named("coupler ball"),
                                Universal(coupler, rocker, {b, 0, 0}, {c, 0, 0}, in.vector(), axisZ).named("rocker cross"),
                                Revolute(ground, rocker, {d, 0, 0}, {0, 0, 0}, axisZ, in.vector()).named("rocker pin"),
                                drive_);
    drive(sys, in);
  }
}

void fuzzSpline(FuzzInput& in) {
  const int k = 2 + in.byte() % 5;
  std::vector<double> times, values;
  for (int i = 0; i < k; ++i) {
    times.push_back(in.number());
    values.push_back(in.number());
  }
  fuzzBoom(in, cubicSpline(times, values));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzInput in(data, size);
  try {
    switch (in.byte() % 6) {
      case 0: fuzzBoom(in, linear(in.number(), in.number())); break;
      case 1: fuzzSliderCrank(in); break;
      case 2: fuzzFourBar(in, false); break;
      case 3: fuzzFourBar(in, true); break;
      case 4: fuzzSpline(in); break;
      default: fuzzBoom(in, smoothStep(in.number(), in.number(), in.number(), in.number())); break;
    }
  } catch (const ModelError&) {
    // the model (a joint, a driver, a time function or spline) was refused at construction, by
    // name: the intended outcome for hostile parameters
  }
  return 0;
}
