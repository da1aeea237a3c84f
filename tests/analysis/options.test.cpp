// Every option struct is checked at the door (issue 17): BatchOptions, AssemblyOptions and
// MonitorOptions as SolverOptions already is, the field named, before any work.
#include <catch2/catch.hpp>

#include <limits>

#include <mbkin/analysis.hpp>
#include <mbkin/batch/batch_solver.hpp>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

TEST_CASE("unusable BatchOptions refuse the batch, naming the field", "[analysis][options]") {
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, input(0));
  BatchInputs in;
  in.inputs = Eigen::MatrixXd::Constant(1, 4, 0.5);
  in.guess = sliderCrankGuess(g, 0.5);
  CHECK(checkOptions(BatchOptions{}).empty());
  struct Case {
    BatchOptions o;
    const char* field;
  };
  std::vector<Case> cases(4);
  cases[0].o.threads = -1;
  cases[0].field = "BatchOptions::threads is -1";
  cases[1].o.threads = 100000;
  cases[1].field = "BatchOptions::threads is 100000";
  cases[2].o.minPosesPerThread = 0;
  cases[2].field = "BatchOptions::minPosesPerThread is 0";
  cases[3].o.solver.residualTolerance = kNaN;
  cases[3].field = "BatchOptions::solver: SolverOptions::residualTolerance is nan";
  for (const Case& c : cases) {
    const BatchResult r = BatchSolver<std::decay_t<decltype(sys)>>(sys, c.o).solve(in);
    INFO(r.error);
    CHECK(r.size() == 0);
    CHECK_THAT(r.error, Contains(c.field));
    CHECK(checkOptions(c.o) == r.error.substr(std::string("mbkin::BatchSolver: ").size()));
  }
  const BatchResult ok = BatchSolver<std::decay_t<decltype(sys)>>(sys).solve(in);
  CHECK(ok.error.empty());
  CHECK(ok.size() == 4);
}

TEST_CASE("unusable AssemblyOptions and MonitorOptions are InvalidInput naming the field", "[analysis][options]") {
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, linear(0.5, 1.0));
  CHECK(checkOptions(AssemblyOptions{}).empty());
  CHECK(checkOptions(MonitorOptions{}).empty());
  {
    AssemblyOptions o;
    o.maxRotationStep = -0.1;
    Eigen::VectorXd q = sliderCrankGuess(g, 0.5);
    const Eigen::VectorXd before = q;
    const AssemblyReport r = assemble(sys, q, 0.0, o);
    CHECK(r.report.status == Status::InvalidInput);
    CHECK_THAT(r.report.message, Contains("AssemblyOptions::maxRotationStep is -0.1"));
    CHECK(q == before);  // nothing was iterated
    o = AssemblyOptions{};
    o.maxIterations = -5;
    CHECK_THAT(assemble(sys, q, 0.0, o).report.message, Contains("AssemblyOptions::maxIterations is -5"));
    o = AssemblyOptions{};
    o.initialDamping = kNaN;
    CHECK_THAT(checkOptions(o), Contains("AssemblyOptions::initialDamping is nan"));
  }
  {
    MonitorOptions o;
    o.lockUpReciprocalCondition = 2.0;
    KinematicSolver<std::decay_t<decltype(sys)>> solver(sys);
    const MonitoredRun r = simulateMonitored(solver, sliderCrankGuess(g, 0.5), TimeGrid{0.0, 0.1, 0.01}, o);
    CHECK(r.report.status == Status::InvalidInput);
    CHECK(r.steps == 0);
    CHECK_THAT(r.report.message, Contains("MonitorOptions::lockUpReciprocalCondition is 2"));
    o = MonitorOptions{};
    o.involvedShare = kNaN;
    CHECK_THAT(checkOptions(o), Contains("MonitorOptions::involvedShare is nan"));
  }
}

TEST_CASE("the SolverOptions fields docs/robustness.md lists are refused with the documented text", "[analysis][options]") {
  // docs/robustness.md, "Hostile input": each unusable value is InvalidInput before any iteration, and
  // checkOptions() words it the same way; the message of a NaN tolerance is quoted there in full
  const SliderCrankGeometry g;
  const auto sys = makeSliderCrank(g, linear(0.3, 1.0));
  struct Case {
    const char* text;
    void (*set)(SolverOptions&);
  };
  const Case cases[] = {
      {"SolverOptions::residualTolerance is nan: it must be a finite number > 0",
       [](SolverOptions& o) { o.residualTolerance = kNaN; }},
      {"SolverOptions::refreshRatio is 1.5", [](SolverOptions& o) { o.refreshRatio = 1.5; }},
      {"SolverOptions::singularTolerance is 1", [](SolverOptions& o) { o.singularTolerance = 1.0; }},
      {"SolverOptions::conditionCheck is 1.5: it must be in [0, 1]", [](SolverOptions& o) { o.conditionCheck = 1.5; }},
      {"SolverOptions::conditionCheck is -0.1", [](SolverOptions& o) { o.conditionCheck = -0.1; }},
      {"SolverOptions::resultTolerance is 0: it must be a finite number > 0",
       [](SolverOptions& o) { o.resultTolerance = 0.0; }},
      {"SolverOptions::maxStoredBytes is -1", [](SolverOptions& o) { o.maxStoredBytes = -1.0; }},
      {"SolverOptions::maxStoredBytes is nan", [](SolverOptions& o) { o.maxStoredBytes = kNaN; }},
  };
  for (const Case& c : cases) {
    SolverOptions o;
    c.set(o);
    INFO(c.text);
    CHECK_THAT(checkOptions(o), Contains(c.text));
    KinematicSolver<std::decay_t<decltype(sys)>> solver(sys, o);
    Eigen::VectorXd q = sliderCrankGuess(g, 0.3);
    const SolveReport rep = solver.solvePosition(q, 0.0);
    CHECK(rep.status == Status::InvalidInput);
    CHECK(rep.iterations == 0);
    CHECK_THAT(rep.message, Contains(checkOptions(o)));
  }
  // the edges of the ranges are usable: conditionCheck 0 (off) and 1, refreshRatio 1, maxStoredBytes 0
  SolverOptions edge;
  edge.conditionCheck = 0.0;
  edge.refreshRatio = 1.0;
  edge.maxStoredBytes = 0.0;
  CHECK(checkOptions(edge).empty());
  edge.conditionCheck = 1.0;
  CHECK(checkOptions(edge).empty());
}

TEST_CASE("the defaults docs/robustness.md states are the options' defaults", "[analysis][options]") {
  // a default changed in the code without the documentation fails here
  const SolverOptions s;
  CHECK(s.residualTolerance == 1e-12);
  CHECK(s.conditionCheck == 1e-2);
  CHECK(s.resultTolerance == 1e-6);
  CHECK(s.maxStoredBytes == 4.0 * 1024 * 1024 * 1024);  // 4 GiB
  const MonitorOptions m;
  CHECK(m.lockUpReciprocalCondition == 1e-9);
  CHECK(RedundancyOptions{}.relativeTolerance == 1e-9);  // checkRedundancy's rank: below 1e-9 of the largest
  CHECK(LeastSquaresOptions{}.relativeRankTolerance == 1e-9);
  const AssemblyOptions a;
  CHECK(a.maxTranslationStep == 0.05);
  CHECK(a.maxRotationStep == 0.15);
  const BatchOptions b;
  CHECK(b.threads == 0);
  BatchOptions most;
  most.threads = 4096;  // the largest count the documentation allows
  CHECK(checkOptions(most).empty());
  most.threads = 4097;
  CHECK_THAT(checkOptions(most), Contains("BatchOptions::threads is 4097"));
  CHECK_THAT(checkOptions(most), Contains("it must be 0 (one per hardware thread) or a count up to 4096"));
}
