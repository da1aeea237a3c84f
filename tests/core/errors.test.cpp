// One error hierarchy: every exception mbkin throws is an mbkin::Error, so one
// `catch (const mbkin::Error&)` sees all of them, and its message names the cause. One representative
// of every thrower: a joint, a driver, a time function, an input slot and a time grid refused at
// construction (ModelError); geometry variants on a system type that cannot take them (ModelError);
// an elimination plan of a singular matrix (ModelError); a time outside a function's range
// (TimeRangeError); a missing input slot (InputError); a system evaluation that fails
// (EvaluationError, naming the constraint). And the other side of the rule: simulate() and
// simulateMonitored() return Status::InvalidInput for the time grid that TimeGrid::size() refuses.
// The OpenCL layer's opencl::Error is checked in tests/opencl/device.test.cpp, which links
// mbkin::opencl.
#include <catch2/catch.hpp>
#include <mbkin/analysis/monitor.hpp>
#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/linalg/elimination.hpp>
#include <mbkin/time/input.hpp>

#include <Eigen/Core>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using Catch::Matchers::Contains;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

// Runs \p f, which must throw; returns the message of what `catch (const mbkin::Error&)` caught, or
// a note saying that nothing, or something else, was thrown.
template <class F>
std::string caughtAsMbkinError(F&& f) {
  try {
    f();
  } catch (const mbkin::Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an mbkin::Error: ") + e.what();
  }
  return "nothing was thrown";
}

// Runs \p f, which must throw exactly an \p E (or a type derived from it).
template <class E, class F>
bool throwsAs(F&& f) {
  try {
    f();
  } catch (const E&) {
    return true;
  } catch (...) {
    return false;
  }
  return false;
}

struct Entry {
  int row, col;
};

}  // namespace

static_assert(std::is_base_of_v<std::runtime_error, mbkin::Error>);
static_assert(std::is_base_of_v<mbkin::Error, ModelError>);
static_assert(std::is_base_of_v<mbkin::Error, TimeRangeError>);
static_assert(std::is_base_of_v<mbkin::Error, InputError>);
static_assert(std::is_base_of_v<mbkin::Error, EvaluationError>);
// a bad time, a missing input and a failed evaluation are not faults of the model's data
static_assert(!std::is_base_of_v<ModelError, TimeRangeError>);
static_assert(!std::is_base_of_v<ModelError, InputError>);
static_assert(!std::is_base_of_v<ModelError, EvaluationError>);

TEST_CASE("model-construction errors are ModelErrors that name the type and the parameter", "[core][errors]") {
  const Body<0> b0;
  const Body<1> b1;
  const Vec3 zero = Vec3::Zero();
  const Vec3 nanPoint(kNaN, 0.0, 0.0);

  SECTION("a joint") {
    const auto make = [&] { return Spherical(b0, b1, nanPoint, zero); };
    CHECK(throwsAs<ModelError>(make));
    CHECK_THAT(caughtAsMbkinError(make), Contains("Spherical") && Contains("point s_i"));
  }
  SECTION("a driver") {
    const auto make = [&] { return RotationDriver(b0, b1, zero, linear(0.0, 1.0)); };
    CHECK(throwsAs<ModelError>(make));
    CHECK_THAT(caughtAsMbkinError(make), Contains("RotationDriver") && Contains("zero length"));
  }
  SECTION("a time function") {
    const auto make = [] { return smoothStep(1.0, 0.0, 1.0, 2.0); };
    CHECK(throwsAs<ModelError>(make));
    CHECK_THAT(caughtAsMbkinError(make), Contains("mbkin::smoothStep") && Contains("t1 must be greater than t0"));
    const auto spline = [] { return cubicSpline({0.0, 1.0, 1.0}, {0.0, 1.0, 2.0}); };
    CHECK(throwsAs<ModelError>(spline));
    CHECK_THAT(caughtAsMbkinError(spline), Contains("mbkin::cubicSpline") && Contains("strictly increasing"));
  }
  SECTION("an input slot") {
    const auto make = [] { return input(-1); };
    CHECK(throwsAs<ModelError>(make));
    CHECK_THAT(caughtAsMbkinError(make), Contains("mbkin::input") && Contains("the slot must be 0 or more"));
  }
  SECTION("a time grid") {
    const TimeGrid grid{0.0, 1.0, -0.01};
    const auto count = [&] { return grid.size(); };
    CHECK(throwsAs<ModelError>(count));
    CHECK_THAT(caughtAsMbkinError(count), Contains("mbkin::TimeGrid") && Contains("dt > 0"));
  }
  SECTION("an elimination plan of a singular matrix") {
    // column 1 has no entry: no pivot can be found for it
    const std::vector<Entry> entries{{0, 0}, {1, 0}};
    const Eigen::MatrixXd J = Eigen::MatrixXd::Identity(2, 2);
    const auto plan = [&] { return analyseElimination(2, entries, J); };
    CHECK(throwsAs<ModelError>(plan));
    CHECK_THAT(caughtAsMbkinError(plan), Contains("mbkin::analyseElimination") && Contains("singular"));
  }
}

TEST_CASE("geometry variants of a system type that cannot be assigned are a ModelError", "[core][errors]") {
  const mbkin_test::SliderCrankGeometry g;
  // a capturing lambda has no copy assignment, so neither has the system that holds it
  const double rate = 1.0;
  const auto sys = mbkin_test::makeSliderCrank(g, timeFunction([rate](double t) { return TimeValue{rate * t, rate, 0.0}; }));
  using Sys = std::decay_t<decltype(sys)>;
  static_assert(!std::is_copy_assignable_v<Sys>);
  BatchSolver<Sys> solver(sys);
  BatchInputs in;
  in.times = Eigen::VectorXd::LinSpaced(2, 0.1, 0.2);
  in.guess = mbkin_test::sliderCrankGuess(g, 0.1);
  const std::vector<Sys> variants{sys, sys};
  const auto solve = [&] { return solver.solve(in, variants); };
  CHECK(throwsAs<ModelError>(solve));
  CHECK_THAT(caughtAsMbkinError(solve), Contains("mbkin::BatchVariants") && Contains("copy-assignable"));
}

TEST_CASE("evaluation errors are mbkin::Errors that name the cause", "[core][errors]") {
  const mbkin_test::SliderCrankGeometry g;

  SECTION("a time outside a time function's range: TimeRangeError") {
    const CubicSpline spline = cubicSpline({0.0, 1.0}, {0.0, 1.0});
    const auto at = [&] { return spline(2.0); };
    CHECK(throwsAs<TimeRangeError>(at));
    CHECK_THAT(caughtAsMbkinError(at), Contains("mbkin::CubicSpline") && Contains("t = 2") &&
                                            Contains("outside the spline range [0, 1]"));
    const auto nan = [] { return harmonic(1.0, 1.0)(kNaN); };
    CHECK(throwsAs<TimeRangeError>(nan));
    CHECK_THAT(caughtAsMbkinError(nan), Contains("time t must be finite"));
  }
  SECTION("an input slot the pose does not give: InputError") {
    const double values[1] = {0.25};
    const detail::InputFrame frame{values, nullptr, nullptr, 1};
    const auto at = [&] { return input(3)(0.0, &frame); };
    CHECK(throwsAs<InputError>(at));
    CHECK_THAT(caughtAsMbkinError(at), Contains("input slot 3 is not given") && Contains("1 input values"));
  }
  SECTION("a system evaluation: EvaluationError, naming the constraint and the cause") {
    const auto sys = mbkin_test::makeSliderCrank(g, cubicSpline({0.0, 1.0}, {0.0, 1.0}));
    using Sys = std::decay_t<decltype(sys)>;
    typename Sys::Data data;
    const Eigen::VectorXd q = mbkin_test::sliderCrankGuess(g, 0.5);
    const auto evaluate = [&] { sys.evaluate(q, 3.0, kEvalPhi, data); };
    CHECK(throwsAs<EvaluationError>(evaluate));
    CHECK_THAT(caughtAsMbkinError(evaluate), Contains("crank drive") && Contains("t = 3") &&
                                                  Contains("outside the spline range"));

    const auto driven = mbkin_test::makeSliderDrivenSliderCrank(g, input(2));
    typename std::decay_t<decltype(driven)>::Data drivenData;
    const double values[1] = {0.2};
    const detail::InputFrame frame{values, nullptr, nullptr, 1};
    drivenData.inputs = &frame;
    const auto missing = [&] { driven.evaluate(q, 0.0, kEvalPhi, drivenData); };
    CHECK(throwsAs<EvaluationError>(missing));
    CHECK_THAT(caughtAsMbkinError(missing), Contains("slider drive") && Contains("input slot 2 is not given"));
  }
}

TEST_CASE("a solve returns a status where construction would throw: a bad time grid", "[core][errors]") {
  const mbkin_test::SliderCrankGeometry g;
  const auto sys = mbkin_test::makeSliderCrank(g, linear(0.3, 1.0));
  using Sys = std::decay_t<decltype(sys)>;
  KinematicSolver<Sys> solver(sys);
  const TimeGrid grid{0.0, 1.0, 0.0};
  REQUIRE(throwsAs<ModelError>([&] { return grid.size(); }));
  const Eigen::VectorXd guess = mbkin_test::sliderCrankGuess(g, 0.3);
  SimulationResult run;
  REQUIRE_NOTHROW(run = solver.simulate(guess, grid));
  CHECK(run.report.status == Status::InvalidInput);
  CHECK_THAT(run.error(), Contains("mbkin::TimeGrid"));
  MonitoredRun monitored;
  REQUIRE_NOTHROW(monitored = simulateMonitored(solver, guess, grid));
  CHECK(monitored.report.status == Status::InvalidInput);
  CHECK_THAT(monitored.report.message, Contains("mbkin::TimeGrid: needs finite t0 <= t1 and dt > 0"));
}
