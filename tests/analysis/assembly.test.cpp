// Assembly from a rough guess (damped, step-limited Newton) and detection of a mirror assembly with a
// joint axis flipped by 180 degrees, on the excavator (exact pose: the closed-form planar geometry).
#include <catch2/catch.hpp>
#include <mbkin/analysis.hpp>

#include <cmath>
#include <limits>
#include <string>

#include "../../examples/backhoe/backhoe_model.hpp"
#include "../support/mechanisms.hpp"

using namespace mbkin_test;
using Catch::Matchers::Contains;
namespace bh = mbkin::backhoe;

namespace {
const double kDeg = std::acos(-1.0) / 180.0;

auto makeStaticBackhoe(double l1, double l2, double l3) {
  return bh::makeBackhoe(linear(l1, 0.0), linear(l2, 0.0), linear(l3, 0.0));
}

// Every body turned 20 degrees in its plane (alternating sign) and moved 10 cm (direction varying by body).
Eigen::VectorXd roughGuess(const Eigen::VectorXd& exact, double angle = 20.0 * kDeg, double offset = 0.10) {
  Eigen::VectorXd q = exact;
  for (int b = 0; b < bh::kBodies; ++b) {
    const double dir = 0.7 * b;
    q.segment<3>(6 * b) += offset * Vec3(std::cos(dir), 0.0, std::sin(dir));
    q[6 * b + 5] += (b % 2 ? angle : -angle);
  }
  return q;
}

// The side link turned 180 degrees about its own x axis (the line of its two pins): Euler313 angles
// (0, 90 deg, theta) become (0, -90 deg, -theta); its body z (the pin direction) becomes global +y.
Eigen::VectorXd flipSideLink(Eigen::VectorXd q) {
  const int b = bh::sideLink.kId;
  q[6 * b + 4] = -q[6 * b + 4];
  q[6 * b + 5] = -q[6 * b + 5];
  return q;
}

std::vector<std::string> names() { return {bh::kBodyNames.begin(), bh::kBodyNames.end()}; }
}  // namespace

TEST_CASE("assembly: the excavator comes together from 20 degrees and 10 cm off on every body", "[analysis]") {
  const double l1 = 1.676, l2 = 1.581, l3 = 1.459;
  const auto sys = makeStaticBackhoe(l1, l2, l3);
  const Eigen::VectorXd exact = bh::initialGuess(l1, l2, l3);
  REQUIRE(residualAt(sys, exact, 0.0) < 1e-12);
  const Eigen::VectorXd guess = roughGuess(exact);
  REQUIRE((guess - exact).cwiseAbs().maxCoeff() >= 0.1 - 1e-12);

  Eigen::VectorXd q = guess;
  const AssemblyReport rep = assemble(sys, q, 0.0);
  INFO(rep.report.message);
  REQUIRE(rep);
  CHECK(rep.report.residual <= 1e-12);
  CHECK(residualAt(sys, q, 0.0) <= 1e-12);
  CHECK(relativeDifference(exact, q) < 1e-9);  // the branch of the guess: the closed-form pose
  CHECK(rep.limitedSteps > 0);                  // the limits were needed
  CHECK(rep.largestRotation == Approx(20.0 * kDeg).margin(1e-6));
  CHECK(rep.largestTranslation == Approx(0.10).margin(1e-6));
  CHECK(detectAxisFlips(sys, guess, q).empty());

  SECTION("the step limits hold on every iteration: a tighter limit needs more iterations") {
    AssemblyOptions tight;
    tight.maxRotationStep = 0.02;
    tight.maxTranslationStep = 0.01;
    Eigen::VectorXd q2 = guess;
    const AssemblyReport r2 = assemble(sys, q2, 0.0, tight);
    REQUIRE(r2);
    // 20 degrees at no more than 0.02 rad an iteration takes at least 18 iterations
    CHECK(r2.report.iterations >= static_cast<int>(std::ceil(20.0 * kDeg / 0.02)));
    CHECK(relativeDifference(exact, q2) < 1e-9);
  }
}

// Same pose up to whole turns of the Euler angles: positions and rotation matrices agree.
template <class Sys>
bool samePose(const Sys& sys, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  for (int k = 0; k < bh::kBodies; ++k)
    if ((a.segment<3>(6 * k) - b.segment<3>(6 * k)).norm() > 1e-8) return false;
  return detectAxisFlips(sys, a, b, 1e-8).empty();
}

TEST_CASE("assembly: from 40 degrees off, full Newton lands on another pose, the damped one does not", "[analysis]") {
  const double l1 = 1.676, l2 = 1.581, l3 = 1.459;
  const auto sys = makeStaticBackhoe(l1, l2, l3);
  const Eigen::VectorXd exact = bh::initialGuess(l1, l2, l3);
  const Eigen::VectorXd guess = roughGuess(exact, 40.0 * kDeg, 0.10);
  KinematicSolver<decltype(sys)> solver(sys);
  Eigen::VectorXd qn = guess;
  const SolveReport newton = solver.solvePosition(qn, 0.0);
  INFO("Newton: " << newton.message);
  CHECK_FALSE((newton && samePose(sys, exact, qn)));
  Eigen::VectorXd qa = guess;
  const AssemblyReport damped = assemble(sys, qa, 0.0);
  INFO(damped.report.message);
  REQUIRE(damped);
  CHECK(samePose(sys, exact, qa));
  CHECK(relativeDifference(exact, qa) < 1e-9);
}

TEST_CASE("assembly: from 60 degrees off the assembly is a mirror one, and the flip is reported", "[analysis]") {
  const auto sys = makeStaticBackhoe(1.676, 1.581, 1.459);
  const Eigen::VectorXd exact = bh::initialGuess(1.676, 1.581, 1.459);
  const Eigen::VectorXd guess = roughGuess(exact, 60.0 * kDeg, 0.10);
  Eigen::VectorXd q = guess;
  const AssemblyReport rep = assemble(sys, q, 0.0);
  INFO(rep.report.message);
  REQUIRE(rep);
  CHECK(residualAt(sys, q, 0.0) <= 1e-12);  // a valid assembly ...
  CHECK_FALSE(samePose(sys, exact, q));      // ... but not the intended one
  const std::vector<AxisFlip> flips = detectAxisFlips(sys, guess, q, 0.5 * kPi, names());
  REQUIRE_FALSE(flips.empty());              // the check against the guess names the flipped bodies
  for (const AxisFlip& f : flips) {
    CHECK(f.angle > 0.5 * kPi);
    CHECK_FALSE(f.reversed.empty());
    CHECK_THAT(f.message, Contains("flipped"));
  }
}

TEST_CASE("assembly: a mirror assembly with the side link flipped 180 degrees is detected", "[analysis]") {
  const double l1 = 1.62, l2 = 1.75, l3 = 1.30;
  const auto sys = makeStaticBackhoe(l1, l2, l3);
  const Eigen::VectorXd exact = bh::initialGuess(l1, l2, l3);
  const Eigen::VectorXd flipped = flipSideLink(exact);
  // the flipped pose satisfies every constraint: a revolute holds axes parallel, not equally directed
  REQUIRE(residualAt(sys, flipped, 0.0) < 1e-12);

  std::vector<AxisFlip> flips = detectAxisFlips(sys, exact, flipped, 0.5 * kPi, names());
  REQUIRE(flips.size() == 1);
  CHECK(flips[0].body == bh::sideLink.kId);
  CHECK(flips[0].angle == Approx(kPi).margin(1e-9));
  CHECK(flips[0].reversed == std::vector<int>{1, 2});
  CHECK(std::abs(flips[0].rotationAxis.x()) == Approx(1.0).margin(1e-9));  // about its own x axis
  CHECK_THAT(flips[0].message, Contains("body 10 'sidelink'"));
  CHECK_THAT(flips[0].message, Contains("180 deg"));

  // assembling from a guess near the mirror pose converges there; the check against the intended
  // orientation names the body
  Eigen::VectorXd q = roughGuess(flipped, 5.0 * kDeg, 0.02);
  const AssemblyReport rep = assemble(sys, q, 0.0);
  REQUIRE(rep);
  flips = detectAxisFlips(sys, exact, q);
  REQUIRE(flips.size() == 1);
  CHECK(flips[0].body == bh::sideLink.kId);
  CHECK(detectAxisFlips(sys, exact, exact).empty());
}

TEST_CASE("assembly: hostile input and impossible assemblies never report Success", "[analysis]") {
  const auto sys = makeStaticBackhoe(1.676, 1.581, 1.459);
  const Eigen::VectorXd exact = bh::initialGuess(1.676, 1.581, 1.459);
  SECTION("a NaN in the guess names the coordinate") {
    Eigen::VectorXd q = exact;
    q[6 * 2 + 4] = std::numeric_limits<double>::quiet_NaN();
    const AssemblyReport rep = assemble(sys, q, 0.0);
    CHECK(rep.report.status == Status::InvalidInput);
    CHECK_THAT(rep.report.message, Contains("body 2 phi2"));
  }
  SECTION("non-positive step limits") {
    Eigen::VectorXd q = exact;
    AssemblyOptions o;
    o.maxRotationStep = 0.0;
    CHECK(assemble(sys, q, 0.0, o).report.status == Status::InvalidInput);
  }
  SECTION("a boom cylinder too short for any assembly stalls as NoConvergence") {
    const auto boom = makeBoom(linear(0.1, 0.0));  // reachable 0.2 .. 0.8 m
    Eigen::VectorXd q = boomGuess(0.3);
    const AssemblyReport rep = assemble(boom, q, 0.0);
    INFO(rep.report.message);
    CHECK(rep.report.status == Status::NoConvergence);
    CHECK(rep.report.residual > 1e-6);
    CHECK_THAT(rep.report.message, Contains("cylinder"));
  }
}
