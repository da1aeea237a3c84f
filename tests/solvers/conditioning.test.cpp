// Trustworthy success (issue 17): a velocity or acceleration solve at an ill-conditioned Phi_q checks how
// much its results depend on where the position solve stopped, and reports Status::IllConditioned
// instead of Success when they are not determined to SolverOptions::resultTolerance. The oracles are
// closed forms: the arm of a distance driven towards 0, the four-bar near its toggle and the
// slider-crank near its dead centre, sampled at random distances from the singular pose.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "../../examples/backhoe/backhoe_model.hpp"
#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {

constexpr Ground ground;
constexpr Body<0, Cardan123> arm;

// An arm on a pin at the origin, its point (1, 0, 0) pulled by a distance driver from the ground point
// (1, 0, 0): |d| = 2 sin(th / 2) = l(t) = l0 + t. So th = 2 asin(l / 2), th' = 1 / sqrt(1 - l^2 / 4),
// th'' = (l / 4) / (1 - l^2 / 4)^(3/2), which tends to 0 with l; at l = 0 the two points meet and
// Phi_q's distance row, 2 d^T d_q, vanishes.
auto makeArm(double l0) {
  return makeSystem(Revolute(ground, arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("pin"),
                    DistanceDriver(ground, arm, {1, 0, 0}, {1, 0, 0}, linear(l0, 1.0)).named("cylinder"));
}

// The largest error of (qd, qdd) against the exact (vd, vdd) of the coordinates \p idx, relative to
// the scales of SolverOptions::resultTolerance: |qd|_inf, and max(|qdd|_inf, |qd|_inf^2).
template <class Idx>
double relativeError(const State& s, const Idx& idx, const std::vector<double>& vd, const std::vector<double>& vdd) {
  const double v = s.qd.lpNorm<Eigen::Infinity>();
  const double av = std::max(s.qdd.lpNorm<Eigen::Infinity>(), v * v);
  double e = 0.0;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    e = std::max(e, std::abs(s.qd[idx[k]] - vd[k]) / v);
    e = std::max(e, std::abs(s.qdd[idx[k]] - vdd[k]) / av);
  }
  return e;
}

// A Success is wrong when its rates are off by more than this many times resultTolerance (the check
// is an estimate; a factor of 100 separates it from the errors it exists to catch, which are of
// order 1).
constexpr double kWrongFactor = 100.0;

}  // namespace

TEMPLATE_TEST_CASE("a distance driven towards 0 is IllConditioned, never a wrong Success", "[solvers][conditioning]",
                   MBKIN_TEST_POLICIES) {
  const SolverOptions opt;
  const std::vector<int> idx{5};
  for (double l0 : {0.5, 0.1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 0.0}) {
    const auto sys = makeArm(l0);
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
    State s;
    s.q = Eigen::VectorXd::Zero(6);
    s.q[5] = 2 * std::asin(l0 / 2) + 1e-3;
    const SolveReport rep = solver.solve(s, 0.0);
    const double c = 1 - l0 * l0 / 4;
    const double err = relativeError(s, idx, {1 / std::sqrt(c)}, {(l0 / 4) / std::pow(c, 1.5)});
    INFO("policy " << TestType::kName << ", l0 = " << l0 << ": " << toString(rep.status) << ", rcond "
                   << rep.reciprocalCondition << ", sensitivity " << rep.sensitivity << ", error " << err << ": "
                   << rep.message);
    CHECK(rep.reciprocalCondition > 0);
    if (l0 >= 1e-2) {
      // far enough from 0: trusted, and right
      CHECK(rep.status == Status::Success);
      CHECK(err < opt.resultTolerance);
    } else {
      // the accelerations are off by 9e-5 of their scale at l0 = 1e-3 and by orders of magnitude below: not Success
      CHECK(err > 10 * opt.resultTolerance);
      CHECK(rep.status == Status::IllConditioned);
      CHECK(rep.sensitivity > opt.resultTolerance);
      CHECK_THAT(rep.message, Contains("ill-conditioned") && Contains("DistanceDriver 'cylinder'"));
      CHECK_THAT(rep.message, Contains("analysis failed at t = 0 s"));
      // the words docs/robustness.md quotes
      CHECK_THAT(rep.message, Contains("Phi_q is ill-conditioned (reciprocal condition estimate ") &&
                                  Contains("): moving the position within its tolerance (a residual of 1e-12) changes the ") &&
                                  Contains("of their size (resultTolerance 1e-06), so they are not trusted; nearest to "
                                           "singular: DistanceDriver 'cylinder' (ground - body 0)") &&
                                  Contains("(a toggle or dead centre, a driven distance near 0, or joints that leave a "
                                           "direction free)"));
      // the solved position is still handed back (it meets its tolerance)
      CHECK(std::abs(s.q[5] - 2 * std::asin(l0 / 2)) < 1e-5);
    }
    // with the check off, the same solve claims success: what the check is for
    SolverOptions off;
    off.conditionCheck = 0.0;
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> unchecked(sys, off);
    State u;
    u.q = Eigen::VectorXd::Zero(6);
    u.q[5] = 2 * std::asin(l0 / 2) + 1e-3;
    CHECK(unchecked.solve(u, 0.0).status == Status::Success);
    CHECK(unchecked.solve(u, 0.0).sensitivity == -1.0);
  }
  // the standalone velocity solve checks too
  const auto sys = makeArm(1e-5);
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), qd;
  q[5] = 1e-5 + 1e-3;
  REQUIRE(solver.solvePosition(q, 0.0));
  const SolveReport v = solver.solveVelocity(q, 0.0, qd);
  CHECK(v.status == Status::IllConditioned);
  CHECK(v.analysis == Analysis::Velocity);
  CHECK_THAT(v.message, Contains("velocity analysis failed") && Contains("changes the velocities"));
  CHECK(v.reciprocalCondition > 0);
}

TEMPLATE_TEST_CASE("every rate solve reports the condition estimate of the factors it used", "[solvers][conditioning]",
                   MBKIN_TEST_POLICIES) {
  const auto sys = makeArm(0.5);
  KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), qd, qdd;
  q[5] = 0.5;
  const SolveReport p = solver.solvePosition(q, 0.0);
  REQUIRE(p);
  const SolveReport v = solver.solveVelocity(q, 0.0, qd);
  const SolveReport a = solver.solveAcceleration(q, qd, 0.0, qdd);
  REQUIRE(v);
  REQUIRE(a);
  CHECK(p.reciprocalCondition > 0);
  CHECK(v.reciprocalCondition > 0);
  CHECK(a.reciprocalCondition > 0);  // the acceleration solve reuses the velocity solve's factors
  CHECK(a.reciprocalCondition == v.reciprocalCondition);
  State s;
  s.q = q;
  const SolveReport all = solver.solve(s, 0.0);
  REQUIRE(all);
  CHECK(all.reciprocalCondition > 0);
  CHECK(all.sensitivity == -1.0);  // well-conditioned (estimate above conditionCheck): not checked
}

TEMPLATE_TEST_CASE("near the four-bar's toggle and the slider-crank's dead centre no Success is wrong",
                   "[solvers][conditioning]", MBKIN_TEST_POLICIES) {
  const SolverOptions opt;
  std::mt19937 rng(20261221);
  std::uniform_real_distribution<double> exponent(1.0, 10.0), rate(1.0, 30.0), unit(0.0, 1.0);
  int successes = 0, illConditioned = 0, other = 0, wrong = 0;

  // the four-bar of issue 17: a = 60, b = 70, c = 50, d = 100 mm; the crank's reach ends where
  // coupler and rocker line up, |BD| = b + c: cos th* = (a^2 + d^2 - (b + c)^2) / (2 a d), 93.82 deg
  FourBarGeometry g{0.06, 0.07, 0.05, 0.1};
  const double toggle = std::acos((g.a * g.a + g.d * g.d - (g.b + g.c) * (g.b + g.c)) / (2 * g.a * g.d));
  CHECK(toggle * 180 / kPi == Approx(93.82).margin(0.005));
  for (int k = 0; k < 60; ++k) {
    const double th = toggle - std::pow(10.0, -exponent(rng)), w = rate(rng);
    const auto sys = makeFourBar(g, linear(th, w));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
    State s;
    s.q = fourBarGuess(g, th, 0.0, 0.0);  // the open branch's exact pose: the branches meet at the toggle
    const SolveReport rep = solver.solve(s, 0.0);
    const FourBarExact x = fourBarExact(g, TimeValue{th, w, 0.0});
    if (rep.status == Status::Success) {
      ++successes;
      const double e = relativeError(s, std::vector<int>{11, 17}, {x.w3, x.w4}, {x.a3, x.a4});
      INFO("four-bar " << toggle - th << " rad before the toggle, error " << e << ", rcond " << rep.reciprocalCondition);
      if (e > kWrongFactor * opt.resultTolerance) ++wrong;
      CHECK(e <= kWrongFactor * opt.resultTolerance);
    } else if (rep.status == Status::IllConditioned) {
      ++illConditioned;
      CHECK_THAT(rep.message, Contains("'crank drive'") || Contains("'rocker cross'") || Contains("'coupler ball'") ||
                                  Contains("'rocker pin'") || Contains("'crank pin'"));
    } else {
      ++other;  // a position solve that found the pose singular: a failure, not a wrong answer
    }
  }

  // the slider-crank driven by its slider towards the dead centre x = l + r (crank angle 0): for a
  // crank angle th, x(th) and its derivatives give th' = x' / x_th and th'' = -x_thth th'^2 / x_th
  const SliderCrankGeometry sc;
  for (int k = 0; k < 60; ++k) {
    const double th = std::pow(10.0, -exponent(rng) / 2), v = (unit(rng) < 0.5 ? -1 : 1) * rate(rng) * 0.01;
    const SliderCrankExact at = sliderCrankExact(sc, TimeValue{th, 1.0, 0.0});  // xd = x_th, xdd = x_thth
    const auto sys = makeSliderDrivenSliderCrank(sc, linear(at.x, v));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
    State s;
    s.q = sliderCrankGuess(sc, th, 0.0, 0.0);
    const SolveReport rep = solver.solve(s, 0.0);
    const double thd = v / at.xd, thdd = -at.xdd * thd * thd / at.xd;
    const SliderCrankExact x = sliderCrankExact(sc, TimeValue{th, thd, thdd});
    if (rep.status == Status::Success && std::abs(s.q[5] - th) < 1e-6) {
      ++successes;
      const double e = relativeError(s, std::vector<int>{5, 11}, {thd, x.psid}, {thdd, x.psidd});
      INFO("slider-crank at crank angle " << th << ", error " << e << ", rcond " << rep.reciprocalCondition);
      if (e > kWrongFactor * opt.resultTolerance) ++wrong;
      CHECK(e <= kWrongFactor * opt.resultTolerance);
    } else if (rep.status == Status::IllConditioned) {
      ++illConditioned;
    } else {
      ++other;  // a failed position solve, or the crank's mirror pose -th (the dead centre's other branch)
    }
  }
  INFO(successes << " successes, " << illConditioned << " ill-conditioned, " << other << " other");
  CHECK(wrong == 0);
  CHECK(successes > 20);       // the check does not refuse everything near a toggle ...
  CHECK(illConditioned >= 10);  // ... nor nothing
  WARN("policy " << TestType::kName << ": " << successes << " Success (none wrong), " << illConditioned
                 << " IllConditioned, " << other << " other of 120 near-singular poses");
}

TEMPLATE_TEST_CASE("near the backhoe's bucket-linkage toggle no Success is wrong", "[solvers][conditioning]",
                   MBKIN_TEST_POLICIES) {
  // The bucket cylinder's length l(b) over the bucket's angle b to the arm (arm frame, the closed form
  // of backhoe::bucketToggleLength) has its minimum at the toggle, about 1.0767 m. With the boom and
  // arm cylinders held, the cylinder l3(t) = l(b) + v t turns the bucket at b' = v / l_b and
  // b'' = -l_bb b'^2 / l_b; l_b and l_bb by five-point differences of l(b), which is smooth in b
  // (h = 1e-3: truncation and round-off near 1e-13 m).
  using namespace mbkin::backhoe;
  using namespace mbkin::backhoe::geometry;
  const auto lengthAt = [](double b) {
    const PlanePoint L = backhoe::detail::plus(kM, backhoe::detail::rotated(b, kL));
    const PlanePoint J = backhoe::detail::circleIntersection(kK, kHLinkLength, L, kSideLinkLength, true, "bucket four-bar");
    return backhoe::detail::length(backhoe::detail::minus(J, kI));
  };
  const double l1 = 1.6, l2 = 1.6, lmin = bucketToggleLength();
  CHECK(lmin == Approx(1.0767).margin(1e-4));
  const SolverOptions opt;
  // A cylinder length within round-off of the minimum is still some 1e-5 rad from the toggle, so the
  // rates' errors stay near resultTolerance (3.5e-6 at most unchecked, conditionCheck = 0) instead
  // of reaching order 1 as at the four-bar's toggle: here a Success is wrong above resultTolerance.
  const double wrongAbove = opt.resultTolerance;
  std::mt19937 rng(20261222);
  std::uniform_real_distribution<double> exponent(2.0, 11.0), rate(1.0, 30.0), unit(0.0, 1.0);
  int successes = 0, illConditioned = 0, other = 0, wrong = 0;
  const int samples = 40;
  for (int k = 0; k < samples; ++k) {
    const PlanarPose pose = planarPose(l1, l2, lmin + std::pow(10.0, -exponent(rng)));
    const double b = pose.angle[backhoe::bucket.kId] - pose.angle[backhoe::arm.kId];
    const double l3 = lengthAt(b), v = (unit(rng) < 0.5 ? -1 : 1) * rate(rng) * 0.01;
    const double h = 1e-3;
    const double fp2 = lengthAt(b + 2 * h), fp1 = lengthAt(b + h), fm1 = lengthAt(b - h), fm2 = lengthAt(b - 2 * h);
    const double lb = (-fp2 + 8 * fp1 - 8 * fm1 + fm2) / (12 * h);
    const double lbb = (-fp2 + 16 * fp1 - 30 * l3 + 16 * fm1 - fm2) / (12 * h * h);
    const double bd = v / lb, bdd = -lbb * bd * bd / lb;
    const auto sys = makeBackhoe(constant(l1), constant(l2), linear(l3, v));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
    State s;
    s.q = coordinates(pose);
    const SolveReport rep = solver.solve(s, 0.0);
    const int angle = 6 * backhoe::bucket.kId + 5;  // the third 3-1-3 angle: the planar angle (planarAngles)
    if (rep.status == Status::Success && std::abs(s.q[angle] - pose.angle[backhoe::bucket.kId]) < 1e-6) {
      ++successes;
      const double e = relativeError(s, std::vector<int>{angle}, {bd}, {bdd});
      INFO("backhoe bucket cylinder " << l3 - lmin << " m above the toggle, error " << e << ", rcond "
                                      << rep.reciprocalCondition);
      if (e > wrongAbove) ++wrong;
      CHECK(e <= wrongAbove);
    } else if (rep.status == Status::IllConditioned) {
      ++illConditioned;
      CHECK_THAT(rep.message, Contains("bucket") || Contains("H-link") || Contains("side link"));
    } else {
      ++other;  // a failed position solve, or the linkage's other branch
    }
  }
  INFO(successes << " successes, " << illConditioned << " ill-conditioned, " << other << " other");
  CHECK(wrong == 0);
  CHECK(successes > 5);
  CHECK(illConditioned >= 5);
  WARN("policy " << TestType::kName << ": " << successes << " Success (none wrong), " << illConditioned
                 << " IllConditioned, " << other << " other of " << samples << " poses near the bucket toggle");
}

TEMPLATE_TEST_CASE("the sensitivity check runs where the conditioning worsens, not at every step",
                   "[solvers][conditioning]", MBKIN_TEST_POLICIES) {
  // a solve reports the check's change in SolveReport::sensitivity (-1 where it did not run). The
  // four-bar and the slider-crank turning their cranks: at most one check over a second of 1 ms steps;
  // the arm whose distance falls towards 0: checked again as its conditioning worsens
  const auto count = [](auto& solver, State s, int n, double dt) {
    int checks = 0, steps = 0;
    for (int k = 0; k < n; ++k, ++steps) {
      const SolveReport rep = solver.solve(s, k * dt);
      REQUIRE(rep.status != Status::NoConvergence);
      if (rep.sensitivity >= 0.0) ++checks;
      if (rep.status == Status::IllConditioned) break;
    }
    return std::pair<int, int>{checks, steps};
  };
  {
    const FourBarGeometry g;
    const auto sys = makeFourBar(g, linear(0.3, 10.0));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
    State s;
    s.q = fourBarGuess(g, 0.3, 0.0, 0.0);
    const auto [checks, steps] = count(solver, s, 1001, 1e-3);
    INFO("four-bar: " << checks << " checks in " << steps << " steps");
    CHECK(steps == 1001);
    CHECK(checks <= 1);
  }
  {
    const SliderCrankGeometry g;
    const auto sys = makeSliderCrank(g, linear(0.3, 10.0));
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys);
    State s;
    s.q = sliderCrankGuess(g, 0.3, 0.0, 0.0);
    const auto [checks, steps] = count(solver, s, 1001, 1e-3);
    INFO("slider-crank: " << checks << " checks in " << steps << " steps");
    CHECK(steps == 1001);
    CHECK(checks <= 1);
  }
  {
    // the arm, its distance l = 0.1 - t falling towards 0 in steps of 1e-4 m, with resultTolerance 1e-3
    // so that the first checks pass: no check while the estimate is at least conditionCheck; after
    // the first, steps skipped while the last change, scaled by the cube law, stays below a hundredth
    // of resultTolerance; checked again as the conditioning worsens; IllConditioned in the end
    const auto sys = makeSystem(Revolute(ground, arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("pin"),
                                DistanceDriver(ground, arm, {1, 0, 0}, {1, 0, 0}, linear(0.1, -1.0)).named("cylinder"));
    SolverOptions opt;
    opt.resultTolerance = 1e-3;
    KinematicSolver<std::decay_t<decltype(sys)>, TestType> solver(sys, opt);
    State s;
    s.q = Eigen::VectorXd::Zero(6);
    s.q[5] = 2 * std::asin(0.05);
    int checks = 0, skipped = 0;
    SolveReport rep;
    for (int k = 0; k <= 999; ++k) {
      rep = solver.solve(s, k * 1e-4);
      if (rep.sensitivity >= 0.0) {
        ++checks;
        CHECK(rep.reciprocalCondition < opt.conditionCheck);
      } else if (checks > 0) {
        ++skipped;
      }
      if (rep.status != Status::Success) break;
    }
    INFO("arm: " << checks << " checks, " << skipped << " skipped after the first");
    CHECK(rep.status == Status::IllConditioned);
    CHECK(rep.sensitivity > opt.resultTolerance);
    CHECK(checks >= 2);
    CHECK(skipped >= 1);
  }
}
