#pragma once
/// \file
/// \brief Shared test models (slider-crank, four-bar, Hooke-joint shaft pair, cylinder-driven boom),
///        their closed-form kinematics, and the checks every whole-mechanism solver test makes.
///
/// The closed forms here are independent oracles: they are derived by hand from the planar loop
/// equations (or the Cardan-joint relation), never from the library's residuals.

#include <catch2/catch.hpp>
#include <mbkin/mbkin.hpp>

#include "policies.hpp"  // MBKIN_TEST_POLICIES

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <type_traits>

namespace mbkin_test {

using namespace mbkin;

/// \brief pi.
inline const double kPi = std::acos(-1.0);

/// \brief The angle \p a reduced to (-pi, pi].
inline double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }


/// \brief Another CPU policy (Eigen, or Classical for Eigen), for cross-policy agreement checks.
template <class Policy>
using OtherPolicy = std::conditional_t<std::is_same_v<Policy, EigenPolicy>, ClassicalPolicy, EigenPolicy>;

/// \brief "LUSolve" or "InverseJacobian", for INFO().
inline const char* stepName(NewtonStep s) { return s == NewtonStep::LUSolve ? "LUSolve" : "InverseJacobian"; }

// ---------------------------------------------------------------------------------------------------
// Slider-crank, built in 3D without a redundant equation: crank revolute to ground (5), rod spherical
// to crank (3), rod universal to slider (4), slider translational to ground (5), crank driver (1):
// 18 equations for 3 bodies. Planar in x-y, pins along global z, so all bodies are Cardan123 (they
// turn about their last axis; the middle angle stays 0, far from the Cardan singularity).
// ---------------------------------------------------------------------------------------------------

/// \brief Bodies of the slider-crank.
namespace slider_crank {
constexpr Ground ground;
constexpr Body<0, Cardan123> crank;
constexpr Body<1, Cardan123> rod;
constexpr Body<2, Cardan123> slider;
}  // namespace slider_crank

/// \brief Crank radius r, rod length l, slider line offset e (the slider moves along y = -e).
struct SliderCrankGeometry {
  double r = 0.05;  ///< crank radius, m
  double l = 0.2;   ///< rod length, m
  double e = 0.0;   ///< offset of the slider line below the crank pivot, m
};

/// \brief The joints of the slider-crank, without its driver (17 equations). Crank frame at the
///        crank pivot, crank pin at {r, 0, 0}; rod frame at the crank pin, rod along its x; slider
///        frame on the slider pin.
inline auto sliderCrankJoints(const SliderCrankGeometry& g) {
  using namespace slider_crank;
  return std::make_tuple(
      Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
      Spherical(crank, rod, {g.r, 0, 0}, {0, 0, 0}).named("crank ball"),
      Universal(rod, slider, {g.l, 0, 0}, {0, 0, 0}, axisY, axisZ).named("rod cross"),
      Translational(ground, slider, {0, -g.e, 0}, {0, 0, 0}, axisX, axisX).named("slider guide"));
}

/// \brief The slider-crank driven by the crank angle theta(t) ("crank drive").
template <class F>
auto makeSliderCrank(const SliderCrankGeometry& g, F theta) {
  const auto driver = RotationDriver(slider_crank::ground, slider_crank::crank, axisZ, std::move(theta));
  return std::apply([&](const auto&... j) { return makeSystem(j..., driver.named("crank drive")); },
                    sliderCrankJoints(g));
}

/// \brief The slider-crank driven by the slider position x(t) ("slider drive"); it has toggle
///        positions at x = l +- r (for e = 0), where the crank angle is not controlled.
template <class F>
auto makeSliderDrivenSliderCrank(const SliderCrankGeometry& g, F x) {
  const auto driver = CoordinateDriver(slider_crank::slider, Coordinate::x, std::move(x));
  return std::apply([&](const auto&... j) { return makeSystem(j..., driver.named("slider drive")); },
                    sliderCrankJoints(g));
}

/// \brief Closed-form slider-crank kinematics at crank angle (th, th', th'').
struct SliderCrankExact {
  double x, xd, xdd;        ///< slider position x = r cos th + sqrt(l^2 - (r sin th + e)^2) and its rates
  double psi, psid, psidd;  ///< rod angle (about z, from global x) and its rates
};

/// \brief The slider-crank's closed form, derived by hand.
///
/// With u = r sin th + e and w = sqrt(l^2 - u^2): x = r cos th + w,
/// x_th = -r sin th - r cos th u / w, x_thth = -r cos th + r sin th u / w - r^2 cos^2 th l^2 / w^3,
/// x' = x_th th', x'' = x_thth th'^2 + x_th th''. The rod points from the crank pin to the slider,
/// (w, -u), so psi = atan2(-u, w), psi' = -r cos th th' / w and
/// psi'' = (r sin th th'^2 - r cos th th'') / w - r^2 cos^2 th th'^2 u / w^3.
inline SliderCrankExact sliderCrankExact(const SliderCrankGeometry& g, const TimeValue& th) {
  const double r = g.r, l = g.l, s = std::sin(th.f), c = std::cos(th.f);
  const double u = r * s + g.e, w = std::sqrt(l * l - u * u);
  const double xth = -r * s - r * c * u / w;
  const double xthth = -r * c + r * s * u / w - r * r * c * c * l * l / (w * w * w);
  SliderCrankExact x;
  x.x = r * c + w;
  x.xd = xth * th.df;
  x.xdd = xthth * th.df * th.df + xth * th.ddf;
  x.psi = std::atan2(-u, w);
  x.psid = -r * c * th.df / w;
  x.psidd = (r * s * th.df * th.df - r * c * th.ddf) / w - r * r * c * c * th.df * th.df * u / (w * w * w);
  return x;
}

/// \brief A rough starting guess near the assembly at crank angle \p th: every angle off by \p da,
///        every position off by \p dx.
inline Eigen::VectorXd sliderCrankGuess(const SliderCrankGeometry& g, double th, double da = 0.03,
                                        double dx = 0.004) {
  using namespace slider_crank;
  const SliderCrankExact x = sliderCrankExact(g, TimeValue{th, 0.0, 0.0});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(18);
  setCoordinates(crank, q, {dx, -dx, dx}, {da, -da, th + da});
  setCoordinates(rod, q, {g.r * std::cos(th) - dx, g.r * std::sin(th) + dx, -dx}, {-da, da, x.psi - da});
  setCoordinates(slider, q, {x.x + dx, -g.e - dx, dx}, {da, da, -da});
  return q;
}

// ---------------------------------------------------------------------------------------------------
// Four-bar, R-S-U-R in 3D: crank a, coupler b, rocker c, ground link d (pivots at (0,0) and (d,0)).
// 5 + 3 + 4 + 5 + 1 = 18 equations for 3 Cardan123 bodies. a = 0.05, b = 0.15, c = 0.09, d = 0.12 is
// a Grashof crank-rocker: s + l = 0.20 < p + q = 0.21, and the shortest link is the crank.
// ---------------------------------------------------------------------------------------------------

/// \brief Bodies of the four-bar.
namespace four_bar {
constexpr Ground ground;
constexpr Body<0, Cardan123> crank;
constexpr Body<1, Cardan123> coupler;
constexpr Body<2, Cardan123> rocker;
}  // namespace four_bar

/// \brief Link lengths of the four-bar.
struct FourBarGeometry {
  double a = 0.05;  ///< crank, m
  double b = 0.15;  ///< coupler, m
  double c = 0.09;  ///< rocker, m
  double d = 0.12;  ///< ground link, m
};

/// \brief The four-bar's joints without the driver (17 equations). Crank frame at the origin, pin at
///        {a,0,0}; coupler frame at the crank pin, coupler along x; rocker frame at (d,0), pin at {c,0,0}.
inline auto fourBarJoints(const FourBarGeometry& g) {
  using namespace four_bar;
  return std::make_tuple(
      Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
      Spherical(crank, coupler, {g.a, 0, 0}, {0, 0, 0}).named("coupler ball"),
      Universal(coupler, rocker, {g.b, 0, 0}, {g.c, 0, 0}, axisY, axisZ).named("rocker cross"),
      Revolute(ground, rocker, {g.d, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("rocker pin"));
}

/// \brief The four-bar driven by the crank angle theta(t) ("crank drive").
template <class F>
auto makeFourBar(const FourBarGeometry& g, F theta) {
  const auto driver = RotationDriver(four_bar::ground, four_bar::crank, axisZ, std::move(theta));
  return std::apply([&](const auto&... j) { return makeSystem(j..., driver.named("crank drive")); },
                    fourBarJoints(g));
}

/// \brief Closed-form four-bar kinematics: coupler angle th3 and rocker angle th4 with their rates.
struct FourBarExact {
  double th3, th4;  ///< coupler and rocker angles, rad
  double w3, w4;    ///< their angular velocities
  double a3, a4;    ///< their angular accelerations
};

/// \brief The four-bar's closed form (open branch: rocker above the ground line).
///
/// Position: |C - B| = b with B = a e^{i th2}, C = d + c e^{i th4} gives P cos th4 + Q sin th4 + R = 0,
/// P = 2 c (d - a cos th2), Q = -2 a c sin th2, R = a^2 + c^2 + d^2 - b^2 - 2 a d cos th2, which divided
/// by 2ac is Freudenstein's K1 cos th4 - K2 cos th2 + K3 = cos(th2 - th4); so
/// th4 = atan2(Q, P) + acos(-R / hypot(P, Q)). Velocity and acceleration: the time derivatives of the
/// loop a e^{i th2} + b e^{i th3} = d + c e^{i th4}, real and imaginary parts, a 2x2 linear system in
/// (w3, w4) and (a3, a4), solved here by Cramer's rule.
inline FourBarExact fourBarExact(const FourBarGeometry& g, const TimeValue& th) {
  const double a = g.a, b = g.b, c = g.c, d = g.d;
  const double t2 = th.f, w2 = th.df, a2 = th.ddf;
  const double s2 = std::sin(t2), c2 = std::cos(t2);
  const double P = 2.0 * c * (d - a * c2), Q = -2.0 * a * c * s2, R = a * a + c * c + d * d - b * b - 2.0 * a * d * c2;
  FourBarExact x;
  x.th4 = std::atan2(Q, P) + std::acos(-R / std::hypot(P, Q));
  const double s4 = std::sin(x.th4), c4 = std::cos(x.th4);
  x.th3 = std::atan2(c * s4 - a * s2, d + c * c4 - a * c2);
  const double s3 = std::sin(x.th3), c3 = std::cos(x.th3);
  // [m11 m12; m21 m22] [w3; w4] = [f1; f2] from the real and imaginary parts of the loop's rate
  const double m11 = -b * s3, m12 = c * s4, m21 = b * c3, m22 = -c * c4;
  const double det = m11 * m22 - m12 * m21;
  const auto cramer = [&](double f1, double f2, double& u, double& v) {
    u = (f1 * m22 - m12 * f2) / det;
    v = (m11 * f2 - m21 * f1) / det;
  };
  cramer(a * s2 * w2, -a * c2 * w2, x.w3, x.w4);
  cramer(a * s2 * a2 + a * c2 * w2 * w2 + b * c3 * x.w3 * x.w3 - c * c4 * x.w4 * x.w4,
         -a * c2 * a2 + a * s2 * w2 * w2 + b * s3 * x.w3 * x.w3 - c * s4 * x.w4 * x.w4, x.a3, x.a4);
  return x;
}

/// \brief A rough guess near the open assembly at crank angle \p th, angles off by \p da.
inline Eigen::VectorXd fourBarGuess(const FourBarGeometry& g, double th, double da = 0.03, double dx = 0.003) {
  using namespace four_bar;
  const FourBarExact x = fourBarExact(g, TimeValue{th, 0.0, 0.0});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(18);
  setCoordinates(crank, q, {dx, dx, -dx}, {da, da, th - da});
  setCoordinates(coupler, q, {g.a * std::cos(th) + dx, g.a * std::sin(th) - dx, dx}, {-da, da, x.th3 + da});
  setCoordinates(rocker, q, {g.d - dx, dx, dx}, {da, -da, x.th4 + da});
  return q;
}

// ---------------------------------------------------------------------------------------------------
// Hooke (Cardan) joint shaft pair, spatial: the input shaft turns about global x on a revolute and is
// driven; the output shaft's axis e2 = (cos beta, sin beta, 0) is inclined by beta. The cross couples
// them: a universal joint at the axes' intersection (its spherical part holds the output shaft's
// point, its dot-1 the arms perpendicular), and two dot-1 conditions with ground hold the output
// axis direction. 5 + 1 + 4 + 1 + 1 = 12 equations for 2 bodies, no redundancy (a revolute for the
// output shaft would repeat the spherical's three equations).
//
// Input shaft: Euler313 with body z along global x (phi = (pi/2, pi/2, th1); |sin phi2| = 1, far from
// the 3-1-3 singularity); its arm is body x, global y at th1 = 0. Output shaft: Cardan321 with body x
// along e2 (phi = (beta, 0, th2); |cos phi2| = 1, far from the Cardan singularity); its arm is body z,
// global z at th2 = 0. With the arms u1 = (0, cos th1, sin th1) and u2 = cos th2 n + sin th2 (e2 x n),
// n = z, u1.u2 = 0 is tan th2 = tan th1 / cos beta, the classic relation.
// ---------------------------------------------------------------------------------------------------

/// \brief Bodies of the Hooke-joint shaft pair.
namespace hooke {
constexpr Ground ground;
constexpr Body<0, Euler313> input;
constexpr Body<1, Cardan321> output;
}  // namespace hooke

/// \brief Shaft angle of the Hooke-joint pair.
struct HookeGeometry {
  double beta = 0.5;  ///< angle between the shafts, rad
  /// \brief The output axis e2 (global).
  Vec3 outputAxis() const { return {std::cos(beta), std::sin(beta), 0.0}; }
  /// \brief The global reference n = z (perpendicular to both shafts), output arm at th2 = 0.
  Vec3 normal() const { return axisZ; }
  /// \brief e2 x n: the output arm at th2 = 90 degrees.
  Vec3 binormal() const { return outputAxis().cross(normal()); }
};

/// \brief The Hooke-joint shaft pair driven by the input angle theta(t) ("input drive").
template <class F>
auto makeHooke(const HookeGeometry& g, F theta) {
  using namespace hooke;
  const Vec3 m(-std::sin(g.beta), std::cos(g.beta), 0.0);  // in-plane, perpendicular to e2
  return makeSystem(
      Revolute(ground, input, {0, 0, 0}, {0, 0, 0}, axisX, axisZ).named("input bearing"),
      RotationDriver(ground, input, axisX, axisY, axisX, std::move(theta)).named("input drive"),
      Universal(input, output, {0, 0, 0}, {0, 0, 0}, axisX, axisZ).named("cross"),
      Dot1(ground, output, g.normal(), axisX).named("output bearing n"),
      Dot1(ground, output, m, axisX).named("output bearing m"));
}

/// \brief Closed-form output angle and its rates of a Cardan joint.
struct HookeExact {
  double th2, w2, a2;  ///< output angle (continuous, within 90 degrees of th1) and its rates
};

/// \brief tan th2 = tan th1 / cos beta; th2' = cos beta th1' / D with D = 1 - sin^2 beta cos^2 th1;
///        th2'' = cos beta th1'' / D - cos beta sin^2 beta sin(2 th1) th1'^2 / D^2.
inline HookeExact hookeExact(const HookeGeometry& g, const TimeValue& th) {
  const double cb = std::cos(g.beta), sb = std::sin(g.beta), c1 = std::cos(th.f);
  const double D = 1.0 - sb * sb * c1 * c1;
  HookeExact x;
  x.th2 = th.f + wrapAngle(std::atan2(std::sin(th.f), cb * c1) - th.f);
  x.w2 = cb * th.df / D;
  x.a2 = cb * th.ddf / D - cb * sb * sb * std::sin(2.0 * th.f) * th.df * th.df / (D * D);
  return x;
}

/// \brief A rough guess near the assembly at input angle \p th.
inline Eigen::VectorXd hookeGuess(const HookeGeometry& g, double th, double da = 0.03, double dx = 0.003) {
  using namespace hooke;
  const HookeExact x = hookeExact(g, TimeValue{th, 0.0, 0.0});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(12);
  setCoordinates(input, q, {dx, -dx, dx}, {kPi / 2 + da, kPi / 2 - da, th + da});
  setCoordinates(output, q, {-dx, dx, dx}, {g.beta - da, da, x.th2 - da});
  return q;
}

// ---------------------------------------------------------------------------------------------------
// Boom lifted by a hydraulic cylinder: one body on a revolute to ground, and a distance driver from
// the ground anchor (0.5, 0, 0) to the boom point {0.3, 0, 0}: reachable lengths 0.2 .. 0.8.
// ---------------------------------------------------------------------------------------------------

/// \brief Bodies of the boom.
namespace boom {
constexpr Ground ground;
constexpr Body<0, Cardan123> arm;
}  // namespace boom

/// \brief The boom with a cylinder of length length(t) ("cylinder").
template <class F>
auto makeBoom(F length) {
  using namespace boom;
  return makeSystem(Revolute(ground, arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("boom pin"),
                    DistanceDriver(ground, arm, {0.5, 0, 0}, {0.3, 0, 0}, std::move(length)).named("cylinder"));
}

/// \brief The boom at angle \p th.
inline Eigen::VectorXd boomGuess(double th) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  setCoordinates(boom::arm, q, {0, 0, 0}, {0, 0, th});
  return q;
}

// ---------------------------------------------------------------------------------------------------
// Checks shared by the solver tests.
// ---------------------------------------------------------------------------------------------------

/// \brief Residual tolerance every solved step must meet (the solver's default is 1e-12).
constexpr double kStepResidual = 1e-10;

/// \brief Checks the bookkeeping of a successful simulation over \p expectedSteps points.
inline void checkSimulation(const SimulationResult& run, const SolverOptions& opt, int expectedSteps) {
  INFO(run.error());
  REQUIRE(static_cast<bool>(run));
  REQUIRE(run.report.status == Status::Success);
  REQUIRE(run.error().empty());
  REQUIRE(static_cast<int>(run.steps.size()) == expectedSteps);
  int total = 0, most = 0;
  double worst = 0.0;
  for (const State& s : run.steps) {
    CHECK(s.residual <= kStepResidual);
    CHECK(s.residual <= opt.residualTolerance);
    CHECK(s.iterations >= 0);
    CHECK(s.iterations <= opt.maxIterations);
    total += s.iterations;
    most = std::max(most, s.iterations);
    worst = std::max(worst, s.residual);
  }
  CHECK(run.totalIterations == total);
  CHECK(run.maxIterations == most);
  CHECK(run.maxResidual == worst);
  CHECK(run.maxResidual <= kStepResidual);
  CHECK(run.maxIterations <= opt.maxIterations);
  // the rough guess needs at least one correction at the first point
  CHECK(run.steps.front().iterations >= 1);
  CHECK(run.report.residual <= opt.residualTolerance);
}

/// \brief ||a - b||_inf / ||a||_inf (absolute when a is zero).
inline double relativeDifference(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double scale = a.lpNorm<Eigen::Infinity>();
  const double diff = (a - b).lpNorm<Eigen::Infinity>();
  return scale > 0.0 ? diff / scale : diff;
}

/// \brief Checks that two simulations over the same grid agree step by step to \p tol relative
///        (q, qdot and qddot each relative to their own max-norm).
inline void checkAgreement(const SimulationResult& a, const SimulationResult& b, double tol) {
  REQUIRE(a.steps.size() == b.steps.size());
  double dq = 0.0, dqd = 0.0, dqdd = 0.0;
  for (std::size_t k = 0; k < a.steps.size(); ++k) {
    REQUIRE(a.steps[k].t == b.steps[k].t);
    dq = std::max(dq, relativeDifference(a.steps[k].q, b.steps[k].q));
    dqd = std::max(dqd, relativeDifference(a.steps[k].qd, b.steps[k].qd));
    dqdd = std::max(dqdd, relativeDifference(a.steps[k].qdd, b.steps[k].qdd));
  }
  CHECK(dq <= tol);
  CHECK(dqd <= tol);
  CHECK(dqdd <= tol);
}

/// \brief Runs the same simulation with OtherPolicy<Policy> (same options and grid) and checks that it
///        succeeds step by step and agrees with \p run to round-off (1e-12 relative).
template <class Policy, class Sys>
void checkOtherPolicyAgrees(const Sys& sys, const SolverOptions& opt, const Eigen::VectorXd& guess,
                            const TimeGrid& grid, const SimulationResult& run) {
  KinematicSolver<Sys, OtherPolicy<Policy>> other(sys, opt);
  const SimulationResult run2 = other.simulate(guess, grid);
  checkSimulation(run2, opt, grid.size());
  checkAgreement(run, run2, 1e-12);
}

/// \brief The numerical rank of \f$\Phi_q\f$ at (q, t), by Eigen's full-pivoting LU.
template <class Sys>
int jacobianRank(const Sys& sys, const Eigen::VectorXd& q, double t) {
  typename Sys::Data data;
  sys.evaluate(q, t, kEvalJacobian, data);
  return static_cast<int>(Eigen::FullPivLU<Eigen::MatrixXd>(data.J).rank());
}

/// \brief Max-norm of \f$\Phi\f$ at (q, t), evaluated afresh (independent of the solver's report).
template <class Sys>
double residualAt(const Sys& sys, const Eigen::VectorXd& q, double t) {
  typename Sys::Data data;
  sys.evaluate(q, t, kEvalPhi, data);
  return data.phi.template lpNorm<Eigen::Infinity>();
}

}  // namespace mbkin_test
