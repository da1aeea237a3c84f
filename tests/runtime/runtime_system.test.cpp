// RuntimeSystem against independent oracles: the compile-time System of the same mechanism (the
// backhoe's digging cycle, step by step, with both CPU policies; every label and name), the four-bar
// built from shapes at run time against its closed form (Freudenstein) with every CPU policy, the
// redundancy tools on an all-revolute four-bar against the compile-time report and the known count
// (four revolutes, 20 equations, leave the planar loop 1 degree of freedom where the spatial
// Gruebler count gives -2: 3 equations repeat), and bad construction rejected by name.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include <mbkin/analysis/assembly.hpp>
#include <mbkin/analysis/monitor.hpp>
#include <mbkin/analysis/redundancy.hpp>
#include <mbkin/batch/batch_solver.hpp>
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

TEST_CASE("RuntimeSystem: the redundancy tools name the repeated equations of an all-revolute four-bar",
          "[runtime]") {
  using namespace four_bar;
  const FourBarGeometry g;
  const auto fixed = makeRedundantSystem(
      AllowRedundant{}, Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
      Revolute(crank, coupler, {g.a, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("coupler pin"),
      Revolute(coupler, rocker, {g.b, 0, 0}, {g.c, 0, 0}, axisZ, axisZ).named("rocker coupler pin"),
      Revolute(ground, rocker, {g.d, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("rocker pin"),
      RotationDriver(ground, crank, axisZ, linear(0.3, 0.0)).named("crank drive"));
  const RuntimeSystem rt = toRuntimeSystem(fixed);
  REQUIRE(rt.equations() == 21);
  REQUIRE_FALSE(rt.determined());
  const double t = 0.0;
  const Eigen::VectorXd exact = fourBarGuess(g, 0.3, 0.0, 0.0);  // the closed-form pose
  const RedundancyReport a = checkRedundancy(fixed, exact, t);
  const RedundancyReport b = checkRedundancy(rt, exact, t);
  CAPTURE(b.message);
  CHECK(b.rank == 18);  // 21 equations (20 of joints, 1 driver), 3 of them repeated
  CHECK(b.rank == a.rank);
  CHECK(b.jointRank == a.jointRank);
  CHECK(b.degreesOfFreedom == 1);
  CHECK(b.grueblerDegreesOfFreedom == a.grueblerDegreesOfFreedom);
  CHECK(b.message == a.message);
  REQUIRE(b.redundant.size() == a.redundant.size());
  for (std::size_t k = 0; k < a.redundant.size(); ++k) {
    CHECK(b.redundant[k].row == a.redundant[k].row);
    CHECK(b.redundant[k].constraint == a.redundant[k].constraint);
  }
  // and the least-squares position analysis of the consistent redundant set lands on the closed form
  Eigen::VectorXd q = fourBarGuess(g, 0.3);
  const SolveReport rep = solvePositionLeastSquares(rt, q, t);
  REQUIRE(rep);
  const FourBarExact x = fourBarExact(g, TimeValue{0.3, 0.0, 0.0});
  CHECK(std::abs(wrapAngle(q[11] - x.th3)) < 1e-10);
  CHECK(std::abs(wrapAngle(q[17] - x.th4)) < 1e-10);
}

TEST_CASE("RuntimeSystem: assembly from a rough guess lands where the compile-time system's does", "[runtime]") {
  const FourBarGeometry g;
  const auto fixed = makeFourBar(g, linear(0.3, 0.0));
  const RuntimeSystem rt = toRuntimeSystem(fixed);
  Eigen::VectorXd qa = fourBarGuess(g, 0.3, 0.25, 0.02), qb = qa;  // about 14 degrees and 2 cm off
  const AssemblyReport a = assemble(fixed, qa, 0.0);
  const AssemblyReport b = assemble(rt, qb, 0.0);
  REQUIRE(a.report);
  REQUIRE(b.report);
  CHECK(qa == qb);  // the same doubles, step by step
  CHECK(b.largestRotation == a.largestRotation);
  CHECK(b.largestTranslation == a.largestTranslation);
  const FourBarExact x = fourBarExact(g, TimeValue{0.3, 0.0, 0.0});
  CHECK(std::abs(wrapAngle(qb[11] - x.th3)) < 1e-10);
  CHECK(std::abs(wrapAngle(qb[17] - x.th4)) < 1e-10);
  CHECK(detectAxisFlips(rt, fourBarGuess(g, 0.3, 0.0, 0.0), qb).empty());
}

TEST_CASE("RuntimeSystem: the monitor finds the slider-crank's dead centre and a 3-1-3 body's singularity",
          "[runtime]") {
  const SliderCrankGeometry g;  // r = 0.05, l = 0.2: dead centre at x = l + r = 0.25, reached at t = 0.5 s
  const auto fixed = makeSliderDrivenSliderCrank(g, linear(0.2, 0.1));
  const RuntimeSystem rt = toRuntimeSystem(fixed);
  const double th0 = std::acos((0.2 * 0.2 + g.r * g.r - g.l * g.l) / (2 * 0.2 * g.r));
  const TimeGrid grid{0.0, 1.0, 0.01};
  MonitorOptions mo;
  mo.bodyNames = {"crank", "rod", "slider"};
  KinematicSolver<decltype(fixed), SparseLUPolicy> a(fixed);
  KinematicSolver<RuntimeSystem, SparseLUPolicy> b(rt);
  const MonitoredRun ra = simulateMonitored(a, sliderCrankGuess(g, th0), grid, mo);
  const MonitoredRun rb = simulateMonitored(b, sliderCrankGuess(g, th0), grid, mo);
  INFO(rb.report.message);
  REQUIRE(rb.report.status == Status::LockUp);
  CHECK(rb.lockUp.t >= 0.45);
  CHECK(rb.lockUp.t <= 0.52);
  CHECK(rb.lockUp.t == ra.lockUp.t);
  CHECK(rb.report.message == ra.report.message);
  CHECK(rb.lockUp.bodies == ra.lockUp.bodies);
  CHECK(rb.lockUp.joints == ra.lockUp.joints);

  // a 3-1-3 body whose middle angle is 0.01 rad from 0: |det G| = |sin phi2|
  RuntimeSystem w;
  w.addBody("wheel", EulerAxes::parse("Euler313"));
  w.addBody("arm", EulerAxes::parse("Cardan123"));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(12);
  q[4] = 0.01;
  q[10] = 0.3;
  const EulerSingularity e = nearestEulerSingularity(w, q, {"wheel", "arm"});
  CHECK(e.body == 0);
  CHECK(std::abs(e.measure - std::sin(0.01)) < 1e-15);
  CHECK_THAT(e.message, Catch::Matchers::Contains("3-1-3"));
}

TEST_CASE("RuntimeSystem: the CPU batch solves poses and geometry variants as each solved alone", "[runtime]") {
  const FourBarGeometry g;
  const auto build = [&](double a, double b) {  // a four-bar of crank a and coupler b, driven to theta(t)
    RuntimeSystem sys;
    const auto crank = sys.addBody("crank", EulerAxes::parse("Cardan123"));
    const auto coupler = sys.addBody("coupler", EulerAxes::parse("Cardan123"));
    const auto rocker = sys.addBody("rocker", EulerAxes::parse("Cardan123"));
    const auto ground = RuntimeSystem::ground();
    const Vec3 o = Vec3::Zero();
    sys.add(shapes::Revolute(o, o, axisZ, axisZ), ground, crank, "crank pin");
    sys.add(shapes::Spherical(Vec3(a, 0, 0), o), crank, coupler, "coupler ball");
    sys.add(shapes::Universal(Vec3(b, 0, 0), Vec3(g.c, 0, 0), axisY, axisZ), coupler, rocker, "rocker cross");
    sys.add(shapes::Revolute(Vec3(g.d, 0, 0), o, axisZ, axisZ), ground, rocker, "rocker pin");
    sys.add(shapes::RotationDriver<AnyTimeFunction>(axisZ, perpendicular(axisZ), perpendicular(axisZ),
                                                     AnyTimeFunction(linear(0.2, 1.0))),
            ground, crank, "crank drive");
    return sys;
  };
  const RuntimeSystem base = build(g.a, g.b);
  constexpr int N = 64;
  BatchInputs in;
  in.times = Eigen::VectorXd::LinSpaced(N, 0.0, 1.0);
  in.guess = fourBarGuess(g, 0.5);
  BatchOptions opt;
  opt.threads = 2;
  opt.guess = BatchGuess::Chain;
  BatchSolver<RuntimeSystem> batch(base, opt);
  CHECK(batch.size() == 18);
  const BatchResult r = batch.solve(in);
  REQUIRE(r.error.empty());
  REQUIRE(r.succeeded() == N);
  for (int k = 0; k < N; ++k) {
    const FourBarExact x = fourBarExact(g, TimeValue{0.2 + in.times[k], 1.0, 0.0});
    CHECK(std::abs(wrapAngle(r.q(17, k) - x.th4)) < 1e-10);
    CHECK(std::abs(r.qd(17, k) - x.w4) < 1e-9);
  }

  // geometry variants: crank and coupler lengths perturbed, each pose against its variant alone
  std::vector<RuntimeSystem> variants;
  for (int k = 0; k < N; ++k) variants.push_back(build(g.a * (1.0 + 0.002 * std::sin(k)), g.b * (1.0 + 0.002 * std::cos(k))));
  BatchInputs vin = in;
  vin.times = Eigen::VectorXd::Constant(N, 0.3);
  BatchOptions vopt;
  vopt.threads = 2;
  const BatchResult v = BatchSolver<RuntimeSystem>(base, vopt).solve(vin, variants);
  REQUIRE(v.error.empty());
  REQUIRE(v.succeeded() == N);
  for (int k = 0; k < N; k += 7) {
    KinematicSolver<RuntimeSystem, SparseLUPolicy> alone(variants[static_cast<std::size_t>(k)]);
    State s;
    s.q = vin.guess;
    REQUIRE(alone.solve(s, 0.3));
    CHECK((s.q - v.q.col(k)).lpNorm<Eigen::Infinity>() < 1e-12);
  }
  // a "variant" with another structure is refused pose by pose, by name
  std::vector<RuntimeSystem> odd = variants;
  odd[5] = toRuntimeSystem(makeFourBar(g, linear(0.3, 0.0)));  // its driver a RotationDriver<Linear>: another shape
  const BatchResult o = BatchSolver<RuntimeSystem>(base, vopt).solve(vin, odd);
  CHECK(o.succeeded() == N - 1);
  CHECK(o.status[5] == Status::InvalidInput);
  CHECK_THAT(o.messages[5], Catch::Matchers::Contains("other bodies or constraints"));
}
