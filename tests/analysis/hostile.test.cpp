// Hostile input, item by item: each is a clear error naming the item, never a crash and never a
// Success with a residual above tolerance.
#include <catch2/catch.hpp>

#include <limits>
#include <string>

#include "../support/mechanisms.hpp"

using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr Ground ground;
constexpr Body<0, Cardan123> b0;
}  // namespace

TEST_CASE("hostile: non-finite parameters and zero-length axes are refused by name", "[analysis]") {
  CHECK_THROWS_WITH(Revolute(ground, b0, {kInf, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                    Contains("Revolute") && Contains("point s_i") && Contains("non-finite"));
  CHECK_THROWS_WITH(Revolute(ground, b0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, axisZ),
                    Contains("Revolute") && Contains("axis h_i has zero length"));
  CHECK_THROWS_WITH(Universal(ground, b0, {0, 0, 0}, {0, 0, 0}, axisZ, {0, 0, 0}),
                    Contains("Universal") && Contains("axis h_j") && Contains("zero length"));
  CHECK_THROWS_WITH(Translational(ground, b0, {0, 0, 0}, {0, 0, 0}, {0, kNaN, 0}, axisX),
                    Contains("Translational") && Contains("axis h_i"));
  CHECK_THROWS_WITH(Dot1(ground, b0, {0, 0, 0}, axisX), Contains("Dot1") && Contains("vector a_i") && Contains("zero length"));
  CHECK_THROWS_WITH(Dot2(ground, b0, {0, 0, 0}, {0, 0, 0}, {1, 0, 0}), Contains("Dot2") && Contains("zero length"));
  CHECK_THROWS_WITH(Distance(ground, b0, {0, 0, 0}, {0, 0, 0}, kNaN), Contains("Distance") && Contains("length"));
  CHECK_THROWS_WITH(Distance(ground, b0, {0, 0, 0}, {0, 0, 0}, -1.0), Contains("Distance") && Contains("positive"));
  CHECK_THROWS_WITH(constant(kInf), Contains("parameter"));
  CHECK_THROWS_WITH(linear(0.0, kNaN), Contains("parameter"));
  // each is a ModelError (docs/robustness.md, "Hostile input"), thrown at construction
  CHECK_THROWS_AS(Revolute(ground, b0, {kInf, 0, 0}, {0, 0, 0}, axisZ, axisZ), ModelError);
  CHECK_THROWS_AS(Revolute(ground, b0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, axisZ), ModelError);
  CHECK_THROWS_AS(Dot1(ground, b0, {0, 0, 0}, axisX), ModelError);
  CHECK_THROWS_AS(Distance(ground, b0, {0, 0, 0}, {0, 0, 0}, kNaN), ModelError);
  CHECK_THROWS_AS(linear(0.0, kNaN), ModelError);
}

TEST_CASE("hostile: splines with unsorted or repeated knots are refused, naming the knot", "[analysis]") {
  CHECK_THROWS_WITH(cubicSpline({0.0, 2.0, 1.0}, {0.0, 1.0, 2.0}), Contains("strictly increasing") && Contains("t[2]"));
  CHECK_THROWS_WITH(cubicSpline({0.0, 1.0, 1.0}, {0.0, 1.0, 2.0}), Contains("strictly increasing") && Contains("t[2]"));
  CHECK_THROWS_WITH(cubicSpline({0.0, kNaN}, {0.0, 1.0}), Contains("t[1]"));
  CHECK_THROWS_WITH(cubicSpline({0.0, 1.0}, {0.0, kInf}), Contains("y[1]"));
  CHECK_THROWS_WITH(cubicSpline({0.0}, {0.0}), Contains("at least 2"));
  CHECK_THROWS_AS(cubicSpline({0.0, 1.0, 1.0}, {0.0, 1.0, 2.0}), ModelError);
}

TEMPLATE_TEST_CASE("hostile: solver input is checked, and every failure names its item", "[analysis]",
                   MBKIN_TEST_POLICIES) {
  SECTION("NaN and infinite coordinates name the coordinate") {
    const SliderCrankGeometry g;
    const auto sys = makeSliderCrank(g, linear(0.3, 1.0));
    KinematicSolver<decltype(sys), TestType> solver(sys);
    for (double bad : {kNaN, kInf, -kInf}) {
      Eigen::VectorXd q = sliderCrankGuess(g, 0.3);
      q[6 * 1 + 4] = bad;
      const SolveReport rep = solver.solvePosition(q, 0.0);
      CHECK(rep.status == Status::InvalidInput);
      CHECK_THAT(rep.message, Contains("body 1 phi2"));
    }
    Eigen::VectorXd q = sliderCrankGuess(g, 0.3);
    const SolveReport rep = solver.solvePosition(q, kNaN);  // a NaN time reaches the driver
    CHECK(rep.status == Status::InvalidInput);
    CHECK_THAT(rep.message, Contains("crank drive"));
  }
  SECTION("coincident points of a distance constraint name the constraint") {
    const auto sys = makeSystem(Revolute(boom::ground, boom::arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("pin"),
                                Distance(boom::ground, boom::arm, {0.3, 0, 0}, {0.3, 0, 0}, 0.1).named("tie"));
    KinematicSolver<decltype(sys), TestType> solver(sys);
    Eigen::VectorXd q = boomGuess(0.0);
    const SolveReport rep = solver.solvePosition(q, 0.0);
    INFO(rep.message);
    CHECK(rep.status == Status::InvalidInput);
    CHECK_THAT(rep.message, Contains("Distance 'tie'") && Contains("the two points coincide (d = 0)"));
  }
  SECTION("a time outside a spline's range names the driver and the time") {
    const auto sys = makeBoom(cubicSpline({0.0, 1.0}, {0.5, 0.6}));
    KinematicSolver<decltype(sys), TestType> solver(sys);
    const SimulationResult run = solver.simulate(boomGuess(1.0), TimeGrid{0.0, 1.5, 0.1});
    CHECK(run.report.status == Status::InvalidInput);
    CHECK_THAT(run.error(), Contains("DistanceDriver 'cylinder'") && Contains("outside the spline range"));
    CHECK(run.steps.size() == 11);
  }
  SECTION("a driver value beyond reach fails naming the driver, never as Success") {
    for (double l : {0.85, 0.15}) {  // the boom reaches 0.2 .. 0.8 m
      const auto sys = makeBoom(linear(l, 0.0));
      KinematicSolver<decltype(sys), TestType> solver(sys);
      Eigen::VectorXd q = boomGuess(1.0);
      const SolveReport rep = solver.solvePosition(q, 0.0);
      INFO(rep.message);
      CHECK_FALSE(rep);
      CHECK(residualAt(sys, q, 0.0) > 1e-6);
      CHECK_THAT(rep.message, Contains("cylinder"));
    }
  }
}
