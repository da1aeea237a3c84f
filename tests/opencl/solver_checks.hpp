// Whole-mechanism checks over an OpenCL policy, shared by tests/opencl (OpenCLCpu) and tests/gpu
// (OpenCLGpu): the shared mechanisms of tests/support/mechanisms.hpp against their closed forms and
// against the same simulation through EigenPolicy, step by step to 1e-12 relative, both Newton steps.
#pragma once

#include <catch2/catch.hpp>

#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/opencl/opencl.hpp>

#include <algorithm>
#include <cmath>

#include <mbkin/system/runtime_system.hpp>

#include "../support/mechanisms.hpp"

namespace mbkin_test {

constexpr double kAgreement = 1e-12;  // OpenCL against Eigen, relative, q, qd and qdd
constexpr double kOpenCLPositionTol = 1e-10;
constexpr double kOpenCLRateTol = 1e-9;

/// \brief Simulates sys over grid with Policy and with EigenPolicy; checks both runs and their agreement.
template <class Policy, class Sys>
SimulationResult simulateBoth(const Sys& sys, const Eigen::VectorXd& guess, const TimeGrid& grid, NewtonStep step) {
  INFO("policy " << Policy::kName << ", step " << stepName(step));
  SolverOptions opt;
  opt.step = step;
  KinematicSolver<Sys, Policy> solver(sys, opt);
  const SimulationResult run = solver.simulate(guess, grid);
  checkSimulation(run, opt, grid.size());
  // the products really ran on the device: the n-vectors went there and back
  CHECK(solver.policy().transfers().launches > 0);
  CHECK(solver.policy().transfers().bytesFromDevice > 0);
  KinematicSolver<Sys, EigenPolicy> reference(sys, opt);
  const SimulationResult ref = reference.simulate(guess, grid);
  checkSimulation(ref, opt, grid.size());
  checkAgreement(ref, run, kAgreement);
  return run;
}

/// \brief Slider-crank over a crank turn: closed form, and Eigen's answers.
template <class Policy>
void checkSliderCrankOver() {
  const SliderCrankGeometry g{0.05, 0.2, 0.01};
  const auto theta = linear(0.3, 2.0 * kPi);
  const auto sys = makeSliderCrank(g, theta);
  const TimeGrid grid{0.0, 1.0, 0.01};
  for (NewtonStep step : {NewtonStep::LUSolve, NewtonStep::InverseJacobian}) {
    const SimulationResult run = simulateBoth<Policy>(sys, sliderCrankGuess(g, theta(0.0).f), grid, step);
    double errX = 0.0, errV = 0.0, errA = 0.0;
    const double vScale = g.r * 2.0 * kPi, aScale = g.r * 4.0 * kPi * kPi;
    for (const State& s : run.steps) {
      const SliderCrankExact x = sliderCrankExact(g, theta(s.t));
      const BodyKinematics slider = s.body(slider_crank::slider);
      errX = std::max(errX, std::abs(slider.r.x() - x.x));
      errV = std::max(errV, std::abs(slider.rd.x() - x.xd) / vScale);
      errA = std::max(errA, std::abs(slider.rdd.x() - x.xdd) / aScale);
    }
    CHECK(errX <= kOpenCLPositionTol);
    CHECK(errV <= kOpenCLRateTol);
    CHECK(errA <= kOpenCLRateTol);
  }
}

/// \brief Four-bar crank-rocker with crank acceleration: Freudenstein's closed form, and Eigen's answers.
///        With \p Runtime, the same four-bar as a RuntimeSystem (toRuntimeSystem()): the policy takes a
///        system whose size is known at run time only.
template <class Policy, bool Runtime = false>
void checkFourBarOver() {
  const FourBarGeometry g;
  const auto theta = polynomial({0.5, 4.0, 6.0});
  const auto fixed = makeFourBar(g, theta);
  const auto sys = [&] {
    if constexpr (Runtime)
      return toRuntimeSystem(fixed);
    else
      return fixed;
  }();
  const TimeGrid grid{0.0, 0.8, 0.01};
  for (NewtonStep step : {NewtonStep::LUSolve, NewtonStep::InverseJacobian}) {
    const SimulationResult run = simulateBoth<Policy>(sys, fourBarGuess(g, theta(0.0).f), grid, step);
    double errAngle = 0.0, errW = 0.0, errAl = 0.0;
    for (const State& s : run.steps) {
      const TimeValue th = theta(s.t);
      const FourBarExact x = fourBarExact(g, th);
      const BodyKinematics rocker = s.body(four_bar::rocker);
      const double wScale = 1.0 + std::abs(th.df), aScale = 1.0 + th.df * th.df + std::abs(th.ddf);
      errAngle = std::max(errAngle, std::abs(wrapAngle(rocker.angles.z() - x.th4)));
      errW = std::max(errW, std::abs(rocker.omega.z() - x.w4) / wScale);
      errAl = std::max(errAl, std::abs(rocker.alpha.z() - x.a4) / aScale);
    }
    CHECK(errAngle <= kOpenCLPositionTol);
    CHECK(errW <= kOpenCLRateTol);
    CHECK(errAl <= kOpenCLRateTol);
  }
}

/// \brief Hooke-joint shafts: the Cardan relation, and Eigen's answers.
template <class Policy>
void checkHookeOver() {
  const HookeGeometry g;
  const auto theta = linear(0.2, 3.0);
  const auto sys = makeHooke(g, theta);
  const TimeGrid grid{0.0, 1.0, 0.02};
  for (NewtonStep step : {NewtonStep::LUSolve, NewtonStep::InverseJacobian}) {
    const SimulationResult run = simulateBoth<Policy>(sys, hookeGuess(g, theta(0.0).f), grid, step);
    double errW = 0.0;
    for (const State& s : run.steps) {
      const HookeExact x = hookeExact(g, theta(s.t));
      const BodyKinematics out = s.body(hooke::output);
      // the output turns about its own axis e2 at th2'
      errW = std::max(errW, (out.omega - g.outputAxis() * x.w2).template lpNorm<Eigen::Infinity>() / 3.0);
    }
    CHECK(errW <= kOpenCLRateTol);
  }
}

/// \brief Boom lifted by a cylinder: the end angle from the cylinder length, and Eigen's answers.
template <class Policy>
void checkBoomOver() {
  const auto sys = makeBoom(smoothStep(0.0, 0.35, 1.0, 0.65));
  const TimeGrid grid{0.0, 1.0, 0.02};
  // the cylinder from (0.5, 0) to the boom point at 0.3: length^2 = 0.34 - 0.3 cos th
  const double th0 = std::acos((0.34 - 0.35 * 0.35) / 0.3);
  for (NewtonStep step : {NewtonStep::LUSolve, NewtonStep::InverseJacobian}) {
    const SimulationResult run = simulateBoth<Policy>(sys, boomGuess(th0 + 0.05), grid, step);
    const double thEnd = std::acos((0.34 - 0.65 * 0.65) / 0.3);
    CHECK(std::abs(std::abs(run.steps.back().body(boom::arm).angles.z()) - thEnd) <= kOpenCLPositionTol);
  }
}

/// \brief The policy as a template argument (default-constructed) and as an object handed over.
template <class Policy>
void checkDropIn() {
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, constant(0.7));
  Eigen::VectorXd q = sliderCrankGuess(g, 0.7);
  KinematicSolver<std::decay_t<decltype(sys)>, Policy> a(sys);
  const SolveReport ra = a.solvePosition(q, 0.0);
  REQUIRE(ra);
  CHECK(std::abs(q[12] - sliderCrankExact(g, TimeValue{0.7, 0, 0}).x) <= kOpenCLPositionTol);

  mbkin::opencl::PolicyOptions o;
  o.tuning = mbkin::opencl::TuningSource::Defaults;
  KinematicSolver<std::decay_t<decltype(sys)>, Policy> b(sys, Policy(o));
  Eigen::VectorXd q2 = sliderCrankGuess(g, 0.7);
  REQUIRE(b.solvePosition(q2, 0.0));
  CHECK(relativeDifference(q, q2) <= kAgreement);
}

}  // namespace mbkin_test
