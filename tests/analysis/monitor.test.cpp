// Lock-up and Euler-singularity monitoring along a simulation: a slider-crank driven by its slider
// through the dead centre x = l + r (closed form: t = 0.5 s), and a body whose 3-1-3 middle angle
// runs to zero.
#include <catch2/catch.hpp>
#include <mbkin/analysis.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "../../examples/backhoe/backhoe_model.hpp"
#include "../support/mechanisms.hpp"

using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {
constexpr Ground ground;
constexpr Body<0, Euler313> wheel313;
constexpr Body<0, Cardan123> wheel123;

// A body on a revolute about global x, turned by theta(t): for a 3-1-3 body A = Rx(theta) is the
// middle rotation, singular at theta = 0; for a 1-2-3 body it is the first, never singular.
template <class B, class F>
auto makeWheel(B b, F theta) {
  return makeSystem(Revolute(ground, b, {0, 0, 0}, {0, 0, 0}, axisX, axisX).named("axle"),
                    RotationDriver(ground, b, axisX, axisY, axisY, std::move(theta)).named("axle drive"));
}
}  // namespace

TEMPLATE_TEST_CASE("monitor: a slider driven through dead centre is a LockUp at the toggle", "[analysis]",
                   MBKIN_TEST_POLICIES) {
  const SliderCrankGeometry g;  // r = 0.05, l = 0.2: dead centre at x = 0.25, reached at t = 0.5 s
  const auto sys = makeSliderDrivenSliderCrank(g, linear(0.2, 0.1));
  const double th0 = std::acos((0.2 * 0.2 + g.r * g.r - g.l * g.l) / (2 * 0.2 * g.r));
  for (NewtonStep step : {NewtonStep::LUSolve, NewtonStep::InverseJacobian}) {
    INFO(stepName(step));
    SolverOptions opt;
    opt.step = step;
    KinematicSolver<decltype(sys), TestType> solver(sys, opt);
    const TimeGrid grid{0.0, 1.0, 0.01};
    // the plain simulate diagnoses the failure too (KinematicSolver::diagnose): the same lock-up,
    // bracketed to x = l + r, the driver named; the monitor adds the joints and bodies of the SVD
    const SimulationResult plain = solver.simulate(sliderCrankGuess(g, th0), grid);
    CHECK_FALSE(plain);
    CHECK(plain.report.status == Status::LockUp);
    CHECK(std::abs(0.2 + 0.1 * plain.report.limitTime - (g.l + g.r)) < 1e-9);

    solver.reset();
    MonitorOptions mo;
    mo.bodyNames = {"crank", "rod", "slider"};
    int seen = 0;
    const MonitoredRun run = simulateMonitored(solver, sliderCrankGuess(g, th0), grid, mo, [&](const State&) { ++seen; });
    INFO(run.report.message);
    REQUIRE(run.report.status == Status::LockUp);
    REQUIRE(run.lockedUp);
    CHECK(std::string(toString(run.report.status)) == "lock-up");
    CHECK(run.lockUp.t >= 0.45);
    CHECK(run.lockUp.t <= 0.52);
    CHECK(seen == run.steps);
    CHECK(run.minReciprocalCondition < 0.1 * run.maxReciprocalCondition);
    CHECK(run.timeOfMinimum >= 0.4);
    CHECK_THAT(run.report.message, Contains("lock-up"));
    CHECK_THAT(run.report.message, Contains("t = "));
    // the uncontrolled motion at dead centre is the crank's turning (with the rod)
    CHECK(std::find(run.lockUp.bodies.begin(), run.lockUp.bodies.end(), 0) != run.lockUp.bodies.end());
    CHECK_THAT(run.report.message, Contains("body 0 'crank'"));
    REQUIRE_FALSE(run.lockUp.joints.empty());
    CHECK(run.lockUp.conditionRatio < 1e-2);
  }
}

TEMPLATE_TEST_CASE("monitor: a crank-driven slider-crank runs clean, with its conditioning tracked", "[analysis]",
                   MBKIN_TEST_POLICIES) {
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, linear(0.3, 2.0));
  KinematicSolver<decltype(sys), TestType> solver(sys);
  std::vector<State> seen;
  const MonitoredRun run = simulateMonitored(solver, sliderCrankGuess(g, 0.3), TimeGrid{0.0, 3.0, 0.01}, MonitorOptions{},
                                             [&](const State& s) { seen.push_back(s); });
  INFO(run.report.message);
  CHECK(run);
  CHECK(run.steps == 301);
  // the same steps as KinematicSolver::simulate (same predictor, one solve a step): the same states
  KinematicSolver<decltype(sys), TestType> plain(sys);
  const SimulationResult sim = plain.simulate(sliderCrankGuess(g, 0.3), TimeGrid{0.0, 3.0, 0.01});
  REQUIRE(sim);
  REQUIRE(sim.steps.size() == seen.size());
  double diff = 0.0;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    CHECK(seen[k].t == sim.steps[k].t);
    diff = std::max({diff, (seen[k].q - sim.steps[k].q).template lpNorm<Eigen::Infinity>(),
                     (seen[k].qd - sim.steps[k].qd).template lpNorm<Eigen::Infinity>(),
                     (seen[k].qdd - sim.steps[k].qdd).template lpNorm<Eigen::Infinity>()});
  }
  CHECK(diff == 0.0);
  CHECK_FALSE(run.lockedUp);
  CHECK(run.minReciprocalCondition > 1e-4);
  CHECK(run.worstEuler.measure == Approx(1.0));  // Cardan bodies turning about their last axis
}

TEMPLATE_TEST_CASE("monitor: an Euler-angle singularity is reported with the body named", "[analysis]",
                   MBKIN_TEST_POLICIES) {
  const TimeGrid grid{0.0, 1.0, 0.01};
  SECTION("3-1-3: the middle angle runs to 0 at t = 0.5 s") {
    const auto sys = makeWheel(wheel313, linear(0.5, -1.0));
    KinematicSolver<decltype(sys), TestType> solver(sys);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
    setCoordinates(wheel313, q, {0, 0, 0}, {0.0, 0.5, 0.0});
    MonitorOptions mo;
    mo.bodyNames = {"wheel"};
    mo.eulerSingularityMeasure = 0.05;
    const MonitoredRun run = simulateMonitored(solver, q, grid, mo);
    INFO(run.report.message);
    CHECK_FALSE(run);
    CHECK(run.eulerStopped);
    CHECK(run.report.status == Status::SingularJacobian);
    CHECK_THAT(run.report.message, Contains("body 0 'wheel'"));
    CHECK_THAT(run.report.message, Contains("Euler-angle singularity"));
    CHECK(run.worstEuler.body == 0);
    // oracle: |sin phi2| of a rotation Rx(theta) is |sin theta|, theta = 0.5 - t; stop when below 0.05
    const double t = run.timeOfWorstEuler;
    CHECK(t >= 0.45);
    CHECK(t <= 0.5);
    CHECK(run.worstEuler.measure == Approx(std::abs(std::sin(0.5 - t))).margin(1e-9));
    CHECK(run.worstEuler.singularAngle == Approx(0.0).margin(1e-12));
  }
  SECTION("the same motion with a 1-2-3 body never comes near a singularity") {
    const auto sys = makeWheel(wheel123, linear(0.5, -1.0));
    KinematicSolver<decltype(sys), TestType> solver(sys);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
    setCoordinates(wheel123, q, {0, 0, 0}, {0.5, 0.0, 0.0});
    const MonitoredRun run = simulateMonitored(solver, q, grid);
    INFO(run.report.message);
    CHECK(run);
    CHECK_FALSE(run.eulerStopped);
    CHECK(run.worstEuler.measure == Approx(1.0).margin(1e-9));
  }
}

TEST_CASE("monitor: nearestEulerSingularity names the body and EulerMonitor stops simulate()", "[analysis]") {
  namespace bh = mbkin::backhoe;
  const auto sys = bh::makeBackhoe(linear(1.676, 0.0), linear(1.581, 0.0), linear(1.459, 0.0));
  Eigen::VectorXd q = bh::initialGuess(1.676, 1.581, 1.459);
  const std::vector<std::string> names(bh::kBodyNames.begin(), bh::kBodyNames.end());
  EulerSingularity e = nearestEulerSingularity(sys, q, names);
  CHECK(e.measure == Approx(1.0));  // every body at phi2 = 90 deg
  q[6 * 3 + 4] = 3.14;              // boom barrel: phi2 near pi
  e = nearestEulerSingularity(sys, q, names);
  CHECK(e.body == 3);
  CHECK(e.measure == Approx(std::sin(3.14)));
  CHECK(e.singularAngle == Approx(std::acos(-1.0)));
  CHECK_THAT(e.message, Contains("body 3 'boom_barrel'"));

  const auto wheel = makeWheel(wheel313, linear(0.5, -1.0));
  KinematicSolver<decltype(wheel)> solver(wheel);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(6);
  setCoordinates(wheel313, w, {0, 0, 0}, {0.0, 0.5, 0.0});
  EulerMonitor<decltype(wheel)> monitor(wheel, 0.05, {"wheel"});
  const SolveReport rep = solver.simulate(w, TimeGrid{0.0, 1.0, 0.01}, std::ref(monitor));
  CHECK(monitor.triggered());
  CHECK(monitor.worst().body == 0);
  CHECK(monitor.worstTime() <= 0.5);
  CHECK(monitor.worstTime() >= 0.45);
  // the observer's false stopped simulate() there: no step after it was solved (the grid runs to 1 s)
  CHECK(rep.t == Approx(monitor.worstTime()).margin(1e-12));
  CHECK(std::abs(std::sin(0.5 - rep.t)) < 0.05);
}

TEST_CASE("monitor: a solved step below lockUpReciprocalCondition stops the run as a LockUp", "[analysis]") {
  // the slider-driven slider-crank up to x = 0.24 m, short of its dead centre at 0.25 m, runs clean (no
  // step fails) while its conditioning worsens. A threshold between the run's smallest and largest
  // estimate must stop it, at a step whose estimate is below the threshold, no later than the clean
  // run's minimum, with the joints named.
  const SliderCrankGeometry g;
  const auto sys = makeSliderDrivenSliderCrank(g, linear(0.2, 0.1));
  const double th0 = std::acos((0.2 * 0.2 + g.r * g.r - g.l * g.l) / (2 * 0.2 * g.r));
  const TimeGrid grid{0.0, 0.4, 0.01};
  KinematicSolver<decltype(sys)> solver(sys);
  const MonitoredRun clean = simulateMonitored(solver, sliderCrankGuess(g, th0), grid);
  INFO(clean.report.message);
  REQUIRE(clean);
  REQUIRE(clean.minReciprocalCondition < 0.8 * clean.maxReciprocalCondition);  // 0.033 against 0.052
  MonitorOptions mo;
  mo.lockUpReciprocalCondition = std::sqrt(clean.minReciprocalCondition * clean.maxReciprocalCondition);
  solver.reset();
  const MonitoredRun run = simulateMonitored(solver, sliderCrankGuess(g, th0), grid, mo);
  INFO(run.report.message);
  CHECK_FALSE(run);
  CHECK(run.report.status == Status::LockUp);
  CHECK(run.lockedUp);
  CHECK(run.lockUp.t <= clean.timeOfMinimum + 1e-12);
  CHECK(run.steps < clean.steps);
  CHECK(run.lockUp.reciprocalCondition < mo.lockUpReciprocalCondition);
  CHECK_FALSE(run.lockUp.joints.empty());
  // the default, 1e-9, lets the same run through
  CHECK(MonitorOptions{}.lockUpReciprocalCondition == 1e-9);
}
