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
