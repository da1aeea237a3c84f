// The sparse LU path (the backhoe example's default) against the dense Eigen LU path over the whole
// digging cycle: every step's positions, velocities and accelerations must agree to 1e-12 relative.
// The sparse path also writes Phi_q straight into its factors (no dense matrix): data().J must still
// be the Jacobian when asked for. The two factorizations share nothing: Eigen's partial-pivoting dense LU on one side, the
// Markowitz-ordered packed refactorization (with the plan that leaves out the numeric zeros) on
// the other.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstddef>

#include <mbkin/linalg/eigen_policy.hpp>
#include "backhoe_model.hpp"

using namespace mbkin;
using namespace mbkin::backhoe;

namespace {

constexpr double kStep = 1e-3;

// max over the three vectors of |a - b|_inf / |b|_inf (|b|_inf of a velocity or an acceleration can
// be small at a standstill: the floor 1e-3 keeps the quotient meaningful there)
double relativeDifference(const State& a, const State& b) {
  double worst = 0.0;
  for (auto v : {std::make_pair(&a.q, &b.q), std::make_pair(&a.qd, &b.qd), std::make_pair(&a.qdd, &b.qdd)}) {
    const double scale = std::max(1e-3, v.second->lpNorm<Eigen::Infinity>());
    worst = std::max(worst, (*v.first - *v.second).lpNorm<Eigen::Infinity>() / scale);
  }
  return worst;
}

}  // namespace

TEST_CASE("backhoe: the sparse LU path gives the dense Eigen LU answers to 1e-12 over the whole cycle",
          "[backhoe][sparse]") {
  static const DiggingBackhoe sys = makeDiggingBackhoe();
  const Waypoint& w0 = diggingWaypoints().front();
  const Eigen::VectorXd guess = initialGuess(w0.boom, w0.arm, w0.bucket);
  const TimeGrid grid{0.0, kCycleDuration, kStep};
  for (const bool numericZeros : {true, false}) {
    INFO((numericZeros ? "sparse plan without the numeric zeros" : "structural plan only"));
    KinematicSolver<DiggingBackhoe, EigenPolicy> dense(sys);
    SparseLUPolicy policy;
    policy.useNumericZeros(numericZeros);
    KinematicSolver<DiggingBackhoe, SparseLUPolicy> sparse(sys, policy);
    // Both run in lockstep, each from its own previous state, as the example runs.
    State a, b;
    a.q = guess;
    b.q = guess;
    a.qd.setZero(DiggingBackhoe::kCoordinates);
    a.qdd.setZero(DiggingBackhoe::kCoordinates);
    b.qd = a.qd;
    b.qdd = a.qdd;
    const int n = grid.size();
    double worst = 0.0, worstT = 0.0;
    int numericPlanSteps = 0;
    for (int k = 0; k < n; ++k) {
      const double t = grid.time(k);
      if (k > 0) {
        a.q += kStep * a.qd + (0.5 * kStep * kStep) * a.qdd;
        b.q += kStep * b.qd + (0.5 * kStep * kStep) * b.qdd;
      }
      const SolveReport ra = sparse.solve(a, t);
      const SolveReport rb = dense.solve(b, t);
      INFO("t = " << t << ": " << ra.message << rb.message);
      REQUIRE(ra);
      REQUIRE(rb);
      if (sparse.policy().numericPlanActive()) ++numericPlanSteps;
      if (k % 1000 == 0) {
        // The sparse path writes Phi_q into its factors, not into data().J: asked for, data().J is
        // evaluated then, and is the dense path's Phi_q at the same (agreeing) pose.
        INFO("data().J at t = " << t);
        CHECK((sparse.data().J - dense.data().J).lpNorm<Eigen::Infinity>() <= 1e-9 * dense.data().J.lpNorm<Eigen::Infinity>());
      }
      const double d = relativeDifference(a, b);
      if (d > worst) {
        worst = d;
        worstT = t;
      }
    }
    INFO("largest relative difference " << worst << " at t = " << worstT << " s");
    CHECK(worst <= 1e-12);
    if (numericZeros) {
      // the backhoe is planar: the sparser plan must carry (nearly) the whole cycle, else the
      // benchmark's figure would not be this path's
      CHECK(sparse.policy().numericZeros() > 100);
      CHECK(numericPlanSteps >= n * 99 / 100);
    } else {
      CHECK(numericPlanSteps == 0);
      CHECK(sparse.policy().numericZeros() == 0);
    }
  }
}
