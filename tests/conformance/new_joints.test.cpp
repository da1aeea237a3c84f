// The joints added through docs/extending.md: Planar, Gear and RackPinion. Each passes the
// conformance suite (finite differences of its own Phi, masks, the System kernel and, with
// mbkin::opencl, the device form on PoCL) and solves a mechanism against its closed form.

#include <catch2/catch.hpp>
#include <cmath>
#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/constraints/joints.hpp>
#include <mbkin/drivers/drivers.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>

#include "../support/conformance.hpp"

using namespace mbkin;
using namespace mbkin::fdtest;

TEMPLATE_TEST_CASE("Planar: conformance", "[conformance][joints]", Euler313, Cardan123) {
  Random rnd(701u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    checkConformance(rnd, [&](Random& r) { return Planar(bi, bj, r.vector(), r.vector(), r.axis(), r.axis()); });
  });
  STATIC_REQUIRE(Planar<Ground, Body<0>>::columnMaskI(0) == kAngleColumns);
  STATIC_REQUIRE(Planar<Ground, Body<0>>::columnMaskJ(1) == kAngleColumns);
  STATIC_REQUIRE(Planar<Ground, Body<0>>::columnMaskJ(2) == kAllColumns);
}

TEMPLATE_TEST_CASE("Gear and RackPinion: conformance", "[conformance][joints]", Euler313, Cardan123) {
  Random rnd(702u);
  const Body<0, TestType> a;
  const Body<1, TestType> b;
  checkConformance(rnd, [&](Random& r) { return Gear(a, b, r.uniform(-3.0, -0.2), r.uniform(-1.0, 1.0)); });
  checkConformance(rnd, [&](Random& r) { return Gear(b, a, r.uniform(0.2, 3.0), r.uniform(-1.0, 1.0)); });
  checkConformance(rnd, [&](Random& r) { return RackPinion(a, b, r.uniform(-0.2, 0.2), r.axis(), r.uniform(-1.0, 1.0)); });
  // exact masks: phi3 of each gear; the rack's three positions and the pinion's phi3
  STATIC_REQUIRE(Gear<Body<0>, Body<1>>::columnMaskI(0) == (1u << 5));
  STATIC_REQUIRE(Gear<Body<0>, Body<1>>::columnMaskJ(0) == (1u << 5));
  STATIC_REQUIRE(RackPinion<Body<0>, Body<1>>::columnMaskI(0) == (1u << 5));
  STATIC_REQUIRE(RackPinion<Body<0>, Body<1>>::columnMaskJ(0) == 0x7u);
}

TEST_CASE("New joints: bad data is rejected by name", "[conformance][joints]") {
  const Body<0> a;
  const Body<1> b;
  using Catch::Matchers::Contains;
  CHECK_THROWS_WITH(Planar(a, b, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), axisZ), Contains("normal h_i"));
  CHECK_THROWS_AS(Planar(a, b, Vec3(NAN, 0, 0), Vec3::Zero(), axisZ, axisZ), ModelError);
  CHECK_THROWS_WITH(Gear(a, b, 0.0), Contains("ratio"));
  CHECK_THROWS_WITH(Gear(a, b, INFINITY), Contains("ratio"));
  CHECK_THROWS_WITH(Gear(a, b, 2.0, NAN), Contains("phase"));
  CHECK_THROWS_WITH(RackPinion(a, b, 0.05, Vec3::Zero()), Contains("direction u"));
  CHECK_THROWS_AS(RackPinion(a, b, 0.0, axisX), ModelError);
}

namespace {

/// The rotation about unit axis n by angle t (Rodrigues).
Mat3 rotationAbout(const Vec3& n, double t) { return Eigen::AngleAxisd(t, n).toRotationMatrix(); }

}  // namespace

TEMPLATE_TEST_CASE("Planar: a block driven over a tilted plane follows the closed form", "[conformance][joints]",
                   EigenPolicy, SparseLUPolicy) {
  constexpr Ground ground;
  constexpr Body<0, Cardan123> block;
  const Vec3 n = Vec3(0.2, -0.3, 1.0).normalized();  // the plane's normal, in ground
  const Vec3 p0(0.1, 0.2, 0.3);                       // a point of the plane
  // in-plane motion: x(t), y(t) prescribed, z from the plane; turning theta(t) about the normal
  const auto x = harmonic(0.4, 2.0, 0.3, 0.05);
  const auto y = smoothStep(0.0, 0.2, 1.0, -0.3);
  const auto theta = linear(0.2, 1.5);
  auto sys = makeSystem(Planar(ground, block, p0, Vec3::Zero(), n, axisZ).named("slide"),
                        CoordinateDriver(block, Coordinate::x, x), CoordinateDriver(block, Coordinate::y, y),
                        RotationDriver(ground, block, n, axisZ, theta));
  Eigen::VectorXd guess = Eigen::VectorXd::Zero(6);
  setCoordinates(block, guess, {0.1, 0.2, 0.3}, {0.2, -0.1, 0.2});
  KinematicSolver<decltype(sys), TestType> solver(sys);
  const SimulationResult run = solver.simulate(guess, TimeGrid{0.0, 1.0, 0.01});
  REQUIRE(run);
  const Vec3 f = perpendicular(n), g = n.cross(f);
  // the body's reference f_j = perpendicular(e_z) must be turned by theta from f about n
  const Vec3 fj = perpendicular(axisZ);
  for (const State& s : run.steps) {
    INFO("t = " << s.t);
    const BodyKinematics k = s.body(block);
    const TimeValue X = x(s.t), Y = y(s.t), T = theta(s.t);
    // z on the plane n.(r - p0) = 0, and its rates
    const double z = p0.z() - (n.x() * (X.f - p0.x()) + n.y() * (Y.f - p0.y())) / n.z();
    const double zd = -(n.x() * X.df + n.y() * Y.df) / n.z();
    const double zdd = -(n.x() * X.ddf + n.y() * Y.ddf) / n.z();
    CHECK((k.r - Vec3(X.f, Y.f, z)).norm() < 1e-10);
    CHECK((k.rd - Vec3(X.df, Y.df, zd)).norm() < 1e-10);
    CHECK((k.rdd - Vec3(X.ddf, Y.ddf, zdd)).norm() < 1e-9);
    CHECK((k.A * axisZ - n).norm() < 1e-10);                                         // normals parallel
    CHECK((k.A * fj - (std::cos(T.f) * f + std::sin(T.f) * g)).norm() < 1e-10);    // turned by theta
    CHECK((k.omega - T.df * n).norm() < 1e-10);
    CHECK((k.alpha - T.ddf * n).norm() < 1e-9);
  }
}

TEMPLATE_TEST_CASE("Gear: two gears through three turns keep their ratio", "[conformance][joints]", EigenPolicy,
                   SparseLUPolicy) {
  constexpr Ground ground;
  constexpr Body<0, Cardan123> gear1;  // shafts along global z = each body's z, the third Cardan123 axis
  constexpr Body<1, Cardan123> gear2;
  const double rho = -0.6;  // external mesh, R1 / R2 = 0.6
  const double kTurns = 3.0 * 2.0 * std::acos(-1.0);
  const auto theta = smoothStep(0.0, 0.0, 2.0, kTurns);  // accelerates, then brakes
  auto sys = makeSystem(Revolute(ground, gear1, Vec3::Zero(), Vec3::Zero(), axisZ, axisZ),
                        Revolute(ground, gear2, Vec3(0.16, 0, 0), Vec3::Zero(), axisZ, axisZ),
                        RotationDriver(ground, gear1, axisZ, theta), Gear(gear1, gear2, rho).named("mesh"));
  Eigen::VectorXd guess = Eigen::VectorXd::Zero(12);
  setCoordinates(gear2, guess, {0.16, 0, 0}, {0, 0, 0});
  KinematicSolver<decltype(sys), TestType> solver(sys);
  const SimulationResult run = solver.simulate(guess, TimeGrid{0.0, 2.0, 1e-3});
  REQUIRE(run);
  double worst = 0.0;
  for (const State& s : run.steps) {
    INFO("t = " << s.t);
    const TimeValue T = theta(s.t);
    const BodyKinematics k2 = s.body(gear2);
    // the oracle is the rotation matrix, independent of how the angle is stored
    worst = std::max(worst, (k2.A - rotationAbout(axisZ, rho * T.f)).norm());
    CHECK((k2.A - rotationAbout(axisZ, rho * T.f)).norm() < 1e-10);
    CHECK((k2.omega - rho * T.df * axisZ).norm() < 1e-9);
    CHECK((k2.alpha - rho * T.ddf * axisZ).norm() < 1e-8);
  }
  CAPTURE(worst);
  CHECK(run.steps.back().body(gear1).angles.z() == Approx(kTurns).epsilon(1e-12));  // three full turns, unwrapped
}

TEMPLATE_TEST_CASE("RackPinion: the rack travels ratio times the pinion's angle", "[conformance][joints]",
                   EigenPolicy, SparseLUPolicy) {
  constexpr Ground ground;
  constexpr Body<0, Cardan123> pinion;
  constexpr Body<1, Cardan123> rack;
  const double rho = -0.04;  // pitch radius 40 mm, the rack below the pinion moving against x
  const auto theta = harmonic(4.0, 3.0);  // +-4 rad: more than a half turn each way
  auto sys = makeSystem(Revolute(ground, pinion, Vec3::Zero(), Vec3::Zero(), axisZ, axisZ),
                        Translational(ground, rack, Vec3(0, -0.04, 0), Vec3::Zero(), axisX, axisX),
                        RotationDriver(ground, pinion, axisZ, theta), RackPinion(pinion, rack, rho, axisX));
  Eigen::VectorXd guess = Eigen::VectorXd::Zero(12);
  setCoordinates(rack, guess, {0, -0.04, 0}, {0, 0, 0});
  KinematicSolver<decltype(sys), TestType> solver(sys);
  const SimulationResult run = solver.simulate(guess, TimeGrid{0.0, 2.0, 1e-3});
  REQUIRE(run);
  for (const State& s : run.steps) {
    INFO("t = " << s.t);
    const TimeValue T = theta(s.t);
    const BodyKinematics k = s.body(rack);
    CHECK((k.r - Vec3(rho * T.f, -0.04, 0)).norm() < 1e-10);
    CHECK((k.rd - Vec3(rho * T.df, 0, 0)).norm() < 1e-10);
    CHECK((k.rdd - Vec3(rho * T.ddf, 0, 0)).norm() < 1e-9);
    CHECK((k.A - Mat3::Identity()).norm() < 1e-10);
  }
}
