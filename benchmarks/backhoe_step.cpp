// One full kinematic step of the backhoe (predictor, position Newton to 1e-12, velocity and
// acceleration) per linear-algebra policy and Newton step; the dense Eigen LU path is the baseline.
//
//   backhoe_step --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//                --benchmark_out=step.json --benchmark_out_format=json   (one command line)
//
// Names: step/<policy>/<lu|inverse>; step/runtime-<policy>/<lu|inverse> solve the same constraints as
// a RuntimeSystem (toRuntimeSystem), the path of a model loaded at run time. Each benchmark iteration
// advances the digging cycle by 1 ms from the last solved state (wrapping round at the end of the
// cycle), exactly as a simulation does.
// step/sparse-structural/lu is the sparse policy held to the compile-time pattern (useNumericZeros
// off): what a model without numeric zeros (a truly spatial one) would get. step/klu/lu and
// step/klu-structural/lu (built when SuiteSparse KLU is found) are the same steps with KLU behind the
// policy interface (klu_policy.hpp), the numeric zeros left out or not. step/opencl-cpu/* and
// step/opencl-gpu/* (built with mbkin::opencl) are the OpenCL policies: the products of the Newton
// step (the kept inverse's, and the refinement's) on the device, the LU on the host.
//
// step/fourbar-<policy>/lu: a full step of examples/fourbar's four-bar (18 coordinates) at 1 ms along
// its crank revolution: the mechanism that chose the solver's default policy (design.md).
//
// iteration/<policy>/<lu|inverse>: one Newton iteration in context, at the predicted pose of a step
// in the reach-out phase: evaluate Phi and Phi_q, factorize, solve (lu), or evaluate Phi and apply
// the kept inverse (inverse, the paper's product).
#include <benchmark/benchmark.h>

#include <mbkin/mbkin.hpp>
#include <mbkin/system/runtime_system.hpp>
#include <type_traits>

#include "backhoe_model.hpp"
#ifdef MBKIN_HAVE_KLU
#include "klu_policy.hpp"
#endif
#ifdef MBKIN_BENCH_OPENCL
#include <mbkin/opencl/opencl.hpp>
#endif

namespace {

using namespace mbkin;

// The backhoe as the compile-time system, or (Sys = RuntimeSystem) as the run-time system of the
// same constraints (toRuntimeSystem).
template <class Sys>
Sys backhoeSystem() {
  if constexpr (std::is_same_v<Sys, RuntimeSystem>)
    return toRuntimeSystem(backhoe::makeDiggingBackhoe());
  else
    return backhoe::makeDiggingBackhoe();
}

template <class Policy, class Sys = backhoe::DiggingBackhoe>
void fullStep(benchmark::State& st, NewtonStep stepKind, Policy policy = Policy()) {
  const Sys sys = backhoeSystem<Sys>();
  SolverOptions opt;
  opt.step = stepKind;
  KinematicSolver<Sys, Policy> solver(sys, std::move(policy), opt);
  constexpr double h = 1e-3;
  const int steps = static_cast<int>(backhoe::kCycleDuration / h);
  State start;
  start.q = backhoe::initialGuess(1.676, 1.581, 1.459);
  if (!solver.solve(start, 0.0)) {
    st.SkipWithError("the backhoe does not assemble at t = 0");
    return;
  }
  State s = start;
  int k = 0;
  long iterations = 0;
  for (auto _ : st) {
    if (++k > steps) {  // wrap round: back to the start of the cycle
      k = 1;
      s = start;
    }
    const double t = k * h;
    s.q += h * s.qd + (0.5 * h * h) * s.qdd;
    const SolveReport rep = solver.solve(s, t);
    if (!rep) {
      st.SkipWithError(rep.message.c_str());
      return;
    }
    iterations += rep.iterations;
    benchmark::DoNotOptimize(s.qdd.data());
  }
  st.counters["newton_iterations_per_step"] = static_cast<double>(iterations) / static_cast<double>(st.iterations());
}

// The four-bar of examples/fourbar, one full step per iteration around its crank revolution.
template <class Policy>
void fourBarStep(benchmark::State& st) {
  constexpr Ground ground;
  constexpr Body<0, Cardan123> crank;
  constexpr Body<1, Cardan123> coupler;
  constexpr Body<2, Cardan123> rocker;
  constexpr double kOB = 0.05, kBC = 0.15, kDC = 0.09, kOD = 0.12;
  const auto sys = makeSystem(Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("O"),
                              Spherical(crank, coupler, {kOB, 0, 0}, {0, 0, 0}).named("B"),
                              Universal(coupler, rocker, {kBC, 0, 0}, {kDC, 0, 0}, axisY, axisZ).named("C"),
                              Revolute(ground, rocker, {kOD, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("D"),
                              RotationDriver(ground, crank, axisZ, linear(0.5, 10.0)).named("crank motor"));
  KinematicSolver<std::decay_t<decltype(sys)>, Policy> solver(sys);
  State start;
  start.q = Eigen::VectorXd::Zero(18);
  setCoordinates(crank, start.q, {0, 0, 0}, {0, 0, 0.5});
  setCoordinates(coupler, start.q, {0.044, 0.024, 0}, {0, 0, 0.3});
  setCoordinates(rocker, start.q, {kOD, 0, 0}, {0, 0, 1.6});
  if (!solver.solve(start, 0.0)) {
    st.SkipWithError("the four-bar does not assemble at t = 0");
    return;
  }
  constexpr double h = 1e-3;
  constexpr int steps = 628;  // one revolution at 10 rad/s
  State s = start;
  int k = 0;
  for (auto _ : st) {
    if (++k > steps) {
      k = 1;
      s = start;
    }
    s.q += h * s.qd + (0.5 * h * h) * s.qdd;
    const SolveReport rep = solver.solve(s, k * h);
    if (!rep) {
      st.SkipWithError(rep.message.c_str());
      return;
    }
    benchmark::DoNotOptimize(s.qdd.data());
  }
}

// One Newton iteration at the predicted pose of the step to t = 1.001 s (reach-out phase).
template <class Policy>
void newtonIteration(benchmark::State& st, NewtonStep stepKind) {
  using Sys = backhoe::DiggingBackhoe;
  const auto sys = backhoe::makeDiggingBackhoe();
  KinematicSolver<Sys, Policy> solver(sys);
  constexpr double h = 1e-3, t0 = 1.0;
  const SimulationResult run = solver.simulate(backhoe::initialGuess(1.676, 1.581, 1.459), TimeGrid{0.0, t0, h});
  if (!run) {
    st.SkipWithError(run.error().c_str());
    return;
  }
  const State& s = run.steps.back();
  const Eigen::VectorXd predicted = s.q + h * s.qd + (0.5 * h * h) * s.qdd;
  Policy policy;
  if constexpr (detail::TakesPattern<Policy, Sys>::value)
    policy.setPattern(Sys::kCoordinates, Sys::kJacobianEntries);
  else
    policy.resize(Sys::kCoordinates);
  Sys::Data data;
  sys.evaluate(predicted, t0 + h, kEvalPhi | kEvalJacobian, data);
  if (stepKind == NewtonStep::InverseJacobian ? !(policy.invert(data.J) > 0.0) : !(policy.factorize(data.J) > 0.0)) {
    st.SkipWithError("singular Jacobian at the predicted pose");
    return;
  }
  Eigen::VectorXd q = predicted, dq(Sys::kCoordinates);
  for (auto _ : st) {
    q = predicted;
    if (stepKind == NewtonStep::LUSolve) {
      sys.evaluate(q, t0 + h, kEvalPhi | kEvalJacobian, data);
      policy.factorize(data.J);
      policy.solve(data.phi, dq);
    } else {
      sys.evaluate(q, t0 + h, kEvalPhi, data);
      policy.applyInverse(data.phi, dq);
    }
    q -= dq;
    benchmark::DoNotOptimize(q.data());
  }
}

#ifdef MBKIN_BENCH_OPENCL
// The OpenCL policies (products on the device, factorizations on the host): skipped, with the
// reason, where there is no device of the kind.
template <class Policy>
void openclStep(benchmark::State& st, NewtonStep stepKind) {
  try {
    Policy policy;
    fullStep<Policy>(st, stepKind, std::move(policy));
  } catch (const opencl::Error& e) {
    st.SkipWithError(e.what());
  }
}
#endif

void registerAll() {
  const std::pair<const char*, NewtonStep> kinds[] = {{"lu", NewtonStep::LUSolve}, {"inverse", NewtonStep::InverseJacobian}};
  for (const auto& [name, kind] : kinds) {
    const NewtonStep k = kind;
    benchmark::RegisterBenchmark((std::string("step/eigen/") + name).c_str(),
                                 [k](benchmark::State& st) { fullStep<EigenPolicy>(st, k); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string("step/classical/") + name).c_str(),
                                 [k](benchmark::State& st) { fullStep<ClassicalPolicy>(st, k); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string("step/sparse/") + name).c_str(),
                                 [k](benchmark::State& st) { fullStep<SparseLUPolicy>(st, k); })
        ->Unit(benchmark::kMicrosecond);
    // the same constraints as a RuntimeSystem (a model loaded at run time)
    benchmark::RegisterBenchmark((std::string("step/runtime-sparse/") + name).c_str(),
                                 [k](benchmark::State& st) { fullStep<SparseLUPolicy, RuntimeSystem>(st, k); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string("step/runtime-eigen/") + name).c_str(),
                                 [k](benchmark::State& st) { fullStep<EigenPolicy, RuntimeSystem>(st, k); })
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::RegisterBenchmark("step/fourbar-sparse/lu", fourBarStep<SparseLUPolicy>)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("step/fourbar-eigen/lu", fourBarStep<EigenPolicy>)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("step/fourbar-classical/lu", fourBarStep<ClassicalPolicy>)->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("step/sparse-structural/lu", [](benchmark::State& st) {
    SparseLUPolicy structural;
    structural.useNumericZeros(false);
    fullStep<SparseLUPolicy>(st, NewtonStep::LUSolve, structural);
  })->Unit(benchmark::kMicrosecond);
#ifdef MBKIN_BENCH_OPENCL
  for (const auto& [name, kind] : kinds) {
    const NewtonStep k = kind;
    // wall time: the device's work (and PoCL's threads) is not the calling thread's CPU time
    benchmark::RegisterBenchmark((std::string("step/opencl-cpu/") + name).c_str(),
                                 [k](benchmark::State& st) { openclStep<OpenCLCpu>(st, k); })
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
    benchmark::RegisterBenchmark((std::string("step/opencl-gpu/") + name).c_str(),
                                 [k](benchmark::State& st) { openclStep<OpenCLGpu>(st, k); })
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
  }
#endif
#ifdef MBKIN_HAVE_KLU
  // the peer: SuiteSparse KLU behind the same policy interface (klu_policy.hpp)
  benchmark::RegisterBenchmark("step/klu/lu", [](benchmark::State& st) {
    fullStep<KluPolicy>(st, NewtonStep::LUSolve);
  })->Unit(benchmark::kMicrosecond);
  benchmark::RegisterBenchmark("step/klu-structural/lu", [](benchmark::State& st) {
    fullStep<KluPolicy>(st, NewtonStep::LUSolve, KluPolicy(false));
  })->Unit(benchmark::kMicrosecond);
#endif
  for (const auto& [name, kind] : kinds) {
    const NewtonStep k = kind;
    benchmark::RegisterBenchmark((std::string("iteration/eigen/") + name).c_str(),
                                 [k](benchmark::State& st) { newtonIteration<EigenPolicy>(st, k); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string("iteration/classical/") + name).c_str(),
                                 [k](benchmark::State& st) { newtonIteration<ClassicalPolicy>(st, k); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark((std::string("iteration/sparse/") + name).c_str(),
                                 [k](benchmark::State& st) { newtonIteration<SparseLUPolicy>(st, k); })
        ->Unit(benchmark::kMicrosecond);
  }
#ifdef MBKIN_HAVE_KLU
  benchmark::RegisterBenchmark("iteration/klu/lu", [](benchmark::State& st) {
    newtonIteration<KluPolicy>(st, NewtonStep::LUSolve);
  })->Unit(benchmark::kMicrosecond);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  registerAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
