// Redundancy check (Gruebler count against the numerical rank of Phi_q, redundant equations named)
// and least-squares solves of consistent redundant systems, on the all-revolute excavator (78
// equations of rank 66: shared/reference/excavator.md) and an all-revolute planar four-bar.
#include <catch2/catch.hpp>
#include <mbkin/analysis.hpp>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <map>
#include <string>

#include "../../examples/backhoe/backhoe_model.hpp"
#include "../support/mechanisms.hpp"

using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {

// The excavator with every pin a revolute joint and each cylinder a translational joint: four planar
// loops closed by spatial joints, three redundant equations each. Constant cylinder lengths.
auto makeRevoluteBackhoe(double l1, double l2, double l3, double outOfPlane = 0.0) {
  using namespace mbkin::backhoe;
  using namespace mbkin::backhoe::geometry;
  using mbkin::backhoe::boom;  // not the namespace mbkin_test::boom
  const Vec3 o = Vec3::Zero();
  const Vec3 pin = pinAxis();
  const Vec3 jH = inBody({kHLinkLength, 0.0}), jS = inBody({kSideLinkLength, 0.0});
  return makeRedundantSystem(
      AllowRedundant{},
      Revolute(chassis, boom, inChassis(kC), o, pin, axisZ).named("boom foot pin"),                     // 0
      Revolute(boom, arm, inBody(kH), o, axisZ, axisZ).named("arm pin"),                                // 1
      Revolute(arm, bucket, inBody(kM), o, axisZ, axisZ).named("bucket pin"),                           // 2
      Revolute(chassis, boomBarrel, inChassis(kD), o, pin, axisZ).named("boom barrel pin"),             // 3
      Translational(boomBarrel, boomRod, o, o, axisX, axisX).named("boom slide"),                       // 4
      Revolute(boomRod, boom, o, inBody(kE), axisZ, axisZ).named("boom rod eye"),                       // 5 closes
      DistanceDriver(boomBarrel, boomRod, o, o, linear(l1, 0.0)).named("boom cylinder"),                   // 6
      Revolute(boom, armBarrel, inBody(kF), o, axisZ, axisZ).named("arm barrel pin"),                   // 7
      Translational(armBarrel, armRod, o, o, axisX, axisX).named("arm slide"),                          // 8
      Revolute(armRod, arm, o, inBody(kG), axisZ, axisZ).named("arm rod eye"),                          // 9 closes
      DistanceDriver(armBarrel, armRod, o, o, linear(l2, 0.0)).named("arm cylinder"),                      // 10
      Revolute(arm, bucketBarrel, inBody(kI), o, axisZ, axisZ).named("bucket barrel pin"),              // 11
      Translational(bucketBarrel, bucketRod, o, o, axisX, axisX).named("bucket slide"),                 // 12
      Revolute(bucketRod, hLink, o, jH, axisZ, axisZ).named("bucket rod eye"),                          // 13
      DistanceDriver(bucketBarrel, bucketRod, o, o, linear(l3, 0.0)).named("bucket cylinder"),             // 14
      Revolute(arm, hLink, inBody(kK) + Vec3(0, 0, outOfPlane), o, axisZ, axisZ).named("H-link pin"),   // 15 closes
      Revolute(hLink, sideLink, jH, jS, axisZ, axisZ).named("side link - H-link pin"),                  // 16
      Revolute(sideLink, bucket, o, inBody(kL), axisZ, axisZ).named("side link - bucket pin"));         // 17 closes
}

// The planar four-bar with four revolute joints (20 + 1 equations for 18 coordinates, rank 18).
template <class F>
auto makeRevoluteFourBar(const FourBarGeometry& g, F theta, double rockerOffset = 0.0) {
  using namespace four_bar;
  return makeRedundantSystem(
      AllowRedundant{}, Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
      Revolute(crank, coupler, {g.a, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("coupler pin"),
      Revolute(coupler, rocker, {g.b, 0, 0}, {g.c, 0, 0}, axisZ, axisZ).named("rocker coupler pin"),
      Revolute(ground, rocker, {g.d, 0, rockerOffset}, {0, 0, 0}, axisZ, axisZ).named("rocker pin"),
      RotationDriver(ground, crank, axisZ, std::move(theta)).named("crank drive"));
}

}  // namespace

TEST_CASE("redundancy: the all-revolute excavator has 78 equations of rank 66, 12 named", "[analysis]") {
  const double l1 = 1.676, l2 = 1.581, l3 = 1.459;
  const auto sys = makeRevoluteBackhoe(l1, l2, l3);
  using Sys = std::decay_t<decltype(sys)>;
  STATIC_REQUIRE(Sys::kEquations == 78);
  STATIC_REQUIRE(Sys::kCoordinates == 66);
  STATIC_REQUIRE(!Sys::kDetermined);
  const Eigen::VectorXd q = mbkin::backhoe::initialGuess(l1, l2, l3);
  REQUIRE(residualAt(sys, q, 0.0) < 1e-12);  // the closed-form planar pose satisfies the redundant set too

  const RedundancyReport rep = checkRedundancy(sys, q, 0.0);
  INFO(rep.message);
  CHECK(rep.coordinates == 66);
  CHECK(rep.jointEquations == 75);
  CHECK(rep.driverEquations == 3);
  CHECK(rep.grueblerDegreesOfFreedom == 66 - 75);  // the count says over-constrained by 9 ...
  CHECK(rep.jointRank == 63);                      // ... the geometry leaves 3 degrees of freedom
  CHECK(rep.degreesOfFreedom == 3);
  CHECK(rep.rank == 66);
  CHECK(rep.rank == jacobianRank(sys, q, 0.0));  // an independent rank (full-pivoting LU)
  REQUIRE(rep.redundantCount() == 12);
  // each loop is closed by a revolute whose three out-of-plane equations repeat the loop's other joints:
  // spherical along the pin (global y) and both dot-1 rows
  std::map<int, int> perJoint;
  for (const RedundantEquation& e : rep.redundant) {
    ++perJoint[e.constraint];
    CHECK(e.constraint == Sys::constraintOfRow(e.row));
    CHECK(e.description == sys.describeEquation(e.row));
    const bool outOfPlane = e.description.find("spherical y") != std::string::npos ||
                            e.description.find("dot-1") != std::string::npos;
    CHECK(outOfPlane);
    CHECK_FALSE(e.dependsOn.empty());
    for (int r : e.dependsOn) CHECK(r < e.row);
  }
  CHECK(perJoint == std::map<int, int>{{5, 3}, {9, 3}, {15, 3}, {17, 3}});
  CHECK_THAT(rep.message, Contains("Revolute 'boom rod eye' (body 4 - body 0), equation 2 of 5 (spherical y)"));
  CHECK_THAT(rep.message, Contains("Revolute 'side link - bucket pin'"));
  CHECK_THAT(rep.message, Contains("Gruebler count: 66 - 75 = -9"));
}

TEST_CASE("redundancy: the square excavator and four-bar have no redundant equation", "[analysis]") {
  const auto sys = mbkin::backhoe::makeBackhoe(linear(1.676, 0.0), linear(1.581, 0.0), linear(1.459, 0.0));
  const Eigen::VectorXd q = mbkin::backhoe::initialGuess(1.676, 1.581, 1.459);
  const RedundancyReport rep = checkRedundancy(sys, q, 0.0);
  INFO(rep.message);
  CHECK(rep.independent());
  CHECK(rep.rank == 66);
  CHECK(rep.grueblerDegreesOfFreedom == 3);
  CHECK(rep.degreesOfFreedom == 3);

  const FourBarGeometry g;
  const auto fb = makeFourBar(g, constant(0.7));
  KinematicSolver<decltype(fb)> solver(fb);
  Eigen::VectorXd x = fourBarGuess(g, 0.7);
  REQUIRE(solver.solvePosition(x, 0.0));
  const RedundancyReport r2 = checkRedundancy(fb, x, 0.0);
  CHECK(r2.independent());
  CHECK(r2.rank == 18);
}

TEST_CASE("redundancy: a degenerate distance constraint is named", "[analysis]") {
  using namespace mbkin_test::boom;
  // a fixed distance between coincident points: its row of Phi_q vanishes at the pose
  const auto sys = makeRedundantSystem(AllowRedundant{}, Revolute(ground, arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("pin"),
                                       Distance(ground, arm, {0.3, 0, 0}, {0.3, 0, 0}, 0.1).named("tie"));
  // the constraint refuses to be evaluated there, by name (a zero row of Phi_q would be anonymous)
  CHECK_THROWS_WITH(checkRedundancy(sys, boomGuess(0.0), 0.0), Contains("Distance 'tie'") && Contains("coincide"));
}

TEST_CASE("least squares: consistent redundant systems are solved, inconsistent ones are not", "[analysis]") {
  SECTION("the all-revolute excavator from a perturbed guess reaches the closed-form pose") {
    const double l1 = 1.62, l2 = 1.75, l3 = 1.30;
    const auto sys = makeRevoluteBackhoe(l1, l2, l3);
    const Eigen::VectorXd exact = mbkin::backhoe::initialGuess(l1, l2, l3);
    Eigen::VectorXd q = exact;
    for (int i = 0; i < q.size(); ++i) q[i] += (i % 2 ? 0.01 : -0.008) * (i % 6 < 3 ? 1.0 : 2.0);
    const SolveReport rep = solvePositionLeastSquares(sys, q, 0.0);
    INFO(rep.message);
    REQUIRE(rep);
    CHECK(rep.residual <= 1e-12);
    CHECK(residualAt(sys, q, 0.0) <= 1e-12);
    CHECK(relativeDifference(exact, q) < 1e-9);
    CHECK(rep.iterations <= 10);
  }
  SECTION("the all-revolute four-bar: position, velocity and acceleration against the closed form") {
    const FourBarGeometry g;
    const double th0 = 0.9, w = 2.0;
    const auto sys = makeRevoluteFourBar(g, linear(th0, w));
    Eigen::VectorXd q = fourBarGuess(g, th0), qd, qdd;
    REQUIRE(solvePositionLeastSquares(sys, q, 0.0));
    const FourBarExact x = fourBarExact(g, TimeValue{th0, w, 0.0});
    CHECK(wrapAngle(q[6 * 2 + 5] - x.th4) == Approx(0.0).margin(1e-10));
    CHECK(wrapAngle(q[6 * 1 + 5] - x.th3) == Approx(0.0).margin(1e-10));
    const SolveReport v = solveVelocityLeastSquares(sys, q, 0.0, qd);
    INFO(v.message);
    REQUIRE(v);
    CHECK(qd[6 * 2 + 5] == Approx(x.w4).epsilon(1e-9));
    CHECK(qd[6 * 1 + 5] == Approx(x.w3).epsilon(1e-9));
    const SolveReport a = solveAccelerationLeastSquares(sys, q, qd, 0.0, qdd);
    INFO(a.message);
    REQUIRE(a);
    CHECK(qdd[6 * 2 + 5] == Approx(x.a4).epsilon(1e-8));
    CHECK(qdd[6 * 1 + 5] == Approx(x.a3).epsilon(1e-8));
    // each solve reports the reciprocal condition of the rank-18 part it inverted (1-norm); the
    // 2-norm's sigma_18 / sigma_1 from an SVD bounds it within a factor of n = 18 either way
    typename std::decay_t<decltype(sys)>::Data data;
    sys.evaluate(q, 0.0, kEvalJacobian, data);
    const Eigen::MatrixXd J = data.J;
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
    const double rc2 = svd.singularValues()[17] / svd.singularValues()[0];
    REQUIRE(svd.singularValues().size() == 18);  // 21 rows of rank 18: full column rank
    REQUIRE(rc2 > 1e-9);
    for (const SolveReport* r : {&v, &a}) {
      CHECK(r->reciprocalCondition > rc2 / 18);
      CHECK(r->reciprocalCondition < rc2 * 18);
    }
    CHECK(v.reciprocalCondition == a.reciprocalCondition);  // the same Phi_q
    Eigen::VectorXd again = q;
    const SolveReport p = solvePositionLeastSquares(sys, again, 0.0);
    REQUIRE(p);
    CHECK(p.reciprocalCondition == Approx(v.reciprocalCondition).epsilon(1e-6));
    const RedundancyReport r = checkRedundancy(sys, q, 0.0);
    CHECK(r.redundantCount() == 3);
    for (const RedundantEquation& e : r.redundant) CHECK_THAT(e.description, Contains("rocker pin"));
  }
  SECTION("a rocker pin 1 cm out of the plane: the loop cannot close, and no Success is claimed") {
    const FourBarGeometry g;
    const auto sys = makeRevoluteFourBar(g, constant(0.9), 0.01);
    Eigen::VectorXd q = fourBarGuess(g, 0.9);
    const SolveReport rep = solvePositionLeastSquares(sys, q, 0.0);
    INFO(rep.message);
    CHECK(rep.status == Status::NoConvergence);
    CHECK(rep.residual > 1e-6);
    CHECK_THAT(rep.message, Contains("inconsistent"));
    // the message names the worst equation: the one of largest |Phi| at the pose it stopped at
    typename std::decay_t<decltype(sys)>::Data data;
    sys.evaluate(q, 0.0, kEvalPhi, data);
    int worst = -1;
    data.phi.cwiseAbs().maxCoeff(&worst);
    CHECK(rep.worstEquation == worst);
    CHECK_THAT(rep.message, Contains(sys.describeEquation(worst)));
  }
  SECTION("a rocker driven at rates the crank does not give: nu, then gamma, outside the range of Phi_q") {
    // the revolute four-bar with its rocker driven too (22 equations of rank 18): at t = 0 the rocker
    // driver holds the closed-form angle, so the position is consistent; its rate (then its second
    // rate) differs from the closed form's, so the velocity (then the acceleration) equations are not
    const FourBarGeometry g;
    const double th0 = 0.9, w = 2.0;
    const FourBarExact x = fourBarExact(g, TimeValue{th0, w, 0.0});
    REQUIRE(std::abs(x.a4) > 1e-3);  // a constant crank rate still accelerates the rocker
    const auto make = [&](double rockerRate) {
      using namespace four_bar;
      return makeRedundantSystem(
          AllowRedundant{}, Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
          Revolute(crank, coupler, {g.a, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("coupler pin"),
          Revolute(coupler, rocker, {g.b, 0, 0}, {g.c, 0, 0}, axisZ, axisZ).named("rocker coupler pin"),
          Revolute(ground, rocker, {g.d, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("rocker pin"),
          RotationDriver(ground, crank, axisZ, linear(th0, w)).named("crank drive"),
          RotationDriver(ground, rocker, axisZ, linear(x.th4, rockerRate)).named("rocker drive"));
    };
    {
      const auto sys = make(0.0);  // the rocker held still: no velocity satisfies both drivers
      Eigen::VectorXd q = fourBarGuess(g, th0), qd;
      REQUIRE(solvePositionLeastSquares(sys, q, 0.0));
      const SolveReport v = solveVelocityLeastSquares(sys, q, 0.0, qd);
      INFO(v.message);
      CHECK(v.status == Status::NoConvergence);
      CHECK(v.residual > 1e-3 * std::abs(x.w4));
      CHECK_THAT(v.message, Contains("nu is not in the range of Phi_q") && Contains("inconsistent"));
    }
    {
      const auto sys = make(x.w4);  // the closed-form rate: velocities consistent, accelerations not
      Eigen::VectorXd q = fourBarGuess(g, th0), qd, qdd;
      REQUIRE(solvePositionLeastSquares(sys, q, 0.0));
      const SolveReport v = solveVelocityLeastSquares(sys, q, 0.0, qd);
      INFO(v.message);
      REQUIRE(v);
      CHECK(qd[6 * 2 + 5] == Approx(x.w4).epsilon(1e-9));
      const SolveReport a = solveAccelerationLeastSquares(sys, q, qd, 0.0, qdd);
      INFO(a.message);
      CHECK(a.status == Status::NoConvergence);
      CHECK(a.residual > 1e-3 * std::abs(x.a4));
      CHECK_THAT(a.message, Contains("gamma is not in the range of Phi_q"));
    }
  }
  SECTION("an excavator H-link pin 2 cm out of the plane stalls as well") {
    const auto sys = makeRevoluteBackhoe(1.676, 1.581, 1.459, 0.02);
    Eigen::VectorXd q = mbkin::backhoe::initialGuess(1.676, 1.581, 1.459);
    const SolveReport rep = solvePositionLeastSquares(sys, q, 0.0);
    CHECK(rep.status == Status::NoConvergence);
    CHECK(rep.residual > 1e-6);
  }
  SECTION("non-finite input is refused") {
    const FourBarGeometry g;
    const auto sys = makeRevoluteFourBar(g, constant(0.9));
    Eigen::VectorXd q = fourBarGuess(g, 0.9);
    q[4] = std::numeric_limits<double>::quiet_NaN();
    CHECK(solvePositionLeastSquares(sys, q, 0.0).status == Status::InvalidInput);
  }
}
