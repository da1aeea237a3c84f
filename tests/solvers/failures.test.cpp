// Failure paths of the kinematic solver: every failure has the right Status and a message that names
// the analysis, the time and the cause (the driver or joint, the coordinate, the iteration count),
// and no Success is ever reported with a residual above the tolerance.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <mbkin/system/runtime_system.hpp>

#include "../support/mechanisms.hpp"

using namespace mbkin_test;
using Catch::Matchers::Contains;
namespace sc = mbkin_test::slider_crank;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SolverOptions optionsFor(NewtonStep step) {
  SolverOptions o;
  o.step = step;
  return o;
}

/// A Success report must meet the tolerance; checked after every solve in this file.
void checkHonest(const SolveReport& rep, const SolverOptions& opt) {
  if (rep.status == Status::Success) {
    CHECK(rep.residual <= opt.residualTolerance);
    CHECK(rep.message.empty());
  } else {
    CHECK_FALSE(rep.message.empty());
    CHECK_FALSE(static_cast<bool>(rep));
  }
}

/// The analysis named in messages ("position analysis failed at t = ...").
const char* analysisWords(Analysis a) {
  switch (a) {
    case Analysis::Position: return "position analysis failed at t = ";
    case Analysis::Velocity: return "velocity analysis failed at t = ";
    case Analysis::Acceleration: return "acceleration analysis failed at t = ";
  }
  return "?";
}

}  // namespace

TEMPLATE_TEST_CASE("a driver value out of reach fails without claiming success", "[solvers]", MBKIN_TEST_POLICIES) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  const SolverOptions opt = optionsFor(step);
  INFO("policy " << TestType::kName << ", step " << stepName(step));

  SECTION("a cylinder asked for a length the boom cannot reach (0.2 .. 0.8 m)") {
    const auto sys = makeBoom(linear(1.0, 0.0));  // 1 m at every time
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    Eigen::VectorXd q = boomGuess(0.7);
    const SolveReport rep = solver.solvePosition(q, 0.25);
    INFO(rep.message);
    checkHonest(rep, opt);
    CHECK((rep.status == Status::NoConvergence || rep.status == Status::SingularJacobian));
    CHECK(rep.analysis == Analysis::Position);
    CHECK(rep.t == 0.25);
    CHECK_THAT(rep.message, Contains("position analysis failed at t = 0.25 s"));
    if (rep.status == Status::NoConvergence) {
      // the worst equation is the cylinder's: the revolute can always be met
      CHECK(rep.worstEquation == 5);
      CHECK(rep.iterations == opt.maxIterations);
      CHECK_THAT(rep.message, Contains("no convergence after 25 iterations"));
      CHECK_THAT(rep.message, Contains("DistanceDriver 'cylinder' (ground - body 0), equation 1 of 1"));
      CHECK(rep.residual > opt.residualTolerance);
    } else {
      CHECK_THAT(rep.message, Contains("singular"));
    }
  }

  SECTION("a slider driven past the stroke end x = l + r during a simulation") {
    const SliderCrankGeometry g;  // stroke 0.15 .. 0.25 m
    const auto sys = makeSliderDrivenSliderCrank(g, linear(0.2, 0.1));  // reaches 0.25 m at t = 0.5 s
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    // crank at 60 degrees, x = 0.2 + small: start near the true assembly
    const double th0 = std::acos((g.r * g.r + 0.2 * 0.2 - g.l * g.l) / (2 * g.r * 0.2));
    const SimulationResult run = solver.simulate(sliderCrankGuess(g, th0), TimeGrid{0.0, 1.0, 0.01});
    INFO(run.error());
    REQUIRE_FALSE(static_cast<bool>(run));
    checkHonest(run.report, opt);
    // diagnosed (tests/solvers/diagnosis.test.cpp): the dead centre, bracketed to x = l + r
    CHECK(run.report.status == Status::LockUp);
    CHECK(std::abs(0.2 + 0.1 * run.report.limitTime - (g.l + g.r)) < 1e-9);
    // every step before the failure was solved, none beyond the reach
    CHECK(run.steps.size() >= 40);
    CHECK(run.steps.size() <= 51);
    for (const State& s : run.steps) CHECK(s.q[12] <= g.l + g.r + 1e-9);
    CHECK(run.report.t >= 0.4);
    CHECK(run.report.t <= 0.52);
    CHECK_THAT(run.error(), Contains(analysisWords(run.report.analysis)));
    CHECK_THAT(run.error(), Contains("singular") && Contains("'slider drive'"));
  }
}

TEMPLATE_TEST_CASE("a singular Jacobian at a toggle position is reported as SingularJacobian", "[solvers]",
                   MBKIN_TEST_POLICIES) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  const SolverOptions opt = optionsFor(step);
  INFO("policy " << TestType::kName << ", step " << stepName(step));
  // The slider-driven slider-crank at its outer dead centre: crank and rod in line along x. There the
  // slider position does not control the crank angle, so Phi_q loses rank.
  const SliderCrankGeometry g;
  const auto sys = makeSliderDrivenSliderCrank(g, constant(g.l + g.r));
  using Sys = std::decay_t<decltype(sys)>;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(18);
  setCoordinates(sc::rod, q, {g.r, 0, 0}, {0, 0, 0});
  setCoordinates(sc::slider, q, {g.l + g.r, 0, 0}, {0, 0, 0});
  REQUIRE(residualAt(sys, q, 0.0) == 0.0);
  REQUIRE(jacobianRank(sys, q, 0.0) == 17);  // the oracle: full-pivoting LU sees the lost rank
  KinematicSolver<Sys, TestType> solver(sys, opt);

  SECTION("started exactly at dead centre: the position is met, the velocity analysis is singular") {
    Eigen::VectorXd qs = q;
    const SolveReport pos = solver.solvePosition(qs, 0.0);
    checkHonest(pos, opt);
    CHECK(pos.status == Status::Success);  // a residual of zero needs no Newton step
    CHECK(pos.iterations == 0);
    Eigen::VectorXd qd;
    const SolveReport vel = solver.solveVelocity(qs, 0.0, qd);
    INFO(vel.message);
    checkHonest(vel, opt);
    CHECK(vel.status == Status::SingularJacobian);
    CHECK(vel.analysis == Analysis::Velocity);
    CHECK(vel.reciprocalCondition < opt.singularTolerance);
    CHECK_THAT(vel.message, Contains("velocity analysis failed at t = 0 s"));
    CHECK_THAT(vel.message, Contains("singular"));
    CHECK_THAT(vel.message, Contains("toggle"));

    const SimulationResult run = solver.simulate(q, TimeGrid{0.0, 0.1, 0.01});
    INFO(run.error());
    CHECK(run.report.status == Status::SingularJacobian);
    CHECK(run.steps.empty());
    CHECK_THAT(run.error(), Contains("velocity analysis failed at t = 0 s"));
    CHECK_THAT(run.error(), Contains("singular"));
  }

  SECTION("Newton started at dead centre with the slider off its guide: the position analysis is singular") {
    Eigen::VectorXd qs = q;
    qs[14] = 1e-3;  // slider z: the guide's equations are violated, the toggle is not left
    REQUIRE(jacobianRank(sys, qs, 0.0) == 17);
    const SolveReport pos = solver.solvePosition(qs, 0.5);
    INFO(pos.message);
    checkHonest(pos, opt);
    CHECK(pos.status == Status::SingularJacobian);
    CHECK(pos.analysis == Analysis::Position);
    CHECK(pos.factorizations == 1);
    CHECK(pos.iterations == 0);
    CHECK_THAT(pos.message, Contains("position analysis failed at t = 0.5 s"));
    CHECK_THAT(pos.message, Contains("the Jacobian Phi_q is singular"));
  }
}

TEMPLATE_TEST_CASE("non-finite input is InvalidInput and names the coordinate or driver", "[solvers]",
                   MBKIN_TEST_POLICIES) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  const SolverOptions opt = optionsFor(step);
  INFO("policy " << TestType::kName << ", step " << stepName(step));
  const SliderCrankGeometry g;

  SECTION("NaN in the initial guess names the coordinate") {
    const auto sys = makeSliderCrank(g, linear(0.3, 1.0));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    const int which = GENERATE(0, 7, 17);
    const char* const names[] = {"body 0 x", "body 1 y", "body 2 phi3"};
    const std::string name = names[which == 0 ? 0 : which == 7 ? 1 : 2];
    Eigen::VectorXd q = sliderCrankGuess(g, 0.3);
    q[which] = kNaN;
    const SolveReport rep = solver.solvePosition(q, 0.0);
    INFO(rep.message);
    checkHonest(rep, opt);
    CHECK(rep.status == Status::InvalidInput);
    CHECK(rep.iterations == 0);
    CHECK_THAT(rep.message, Contains("position analysis failed at t = 0 s"));
    CHECK_THAT(rep.message, Contains("the position guess q is not finite at " + name));

    const SimulationResult run = solver.simulate(q, TimeGrid{0.0, 0.1, 0.01});
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.steps.empty());
    CHECK_THAT(run.error(), Contains(name));

    // the velocity and acceleration analyses check their inputs too
    Eigen::VectorXd good = sliderCrankGuess(g, 0.3), qd = Eigen::VectorXd::Zero(18), qdd;
    REQUIRE(solver.solvePosition(good, 0.0));
    qd[which] = kNaN;
    const SolveReport acc = solver.solveAcceleration(good, qd, 0.0, qdd);
    CHECK(acc.status == Status::InvalidInput);
    CHECK_THAT(acc.message, Contains("acceleration analysis failed at t = 0 s"));
    CHECK_THAT(acc.message, Contains("the velocity qd is not finite at " + name));
    const SolveReport vel = solver.solveVelocity(q, 0.0, qd);
    CHECK(vel.status == Status::InvalidInput);
    CHECK_THAT(vel.message, Contains("velocity analysis failed at t = 0 s"));
    CHECK_THAT(vel.message, Contains("the position q is not finite at " + name));
  }

  SECTION("a user time function returning NaN names the driver and the time") {
    const auto theta = timeFunction([](double t) { return TimeValue{t > 0.055 ? kNaN : 0.3 + t, 1.0, 0.0}; });
    const auto sys = makeSliderCrank(g, theta);
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    const SimulationResult run = solver.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 0.2, 0.01});
    INFO(run.error());
    checkHonest(run.report, opt);
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.steps.size() == 6);  // t = 0 .. 0.05
    CHECK(run.report.t == Approx(0.06));
    CHECK(run.report.worstEquation == 17);
    CHECK_THAT(run.error(), Contains("position analysis failed at t = 0.06 s"));
    CHECK_THAT(run.error(), Contains("non-finite residual in RotationDriver 'crank drive' (ground - body 0)"));
  }

  SECTION("a user time function with a NaN rate fails the velocity analysis, naming the driver") {
    const auto theta = timeFunction([](double t) { return TimeValue{0.3 + t, t > 0.055 ? kNaN : 1.0, 0.0}; });
    const auto sys = makeSliderCrank(g, theta);
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    const SimulationResult run = solver.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 0.2, 0.01});
    INFO(run.error());
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.report.analysis == Analysis::Velocity);
    CHECK(run.steps.size() == 6);
    CHECK_THAT(run.error(), Contains("velocity analysis failed at t = 0.06 s"));
    CHECK_THAT(run.error(), Contains("non-finite nu in RotationDriver 'crank drive' (ground - body 0)"));
  }

  SECTION("a user time function with a NaN second derivative fails the acceleration analysis") {
    const auto theta = timeFunction([](double t) { return TimeValue{0.3 + t, 1.0, t > 0.055 ? kNaN : 0.0}; });
    const auto sys = makeSliderCrank(g, theta);
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    const SimulationResult run = solver.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 0.2, 0.01});
    INFO(run.error());
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.report.analysis == Analysis::Acceleration);
    CHECK(run.steps.size() == 6);
    CHECK_THAT(run.error(), Contains("acceleration analysis failed at t = 0.06 s"));
    CHECK_THAT(run.error(), Contains("non-finite gamma in RotationDriver 'crank drive' (ground - body 0)"));
  }

  SECTION("a cubic-spline driver evaluated past its last knot names the driver and the time") {
    const auto theta = cubicSpline({0.0, 0.2, 0.5}, {0.3, 0.6, 1.4});
    const auto sys = makeSliderCrank(g, theta);
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    const SimulationResult run = solver.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 1.0, 0.01});
    INFO(run.error());
    checkHonest(run.report, opt);
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.report.analysis == Analysis::Position);
    CHECK(run.steps.size() == 51);  // t = 0 .. 0.5, the knot span
    CHECK(run.report.t == Approx(0.51));
    CHECK_THAT(run.error(), Contains("position analysis failed at t = 0.51 s"));
    CHECK_THAT(run.error(), Contains("RotationDriver 'crank drive' (ground - body 0) at t = 0.51 s"));
    CHECK_THAT(run.error(), Contains("outside the spline range [0, 0.5]"));
  }
}

TEMPLATE_TEST_CASE("wrong-size vectors and bad time grids are InvalidInput", "[solvers]", MBKIN_TEST_POLICIES) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  const SolverOptions opt = optionsFor(step);
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, linear(0.3, 1.0));
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);

  SECTION("a q vector of the wrong size") {
    const int n = GENERATE(0, 17, 19);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
    const std::string words = "has " + std::to_string(n) + " entries, the system has 18 coordinates";
    const SolveReport pos = solver.solvePosition(q, 0.0);
    CHECK(pos.status == Status::InvalidInput);
    CHECK_THAT(pos.message, Contains("position analysis failed at t = 0 s: the position guess q " + words));
    CHECK(q.size() == n);  // left alone
    Eigen::VectorXd qd;
    const SolveReport vel = solver.solveVelocity(q, 0.0, qd);
    CHECK(vel.status == Status::InvalidInput);
    CHECK_THAT(vel.message, Contains("velocity analysis failed at t = 0 s: the position q " + words));
    Eigen::VectorXd good = sliderCrankGuess(g, 0.3), qdd;
    REQUIRE(solver.solvePosition(good, 0.0));
    const SolveReport acc = solver.solveAcceleration(good, q, 0.0, qdd);
    CHECK(acc.status == Status::InvalidInput);
    CHECK_THAT(acc.message, Contains("acceleration analysis failed at t = 0 s: the velocity qd " + words));
    const SimulationResult run = solver.simulate(q, TimeGrid{0.0, 0.1, 0.01});
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.steps.empty());
    CHECK_THAT(run.error(), Contains(words));
  }

  SECTION("a bad time grid") {
    const TimeGrid grid = GENERATE(TimeGrid{0.0, 1.0, 0.0}, TimeGrid{0.0, 1.0, -0.01}, TimeGrid{1.0, 0.0, 0.01},
                                   TimeGrid{0.0, 1.0, kNaN}, TimeGrid{kNaN, 1.0, 0.01},
                                   TimeGrid{0.0, std::numeric_limits<double>::infinity(), 0.01});
    INFO("grid " << grid.t0 << " .. " << grid.t1 << " step " << grid.dt);
    CHECK_THROWS_AS(grid.size(), ModelError);
    CHECK_THROWS_AS(grid.size(), mbkin::Error);
    int calls = 0;
    const SolveReport rep = solver.simulate(sliderCrankGuess(g, 0.3), grid, [&](const State&) { ++calls; });
    CHECK(rep.status == Status::InvalidInput);
    CHECK(calls == 0);
    CHECK_THAT(rep.message, Contains("mbkin::TimeGrid: needs finite t0 <= t1 and dt > 0"));
    CHECK_THAT(rep.message, Contains("t = "));
    const SimulationResult run = solver.simulate(sliderCrankGuess(g, 0.3), grid);
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.steps.empty());
    CHECK(run.totalIterations == 0);
  }
}

TEMPLATE_TEST_CASE("the iteration limit gives NoConvergence with the count and the worst equation", "[solvers]",
                   MBKIN_TEST_POLICIES) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  SolverOptions opt = optionsFor(step);
  opt.maxIterations = 1;
  INFO("policy " << TestType::kName << ", step " << stepName(step));
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, linear(0.3, 1.0));
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
  Eigen::VectorXd q = sliderCrankGuess(g, 0.3, 0.3, 0.03);  // angles 0.3 rad off, positions 3 cm
  const SolveReport rep = solver.solvePosition(q, 0.0);
  INFO(rep.message);
  checkHonest(rep, opt);
  CHECK(rep.status == Status::NoConvergence);
  CHECK(rep.iterations == 1);
  CHECK(rep.residual > opt.residualTolerance);
  REQUIRE(rep.worstEquation >= 0);
  CHECK(rep.residual == Approx(residualAt(sys, q, 0.0)).epsilon(1e-12));  // q holds the last iterate
  CHECK_THAT(rep.message, Contains("position analysis failed at t = 0 s: no convergence after 1 iterations"));
  CHECK_THAT(rep.message, Contains(" in " + sys.describeEquation(rep.worstEquation)));

  // the same start converges with the default limit
  SolverOptions full = optionsFor(step);
  solver.setOptions(full);
  q = sliderCrankGuess(g, 0.3, 0.3, 0.03);
  const SolveReport ok = solver.solvePosition(q, 0.0);
  INFO(ok.message);
  CHECK(ok.status == Status::Success);
  CHECK(ok.iterations > 1);
  CHECK(ok.iterations <= full.maxIterations);
  checkHonest(ok, full);
  CHECK(residualAt(sys, q, 0.0) <= full.residualTolerance);
}

TEMPLATE_TEST_CASE("no Success is ever reported with a residual above the tolerance", "[solvers]",
                   MBKIN_TEST_POLICIES) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  INFO("policy " << TestType::kName << ", step " << stepName(step));
  const FourBarGeometry g;
  const auto sys = makeFourBar(g, linear(0.5, 10.0));
  int successes = 0, failures = 0;
  // guesses from good to hopeless, iteration limits from 1 to the default, tolerances from loose to tight
  for (int limit : {1, 2, 3, 5, 25}) {
    for (double tol : {1e-6, 1e-10, 1e-12, 1e-14}) {
      for (double off : {0.0, 0.01, 0.1, 0.5, 1.5}) {
        SolverOptions opt = optionsFor(step);
        opt.maxIterations = limit;
        opt.residualTolerance = tol;
        KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
        Eigen::VectorXd q = fourBarGuess(g, 0.5, off, 0.1 * off);
        const SolveReport rep = solver.solvePosition(q, 0.0);
        INFO("limit " << limit << ", tolerance " << tol << ", offset " << off << ": " << rep.message);
        checkHonest(rep, opt);
        CHECK(rep.iterations <= limit);
        if (rep) {
          ++successes;
          // recomputed independently of the report
          CHECK(residualAt(sys, q, 0.0) <= tol);
        } else {
          ++failures;
          CHECK(rep.status != Status::InvalidInput);
          CHECK_THAT(rep.message, Contains("t = 0 s"));
        }
      }
    }
  }
  CHECK(successes > 0);
  CHECK(failures > 0);
}

TEMPLATE_TEST_CASE("a user time function that throws anything is a failed solve naming the driver", "[solvers]",
                   MBKIN_TEST_POLICIES) {
  const SliderCrankGeometry g;
  const SolverOptions opt;
  SECTION("not a std::exception: an int") {
    const auto theta = timeFunction([](double t) {
      if (t > 0.055) throw 42;
      return TimeValue{0.3 + t, 1.0, 0.0};
    });
    const auto sys = makeSliderCrank(g, theta);
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    SimulationResult run;
    REQUIRE_NOTHROW(run = solver.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 0.2, 0.01}));
    INFO(run.error());
    checkHonest(run.report, opt);
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.steps.size() == 6);
    CHECK_THAT(run.error(), Contains("position analysis failed at t = 0.06 s: RotationDriver 'crank drive'"));
    CHECK_THAT(run.error(), Contains("a non-standard exception (an object not derived from std::exception)"));
    // and on the run-time system
    const RuntimeSystem rt = toRuntimeSystem(sys);
    KinematicSolver<RuntimeSystem, TestType> runtime(rt, opt);
    SimulationResult r2;
    REQUIRE_NOTHROW(r2 = runtime.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 0.2, 0.01}));
    CHECK(r2.report.status == Status::InvalidInput);
    CHECK_THAT(r2.error(), Contains("a non-standard exception"));
  }
  SECTION("a std::exception keeps its message") {
    const auto theta = timeFunction([](double t) {
      if (t > 0.055) throw std::out_of_range("no table entry");
      return TimeValue{0.3 + t, 1.0, 0.0};
    });
    const auto sys = makeSliderCrank(g, theta);
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    const SimulationResult run = solver.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 0.2, 0.01});
    CHECK(run.report.status == Status::InvalidInput);
    CHECK_THAT(run.error(), Contains("RotationDriver 'crank drive' (ground - body 0) at t = 0.06 s: no table entry"));
  }
}

TEMPLATE_TEST_CASE("unusable SolverOptions are InvalidInput naming the field, before any iteration", "[solvers]",
                   MBKIN_TEST_POLICIES) {
  CHECK(checkOptions(SolverOptions{}).empty());
  struct Bad {
    const char* field;
    SolverOptions options;
  };
  std::vector<Bad> bad;
  const auto with = [&](const char* field, auto set) {
    SolverOptions o;
    set(o);
    bad.push_back({field, o});
  };
  with("residualTolerance is nan", [](SolverOptions& o) { o.residualTolerance = kNaN; });
  with("residualTolerance is -1", [](SolverOptions& o) { o.residualTolerance = -1.0; });
  with("residualTolerance is inf", [](SolverOptions& o) { o.residualTolerance = std::numeric_limits<double>::infinity(); });
  with("stepTolerance is 0", [](SolverOptions& o) { o.stepTolerance = 0.0; });
  with("maxIterations is -5", [](SolverOptions& o) { o.maxIterations = -5; });
  with("refreshRatio is 0", [](SolverOptions& o) { o.refreshRatio = 0.0; });
  with("singularTolerance is 1.5", [](SolverOptions& o) { o.singularTolerance = 1.5; });
  with("singularTolerance is nan", [](SolverOptions& o) { o.singularTolerance = kNaN; });
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, linear(0.3, 1.0));
  for (const Bad& b : bad) {
    INFO(b.field);
    CHECK_THAT(checkOptions(b.options), Contains(std::string("SolverOptions::") + b.field));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, b.options);
    Eigen::VectorXd q = sliderCrankGuess(g, 0.3), qd = Eigen::VectorXd::Zero(q.size()), qdd = qd;
    const Eigen::VectorXd q0 = q;
    const SolveReport p = solver.solvePosition(q, 0.0);
    CHECK(p.status == Status::InvalidInput);
    CHECK(p.iterations == 0);
    CHECK(q == q0);  // nothing iterated
    CHECK_THAT(p.message, Contains(std::string("position analysis failed at t = 0 s: SolverOptions::") + b.field));
    CHECK(solver.solveVelocity(q, 0.0, qd).status == Status::InvalidInput);
    CHECK(solver.solveAcceleration(q, qd, 0.0, qdd).status == Status::InvalidInput);
    const SimulationResult run = solver.simulate(q, TimeGrid{0.0, 0.1, 0.01});
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.steps.empty());
  }
}

TEMPLATE_TEST_CASE("a rotation driver's other root (its angle + pi) is not reported as success", "[solvers]",
                   MBKIN_TEST_POLICIES) {
  // sin(angle - theta) = 0 holds at the driven angle and at the angle + pi: from a guess near the
  // second, Newton converges there, which is not the mechanism asked for
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, linear(0.3, 1.0));
  const RuntimeSystem rt = toRuntimeSystem(sys);
  const SolverOptions opt;
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> fixed(sys, opt);
  KinematicSolver<RuntimeSystem, TestType> runtime(rt, opt);
  for (int which = 0; which < 2; ++which) {
    INFO((which == 0 ? "compile-time system" : "run-time system"));
    Eigen::VectorXd q = sliderCrankGuess(g, 0.3 + kPi, 0.02, 0.002);
    const SolveReport far = which == 0 ? fixed.solvePosition(q, 0.0) : runtime.solvePosition(q, 0.0);
    INFO(far.message);
    checkHonest(far, opt);
    CHECK(far.status == Status::NoConvergence);
    CHECK(far.residual <= opt.residualTolerance);  // a root of Phi, but the other one
    CHECK(std::abs(wrapAngle(q[5] - (0.3 + kPi))) < 1e-9);
    CHECK_THAT(far.message, Contains("position analysis failed at t = 0 s: converged to the other root of "
                                     "RotationDriver 'crank drive' (ground - body 0): the angle is the driven 0.3 rad + pi"));
    // from a guess within 90 degrees, the driven angle
    q = sliderCrankGuess(g, 0.3 + 1.4, 0.02, 0.002);
    const SolveReport near = which == 0 ? fixed.solvePosition(q, 0.0) : runtime.solvePosition(q, 0.0);
    INFO(near.message);
    CHECK(near.status == Status::Success);
    CHECK(std::abs(wrapAngle(q[5] - 0.3)) < 1e-9);
  }
}
