// Input time functions read the pose's input values from the solver's workspace
// (KinematicSolver::setInputs), not from ambient state: a slider-crank driven through input(0)
// solves like the same mechanism driven by the time function with those values, and two solvers of
// one system, on two threads or interleaved on one, each with inputs of its own, never see each
// other's values.
#include <catch2/catch.hpp>
#include <mbkin/mbkin.hpp>

#include <Eigen/Core>
#include <thread>
#include <tuple>
#include <type_traits>
#include <vector>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using mbkin_test::SliderCrankGeometry;

namespace mbkin::shapes {
/// A user's driver shape written before inputs existed: drive(double t) alone (x of body j follows t^2).
struct SquareLawDriver {
  static constexpr int kEquations = 1;
  static constexpr const char* kKind = "SquareLawDriver";
  static constexpr bool kIsDriver = true;
  static const char* equationName(int /*k*/) { return "x - t^2"; }
  TimeValue drive(double t) const { return TimeValue{base + t * t, 2.0 * t, 2.0}; }
  template <class X>
  static constexpr void describe(X& x) {
    x.linear(x.driven(), x.number(1.0), x.coordinate(x.j, coordinateAt<0>));
  }
  double base = 0.0;
};
}  // namespace mbkin::shapes

namespace {

template <class B>
class SquareLawDriver : public Described<SquareLawDriver<B>, Ground, B, shapes::SquareLawDriver> {
 public:
  SquareLawDriver(B, double base) : SquareLawDriver::Described(shapes::SquareLawDriver{base}) {}
};

static_assert(detail::DriveTakesInputs<shapes::CoordinateDriver<Input>>::value);
static_assert(detail::DriveTakesInputs<shapes::Distance<Linear>>::value);
static_assert(!detail::DriveTakesInputs<shapes::SquareLawDriver>::value);
static_assert(kIsTimeFunction<Input> && detail::kReadsInputs<Input> && !detail::kReadsInputs<Linear>);

// Position, velocity and acceleration equal to the last bit. The solvers here use EigenPolicy, whose
// factors depend on the matrix alone: the sparse policy's pivot order comes from the first matrix it
// analysed, so two of its solvers with different histories may differ in the last bits.
void requireSameState(const State& a, const State& b) {
  REQUIRE(a.q.size() == b.q.size());
  CHECK((a.q.array() == b.q.array()).all());
  CHECK((a.qd.array() == b.qd.array()).all());
  CHECK((a.qdd.array() == b.qdd.array()).all());
  CHECK(a.iterations == b.iterations);
}

}  // namespace

TEST_CASE("setInputs: an input-driven slider-crank solves like the one driven by its time function",
          "[batch][inputs]") {
  const SliderCrankGeometry g;
  SECTION("the crank angle (RotationDriver): input(0) with rates against linear(theta, theta') at t = 0") {
    const auto byInput = mbkin_test::makeSliderCrank(g, input(0));
    using InputSys = std::decay_t<decltype(byInput)>;
    KinematicSolver<InputSys, EigenPolicy> solver(byInput);
    for (const double th : {0.3, 1.2, 2.5, -0.8}) {
      const double value[1] = {th}, rate[1] = {2.0}, acceleration[1] = {0.0};
      solver.setInputs(value, 1, rate, acceleration);
      State a;
      a.q = mbkin_test::sliderCrankGuess(g, th);
      REQUIRE(solver.solve(a, 0.0));

      const auto byTime = mbkin_test::makeSliderCrank(g, linear(th, 2.0));
      KinematicSolver<std::decay_t<decltype(byTime)>, EigenPolicy> reference(byTime);
      State b;
      b.q = mbkin_test::sliderCrankGuess(g, th);
      REQUIRE(reference.solve(b, 0.0));
      INFO("theta = " << th);
      requireSameState(a, b);
      // and the closed form: the slider position x and its rates
      const mbkin_test::SliderCrankExact x = mbkin_test::sliderCrankExact(g, TimeValue{th, 2.0, 0.0});
      CHECK(a.q[12] == Approx(x.x).margin(1e-12));
      CHECK(a.qd[12] == Approx(x.xd).margin(1e-10));
      CHECK(a.qdd[12] == Approx(x.xdd).margin(1e-8));
    }
  }
  SECTION("the slider position (CoordinateDriver): input(2) without rates against constant(x)") {
    const auto byInput = mbkin_test::makeSliderDrivenSliderCrank(g, input(2));
    KinematicSolver<std::decay_t<decltype(byInput)>, EigenPolicy> solver(byInput);
    for (const double th : {0.4, 1.0, 2.2}) {
      const double x = mbkin_test::sliderCrankExact(g, TimeValue{th, 0.0, 0.0}).x;
      const double values[3] = {-1.0, 7.0, x};  // slots 0 and 1 are not read
      solver.setInputs(values, 3);
      State a;
      a.q = mbkin_test::sliderCrankGuess(g, th);
      REQUIRE(solver.solve(a, 0.5));

      const auto byTime = mbkin_test::makeSliderDrivenSliderCrank(g, constant(x));
      KinematicSolver<std::decay_t<decltype(byTime)>, EigenPolicy> reference(byTime);
      State b;
      b.q = mbkin_test::sliderCrankGuess(g, th);
      REQUIRE(reference.solve(b, 0.5));
      INFO("theta = " << th);
      requireSameState(a, b);
      CHECK(a.q[5] == Approx(th).margin(1e-12));  // the crank angle of that slider position
    }
  }
  SECTION("without inputs an Input gives its fallback; a missing slot is InvalidInput naming it") {
    const double th = 0.7;
    const auto byInput = mbkin_test::makeSliderCrank(g, input(1, th));
    KinematicSolver<std::decay_t<decltype(byInput)>, EigenPolicy> solver(byInput);
    CHECK(solver.inputs() == nullptr);
    State a;
    a.q = mbkin_test::sliderCrankGuess(g, th);
    REQUIRE(solver.solve(a, 0.0));
    CHECK(a.q[5] == Approx(th).margin(1e-12));

    const double one[1] = {0.2};
    solver.setInputs(one, 1);
    REQUIRE(solver.inputs() != nullptr);
    CHECK(solver.inputs()->count == 1);
    State b;
    b.q = mbkin_test::sliderCrankGuess(g, th);
    const SolveReport rep = solver.solve(b, 0.0);
    CHECK(rep.status == Status::InvalidInput);
    CHECK_THAT(rep.message, Catch::Contains("crank drive") && Catch::Contains("input slot 1 is not given"));

    solver.clearInputs();
    CHECK(solver.inputs() == nullptr);
    State c;
    c.q = mbkin_test::sliderCrankGuess(g, th);
    REQUIRE(solver.solve(c, 0.0));
    requireSameState(a, c);
  }
}

TEST_CASE("setInputs: a user's driver shape with drive(double) alone still drives, inputs set or not",
          "[batch][inputs]") {
  const SliderCrankGeometry g;
  const auto sys = std::apply(
      [&](const auto&... j) {
        return makeSystem(j..., SquareLawDriver(mbkin_test::slider_crank::slider, 0.2).named("square law"));
      },
      mbkin_test::sliderCrankJoints(g));
  KinematicSolver<std::decay_t<decltype(sys)>> solver(sys);
  const double t = 0.1;  // x = 0.21: the crank angle th with r cos th + sqrt(l^2 - r^2 sin^2 th) = 0.21
  for (int withInputs = 0; withInputs < 2; ++withInputs) {
    const double unused[1] = {5.0};
    if (withInputs) solver.setInputs(unused, 1);
    State s;
    s.q = mbkin_test::sliderCrankGuess(g, 1.2);
    INFO("inputs set: " << withInputs);
    REQUIRE(solver.solve(s, t));
    CHECK(s.q[12] == Approx(0.21).margin(1e-12));
    CHECK(s.qd[12] == Approx(0.2).margin(1e-12));
    CHECK(s.qdd[12] == Approx(2.0).margin(1e-10));
  }
}

TEST_CASE("setInputs: solvers of one system, on two threads or interleaved on one, solve with their own inputs",
          "[batch][inputs]") {
  const SliderCrankGeometry g;
  const auto sys = mbkin_test::makeSliderCrank(g, input(0));
  using Sys = std::decay_t<decltype(sys)>;
  constexpr int kSolves = 300;
  // thread 0 turns the crank through (0, 1.5), thread 1 through (-3, -1.5): disjoint sets of poses
  const auto angle = [](int thread, int k) { return (thread == 0 ? 0.0 : -3.0) + 1.5 * (k + 0.5) / kSolves; };
  const auto rate = [](int thread) { return thread == 0 ? 1.0 : -4.0; };

  // the poses each thread should find, solved beforehand on this thread alone
  std::vector<std::vector<State>> expected(2);
  {
    KinematicSolver<Sys, EigenPolicy> solver(sys);
    for (int w = 0; w < 2; ++w)
      for (int k = 0; k < kSolves; ++k) {
        const double value = angle(w, k), r = rate(w);
        solver.setInputs(&value, 1, &r);
        State s;
        s.q = mbkin_test::sliderCrankGuess(g, value);
        REQUIRE(solver.solve(s, 0.0));
        expected[static_cast<std::size_t>(w)].push_back(s);
      }
  }

  std::vector<std::vector<State>> got(2, std::vector<State>(kSolves));
  std::vector<int> failures(2, 0);
  const auto work = [&](int w) {
    KinematicSolver<Sys, EigenPolicy> solver(sys);
    double value = 0.0, r = rate(w);
    solver.setInputs(&value, 1, &r);  // the arrays are read at every solve: changing value changes the pose
    for (int k = 0; k < kSolves; ++k) {
      value = angle(w, k);
      State& s = got[static_cast<std::size_t>(w)][static_cast<std::size_t>(k)];
      s.q = mbkin_test::sliderCrankGuess(g, value);
      if (!solver.solve(s, 0.0)) ++failures[static_cast<std::size_t>(w)];
    }
  };
  std::thread other(work, 1);
  work(0);
  other.join();

  CHECK(failures[0] == 0);
  CHECK(failures[1] == 0);
  int mismatches = 0;
  for (std::size_t w = 0; w < 2; ++w)
    for (std::size_t k = 0; k < static_cast<std::size_t>(kSolves); ++k) {
      const State& a = got[w][k];
      const State& b = expected[w][k];
      if (!((a.q.array() == b.q.array()).all() && (a.qd.array() == b.qd.array()).all() &&
            (a.qdd.array() == b.qdd.array()).all()))
        ++mismatches;
    }
  CHECK(mismatches == 0);

  // and two solvers on one thread, their solves interleaved: each reads its own frame (state kept
  // per thread could not tell them apart)
  {
    KinematicSolver<Sys, EigenPolicy> a(sys), b(sys);
    double va = 0.0, vb = 0.0;
    const double ra = rate(0), rb = rate(1);
    a.setInputs(&va, 1, &ra);
    b.setInputs(&vb, 1, &rb);
    int interleaved = 0;
    for (int k = 0; k < kSolves; ++k) {
      va = angle(0, k);
      vb = angle(1, k);
      State sa, sb;
      sa.q = mbkin_test::sliderCrankGuess(g, va);
      sb.q = mbkin_test::sliderCrankGuess(g, vb);
      const bool okA = static_cast<bool>(a.solve(sa, 0.0));
      const bool okB = static_cast<bool>(b.solve(sb, 0.0));
      const State& ea = expected[0][static_cast<std::size_t>(k)];
      const State& eb = expected[1][static_cast<std::size_t>(k)];
      if (!(okA && okB && (sa.q.array() == ea.q.array()).all() && (sa.qd.array() == ea.qd.array()).all() &&
            (sb.q.array() == eb.q.array()).all() && (sb.qd.array() == eb.qd.array()).all()))
        ++interleaved;
    }
    CHECK(interleaved == 0);
  }
  // each thread's crank angle is its own (the crank's third Euler angle, q[5])
  CHECK(got[0][0].q[5] == Approx(angle(0, 0)).margin(1e-12));
  CHECK(got[1][0].q[5] == Approx(angle(1, 0)).margin(1e-12));
  CHECK(got[1][0].qd[5] == Approx(rate(1)).margin(1e-10));
}
