// The analysis tools and the CPU batch on run-time systems, against the compile-time system of the
// same mechanism and closed forms: the redundancy tools on an all-revolute four-bar (four
// revolutes, 20 equations, leave the planar loop 1 degree of freedom where the spatial Gruebler
// count gives -2: 3 equations repeat), assembly, the monitor at the slider-crank's dead centre, and
// the batch over times and geometry variants.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <mbkin/analysis/assembly.hpp>
#include <mbkin/analysis/monitor.hpp>
#include <mbkin/analysis/redundancy.hpp>
#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/system/runtime_system.hpp>
#include <mbkin/time/any_function.hpp>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;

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
