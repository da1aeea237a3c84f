// Failure diagnosis (issue 17): when a simulation step fails, the solver brackets the failure in time
// and tells a toggle (Status::LockUp, the joints and the driver's last reachable value named) from a
// plain convergence failure, whatever the step. Oracles: the closed-form toggle of a four-bar that
// cannot turn round, and the dead centre x = l + r of a slider-driven slider-crank.
#include <catch2/catch.hpp>

#include <cmath>

#include <mbkin/analysis/monitor.hpp>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;
using Catch::Matchers::Contains;

TEMPLATE_TEST_CASE("a four-bar driven past its toggle is a lock-up at the closed-form angle, at any step",
                   "[solvers][diagnosis]", MBKIN_TEST_POLICIES) {
  // issue 17's four-bar: a = 60, b = 70, c = 50, d = 100 mm; the crank, from 40 deg at 25 rad/s, can
  // reach only th* = acos((a^2 + d^2 - (b + c)^2) / (2 a d)) = 93.82 deg, where coupler and rocker line up
  const FourBarGeometry g{0.06, 0.07, 0.05, 0.1};
  const double th0 = 40 * kPi / 180, w = 25.0;
  const double toggle = std::acos((g.a * g.a + g.d * g.d - (g.b + g.c) * (g.b + g.c)) / (2 * g.a * g.d));
  const auto sys = makeFourBar(g, linear(th0, w));
  const double dt = GENERATE(1e-2, 1e-3, 1e-5);
  INFO("policy " << TestType::kName << ", dt = " << dt);
  // the finest step starts 1.6 ms before the toggle (about 160 steps; the sanitizer job runs this at -O0)
  const double t0 = dt < 1e-4 ? 0.036 : 0.0;
  const TimeGrid grid{t0, 0.1, dt};
  const Eigen::VectorXd guess = fourBarGuess(g, th0 + w * t0);

  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
  const SimulationResult run = solver.simulate(guess, grid);
  INFO(run.error());
  REQUIRE(run.report.status == Status::LockUp);
  CHECK(std::abs(th0 + w * run.report.limitTime - toggle) < 1e-6);
  CHECK(run.steps.back().t <= run.report.limitTime);
  CHECK_THAT(run.error(), Contains("toggle") && Contains("'rocker cross'") && Contains("'crank drive'") &&
                              Contains("beyond its reach"));
  CHECK(run.report.reciprocalCondition < 1e-6);

  // the monitor reports the same lock-up, with the joints of the singular direction
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> watched(sys);
  const MonitoredRun m = simulateMonitored(watched, guess, grid);
  INFO(m.report.message);
  REQUIRE(m.lockedUp);
  CHECK(m.report.status == Status::LockUp);
  CHECK(std::abs(th0 + w * m.lockUp.t - toggle) < 1e-6);
  CHECK_FALSE(m.lockUp.joints.empty());
  CHECK_THAT(m.report.message, Contains("'crank drive'") && Contains("beyond its reach"));
}

TEMPLATE_TEST_CASE("a slider driven past dead centre is a lock-up at x = l + r, at any step", "[solvers][diagnosis]",
                   MBKIN_TEST_POLICIES) {
  const SliderCrankGeometry g;  // r = 0.05, l = 0.2: dead centre at x = 0.25 m, reached at t = 0.5 s
  const auto sys = makeSliderDrivenSliderCrank(g, linear(0.2, 0.1));
  const double dt = GENERATE(1e-2, 1e-3, 1e-5);
  INFO("policy " << TestType::kName << ", dt = " << dt);
  // the finest step starts 5 ms before the dead centre (500 steps), the others at t = 0
  const double t0 = dt < 1e-4 ? 0.495 : 0.0, x0 = 0.2 + 0.1 * t0;
  const double th0 = std::acos((g.r * g.r + x0 * x0 - g.l * g.l) / (2 * g.r * x0));
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
  const SimulationResult run = solver.simulate(sliderCrankGuess(g, th0), TimeGrid{t0, 1.0, dt});
  INFO(run.error());
  REQUIRE(run.report.status == Status::LockUp);
  CHECK(std::abs(0.2 + 0.1 * run.report.limitTime - (g.l + g.r)) < 1e-9);
  CHECK_THAT(run.error(), Contains("'slider drive'") && Contains("= 0.25") && Contains("beyond its reach"));
}

TEMPLATE_TEST_CASE("a step too large for the drivers is a plain convergence failure, not a toggle",
                   "[solvers][diagnosis]", MBKIN_TEST_POLICIES) {
  const FourBarGeometry g;  // the crank-rocker: the crank turns all the way round, no toggle
  const auto sys = makeFourBar(g, linear(0.5, 10.0));
  SolverOptions opt;
  opt.maxIterations = 2;  // two corrections cannot follow 0.5 rad of crank per step
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
  State s;
  s.q = fourBarGuess(g, 0.5, 0.0, 0.0);
  REQUIRE(solver.solve(s, 0.0));
  const SimulationResult run = solver.simulate(s.q, TimeGrid{0.0, 1.0, 0.05});
  INFO(run.error());
  REQUIRE_FALSE(static_cast<bool>(run));
  CHECK(run.report.status == Status::NoConvergence);
  CHECK_THAT(run.error(), Contains("not a toggle") && Contains("smaller steps") && Contains("no convergence after 2"));
  CHECK(solver.options().maxIterations == 2);  // the diagnosis's own settings are undone
}

TEMPLATE_TEST_CASE("a driver that jumps beyond reach is not a toggle: the failure begins at the jump, to 1e-12 s",
                   "[solvers][diagnosis]", MBKIN_TEST_POLICIES) {
  // the slider-driven slider-crank, its slider at 0.2 + 0.1 t until t = 0.3 s and then at 0.3 m, beyond
  // the dead centre l + r = 0.25 m: up to the jump Phi_q stays regular (x = 0.23 m), after it no pose exists
  const SliderCrankGeometry g;
  const double tJump = 0.3;
  const auto x = timeFunction([tJump](double t) { return t < tJump ? TimeValue{0.2 + 0.1 * t, 0.1, 0.0} : TimeValue{0.3, 0.0, 0.0}; });
  const auto sys = makeSliderDrivenSliderCrank(g, x);
  const double th0 = std::acos((g.r * g.r + 0.2 * 0.2 - g.l * g.l) / (2 * g.r * 0.2));
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
  const SimulationResult run = solver.simulate(sliderCrankGuess(g, th0), TimeGrid{0.0, 1.0, 0.01});
  INFO(run.error());
  REQUIRE_FALSE(static_cast<bool>(run));
  CHECK(run.report.status == Status::NoConvergence);
  CHECK_THAT(run.error(), Contains("not a toggle") && Contains("where the failure begins") &&
                              Contains("a driver or time function that jumps there"));
  CHECK_FALSE(Catch::Matchers::Contains("smaller steps").match(run.error()));
  // the bisection brackets the jump to 1e-12 s
  CHECK(run.report.limitTime < tJump);
  CHECK(tJump - run.report.limitTime <= 1e-12);
}

TEMPLATE_TEST_CASE("an ill-conditioned step that can be followed to the end of the grid stays IllConditioned",
                   "[solvers][diagnosis]", MBKIN_TEST_POLICIES) {
  // the arm of tests/solvers/conditioning.test.cpp, its driven distance l = 0.01 - t falling to 1e-4 m at
  // the grid's end: the accelerations there are not determined (IllConditioned), but every pose exists,
  // so the diagnosis finds no time that cannot be solved and the ill-conditioning is the finding
  constexpr Ground ground;
  constexpr Body<0, Cardan123> arm;
  const auto sys =
      makeSystem(Revolute(ground, arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("pin"),
                 DistanceDriver(ground, arm, {1, 0, 0}, {1, 0, 0}, linear(0.01, -1.0)).named("cylinder"));
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  q[5] = 2 * std::asin(0.01 / 2);
  const SimulationResult run = solver.simulate(q, TimeGrid{0.0, 0.0099, 0.0009});
  INFO(run.error());
  REQUIRE_FALSE(static_cast<bool>(run));
  CHECK(run.report.status == Status::IllConditioned);
  CHECK_THAT(run.error(), Contains("ill-conditioned") && Contains("DistanceDriver 'cylinder'"));
  CHECK(run.steps.size() >= 1);
  CHECK(run.steps.size() < 12);
}
