// RuntimeSystem against independent oracles: the compile-time System of the same mechanism (the
// backhoe's digging cycle, step by step, with both CPU policies; every label and name), the four-bar
// built from shapes at run time against its closed form (Freudenstein) with every CPU policy, and
// bad construction rejected by name. The analysis tools and the batch on run-time systems:
// tools.test.cpp.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/system/runtime_system.hpp>
#include <mbkin/time/any_function.hpp>

#include "../support/mechanisms.hpp"
#include "backhoe_model.hpp"

using namespace mbkin;
using namespace mbkin_test;

namespace {

double maxAbsDiff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).lpNorm<Eigen::Infinity>(); }

}  // namespace

TEMPLATE_TEST_CASE("RuntimeSystem: the backhoe's run-time system solves the digging cycle as the compile-time one",
                   "[runtime]", SparseLUPolicy, EigenPolicy) {
  using namespace mbkin::backhoe;
  const DiggingBackhoe sys = makeDiggingBackhoe();
  const RuntimeSystem rt = toRuntimeSystem(sys);
  REQUIRE(rt.bodyCount() == DiggingBackhoe::kBodies);
  REQUIRE(rt.equations() == DiggingBackhoe::kEquations);
  REQUIRE(rt.driverEquations() == DiggingBackhoe::kDriverEquations);
  REQUIRE(rt.determined());
  // the same pattern, entry by entry
  REQUIRE(rt.jacobianEntries().size() == DiggingBackhoe::kJacobianEntries.size());
  for (std::size_t n = 0; n < rt.jacobianEntries().size(); ++n) {
    CHECK(rt.jacobianEntries()[n].row == DiggingBackhoe::kJacobianEntries[n].row);
    CHECK(rt.jacobianEntries()[n].col == DiggingBackhoe::kJacobianEntries[n].col);
  }
  // the same names for every equation and coordinate
  for (int r = 0; r < DiggingBackhoe::kEquations; ++r) CHECK(rt.describeEquation(r) == sys.describeEquation(r));
  for (int c = 0; c < DiggingBackhoe::kCoordinates; ++c)
    CHECK(rt.describeCoordinate(c) == DiggingBackhoe::describeCoordinate(c));

  const Waypoint& w0 = diggingWaypoints().front();
  const Eigen::VectorXd guess = initialGuess(w0.boom, w0.arm, w0.bucket);
  const TimeGrid grid{0.0, kCycleDuration, 1e-3};
  KinematicSolver<DiggingBackhoe, TestType> fixed(sys);
  KinematicSolver<RuntimeSystem, TestType> runtime(rt);
  STATIC_REQUIRE(KinematicSolver<RuntimeSystem, TestType>::kSize == -1);
  const SimulationResult a = fixed.simulate(guess, grid);
  const SimulationResult b = runtime.simulate(guess, grid);
  REQUIRE(a);
  REQUIRE(b);
  REQUIRE(a.steps.size() == b.steps.size());
  // The run-time kernels use the full G of each body where the compile-time ones skip the products
  // with its exact zeros and ones: the same numbers, so the runs agree to the last bit.
  double dq = 0.0, dqd = 0.0, dqdd = 0.0;
  int iterationsDiffer = 0;
  for (std::size_t k = 0; k < a.steps.size(); ++k) {
    dq = std::max(dq, maxAbsDiff(a.steps[k].q, b.steps[k].q));
    dqd = std::max(dqd, maxAbsDiff(a.steps[k].qd, b.steps[k].qd));
    dqdd = std::max(dqdd, maxAbsDiff(a.steps[k].qdd, b.steps[k].qdd));
    iterationsDiffer += a.steps[k].iterations != b.steps[k].iterations;
  }
  CAPTURE(dq, dqd, dqdd);
  CHECK(dq == 0.0);
  CHECK(dqd == 0.0);
  CHECK(dqdd == 0.0);
  CHECK(iterationsDiffer == 0);

  // evaluations at an arbitrary (unsolved) pose and velocity: every buffer, exactly
  DiggingBackhoe::Data da;
  RuntimeSystem::Data db(rt);
  Eigen::VectorXd q = guess, qd = Eigen::VectorXd::Zero(66);
  for (int c = 0; c < 66; ++c) {
    q[c] += 0.01 * std::sin(1.0 + c);
    qd[c] = 0.3 * std::cos(2.0 + c);
  }
  sys.evaluate(q, qd, 1.7, kEvalAll, da);
  rt.evaluate(q, qd, 1.7, kEvalAll, db);
  CHECK(da.phi == db.phi);
  CHECK(da.J == db.J);
  CHECK(da.nu == db.nu);
  CHECK(da.gamma == db.gamma);
}

TEMPLATE_TEST_CASE("RuntimeSystem: a four-bar built from shapes follows Freudenstein's closed form", "[runtime]",
                   ClassicalPolicy, EigenPolicy, SparseLUPolicy) {
  const FourBarGeometry g;
  RuntimeSystem sys;
  const auto ground = RuntimeSystem::ground();
  const auto crank = sys.addBody("crank", EulerAxes::parse("Cardan123"));
  const auto coupler = sys.addBody("coupler", EulerAxes::parse("Cardan123"));
  const auto rocker = sys.addBody("rocker", EulerAxes::parse("123"));
  const Vec3 o = Vec3::Zero();
  sys.add(shapes::Revolute(o, o, axisZ, axisZ), ground, crank, "crank pin");
  sys.add(shapes::Spherical(Vec3(g.a, 0, 0), o), crank, coupler, "coupler ball");
  sys.add(shapes::Universal(Vec3(g.b, 0, 0), Vec3(g.c, 0, 0), axisY, axisZ), coupler, rocker, "rocker cross");
  sys.add(shapes::Revolute(Vec3(g.d, 0, 0), o, axisZ, axisZ), ground, rocker, "rocker pin");
  REQUIRE_FALSE(sys.determined());
  const AnyTimeFunction theta = smoothStep(0.0, 0.3, 1.0, 1.9);  // a law chosen at run time
  sys.add(shapes::RotationDriver<AnyTimeFunction>(axisZ, perpendicular(axisZ), perpendicular(axisZ), theta), ground,
          crank, "crank drive");
  REQUIRE(sys.determined());
  CHECK(sys.counts() == "3 bodies (18 coordinates), 18 equations (17 of joints, 1 of drivers)");
  CHECK(sys.describeEquation(17) == "RotationDriver 'crank drive' (ground - crank), equation 1 of 1 (rotation angle)");
  CHECK(sys.describeCoordinate(17) == "rocker phi3");

  KinematicSolver<RuntimeSystem, TestType> solver(sys);
  const SimulationResult run = solver.simulate(fourBarGuess(g, 0.3), TimeGrid{0.0, 1.0, 0.01});
  REQUIRE(run);
  double err = 0.0, errRate = 0.0, errAcc = 0.0;
  for (const State& s : run.steps) {
    const TimeValue th = theta(s.t);
    const FourBarExact x = fourBarExact(g, th);
    err = std::max({err, std::abs(wrapAngle(s.q[5] - th.f)), std::abs(wrapAngle(s.q[11] - x.th3)),
                    std::abs(wrapAngle(s.q[17] - x.th4))});
    errRate = std::max({errRate, std::abs(s.qd[11] - x.w3), std::abs(s.qd[17] - x.w4)});
    errAcc = std::max({errAcc, std::abs(s.qdd[11] - x.a3), std::abs(s.qdd[17] - x.a4)});
  }
  CAPTURE(err, errRate, errAcc);
  CHECK(err < 1e-10);
  CHECK(errRate < 1e-9);
  CHECK(errAcc < 1e-8);
}

TEST_CASE("RuntimeSystem: bad construction is rejected by name", "[runtime]") {
  using Catch::Matchers::Contains;
  RuntimeSystem sys;
  const auto a = sys.addBody("arm");
  CHECK_THROWS_WITH(sys.addBody("arm"), Contains("already a body named 'arm'"));
  CHECK_THROWS_WITH(sys.addBody(""), Contains("needs a name"));
  CHECK_THROWS_WITH(sys.addBody("ground"), Contains("fixed frame"));
  CHECK_THROWS_WITH(sys.addBody("b", EulerAxes{0, 0, 1}), Contains("not an Euler sequence"));
  CHECK_THROWS_WITH(sys.body("boom"), Contains("no body named 'boom'") && Contains("'arm'"));
  CHECK(sys.body("ground").index == -1);
  CHECK(sys.body("arm").index == a.index);
  CHECK_THROWS_WITH(sys.add(shapes::Spherical(Vec3::Zero(), Vec3::Zero()), a, a, "pin"),
                    Contains("Spherical 'pin' joins arm to itself"));
  CHECK_THROWS_WITH(sys.add(shapes::Spherical(Vec3::Zero(), Vec3::Zero()), a, RuntimeSystem::BodyRef{3}),
                    Contains("body number 3 is not a body"));
  CHECK_THROWS_WITH(EulerAxes::parse("Euler312"), Contains("not an Euler sequence"));
  CHECK_THROWS_WITH(EulerAxes::parse("xyz"), Contains("Cardan123"));
  CHECK(EulerAxes::parse("Euler323") == (EulerAxes{2, 1, 2}));
  CHECK(EulerAxes::parse("Cardan321").name() == "Cardan321");
  CHECK(EulerAxes::of<Euler313>().name() == "Euler313");
  // not determined: the solver refuses it with the counts
  sys.add(shapes::Spherical(Vec3::Zero(), Vec3::Zero()), RuntimeSystem::ground(), a, "pin");
  CHECK_THROWS_AS(KinematicSolver<RuntimeSystem>(sys), ModelError);
  CHECK_THROWS_WITH(KinematicSolver<RuntimeSystem>(sys),
                    Contains("1 body (6 coordinates), 3 equations (3 of joints, 0 of drivers)") &&
                        Contains("3 more equation(s)"));
  // a hand-written constraint object must sit on bodies of its sequence
  const Body<0, Cardan123> b0;
  CHECK_THROWS_WITH(sys.addConstraint(Spherical(Ground{}, b0, Vec3::Zero(), Vec3::Zero()), RuntimeSystem::ground(), a),
                    Contains("written for Cardan123 angles") && Contains("Euler313"));
  // an evaluation failure names the constraint with its body names, and the time
  RuntimeSystem d;
  const auto p = d.addBody("piston");
  d.add(shapes::Distance<AnyTimeFunction>(Vec3::Zero(), Vec3::Zero(), AnyTimeFunction(constant(1.0))),
        RuntimeSystem::ground(), p, "cylinder");
  RuntimeSystem::Data data(d);
  CHECK_THROWS_WITH(d.evaluate(Eigen::VectorXd::Zero(6), 0.5, kEvalPhi | kEvalJacobian, data),
                    Contains("DistanceDriver 'cylinder' (ground - piston) at t = 0.5 s") && Contains("coincide"));
}
