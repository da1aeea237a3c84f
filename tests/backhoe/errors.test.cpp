// The backhoe example's failure modes: a bucket-cylinder length below the linkage toggle, and a
// cylinder length outside its stroke. Each must end in a clear error (the right status, the time,
// the cause in words), never in a success or a wrong pose, and never in a crash.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <mbkin/linalg/eigen_policy.hpp>
#include "backhoe_model.hpp"

using namespace mbkin;
using namespace mbkin::backhoe;
using Catch::Matchers::Contains;

namespace {

constexpr double kStep = 1e-3;

const char* stepName(NewtonStep s) { return s == NewtonStep::LUSolve ? "LU solve" : "inverse Jacobian"; }

bool hasAny(const std::string& s, std::initializer_list<const char*> words) {
  for (const char* w : words)
    if (s.find(w) != std::string::npos) return true;
  return false;
}

}  // namespace

TEMPLATE_TEST_CASE("backhoe: driving the bucket cylinder past the linkage toggle fails cleanly", "[backhoe]",
                   ClassicalPolicy, EigenPolicy) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  INFO(TestType::kName << " policy, Newton step " << stepName(step));
  // 1.20 m to 1.05 m in one second: 1.05 m is inside the listed stroke [1.016, 1.516] m, so the range
  // check does not catch it; the linkage has no assembly below about 1.0767 m.
  const auto bucketLength = smoothStep(0.0, 1.20, 1.0, 1.05);
  const auto sys = makeBackhoe(constant(1.676), constant(1.581), bucketLength);
  SolverOptions o;
  o.step = step;
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, o);
  const SimulationResult run = solver.simulate(initialGuess(1.676, 1.581, 1.20), TimeGrid{0.0, 1.0, kStep});

  const double toggle = bucketToggleLength();
  double tCross = -1.0;  // the first grid time asking for less than the toggle length
  for (int k = 0; k <= 1000 && tCross < 0.0; ++k)
    if (bucketLength(k * kStep).f < toggle) tCross = k * kStep;
  REQUIRE(tCross > 0.5);

  INFO(run.error());
  REQUIRE_FALSE(run);
  // The solver's diagnosis (KinematicSolver::diagnose) finds the toggle: a lock-up, bracketed in time
  // to the closed-form toggle length, the bucket cylinder named with its last reachable length.
  CHECK(run.report.status == Status::LockUp);
  CHECK(run.report.t <= tCross + 1e-12);
  CHECK(run.report.t >= tCross - 0.01);
  CHECK(std::abs(bucketLength(run.report.limitTime).f - toggle) < 1e-6);
  const std::string& msg = run.error();
  CHECK_THAT(msg, Contains("position analysis failed at t = ") && Contains("toggle") &&
                      Contains("DistanceDriver 'bucket cylinder'") && Contains("beyond its reach"));
  CHECK(hasAny(msg, {"bucket", "side link", "H-link"}));
  // The model's own diagnosis of the lengths asked for names the bucket cylinder and the toggle.
  try {
    planarPose(1.676, 1.581, bucketLength(run.report.t).f);
    FAIL("lengths past the toggle were assembled");
  } catch (const UnreachableError& e) {
    CHECK_THAT(e.what(), Contains("bucket") && Contains("toggle"));
  }

  // Every step reported as solved is a true pose on the right branch: residual small, the bucket
  // cylinder at its driven length, and the pose equal to the planar one at those lengths.
  REQUIRE(run.steps.size() >= 100);
  typename std::decay_t<decltype(sys)>::Data d;
  for (const State& s : run.steps) {
    CAPTURE(s.t);
    sys.evaluate(s.q, s.t, kEvalPhi, d);
    REQUIRE(d.phi.template lpNorm<Eigen::Infinity>() <= 1e-10);
    const double l3 = cylinderMotions(s)[2].length;
    REQUIRE(std::abs(l3 - bucketLength(s.t).f) <= 1e-10);
    REQUIRE(l3 >= toggle - 1e-9);
    const Eigen::VectorXd planar = initialGuess(1.676, 1.581, bucketLength(s.t).f);
    REQUIRE((tipPosition(s.q) - tipPosition(planar)).norm() <= 1e-8);
  }
}

TEMPLATE_TEST_CASE("backhoe: a constant bucket-cylinder length below the toggle is refused", "[backhoe]",
                   ClassicalPolicy, EigenPolicy) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  INFO(TestType::kName << " policy, Newton step " << stepName(step));
  const auto sys = makeBackhoe(constant(1.676), constant(1.581), constant(1.05));
  SolverOptions o;
  o.step = step;
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, o);
  for (double from : {1.10, 1.30}) {
    CAPTURE(from);
    Eigen::VectorXd q = initialGuess(1.676, 1.581, from);
    const SolveReport rep = solver.solvePosition(q, 0.0);
    INFO(rep.message);
    REQUIRE_FALSE(rep);
    CHECK((rep.status == Status::NoConvergence || rep.status == Status::SingularJacobian));
    CHECK_THAT(rep.message, Contains("position analysis failed at t = 0 s"));
    CHECK(hasAny(rep.message, {"residual", "singular"}));
  }
  CHECK_THROWS_AS(initialGuess(1.676, 1.581, 1.05), UnreachableError);
}

TEMPLATE_TEST_CASE("backhoe: a cylinder length outside its stroke is refused by name", "[backhoe]", ClassicalPolicy,
                   EigenPolicy) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  INFO(TestType::kName << " policy, Newton step " << stepName(step));
  SolverOptions o;
  o.step = step;
  const Eigen::VectorXd guess = initialGuess(1.676, 1.581, 1.30);

  SECTION("constant lengths just outside each stroke; the stroke ends themselves are fine") {
    struct Case {
      double l1, l2, l3;
      const char* name;
      const char* range;
      bool ok;
    };
    const Case cases[] = {
        {1.95, 1.581, 1.30, "'boom cylinder'", "[1.396, 1.896]", false},
        {1.39, 1.581, 1.30, "'boom cylinder'", "[1.396, 1.896]", false},
        {1.676, 2.10, 1.30, "'arm cylinder'", "[1.427, 2.077]", false},
        {1.676, 1.40, 1.30, "'arm cylinder'", "[1.427, 2.077]", false},
        {1.676, 1.581, 1.60, "'bucket cylinder'", "[1.016, 1.516]", false},
        {1.676, 1.581, 1.00, "'bucket cylinder'", "[1.016, 1.516]", false},
        {1.896, 1.581, 1.30, "", "", true},
        {1.396, 2.077, 1.516, "", "", true},
    };
    for (const Case& c : cases) {
      CAPTURE(c.l1, c.l2, c.l3);
      const auto sys = makeBackhoe(constant(c.l1), constant(c.l2), constant(c.l3));
      KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, o);
      Eigen::VectorXd q = guess;
      const SolveReport rep = solver.solvePosition(q, 0.0);
      INFO(rep.message);
      if (c.ok) {
        CHECK(rep);
        continue;
      }
      REQUIRE_FALSE(rep);
      CHECK(rep.status == Status::InvalidInput);
      CHECK_THAT(rep.message, Contains(c.name) && Contains("outside the admissible range") && Contains(c.range) &&
                                  Contains("t = 0 s"));
    }
  }

  SECTION("a cycle that runs out of the arm stroke stops at the first time outside it") {
    const auto armLength = linear(1.90, 0.3);  // leaves [1.427, 2.077] m at t = 0.59 s
    const auto sys = makeBackhoe(constant(1.676), armLength, constant(1.30));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, o);
    const SimulationResult run = solver.simulate(initialGuess(1.676, 1.90, 1.30), TimeGrid{0.0, 1.0, kStep});
    double tOut = -1.0;
    for (int k = 0; k <= 1000 && tOut < 0.0; ++k)
      if (armLength(k * kStep).f > geometry::kArmStroke.max) tOut = k * kStep;
    INFO(run.error());
    REQUIRE_FALSE(run);
    CHECK(run.report.status == Status::InvalidInput);
    CHECK(run.report.t == Approx(tOut).margin(1e-12));
    CHECK(run.steps.size() == static_cast<std::size_t>(std::lround(tOut / kStep)));
    CHECK_THAT(run.error(), Contains("DistanceDriver 'arm cylinder'") && Contains("outside the admissible range") &&
                                Contains("[1.427, 2.077]"));
  }
}
