// The storing simulate's resource guard (issue 17): it estimates the states it would keep before
// solving and refuses beyond SolverOptions::maxStoredBytes, stating the estimate; within the limit
// it reserves the steps up front. Oracle: storedBytes(), the estimate the limit is compared with.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <limits>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;
using Catch::Matchers::Contains;

TEMPLATE_TEST_CASE("the storing simulate refuses a grid whose states exceed maxStoredBytes, allocating nothing",
                   "[solvers][resources]", MBKIN_TEST_POLICIES) {
  const FourBarGeometry g;
  const auto sys = makeFourBar(g, linear(0.3, 1.0));
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
  const TimeGrid grid{0.0, 1000.0, 1e-6};  // about 1e9 points of 18 coordinates: some 500 GiB
  const int points = grid.size();
  REQUIRE(points > 999000000);
  const double bytes = solver.storedBytes(points);
  CHECK(bytes > 1e3 * kGiB * 0.45);

  const auto start = std::chrono::steady_clock::now();
  const SimulationResult run = solver.simulate(fourBarGuess(g, 0.3), grid);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  INFO(run.error());
  CHECK(run.report.status == Status::InvalidInput);
  CHECK(run.steps.capacity() == 0);
  CHECK(seconds < 1.0);  // refused before the first step: nothing solved
  CHECK_THAT(run.error(), Contains("about " + formatBytes(bytes)) && Contains(std::to_string(points) + " steps of 18 coordinates") &&
                              Contains("SolverOptions::maxStoredBytes = 4 GiB") && Contains("observer") &&
                              Contains("coarser grid"));

  // the observer overload stores nothing and is not limited: it runs (stopped here after 3 steps)
  int seen = 0;
  const SolveReport streamed = solver.simulate(fourBarGuess(g, 0.3), grid, [&](const State&) { return ++seen < 3; });
  CHECK(streamed.status == Status::Success);
  CHECK(seen == 3);
}

TEMPLATE_TEST_CASE("the storing simulate runs within maxStoredBytes, reserving its steps, and without a limit",
                   "[solvers][resources]", MBKIN_TEST_POLICIES) {
  const FourBarGeometry g;
  const auto sys = makeFourBar(g, linear(0.3, 1.0));
  const TimeGrid grid{0.0, 0.1, 1e-3};
  const int points = grid.size();
  SolverOptions opt;
  {
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> probe(sys);
    opt.maxStoredBytes = probe.storedBytes(points);  // exactly the estimate: allowed
    // the estimate docs/robustness.md states: a State and its three vectors of n doubles, each with
    // 16 bytes of heap bookkeeping, per step
    CHECK(probe.storedBytes(points) == points * (static_cast<double>(sizeof(State)) + 3.0 * (8.0 * 18 + 16.0)));
  }
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
  const SimulationResult run = solver.simulate(fourBarGuess(g, 0.3), grid);
  INFO(run.error());
  REQUIRE(run);
  CHECK(static_cast<int>(run.steps.size()) == points);
  CHECK(run.steps.capacity() == run.steps.size());  // reserved once, never grown

  // one byte less: refused
  opt.maxStoredBytes = solver.storedBytes(points) - 1.0;
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> tight(sys, opt);
  const SimulationResult refused = tight.simulate(fourBarGuess(g, 0.3), grid);
  CHECK(refused.report.status == Status::InvalidInput);
  CHECK(refused.steps.empty());

  // 0: no limit
  opt.maxStoredBytes = 0.0;
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> unlimited(sys, opt);
  const SimulationResult unbounded = unlimited.simulate(fourBarGuess(g, 0.3), grid);
  INFO(unbounded.error());
  CHECK(unbounded);
  CHECK(static_cast<int>(unbounded.steps.size()) == points);
}

TEST_CASE("SolverOptions::maxStoredBytes must be 0 or more", "[solvers][resources]") {
  SolverOptions o;
  CHECK(checkOptions(o).empty());
  o.maxStoredBytes = 0.0;
  CHECK(checkOptions(o).empty());
  o.maxStoredBytes = std::numeric_limits<double>::infinity();
  CHECK(checkOptions(o).empty());
  for (const double bad : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    o.maxStoredBytes = bad;
    CHECK_THAT(checkOptions(o), Contains("SolverOptions::maxStoredBytes is") && Contains("0 (no limit) or more"));
    // every solve checks its options first, the storing simulate included (and it reserves nothing)
    const FourBarGeometry g;
    const auto sys = makeFourBar(g, linear(0.3, 1.0));
    KinematicSolver<std::decay_t<decltype(sys)>> solver(sys, o);
    const SimulationResult run = solver.simulate(fourBarGuess(g, 0.3), TimeGrid{0.0, 1000.0, 1e-6});
    CHECK(run.report.status == Status::InvalidInput);
    CHECK_THAT(run.error(), Contains("SolverOptions::maxStoredBytes"));
    CHECK(run.steps.capacity() == 0);
  }
}

TEST_CASE("a time grid of more points than an int counts is a ModelError, and InvalidInput from simulate",
          "[solvers][resources]") {
  // the fuzzer's first finding (docs/robustness.md, "Fuzzing and sanitizers"): the count was converted
  // to int, undefined behaviour; 1e10 points is beyond any int
  const TimeGrid grid{0.0, 1e10, 1.0};
  CHECK_THROWS_AS(grid.size(), ModelError);
  CHECK_THROWS_WITH(grid.size(), Contains("more points than an int can count"));
  const FourBarGeometry g;
  const auto sys = makeFourBar(g, linear(0.3, 1.0));
  KinematicSolver<std::decay_t<decltype(sys)>> solver(sys);
  const SimulationResult run = solver.simulate(fourBarGuess(g, 0.3), grid);
  CHECK(run.report.status == Status::InvalidInput);
  CHECK(run.steps.empty());
  CHECK_THAT(run.error(), Contains("more points than an int can count"));
}
