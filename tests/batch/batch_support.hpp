#pragma once
/// \file
/// \brief What the batch tests share: the backhoe driven by input slots, per-pose inputs over its
///        strokes, and the single-pose oracle (a plain KinematicSolver, one pose at a time).

#include <catch2/catch.hpp>
#include <mbkin/batch/batch_solver.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "backhoe_model.hpp"

namespace mbkin_batch_test {

using namespace mbkin;

/// \brief The backhoe whose three cylinder lengths are input slots 0, 1, 2.
inline auto makeInputBackhoe() { return backhoe::makeBackhoe(input(0), input(1), input(2)); }
/// \brief Its type.
using InputBackhoe = backhoe::BackhoeSystem<Input, Input, Input>;

/// \brief ||a - b||_inf / ||b||_inf (b's norm floored at 1e-300).
inline double relativeError(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / std::max(1e-300, b.lpNorm<Eigen::Infinity>());
}

/// \brief \p N random poses inside the working strokes (bucket clear of the toggle), with random
///        rates and second rates, and per-pose guesses a few millimetres and milliradians off the
///        planar assembly.
inline BatchInputs randomInputs(int N, unsigned seed, bool perPoseGuesses) {
  using namespace backhoe::geometry;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), r(-0.2, 0.2), e(-3e-3, 3e-3);
  BatchInputs in;
  in.inputs.resize(3, N);
  in.inputRates.resize(3, N);
  in.inputAccelerations.resize(3, N);
  const double lo[3] = {kBoomStroke.min + 0.02, kArmStroke.min + 0.02, kBucketWorkingMin + 0.02};
  const double hi[3] = {kBoomStroke.max - 0.02, kArmStroke.max - 0.02, kBucketStroke.max - 0.02};
  if (perPoseGuesses) in.guesses.resize(backhoe::kCoordinates, N);
  for (int k = 0; k < N; ++k) {
    for (int c = 0; c < 3; ++c) {
      in.inputs(c, k) = lo[c] + (hi[c] - lo[c]) * u(rng);
      in.inputRates(c, k) = r(rng);
      in.inputAccelerations(c, k) = r(rng);
    }
    if (perPoseGuesses) {
      Eigen::VectorXd g = backhoe::initialGuess(in.inputs(0, k), in.inputs(1, k), in.inputs(2, k));
      for (int i = 0; i < g.size(); ++i) g[i] += e(rng);
      in.guesses.col(k) = g;
    }
  }
  return in;
}

/// \brief \p N times spread over the digging cycle (first and last included), each with a guess a few
///        millimetres off the planar assembly of the cycle's lengths at that time.
inline BatchInputs diggingCycleInputs(int N) {
  const backhoe::DiggingCycle cycle = backhoe::diggingCycle();
  BatchInputs in;
  in.times.resize(N);
  in.guesses.resize(backhoe::kCoordinates, N);
  for (int k = 0; k < N; ++k) {
    const double t = backhoe::kCycleDuration * k / (N - 1);
    in.times[k] = t;
    in.guesses.col(k) = backhoe::initialGuess(cycle.boom(t).f + 2e-3, cycle.arm(t).f - 2e-3, cycle.bucket(t).f + 1e-3);
  }
  return in;
}

/// \brief Pose \p k solved alone by a fresh KinematicSolver<Sys, Policy> from the same guess.
template <class Policy, class Sys>
SolveReport solveAlone(const Sys& sys, const BatchInputs& in, Eigen::Index k, State& s,
                       const SolverOptions& opt = {}) {
  KinematicSolver<Sys, Policy> solver(sys, opt);
  s.q = in.guesses.size() > 0 ? Eigen::VectorXd(in.guesses.col(k)) : in.guess;
  const double t = in.times.size() > 0 ? in.times[k] : 0.0;
  if (in.inputs.size() == 0) return solver.solve(s, t);
  solver.setInputs(in.inputs.col(k).data(), static_cast<int>(in.inputs.rows()),
                   in.inputRates.size() > 0 ? in.inputRates.col(k).data() : nullptr,
                   in.inputAccelerations.size() > 0 ? in.inputAccelerations.col(k).data() : nullptr);
  return solver.solve(s, t);
}

/// \brief The largest relative difference of q, qd and qdd over the solved poses of \p res against
///        each pose solved alone with Policy; also checks that the statuses agree.
template <class Policy, class Sys>
double worstAgainstAlone(const Sys& sys, const BatchInputs& in, const BatchResult& res) {
  double worst = 0.0;
  for (Eigen::Index k = 0; k < res.size(); ++k) {
    State s;
    const SolveReport rep = solveAlone<Policy>(sys, in, k, s);
    INFO("pose " << k << ": " << rep.message << " / " << res.messages[static_cast<std::size_t>(k)]);
    REQUIRE(rep.status == res.status[static_cast<std::size_t>(k)]);
    if (!rep) continue;
    worst = std::max({worst, relativeError(res.q.col(k), s.q), relativeError(res.qd.col(k), s.qd),
                      relativeError(res.qdd.col(k), s.qdd)});
  }
  return worst;
}

/// \brief \p N pin layouts with every pin moved by a uniform error of up to \p tol metres in each
///        planar coordinate (and the two link lengths likewise): a Monte-Carlo tolerance set.
inline std::vector<backhoe::PinLayout> pinLayouts(int N, unsigned seed, double tol) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-tol, tol);
  std::vector<backhoe::PinLayout> out(static_cast<std::size_t>(N));
  for (backhoe::PinLayout& p : out) {
    for (backhoe::PlanePoint* q : {&p.C, &p.D, &p.E, &p.F, &p.H, &p.G, &p.I, &p.K, &p.M, &p.L}) {
      q->x += u(rng);
      q->z += u(rng);
    }
    p.hLink += u(rng);
    p.sideLink += u(rng);
  }
  return out;
}

/// \brief The input-slot backhoe on each of \p layouts.
inline std::vector<InputBackhoe> backhoeVariants(const std::vector<backhoe::PinLayout>& layouts) {
  std::vector<InputBackhoe> out;
  for (const backhoe::PinLayout& p : layouts) out.push_back(backhoe::makeBackhoe(p, input(0), input(1), input(2)));
  return out;
}

/// \brief Like worstAgainstAlone, pose k solved alone on its own variant \p variants[k].
template <class Policy, class Sys>
double worstAgainstAloneVariants(const std::vector<Sys>& variants, const BatchInputs& in, const BatchResult& res) {
  REQUIRE(static_cast<Eigen::Index>(variants.size()) == res.size());
  double worst = 0.0;
  for (Eigen::Index k = 0; k < res.size(); ++k) {
    State s;
    const SolveReport rep = solveAlone<Policy>(variants[static_cast<std::size_t>(k)], in, k, s);
    INFO("pose " << k << ": " << rep.message << " / " << res.messages[static_cast<std::size_t>(k)]);
    REQUIRE(rep.status == res.status[static_cast<std::size_t>(k)]);
    if (!rep) continue;
    worst = std::max({worst, relativeError(res.q.col(k), s.q), relativeError(res.qd.col(k), s.qd),
                      relativeError(res.qdd.col(k), s.qdd)});
  }
  return worst;
}

/// \brief Two batches of the same inputs agree pose by pose in status and message; returns the largest
///        relative difference of q, qd and qdd over the solved poses.
inline double worstDeviceVsCpu(const BatchResult& dev, const BatchResult& cpu) {
  REQUIRE(dev.size() == cpu.size());
  double worst = 0.0;
  for (Eigen::Index k = 0; k < dev.size(); ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    INFO("pose " << k << ": " << dev.messages[kk] << " / " << cpu.messages[kk]);
    REQUIRE(dev.status[kk] == cpu.status[kk]);
    CHECK(dev.messages[kk] == cpu.messages[kk]);
    if (dev.status[kk] != Status::Success) continue;
    worst = std::max({worst, relativeError(dev.q.col(k), cpu.q.col(k)), relativeError(dev.qd.col(k), cpu.qd.col(k)),
                      relativeError(dev.qdd.col(k), cpu.qdd.col(k))});
  }
  return worst;
}

}  // namespace mbkin_batch_test
