// The backhoe example's digging cycle, checked against independent oracles: the constraint residual
// at every step, central finite differences of the position history for velocities and
// accelerations, an independent planar computation of the linkage for the bucket tip and the joint
// angles, and the two linear-algebra policies against each other.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <map>
#include <vector>

#include <mbkin/linalg/eigen_policy.hpp>
#include "backhoe_model.hpp"

using namespace mbkin;
using namespace mbkin::backhoe;

namespace {

const double kPi = std::acos(-1.0);
constexpr double kStep = 1e-3;  // the cycle's time step, s

// ------------------------------------------------------------------------------------------------
// An independent planar oracle. It shares only the geometry constants with the model header; the
// linkage is closed here by the law of cosines on each triangle (the header's initial guess uses a
// general circle-intersection formula instead), so a mistake in either shows up as a mismatch.
// ------------------------------------------------------------------------------------------------

struct Pt {
  double x, z;
};
Pt pt(const PlanePoint& p) { return {p.x, p.z}; }
Pt add(Pt a, Pt b) { return {a.x + b.x, a.z + b.z}; }
Pt sub(Pt a, Pt b) { return {a.x - b.x, a.z - b.z}; }
double norm(Pt a) { return std::sqrt(a.x * a.x + a.z * a.z); }
double angleOf(Pt a) { return std::atan2(a.z, a.x); }
Pt polar(double r, double angle) { return {r * std::cos(angle), r * std::sin(angle)}; }
Pt turn(Pt a, double angle) { return polar(norm(a), angleOf(a) + angle); }
double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }
// The angle of a triangle opposite its side c, between sides a and b.
double opposite(double a, double b, double c) { return std::acos((a * a + b * b - c * c) / (2.0 * a * b)); }

struct OraclePose {
  double boom, arm, bucket;  // boom absolute, arm relative to the boom, bucket relative to the arm (rad)
  Pt tip;                    // bucket tip, global x-z
};

OraclePose oracle(double l1, double l2, double l3) {
  using namespace geometry;
  const Pt C = pt(kC), D = pt(kD);
  // Boom: triangle C-D-E with |CE| fixed in the boom and |DE| = l1; E lies anticlockwise of C->D.
  const double atC = opposite(norm(sub(D, C)), norm(pt(kE)), l1);
  const double boom = angleOf(sub(D, C)) + atC - angleOf(pt(kE));
  const Pt H = add(C, turn(pt(kH), boom));
  // Arm: triangle F-H-G with |HF| fixed in the boom, |HG| fixed in the arm, |FG| = l2; G lies
  // clockwise of H->F.
  const Pt HF = turn(sub(pt(kF), pt(kH)), boom);
  const double atH = opposite(norm(HF), norm(pt(kG)), l2);
  const double armAbs = angleOf(HF) - atH - angleOf(pt(kG));
  // Bucket four-bar, in the arm frame: J from I (cylinder l3) and K (H-link), anticlockwise of I->K;
  // then L from M (bucket) and J (side link), clockwise of M->J.
  const Pt I = pt(kI), K = pt(kK), M = pt(kM);
  const double atI = opposite(norm(sub(K, I)), l3, kHLinkLength);
  const Pt J = add(I, polar(l3, angleOf(sub(K, I)) + atI));
  const double atM = opposite(norm(sub(J, M)), norm(pt(kL)), kSideLinkLength);
  const double bucket = angleOf(sub(J, M)) - atM - angleOf(pt(kL));
  const Pt Mg = add(H, turn(M, armAbs));
  return OraclePose{wrap(boom), wrap(armAbs - boom), wrap(bucket), add(Mg, turn(pt(kTip), armAbs + bucket))};
}
double deg(double a) { return a * 180.0 / kPi; }

// ------------------------------------------------------------------------------------------------
// The full cycle, solved once per policy and Newton step within a test process.
// ------------------------------------------------------------------------------------------------

const DiggingBackhoe& cycleSystem() {
  static const DiggingBackhoe sys = makeDiggingBackhoe();
  return sys;
}

template <class Policy>
const SimulationResult& cycleRun(NewtonStep step) {
  static std::map<int, SimulationResult> runs;
  auto it = runs.find(static_cast<int>(step));
  if (it == runs.end()) {
    SolverOptions o;
    o.step = step;
    KinematicSolver<DiggingBackhoe, Policy> solver(cycleSystem(), o);
    const Waypoint& w0 = diggingWaypoints().front();
    it = runs.emplace(static_cast<int>(step),
                      solver.simulate(initialGuess(w0.boom, w0.arm, w0.bucket), TimeGrid{0.0, kCycleDuration, kStep}))
             .first;
  }
  return it->second;
}

// What the finite-difference checks need to know of a run besides the states: the residual of each
// step (recomputed) and the smallest singular value of Phi_q over the cycle (sampled), which bound
// how far a solved position can be from the exact one: |dq| <~ |Phi| / sigma_min.
struct RunFacts {
  std::vector<double> residual;
  double sigmaMin = 0.0;
};

template <class Policy>
const RunFacts& runFacts(NewtonStep step) {
  static std::map<int, RunFacts> facts;
  auto it = facts.find(static_cast<int>(step));
  if (it == facts.end()) {
    const SimulationResult& run = cycleRun<Policy>(step);
    RunFacts f;
    DiggingBackhoe::Data d;
    f.sigmaMin = 1e300;
    for (std::size_t k = 0; k < run.steps.size(); ++k) {
      const State& st = run.steps[k];
      cycleSystem().evaluate(st.q, st.t, kEvalPhi | kEvalJacobian, d);
      f.residual.push_back(d.phi.lpNorm<Eigen::Infinity>());
      if (k % 500 == 0) f.sigmaMin = std::min(f.sigmaMin, Eigen::JacobiSVD<Eigen::MatrixXd>(d.J).singularValues().minCoeff());
    }
    it = facts.emplace(static_cast<int>(step), std::move(f)).first;
  }
  return it->second;
}

const char* stepName(NewtonStep s) { return s == NewtonStep::LUSolve ? "LU solve" : "inverse Jacobian"; }

}  // namespace

TEST_CASE("backhoe model: 11 bodies, 66 coordinates, 63 joint and 3 driver equations, no redundancy",
          "[backhoe]") {
  using Sys = DiggingBackhoe;
  STATIC_REQUIRE(Sys::kBodies == 11);
  STATIC_REQUIRE(Sys::kCoordinates == 66);
  STATIC_REQUIRE(Sys::kEquations == 66);
  STATIC_REQUIRE(Sys::kDriverEquations == 3);
  STATIC_REQUIRE(Sys::kDegreesOfFreedom == 3);

  // Over a grid of strokes: the planar initial guess satisfies every constraint, and Phi_q has full
  // rank (its smallest singular value is far from zero), so the joint set has no redundant equation.
  const Stroke b = geometry::kBoomStroke, a = geometry::kArmStroke;
  for (double f1 : {0.0, 0.5, 1.0})
    for (double f2 : {0.0, 0.5, 1.0})
      for (double l3 : {geometry::kBucketWorkingMin, 1.3, geometry::kBucketStroke.max}) {
        const double l1 = b.min + f1 * (b.max - b.min), l2 = a.min + f2 * (a.max - a.min);
        CAPTURE(l1, l2, l3);
        auto constLengths = makeBackhoe(constant(l1), constant(l2), constant(l3));
        decltype(constLengths)::Data d;
        const Eigen::VectorXd q = initialGuess(l1, l2, l3);
        constLengths.evaluate(q, 0.0, kEvalPhi | kEvalJacobian, d);
        CHECK(d.phi.lpNorm<Eigen::Infinity>() <= 1e-12);
        const Eigen::JacobiSVD<Eigen::MatrixXd> svd(d.J);
        CHECK(svd.singularValues().minCoeff() > 1e-3);
      }
}

TEST_CASE("backhoe oracle reproduces the source's reference pose and joint ranges", "[backhoe]") {
  // Reference pose of the source model: boom 30 deg, arm -60 deg, bucket +70 deg at cylinder lengths
  // of about 1.676, 1.581, 1.459 m (the lengths are given to 1 mm, hence 0.1 deg).
  const OraclePose p = oracle(1.676, 1.581, 1.459);
  CHECK(deg(p.boom) == Approx(30.0).margin(0.1));
  CHECK(deg(p.arm) == Approx(-60.0).margin(0.1));
  CHECK(deg(p.bucket) == Approx(70.0).margin(0.1));
  // Boom about -0.9 .. 55.5 deg over its stroke; arm about -38.8 .. -111.6 deg relative (reference).
  CHECK(deg(oracle(geometry::kBoomStroke.min, 1.6, 1.3).boom) == Approx(-0.9).margin(0.1));
  CHECK(deg(oracle(geometry::kBoomStroke.max, 1.6, 1.3).boom) == Approx(55.5).margin(0.1));
  CHECK(deg(oracle(1.6, geometry::kArmStroke.min, 1.3).arm) == Approx(-38.8).margin(0.1));
  CHECK(deg(oracle(1.6, geometry::kArmStroke.max, 1.3).arm) == Approx(-111.6).margin(0.1));
  // The toggle: about 1.076 m.
  CHECK(bucketToggleLength() == Approx(1.0767).margin(5e-4));
}

TEST_CASE("backhoe digging cycle stays inside the strokes and clear of the bucket toggle", "[backhoe]") {
  const DiggingCycle c = diggingCycle();
  const int n = TimeGrid{0.0, kCycleDuration, kStep}.size();
  REQUIRE(n == 10001);
  double lo3 = 10.0;
  for (int k = 0; k < n; ++k) {
    const double t = k * kStep;
    const double l1 = c.boom(t).f, l2 = c.arm(t).f, l3 = c.bucket(t).f;
    CAPTURE(t, l1, l2, l3);
    REQUIRE(l1 >= geometry::kBoomStroke.min);
    REQUIRE(l1 <= geometry::kBoomStroke.max);
    REQUIRE(l2 >= geometry::kArmStroke.min);
    REQUIRE(l2 <= geometry::kArmStroke.max);
    REQUIRE(l3 >= geometry::kBucketWorkingMin);
    REQUIRE(l3 <= geometry::kBucketStroke.max);
    lo3 = std::min(lo3, l3);
  }
  CHECK(lo3 > bucketToggleLength() + 0.02);
  // it starts and ends at rest
  for (double t : {0.0, kCycleDuration}) {
    CHECK(std::abs(c.boom(t).df) <= 1e-12);
    CHECK(std::abs(c.arm(t).df) <= 1e-12);
    CHECK(std::abs(c.bucket(t).df) <= 1e-12);
  }
}

TEMPLATE_TEST_CASE("backhoe full digging cycle, every step checked", "[backhoe]", ClassicalPolicy, EigenPolicy) {
  const DiggingBackhoe& sys = cycleSystem();
  const DiggingCycle lengths = diggingCycle();
  // One run per Newton step, shared by the sections (cycleRun keeps it for the process).
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  {
    INFO(TestType::kName << " policy, Newton step: " << stepName(step));
    const SimulationResult& run = cycleRun<TestType>(step);
    INFO(run.error());
    REQUIRE(run);
    const std::vector<State>& s = run.steps;
    const int n = static_cast<int>(s.size());
    REQUIRE(n == 10001);

    SECTION("constraint residual at most 1e-10 at every step, and the cylinders at their driven lengths") {
      DiggingBackhoe::Data d;
      double worst = 0.0, worstLength = 0.0;
      for (const State& st : s) {
        sys.evaluate(st.q, st.t, kEvalPhi, d);  // recomputed, not the solver's own figure
        worst = std::max(worst, d.phi.template lpNorm<Eigen::Infinity>());
        const auto cyl = cylinderMotions(st);
        const std::array<TimeValue, 3> want = {lengths.boom(st.t), lengths.arm(st.t), lengths.bucket(st.t)};
        for (std::size_t c = 0; c < 3; ++c) {
          worstLength = std::max(worstLength, std::abs(cyl[c].length - want[c].f));
          worstLength = std::max(worstLength, std::abs(cyl[c].rate - want[c].df));
        }
      }
      INFO("largest residual " << worst << ", largest cylinder length/rate error " << worstLength);
      CHECK(worst <= 1e-10);
      CHECK(run.maxResidual <= 1e-10);
      CHECK(worstLength <= 1e-9);
    }

    SECTION("the motion stays planar and the 3-1-3 angles far from their singularity") {
      double worst = 0.0;
      for (const State& st : s)
        for (int b = 0; b < kBodies; ++b) {
          worst = std::max(worst, std::abs(st.q[6 * b + 1]));             // y
          worst = std::max(worst, std::abs(st.q[6 * b + 3]));             // phi1
          worst = std::max(worst, std::abs(st.q[6 * b + 4] - kPi / 2.0));  // phi2: body z along the pin
        }
      CHECK(worst <= 1e-9);
    }

    // The finite-difference checks below bound the truncation error of each difference quotient
    // from the history itself and add a floor for the error of the solved positions. With the LU
    // step Newton converges to round-off (residuals ~1e-15), and the positions are exact to a few
    // ulps (~1e-15 m): that gives the fixed floors. With the kept inverse it stops once the residual
    // is below 1e-12, and a position can be off by up to |Phi| / sigma_min: that part of the floor
    // uses the step's own residual (beyond the 1e-14 that round-off gives any evaluation of Phi)
    // and the smallest singular value of Phi_q met along the cycle, halved for the steps between
    // the samples.
    const RunFacts& facts = runFacts<TestType>(step);
    INFO("largest residual " << run.maxResidual << ", smallest singular value of Phi_q " << facts.sigmaMin);
    REQUIRE(facts.sigmaMin > 1e-3);
    auto positionError = [&](int k) {
      double r = 0.0;
      for (int j = std::max(0, k - 2); j <= std::min(n - 1, k + 2); ++j)
        r = std::max(r, facts.residual[static_cast<std::size_t>(j)]);
      return std::max(0.0, r - 1e-14) / (0.5 * facts.sigmaMin);
    };
    std::vector<int> knots;  // the waypoints, where the splines' third derivative jumps
    for (const Waypoint& w : diggingWaypoints()) knots.push_back(static_cast<int>(std::lround(w.t / kStep)));
    auto isKnot = [&](int k) { return std::find(knots.begin(), knots.end(), k) != knots.end(); };
    auto nearKnot = [&](int k) {
      for (int j : knots)
        if (std::abs(k - j) <= 3) return true;
      return false;
    };
    // Coordinate i of the position or velocity history, the index clamped so that the difference
    // windows below stay inside the run.
    auto q = [&](int j, int i) { return s[static_cast<std::size_t>(std::clamp(j, 0, n - 1))].q[i]; };
    auto v = [&](int j, int i) { return s[static_cast<std::size_t>(std::clamp(j, 0, n - 1))].qd[i]; };
    // Difference estimates of the second, third and fourth derivative of a history f at step j.
    auto second = [&](auto f, int j, int i) {
      j = std::clamp(j, 1, n - 2);
      return (f(j + 1, i) - 2.0 * f(j, i) + f(j - 1, i)) / (kStep * kStep);
    };
    auto third = [&](auto f, int j, int i) {
      j = std::clamp(j, 2, n - 3);
      return (f(j + 2, i) - 2.0 * f(j + 1, i) + 2.0 * f(j - 1, i) - f(j - 2, i)) / (2.0 * kStep * kStep * kStep);
    };
    auto fourth = [&](auto f, int j, int i) {
      j = std::clamp(j, 2, n - 3);
      return (f(j + 2, i) - 4.0 * f(j + 1, i) + 6.0 * f(j, i) - 4.0 * f(j - 1, i) + f(j - 2, i)) / std::pow(kStep, 4);
    };
    // The largest |estimate| over the three windows around k.
    auto around = [](auto estimate, int k) {
      return std::max({std::abs(estimate(k - 1)), std::abs(estimate(k)), std::abs(estimate(k + 1))});
    };

    SECTION("velocities agree with central differences of the positions") {
      // (q(t+h) - q(t-h)) / 2h = qd(t) + h^2/6 q3(xi), xi in [t-h, t+h], q3 the third derivative,
      // estimated by third differences of the positions; the bound takes the largest estimate of the
      // three windows around t and a factor 1.5 for the variation of q3 inside the interval. q3 of
      // the splines jumps at the waypoints, but q stays C2, so the bound holds there too. Floor:
      // 1e-10 for round-off, plus the position error over h.
      double worstRatio = 0.0, worstError = 0.0, largestBound = 0.0;
      for (int k = 1; k + 1 < n; ++k)
        for (int i = 0; i < kCoordinates; ++i) {
          const double fd = (q(k + 1, i) - q(k - 1, i)) / (2.0 * kStep);
          const double m3 = around([&](int j) { return third(q, j, i); }, k);
          const double bound = 1.5 * kStep * kStep / 6.0 * m3 + 1e-10 + positionError(k) / kStep;
          const double err = std::abs(fd - s[k].qd[i]);
          worstError = std::max(worstError, err);
          worstRatio = std::max(worstRatio, err / bound);
          largestBound = std::max(largestBound, bound);
          if (err > bound) {
            INFO("t = " << s[k].t << " s, " << DiggingBackhoe::describeCoordinate(i) << ": qd " << s[k].qd[i]
                        << ", difference " << fd << ", bound " << bound);
            CHECK(err <= bound);
          }
        }
      INFO("largest error " << worstError << ", largest error / bound " << worstRatio << ", largest bound "
                            << largestBound);
      CHECK(worstRatio <= 1.0);
      CHECK(largestBound < 1e-4);  // far below the velocities themselves (up to ~1 m/s, rad/s)
      // The cycle starts and ends at rest: every rate vanishes there.
      CHECK(s.front().qd.template lpNorm<Eigen::Infinity>() <= 1e-12);
      CHECK(s.back().qd.template lpNorm<Eigen::Infinity>() <= 1e-12);
    }

    SECTION("accelerations agree with second central differences of the positions") {
      // (q(t+h) - 2q(t) + q(t-h)) / h^2 = qdd(t) + h^2/12 q4(xi) where q is smooth (q4 the fourth
      // derivative). At a waypoint the splines' third derivative jumps, qdd has a kink there, and the
      // second difference (a hat-weighted mean of qdd over [t-h, t+h]) is off by h/6 times the jump
      // in q3 (only at the waypoint itself: at its neighbours the kink sits at the end of the window).
      // q4 from fourth differences, the jump from third differences two steps either side; factor
      // 1.5 as above. Floor: 5e-8 for round-off (4 x ~1e-15 m / h^2 ~ 4e-9, with margin), plus four
      // times the position error over h^2.
      double worstRatio = 0.0, worstSmooth = 0.0, worstKnot = 0.0, largestSmoothBound = 0.0;
      for (int k = 1; k + 1 < n; ++k)
        for (int i = 0; i < kCoordinates; ++i) {
          const double fd = second(q, k, i);
          const double m4 = around([&](int j) { return fourth(q, j, i); }, k);
          const double jump = isKnot(k) ? std::abs(third(q, k + 2, i) - third(q, k - 2, i)) : 0.0;
          const double bound = 1.5 * (kStep * kStep / 12.0 * m4 + kStep / 6.0 * jump) + 5e-8 +
                               4.0 * positionError(k) / (kStep * kStep);
          const double err = std::abs(fd - s[k].qdd[i]);
          worstRatio = std::max(worstRatio, err / bound);
          if (isKnot(k)) worstKnot = std::max(worstKnot, err);
          if (!nearKnot(k)) {
            worstSmooth = std::max(worstSmooth, err);
            largestSmoothBound = std::max(largestSmoothBound, bound);
          }
          if (err > bound) {
            INFO("t = " << s[k].t << " s, " << DiggingBackhoe::describeCoordinate(i) << ": qdd " << s[k].qdd[i]
                        << ", difference " << fd << ", bound " << bound);
            CHECK(err <= bound);
          }
        }
      INFO("largest error away from waypoints " << worstSmooth << ", at waypoints " << worstKnot
                                                 << ", largest error / bound " << worstRatio
                                                 << ", largest bound away from waypoints " << largestSmoothBound);
      CHECK(worstRatio <= 1.0);
      if (step == NewtonStep::LUSolve) CHECK(largestSmoothBound < 2e-5);
    }

    SECTION("accelerations agree with central differences of the velocities") {
      // The same check one level up, insensitive to the position error of the kept-inverse step:
      // (qd(t+h) - qd(t-h)) / 2h = qdd(t) + h^2/6 q4(xi); at a waypoint the uniform mean of the kinked
      // qdd over [t-h, t+h] is off by h/4 times the jump in q3. q4 from third differences of the
      // velocities, the jump from their second differences two steps either side. Floor 1e-8: a
      // velocity error of ~1e-11 (the position error carried through Phi_q^-1) over 2h.
      double worstRatio = 0.0, worstSmooth = 0.0, largestSmoothBound = 0.0;
      for (int k = 1; k + 1 < n; ++k)
        for (int i = 0; i < kCoordinates; ++i) {
          const double fd = (v(k + 1, i) - v(k - 1, i)) / (2.0 * kStep);
          const double m4 = around([&](int j) { return third(v, j, i); }, k);
          const double jump = isKnot(k) ? std::abs(second(v, k + 2, i) - second(v, k - 2, i)) : 0.0;
          const double bound = 1.5 * (kStep * kStep / 6.0 * m4 + kStep / 4.0 * jump) + 1e-8;
          const double err = std::abs(fd - s[k].qdd[i]);
          worstRatio = std::max(worstRatio, err / bound);
          if (!nearKnot(k)) {
            worstSmooth = std::max(worstSmooth, err);
            largestSmoothBound = std::max(largestSmoothBound, bound);
          }
          if (err > bound) {
            INFO("t = " << s[k].t << " s, " << DiggingBackhoe::describeCoordinate(i) << ": qdd " << s[k].qdd[i]
                        << ", difference " << fd << ", bound " << bound);
            CHECK(err <= bound);
          }
        }
      INFO("largest error away from waypoints " << worstSmooth << ", largest error / bound " << worstRatio
                                                 << ", largest bound away from waypoints " << largestSmoothBound);
      CHECK(worstRatio <= 1.0);
      CHECK(largestSmoothBound < 2e-5);
    }

    SECTION("bucket tip and joint angles match the independent planar computation to 1e-9") {
      double worstTip = 0.0, worstAngle = 0.0;
      for (const State& st : s) {
        const OraclePose o = oracle(lengths.boom(st.t).f, lengths.arm(st.t).f, lengths.bucket(st.t).f);
        const Vec3 tip = tipPosition(st.q);
        worstTip = std::max({worstTip, std::abs(tip.x() - o.tip.x), std::abs(tip.y()), std::abs(tip.z() - o.tip.z)});
        const JointAngles ja = jointAngles(st.q);
        worstAngle = std::max({worstAngle, std::abs(wrap(ja.boom - o.boom)), std::abs(wrap(ja.arm - o.arm)),
                               std::abs(wrap(ja.bucket - o.bucket))});
      }
      INFO("largest tip difference " << worstTip << " m, largest angle difference " << worstAngle << " rad");
      CHECK(worstTip <= 1e-9);
      CHECK(worstAngle <= 1e-9);
    }

    SECTION("the tip velocity and acceleration helpers agree with differences of the tip path") {
      double worstV = 0.0, worstA = 0.0;
      for (int k = 1; k + 1 < n; ++k) {
        const Vec3 p0 = tipPosition(s[k - 1].q), p1 = tipPosition(s[k].q), p2 = tipPosition(s[k + 1].q);
        const TipMotion m = tipMotion(s[k]);
        worstV = std::max(worstV, ((p2 - p0) / (2.0 * kStep) - m.velocity).template lpNorm<Eigen::Infinity>());
        worstA = std::max(worstA, ((p2 - 2.0 * p1 + p0) / (kStep * kStep) - m.acceleration).template lpNorm<Eigen::Infinity>());
      }
      // The tip is a smooth function of q; the coordinate-wise bounds above carry over with the
      // lever arm of a few metres: a few h^2 |x'''| ~ 1e-6 and h |jump| / 6 ~ 1e-3 at the waypoints.
      INFO("largest tip velocity difference " << worstV << ", acceleration difference " << worstA);
      CHECK(worstV <= 1e-5);
      CHECK(worstA <= 5e-3);
    }
  }
}

TEST_CASE("backhoe: EigenPolicy and ClassicalPolicy give the same answers", "[backhoe]") {
  const DiggingBackhoe& sys = cycleSystem();
  const Waypoint& w0 = diggingWaypoints().front();
  const Eigen::VectorXd guess = initialGuess(w0.boom, w0.arm, w0.bucket);
  // Half a second of the reach-out phase, and half a second from the penetration into the curl.
  for (const TimeGrid grid : {TimeGrid{0.0, 0.5, kStep}, TimeGrid{3.0, 3.5, kStep}}) {
    for (NewtonStep step : {NewtonStep::LUSolve, NewtonStep::InverseJacobian}) {
      INFO("t = " << grid.t0 << " .. " << grid.t1 << " s, Newton step " << stepName(step));
      SolverOptions o;
      o.step = step;
      // Start the second stretch from the solved pose of the LU Eigen run at its first time.
      Eigen::VectorXd start = guess;
      if (grid.t0 > 0.0) {
        KinematicSolver<DiggingBackhoe, EigenPolicy> pre(sys);
        const SimulationResult r = pre.simulate(guess, TimeGrid{0.0, grid.t0, kStep});
        REQUIRE(r);
        start = r.steps.back().q;
      }
      KinematicSolver<DiggingBackhoe, EigenPolicy> e(sys, o);
      KinematicSolver<DiggingBackhoe, ClassicalPolicy> c(sys, o);
      const SimulationResult re = e.simulate(start, grid);
      const SimulationResult rc = c.simulate(start, grid);
      INFO(re.error() << rc.error());
      REQUIRE(re);
      REQUIRE(rc);
      REQUIRE(re.steps.size() == rc.steps.size());
      double worst = 0.0;
      for (std::size_t k = 0; k < re.steps.size(); ++k) {
        const State &a = re.steps[k], &b = rc.steps[k];
        REQUIRE(a.t == b.t);
        for (auto v : {std::make_pair(&a.q, &b.q), std::make_pair(&a.qd, &b.qd), std::make_pair(&a.qdd, &b.qdd)}) {
          const double scale = std::max(1.0, v.first->lpNorm<Eigen::Infinity>());
          worst = std::max(worst, (*v.first - *v.second).lpNorm<Eigen::Infinity>() / scale);
        }
      }
      INFO("largest relative difference " << worst);
      CHECK(worst <= 1e-10);
    }
  }
}
