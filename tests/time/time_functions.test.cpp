#include <catch2/catch.hpp>
#include <mbkin/time/time_functions.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

using Catch::Matchers::Contains;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kPi = std::acos(-1.0);

// Finite-difference step. Around 1e-4 the O(h^2) truncation error and the
// O(eps/h^2) round-off of the second difference are both below ~1e-7 of the
// function's scale, small enough to expose any wrong derivative formula.
constexpr double kStep = 1e-4;

// A function evaluation is assumed accurate to kRoundUlps * eps * sup|g|.
// The functions under test use at most a few dozen flops, so 16 ulps of the
// sup norm is a safe bound; it only enters the round-off part of tolerances.
constexpr double kRoundUlps = 16.0;

/// Sup norms of f and its derivatives over the stencils used, and the times
/// where f''' jumps (there only f'' is Lipschitz, so one order is lost).
struct Bounds {
  double f = 0.0;
  double d1 = 0.0;
  double d2 = 0.0;
  double d3 = 0.0;
  double d4 = 0.0;
  std::vector<double> breaks;
};

/// Worst error-to-tolerance ratio of each derivative check; <= 1 passes.
struct DerivativeCheck {
  double dfVsDiffOfF = 0.0;
  double ddfVsDiffOfDf = 0.0;
  double ddfVsSecondDiffOfF = 0.0;
  double worstTime[3] = {0.0, 0.0, 0.0};

  std::string describe() const {
    std::ostringstream out;
    out.precision(17);
    out << "df vs central diff of f: ratio " << dfVsDiffOfF << " at t = " << worstTime[0]
        << "; ddf vs central diff of df: ratio " << ddfVsDiffOfDf << " at t = " << worstTime[1]
        << "; ddf vs second diff of f: ratio " << ddfVsSecondDiffOfF << " at t = " << worstTime[2];
    return out.str();
  }
};

bool stencilStraddlesBreak(double t, double h, const std::vector<double>& breaks) {
  return std::any_of(breaks.begin(), breaks.end(),
                     [&](double b) { return b >= t - h && b <= t + h; });
}

/// Compares df and ddf with finite differences at every point. Tolerances are
/// the classical error bounds of the difference quotients:
///  - central difference of g: h^2/6 sup|g'''|, or h/2 Lip(g') if g''' is
///    not bounded on the stencil;
///  - second difference of f: h^2/12 sup|f''''|, or h/3 Lip(f'');
/// plus round-off: the evaluation error kRoundUlps*eps*sup|g| and the rounding
/// of t +- h (about eps*|t|, times sup|g'|), divided by h (or h^2).
template <class Fn>
DerivativeCheck checkDerivatives(const Fn& fn, const std::vector<double>& points, double h,
                                 const Bounds& b) {
  DerivativeCheck result;
  const auto update = [&](int which, double& worst, double error, double tolerance, double t) {
    // An exact match (e.g. 0 against a zero tolerance) must not yield 0/0.
    const double ratio = error == 0.0 ? 0.0 : error / tolerance;
    if (!(ratio <= worst)) {  // also records NaN
      worst = ratio;
      result.worstTime[which] = t;
    }
  };
  for (const double t : points) {
    const mbkin::TimeValue mid = fn(t);
    const mbkin::TimeValue plus = fn(t + h);
    const mbkin::TimeValue minus = fn(t - h);
    const bool kink = stencilStraddlesBreak(t, h, b.breaks);
    const double timeRound = kEps * (std::abs(t) + h);

    const double round1 = kRoundUlps * kEps * b.f / h + timeRound * b.d1 / h;
    const double tol1 = h * h / 6.0 * b.d3 + round1;
    update(0, result.dfVsDiffOfF, std::abs((plus.f - minus.f) / (2.0 * h) - mid.df), tol1, t);

    const double trunc2 = kink ? h / 2.0 * b.d3 : h * h / 6.0 * b.d4;
    const double round2 = kRoundUlps * kEps * b.d1 / h + timeRound * b.d2 / h;
    update(1, result.ddfVsDiffOfDf, std::abs((plus.df - minus.df) / (2.0 * h) - mid.ddf),
           trunc2 + round2, t);

    const double trunc3 = kink ? h / 3.0 * b.d3 : h * h / 12.0 * b.d4;
    const double round3 = 4.0 * (kRoundUlps * kEps * b.f + timeRound * b.d1) / (h * h);
    update(2, result.ddfVsSecondDiffOfF,
           std::abs((plus.f - 2.0 * mid.f + minus.f) / (h * h) - mid.ddf), trunc3 + round3, t);
  }
  return result;
}

#define REQUIRE_DERIVATIVES_CONSISTENT(fn, points, bounds)                        \
  do {                                                                            \
    const DerivativeCheck check_ = checkDerivatives((fn), (points), kStep, (bounds)); \
    INFO(check_.describe());                                                      \
    REQUIRE(check_.dfVsDiffOfF <= 1.0);                                           \
    REQUIRE(check_.ddfVsDiffOfDf <= 1.0);                                         \
    REQUIRE(check_.ddfVsSecondDiffOfF <= 1.0);                                    \
  } while (false)

/// A regular grid on [a, b] plus random points, so that both hand-picked
/// places (ends, breaks) and unbiased ones are covered.
std::vector<double> samplePoints(double a, double b, std::size_t gridCount,
                                 std::size_t randomCount, unsigned seed) {
  std::vector<double> points;
  for (std::size_t i = 0; i < gridCount; ++i) {
    points.push_back(a + (b - a) * static_cast<double>(i) / static_cast<double>(gridCount - 1));
  }
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> uniform(a, b);
  for (std::size_t i = 0; i < randomCount; ++i) {
    points.push_back(uniform(generator));
  }
  return points;
}

/// sup over |t| <= radius of |p^(j)(t)| <= sum_k |c_k| k!/(k-j)! radius^(k-j).
double polynomialBound(const std::vector<double>& c, double radius, int j) {
  double sum = 0.0;
  for (std::size_t k = static_cast<std::size_t>(j); k < c.size(); ++k) {
    double factor = 1.0;
    for (int m = 0; m < j; ++m) {
      factor *= static_cast<double>(k) - m;
    }
    sum += std::abs(c[k]) * factor * std::pow(radius, static_cast<double>(k) - j);
  }
  return sum;
}

/// Independent reference: p^(j)(t) from explicit powers, not Horner.
double polynomialReference(const std::vector<double>& c, double t, int j) {
  double sum = 0.0;
  for (std::size_t k = static_cast<std::size_t>(j); k < c.size(); ++k) {
    double factor = 1.0;
    for (int m = 0; m < j; ++m) {
      factor *= static_cast<double>(k) - m;
    }
    sum += c[k] * factor * std::pow(t, static_cast<double>(k) - j);
  }
  return sum;
}

mbkin::TimeValue freeUserFunction(double t) { return mbkin::TimeValue{t * t, 2.0 * t, 2.0}; }

}  // namespace

// ---------------------------------------------------------------------------
// Trait and type properties
// ---------------------------------------------------------------------------

namespace {
struct TupleCallable {
  std::tuple<double, double, double> operator()(double t) const { return {t, 1.0, 0.0}; }
};
// timeFunction must decay a const lvalue reference to the stored callable type.
using TupleUser = decltype(mbkin::timeFunction(std::declval<const TupleCallable&>()));
}  // namespace

static_assert(mbkin::kIsTimeFunction<mbkin::Constant>);
static_assert(mbkin::kIsTimeFunction<mbkin::Linear>);
static_assert(mbkin::kIsTimeFunction<mbkin::Polynomial>);
static_assert(mbkin::kIsTimeFunction<mbkin::SmoothStep>);
static_assert(mbkin::kIsTimeFunction<mbkin::Harmonic>);
static_assert(mbkin::kIsTimeFunction<mbkin::CubicSpline>);
static_assert(mbkin::kIsTimeFunction<TupleUser>);
static_assert(mbkin::kIsTimeFunction<mbkin::UserFunction<mbkin::TimeValue (*)(double)>>);
static_assert(mbkin::kIsTimeFunction<mbkin::UserFunction<std::function<std::array<double, 3>(double)>>>);
static_assert(!mbkin::kIsTimeFunction<int>);
static_assert(!mbkin::kIsTimeFunction<double>);
static_assert(!mbkin::kIsTimeFunction<mbkin::TimeValue>);
// A raw callable qualifies only if it already returns exactly TimeValue.
static_assert(!mbkin::kIsTimeFunction<TupleCallable>);
static_assert(!mbkin::kIsTimeFunction<double (*)(double)>);
static_assert(mbkin::kIsTimeFunction<mbkin::TimeValue (*)(double)>);
static_assert(std::is_same_v<TupleUser, mbkin::UserFunction<TupleCallable>>);
// Every error of a time function is an mbkin::Error: a bad parameter a ModelError, a bad time a
// TimeRangeError (the function is well built; the time asked for is at fault).
static_assert(std::is_base_of_v<mbkin::Error, mbkin::TimeRangeError>);
static_assert(!std::is_base_of_v<mbkin::ModelError, mbkin::TimeRangeError>);
static_assert(std::is_base_of_v<mbkin::Error, mbkin::ModelError>);
static_assert(std::is_copy_constructible_v<mbkin::CubicSpline> &&
              std::is_copy_constructible_v<mbkin::Polynomial> &&
              std::is_copy_constructible_v<mbkin::SmoothStep> &&
              std::is_copy_constructible_v<mbkin::Harmonic> &&
              std::is_copy_constructible_v<TupleUser>);

// ---------------------------------------------------------------------------
// The derivative check itself must be able to fail
// ---------------------------------------------------------------------------

TEST_CASE("derivative check rejects derivatives that are wrong by 1e-4", "[time_functions]") {
  const double a = 0.7;
  const Bounds bounds{std::exp(a * 2.1), a * std::exp(a * 2.1), a * a * std::exp(a * 2.1),
                      a * a * a * std::exp(a * 2.1), a * a * a * a * std::exp(a * 2.1), {}};
  const std::vector<double> points = samplePoints(-2.0, 2.0, 21, 20, 7u);

  const auto wrongDf = mbkin::timeFunction([a](double t) {
    const double e = std::exp(a * t);
    return mbkin::TimeValue{e, (1.0 + 1e-4) * a * e, a * a * e};
  });
  const DerivativeCheck df = checkDerivatives(wrongDf, points, kStep, bounds);
  INFO(df.describe());
  CHECK(df.dfVsDiffOfF > 1.0);

  const auto wrongDdf = mbkin::timeFunction([a](double t) {
    const double e = std::exp(a * t);
    return mbkin::TimeValue{e, a * e, (1.0 + 1e-4) * a * a * e};
  });
  const DerivativeCheck ddf = checkDerivatives(wrongDdf, points, kStep, bounds);
  INFO(ddf.describe());
  CHECK(ddf.ddfVsDiffOfDf > 1.0);
  CHECK(ddf.ddfVsSecondDiffOfF > 1.0);
}

// ---------------------------------------------------------------------------
// Constant and Linear
// ---------------------------------------------------------------------------

TEST_CASE("constant has value c and zero derivatives", "[time_functions]") {
  const mbkin::Constant c = mbkin::constant(-2.5);
  for (const double t : {-1e6, -1.0, 0.0, 0.3, 1e6}) {
    const mbkin::TimeValue v = c(t);
    REQUIRE(v.f == -2.5);
    REQUIRE(v.df == 0.0);
    REQUIRE(v.ddf == 0.0);
  }
  Bounds bounds;
  bounds.f = 2.5;
  REQUIRE_DERIVATIVES_CONSISTENT(c, samplePoints(-5.0, 5.0, 11, 20, 1u), bounds);
}

TEST_CASE("linear matches f0 + rate t", "[time_functions]") {
  const mbkin::Linear fn = mbkin::linear(2.0, -3.0);
  // Exactly representable results, so exact comparison is the right oracle.
  REQUIRE(fn(1.5).f == -2.5);
  REQUIRE(fn(0.0).f == 2.0);
  REQUIRE(fn(-4.0).f == 14.0);
  for (const double t : {-4.0, 0.0, 1.5, 100.0}) {
    REQUIRE(fn(t).df == -3.0);
    REQUIRE(fn(t).ddf == 0.0);
  }
  Bounds bounds;
  bounds.f = 2.0 + 3.0 * 5.1;
  bounds.d1 = 3.0;
  REQUIRE_DERIVATIVES_CONSISTENT(fn, samplePoints(-5.0, 5.0, 11, 30, 2u), bounds);
}

// ---------------------------------------------------------------------------
// Polynomial
// ---------------------------------------------------------------------------

TEST_CASE("polynomial matches closed form at chosen points", "[time_functions]") {
  // p = 1 - 2t + 0.5 t^3, p' = -2 + 1.5 t^2, p'' = 3t; all values exact in binary.
  const mbkin::Polynomial p = mbkin::polynomial({1.0, -2.0, 0.0, 0.5});
  REQUIRE(p(2.0).f == 1.0);
  REQUIRE(p(2.0).df == 4.0);
  REQUIRE(p(2.0).ddf == 6.0);
  REQUIRE(p(-1.0).f == 2.5);
  REQUIRE(p(-1.0).df == -0.5);
  REQUIRE(p(-1.0).ddf == -3.0);
  REQUIRE(p(0.0).f == 1.0);
  REQUIRE(p(0.0).df == -2.0);
  REQUIRE(p(0.0).ddf == 0.0);

  SECTION("degree 0 and degree 1") {
    const mbkin::TimeValue c = mbkin::polynomial({4.0})(3.0);
    REQUIRE(c.f == 4.0);
    REQUIRE(c.df == 0.0);
    REQUIRE(c.ddf == 0.0);
    const mbkin::TimeValue l = mbkin::polynomial({1.0, 2.0})(3.0);
    REQUIRE(l.f == 7.0);
    REQUIRE(l.df == 2.0);
    REQUIRE(l.ddf == 0.0);
  }

  SECTION("high degree against explicit powers") {
    const std::vector<double> c = {0.3, -1.1, 0.7, 2.0, -0.4, 0.05, -0.02, 0.001};
    const mbkin::Polynomial q = mbkin::polynomial(c);
    for (const double t : samplePoints(-3.0, 3.0, 13, 30, 3u)) {
      INFO("t = " << t);
      // Both evaluations err by a few ulps of sum |c_k t^k|, the natural scale.
      const mbkin::TimeValue v = q(t);
      REQUIRE(std::abs(v.f - polynomialReference(c, t, 0)) <=
              64.0 * kEps * polynomialBound(c, std::abs(t), 0));
      REQUIRE(std::abs(v.df - polynomialReference(c, t, 1)) <=
              64.0 * kEps * polynomialBound(c, std::abs(t), 1));
      REQUIRE(std::abs(v.ddf - polynomialReference(c, t, 2)) <=
              64.0 * kEps * polynomialBound(c, std::abs(t), 2));
    }
  }
}

TEST_CASE("polynomial derivatives agree with finite differences", "[time_functions]") {
  const std::vector<double> c = {0.3, -1.1, 0.7, 2.0, -0.4, 0.05, -0.02, 0.001};
  const mbkin::Polynomial q = mbkin::polynomial(c);
  const double radius = 3.0 + 2.0 * kStep;
  Bounds bounds;
  bounds.f = polynomialBound(c, radius, 0);
  bounds.d1 = polynomialBound(c, radius, 1);
  bounds.d2 = polynomialBound(c, radius, 2);
  bounds.d3 = polynomialBound(c, radius, 3);
  bounds.d4 = polynomialBound(c, radius, 4);
  REQUIRE_DERIVATIVES_CONSISTENT(q, samplePoints(-3.0, 3.0, 25, 50, 4u), bounds);
}

// ---------------------------------------------------------------------------
// SmoothStep
// ---------------------------------------------------------------------------

TEST_CASE("smooth step closed-form properties", "[time_functions]") {
  const double t0 = 1.0;
  const double f0 = 2.0;
  const double t1 = 3.0;
  const double f1 = 6.0;
  const mbkin::SmoothStep step = mbkin::smoothStep(t0, f0, t1, f1);

  SECTION("end points and midpoint") {
    REQUIRE(step(t0).f == f0);
    REQUIRE(step(t0).df == 0.0);
    REQUIRE(step(t0).ddf == 0.0);
    REQUIRE(step(t1).f == f1);
    REQUIRE(step(t1).df == 0.0);
    REQUIRE(step(t1).ddf == 0.0);
    // By symmetry of 10s^3 - 15s^4 + 6s^5 about s = 1/2.
    REQUIRE(step(2.0).f == Approx((f0 + f1) / 2.0).epsilon(1e-15));
    // f'(mid) = 30/16 (f1 - f0)/(t1 - t0), f''(mid) = 0.
    REQUIRE(step(2.0).df == Approx(1.875 * (f1 - f0) / (t1 - t0)).epsilon(1e-15));
    REQUIRE(std::abs(step(2.0).ddf) <= 1e-14);
  }

  SECTION("constant outside the transition") {
    for (const double t : {-1e9, -3.0, 0.0, 0.999999}) {
      REQUIRE(step(t).f == f0);
      REQUIRE(step(t).df == 0.0);
      REQUIRE(step(t).ddf == 0.0);
    }
    for (const double t : {3.000001, 4.0, 1e9}) {
      REQUIRE(step(t).f == f1);
      REQUIRE(step(t).df == 0.0);
      REQUIRE(step(t).ddf == 0.0);
    }
  }

  SECTION("derivatives vanish continuously at the ends (C2)") {
    // Just inside, |f'| <= 30 s^2 |df|/T and |f''| <= 60 s |df|/T^2 with s = 1e-6/T.
    const double d = 1e-6;
    const double s = d / (t1 - t0);
    const double rise = f1 - f0;
    for (const double t : {t0 + d, t1 - d}) {
      REQUIRE(std::abs(step(t).df) <= 30.0 * s * s * rise / (t1 - t0) * 1.01);
      REQUIRE(std::abs(step(t).ddf) <= 60.0 * s * rise / ((t1 - t0) * (t1 - t0)) * 1.01);
      REQUIRE(std::abs(step(t).ddf) > 0.0);
    }
    // |f - f_end| <= 10 s^3 |f1 - f0|, plus a few ulps for forming f0 + rise * shape.
    REQUIRE(std::abs(step(t0 + d).f - f0) <= 10.0 * s * s * s * rise * 1.01 + 4.0 * kEps * f0);
    REQUIRE(std::abs(step(t1 - d).f - f1) <= 10.0 * s * s * s * rise * 1.01 + 4.0 * kEps * f1);
  }

  SECTION("against the 3-4-5 polynomial written out") {
    for (const double t : samplePoints(t0, t1, 9, 20, 5u)) {
      const double s = (t - t0) / (t1 - t0);
      const double shape = 10.0 * std::pow(s, 3) - 15.0 * std::pow(s, 4) + 6.0 * std::pow(s, 5);
      INFO("t = " << t);
      REQUIRE(step(t).f == Approx(f0 + (f1 - f0) * shape).margin(1e-14 * f1));
    }
  }

  SECTION("a descending step") {
    const mbkin::SmoothStep down = mbkin::smoothStep(-1.0, 5.0, 1.0, -5.0);
    REQUIRE(down(-2.0).f == 5.0);
    REQUIRE(down(2.0).f == -5.0);
    REQUIRE(std::abs(down(0.0).f) <= 1e-14);
    REQUIRE(down(0.0).df == Approx(1.875 * -10.0 / 2.0).epsilon(1e-15));
  }
}

TEST_CASE("smooth step derivatives agree with finite differences", "[time_functions]") {
  const double t0 = -0.5;
  const double f0 = 1.5;
  const double t1 = 1.25;
  const double f1 = -2.0;
  const mbkin::SmoothStep step = mbkin::smoothStep(t0, f0, t1, f1);
  const double rise = std::abs(f1 - f0);
  const double span = t1 - t0;
  Bounds bounds;
  bounds.f = std::max(std::abs(f0), std::abs(f1));
  // Maxima of the shape derivatives on [0, 1]: 30/16, 10/sqrt(3), 60, 360.
  bounds.d1 = 1.875 * rise / span;
  bounds.d2 = 5.78 * rise / (span * span);
  bounds.d3 = 60.0 * rise / std::pow(span, 3);
  bounds.d4 = 360.0 * rise / std::pow(span, 4);
  bounds.breaks = {t0, t1};
  std::vector<double> points = samplePoints(-1.5, 2.25, 31, 60, 6u);
  // Stencils exactly on and straddling the breaks.
  for (const double b : {t0, t1}) {
    for (const double o : {-2e-4, -5e-5, 0.0, 5e-5, 2e-4}) {
      points.push_back(b + o);
    }
  }
  REQUIRE_DERIVATIVES_CONSISTENT(step, points, bounds);
}

// ---------------------------------------------------------------------------
// Harmonic
// ---------------------------------------------------------------------------

TEST_CASE("harmonic matches std::sin and std::cos", "[time_functions]") {
  const double amplitude = 2.0;
  const double omega = 3.0;
  const double phase = 0.5;
  const double offset = 1.0;
  const mbkin::Harmonic fn = mbkin::harmonic(amplitude, omega, phase, offset);
  for (const double t : samplePoints(-4.0, 4.0, 17, 20, 8u)) {
    INFO("t = " << t);
    const mbkin::TimeValue v = fn(t);
    REQUIRE(v.f == Approx(offset + amplitude * std::sin(omega * t + phase)).margin(1e-14));
    REQUIRE(v.df == Approx(amplitude * omega * std::cos(omega * t + phase)).margin(1e-13));
    REQUIRE(v.ddf ==
            Approx(-amplitude * omega * omega * std::sin(omega * t + phase)).margin(1e-13));
  }
  SECTION("default phase and offset are zero") {
    const mbkin::Harmonic unit = mbkin::harmonic(1.0, 1.0);
    REQUIRE(unit(kPi / 2.0).f == Approx(1.0).epsilon(1e-15));
    REQUIRE(std::abs(unit(0.0).f) == 0.0);
    REQUIRE(unit(0.0).df == 1.0);
  }
}

TEST_CASE("harmonic derivatives agree with finite differences", "[time_functions]") {
  const double amplitude = 0.8;
  const double omega = 5.0;
  const mbkin::Harmonic fn = mbkin::harmonic(amplitude, omega, -1.2, 0.3);
  Bounds bounds;
  bounds.f = 0.3 + amplitude;
  bounds.d1 = amplitude * omega;
  bounds.d2 = amplitude * std::pow(omega, 2);
  bounds.d3 = amplitude * std::pow(omega, 3);
  bounds.d4 = amplitude * std::pow(omega, 4);
  REQUIRE_DERIVATIVES_CONSISTENT(fn, samplePoints(-3.0, 3.0, 41, 60, 9u), bounds);
}

// ---------------------------------------------------------------------------
// CubicSpline
// ---------------------------------------------------------------------------

namespace {

// Non-uniform knots so that no accidental symmetry hides an indexing error.
const std::vector<double> kKnotTimes = {0.0, 0.7, 1.5, 2.0, 3.1, 4.4, 5.0, 2.0 * 3.141592653589793};

std::vector<double> sineValues() {
  std::vector<double> y;
  for (const double t : kKnotTimes) {
    y.push_back(std::sin(t));
  }
  return y;
}

// A priori caps for splines through sin samples on these knots (spacing
// >= 0.5): the spline stays close to sin, so |f| <= 2, |f'| <= 3, |f''| <= 5,
// |f'''| <= 50 are generous. The test verifies them, so tolerances built on
// them are sound.
Bounds sineSplineBounds() {
  Bounds b;
  b.f = 2.0;
  b.d1 = 3.0;
  b.d2 = 5.0;
  b.d3 = 50.0;
  b.d4 = 0.0;  // each piece is a cubic
  b.breaks = kKnotTimes;
  return b;
}

void requireBoundsHold(const mbkin::CubicSpline& s, const Bounds& b) {
  for (const double t : samplePoints(s.tBegin(), s.tEnd(), 2001, 0, 0u)) {
    const mbkin::TimeValue v = s(t);
    REQUIRE(std::abs(v.f) <= b.f);
    REQUIRE(std::abs(v.df) <= b.d1);
    REQUIRE(std::abs(v.ddf) <= b.d2);
  }
  // f''' on piece k is (f''(t_{k+1}) - f''(t_k)) / h_k.
  for (std::size_t k = 0; k + 1 < b.breaks.size(); ++k) {
    const double third = (s(b.breaks[k + 1]).ddf - s(b.breaks[k]).ddf) / (b.breaks[k + 1] - b.breaks[k]);
    REQUIRE(std::abs(third) <= b.d3);
  }
}

std::vector<double> splinePoints(unsigned seed) {
  // Stencils must stay inside the range, so keep kStep away from the ends.
  const double a = kKnotTimes.front() + kStep;
  const double b = kKnotTimes.back() - kStep;
  std::vector<double> points = samplePoints(a, b, 63, 100, seed);
  for (std::size_t k = 1; k + 1 < kKnotTimes.size(); ++k) {
    for (const double o : {-1.5e-4, -5e-5, 0.0, 5e-5, 1.5e-4}) {
      points.push_back(kKnotTimes[k] + o);
    }
  }
  return points;
}

}  // namespace

TEST_CASE("spline passes through every knot", "[time_functions]") {
  const std::vector<double> y = sineValues();
  for (const mbkin::SplineEnd end :
       {mbkin::SplineEnd::natural(), mbkin::SplineEnd::clamped(), mbkin::SplineEnd::clamped(1.0, 1.0)}) {
    const mbkin::CubicSpline s = mbkin::cubicSpline(kKnotTimes, y, end);
    REQUIRE(s.tBegin() == kKnotTimes.front());
    REQUIRE(s.tEnd() == kKnotTimes.back());
    for (std::size_t k = 0; k < kKnotTimes.size(); ++k) {
      INFO("knot " << k);
      REQUIRE(std::abs(s(kKnotTimes[k]).f - y[k]) <= 1e-14 * std::abs(y[k]));
    }
  }
}

TEST_CASE("spline end conditions", "[time_functions]") {
  const std::vector<double> y = sineValues();

  SECTION("clamped end slopes equal the requested ones") {
    const mbkin::CubicSpline s = mbkin::cubicSpline(kKnotTimes, y, mbkin::SplineEnd::clamped(1.5, -0.5));
    REQUIRE(s(s.tBegin()).df == Approx(1.5).margin(1e-13));
    REQUIRE(s(s.tEnd()).df == Approx(-0.5).margin(1e-13));
  }

  SECTION("default end condition is clamped with zero slopes") {
    const mbkin::CubicSpline s = mbkin::cubicSpline(kKnotTimes, y);
    REQUIRE(std::abs(s(s.tBegin()).df) <= 1e-13);
    REQUIRE(std::abs(s(s.tEnd()).df) <= 1e-13);
    REQUIRE(mbkin::SplineEnd::clamped().isClamped());
    REQUIRE(mbkin::SplineEnd::clamped().slope0() == 0.0);
    REQUIRE(mbkin::SplineEnd::clamped().slope1() == 0.0);
  }

  SECTION("natural end second derivatives are zero") {
    const mbkin::CubicSpline s = mbkin::cubicSpline(kKnotTimes, y, mbkin::SplineEnd::natural());
    REQUIRE(!mbkin::SplineEnd::natural().isClamped());
    REQUIRE(std::abs(s(s.tBegin()).ddf) <= 1e-13);
    REQUIRE(std::abs(s(s.tEnd()).ddf) <= 1e-13);
    // The ends are not trivially flat: the slope there must be non-zero.
    REQUIRE(std::abs(s(s.tBegin()).df) > 0.5);
  }
}

TEST_CASE("spline is C2 at interior knots", "[time_functions]") {
  const std::vector<double> y = sineValues();
  for (const mbkin::SplineEnd end : {mbkin::SplineEnd::natural(), mbkin::SplineEnd::clamped(0.3, -2.0)}) {
    const mbkin::CubicSpline s = mbkin::cubicSpline(kKnotTimes, y, end);
    const Bounds b = sineSplineBounds();
    for (std::size_t k = 1; k + 1 < kKnotTimes.size(); ++k) {
      const double t = kKnotTimes[k];
      // One ulp to the left lies in the left piece; its values differ from
      // the left limit by about ulp * (next derivative), hence the margins.
      const double left = std::nextafter(t, -kInf);
      const double ulp = t - left;
      const mbkin::TimeValue l = s(left);
      const mbkin::TimeValue r = s(t);
      INFO("knot " << k);
      REQUIRE(std::abs(l.f - r.f) <= 2.0 * ulp * b.d1 + 1e-14);
      REQUIRE(std::abs(l.df - r.df) <= 2.0 * ulp * b.d2 + 1e-13);
      REQUIRE(std::abs(l.ddf - r.ddf) <= 2.0 * ulp * b.d3 + 1e-12);
    }
  }
}

TEST_CASE("spline derivatives agree with finite differences", "[time_functions]") {
  const std::vector<double> y = sineValues();
  unsigned seed = 10u;
  for (const mbkin::SplineEnd end :
       {mbkin::SplineEnd::natural(), mbkin::SplineEnd::clamped(), mbkin::SplineEnd::clamped(1.0, 1.0)}) {
    const mbkin::CubicSpline s = mbkin::cubicSpline(kKnotTimes, y, end);
    const Bounds bounds = sineSplineBounds();
    requireBoundsHold(s, bounds);
    REQUIRE_DERIVATIVES_CONSISTENT(s, splinePoints(seed++), bounds);
  }
}

TEST_CASE("clamped spline through a cubic reproduces the cubic", "[time_functions]") {
  // The cubic satisfies every spline condition, and the spline is unique, so
  // the only admissible difference is round-off.
  const std::vector<double> c = {1.0, -2.0, 0.5, 0.3};
  const std::vector<double> times = {-1.0, -0.3, 0.4, 1.1, 2.5, 3.0};
  std::vector<double> values;
  for (const double t : times) {
    values.push_back(polynomialReference(c, t, 0));
  }
  const mbkin::CubicSpline s = mbkin::cubicSpline(
      times, values,
      mbkin::SplineEnd::clamped(polynomialReference(c, times.front(), 1),
                                polynomialReference(c, times.back(), 1)));
  const double radius = 3.0;
  for (const double t : samplePoints(-1.0, 3.0, 201, 200, 11u)) {
    INFO("t = " << t);
    const mbkin::TimeValue v = s(t);
    REQUIRE(std::abs(v.f - polynomialReference(c, t, 0)) <= 1e-12 * polynomialBound(c, radius, 0));
    REQUIRE(std::abs(v.df - polynomialReference(c, t, 1)) <= 1e-12 * polynomialBound(c, radius, 1));
    REQUIRE(std::abs(v.ddf - polynomialReference(c, t, 2)) <= 1e-12 * polynomialBound(c, radius, 2));
  }
}

TEST_CASE("natural spline reproduces linear data", "[time_functions]") {
  const std::vector<double> times = {-2.0, -0.5, 1.0, 1.3, 4.0};
  std::vector<double> values;
  for (const double t : times) {
    values.push_back(3.0 - 2.0 * t);
  }
  const mbkin::CubicSpline s = mbkin::cubicSpline(times, values, mbkin::SplineEnd::natural());
  for (const double t : samplePoints(-2.0, 4.0, 61, 40, 12u)) {
    INFO("t = " << t);
    REQUIRE(s(t).f == Approx(3.0 - 2.0 * t).margin(1e-13));
    REQUIRE(s(t).df == Approx(-2.0).margin(1e-13));
    REQUIRE(std::abs(s(t).ddf) <= 1e-13);
  }
}

TEST_CASE("two-knot splines", "[time_functions]") {
  SECTION("natural is the straight line") {
    const mbkin::CubicSpline s = mbkin::cubicSpline({1.0, 3.0}, {2.0, -4.0}, mbkin::SplineEnd::natural());
    for (const double t : samplePoints(1.0, 3.0, 21, 10, 13u)) {
      INFO("t = " << t);
      REQUIRE(s(t).f == Approx(2.0 - 3.0 * (t - 1.0)).margin(1e-14));
      REQUIRE(s(t).df == Approx(-3.0).margin(1e-14));
      REQUIRE(s(t).ddf == 0.0);
    }
  }

  SECTION("clamped is the cubic Hermite segment") {
    const double t0 = 0.5;
    const double t1 = 2.5;
    const double y0 = 1.0;
    const double y1 = -1.0;
    const double m0 = 2.0;
    const double m1 = 0.5;
    const mbkin::CubicSpline s = mbkin::cubicSpline({t0, t1}, {y0, y1}, mbkin::SplineEnd::clamped(m0, m1));
    const double h = t1 - t0;
    for (const double t : samplePoints(t0, t1, 21, 20, 14u)) {
      // Hermite basis in u = (t - t0)/h, written out independently.
      const double u = (t - t0) / h;
      const double h00 = 2 * u * u * u - 3 * u * u + 1;
      const double h10 = u * u * u - 2 * u * u + u;
      const double h01 = -2 * u * u * u + 3 * u * u;
      const double h11 = u * u * u - u * u;
      const double d00 = 6 * u * u - 6 * u;
      const double d10 = 3 * u * u - 4 * u + 1;
      const double d01 = -6 * u * u + 6 * u;
      const double d11 = 3 * u * u - 2 * u;
      const double dd00 = 12 * u - 6;
      const double dd10 = 6 * u - 4;
      const double dd01 = -12 * u + 6;
      const double dd11 = 6 * u - 2;
      INFO("t = " << t);
      REQUIRE(s(t).f == Approx(h00 * y0 + h10 * h * m0 + h01 * y1 + h11 * h * m1).margin(1e-13));
      REQUIRE(s(t).df == Approx((d00 * y0 + d01 * y1) / h + d10 * m0 + d11 * m1).margin(1e-13));
      REQUIRE(s(t).ddf ==
              Approx((dd00 * y0 + dd01 * y1) / (h * h) + (dd10 * m0 + dd11 * m1) / h).margin(1e-13));
    }
    REQUIRE(s(t0).df == Approx(m0).margin(1e-14));
    REQUIRE(s(t1).df == Approx(m1).margin(1e-14));
  }
}

TEST_CASE("spline range tolerance at the ends", "[time_functions]") {
  const mbkin::CubicSpline s = mbkin::cubicSpline({0.0, 1.0, 2.5, 4.0}, {0.0, 1.0, -1.0, 2.0});
  const double span = s.tEnd() - s.tBegin();
  const double inside = 0.5 * mbkin::CubicSpline::kRangeTolerance * span;
  const double outside = 10.0 * mbkin::CubicSpline::kRangeTolerance * span;
  REQUIRE_NOTHROW(s(s.tBegin() - inside));
  REQUIRE_NOTHROW(s(s.tEnd() + inside));
  // Within the margin the end piece is continued, so values stay at the knot.
  REQUIRE(s(s.tEnd() + inside).f == Approx(2.0).margin(1e-10));
  REQUIRE_THROWS_AS(s(s.tBegin() - outside), mbkin::TimeRangeError);
  REQUIRE_THROWS_AS(s(s.tEnd() + outside), mbkin::TimeRangeError);
  REQUIRE_THROWS_AS(s(5.0), mbkin::Error);
  REQUIRE_THROWS_WITH(s(5.0), Contains("t = 5") && Contains("outside the spline range [0, 4]"));
  REQUIRE_THROWS_WITH(s(-0.25), Contains("t = -0.25") && Contains("[0, 4]"));
}

// ---------------------------------------------------------------------------
// UserFunction
// ---------------------------------------------------------------------------

TEST_CASE("user functions with each return kind", "[time_functions]") {
  const double a = 0.7;
  const auto asTimeValue = mbkin::timeFunction([a](double t) {
    const double e = std::exp(a * t);
    return mbkin::TimeValue{e, a * e, a * a * e};
  });
  const auto asArray = mbkin::timeFunction([a](double t) {
    const double e = std::exp(a * t);
    return std::array<double, 3>{e, a * e, a * a * e};
  });
  const auto asTuple = mbkin::timeFunction([a](double t) {
    const double e = std::exp(a * t);
    return std::tuple<double, double, double>{e, a * e, a * a * e};
  });
  for (const double t : samplePoints(-2.0, 2.0, 9, 10, 15u)) {
    INFO("t = " << t);
    const double e = std::exp(a * t);
    for (const mbkin::TimeValue v : {asTimeValue(t), asArray(t), asTuple(t)}) {
      REQUIRE(v.f == e);
      REQUIRE(v.df == a * e);
      REQUIRE(v.ddf == a * a * e);
    }
  }

  SECTION("finite differences") {
    const double bound = std::exp(a * (2.0 + 2.0 * kStep));
    const Bounds bounds{bound, a * bound, a * a * bound, a * a * a * bound, a * a * a * a * bound, {}};
    const std::vector<double> points = samplePoints(-2.0, 2.0, 21, 40, 16u);
    REQUIRE_DERIVATIVES_CONSISTENT(asTimeValue, points, bounds);
    REQUIRE_DERIVATIVES_CONSISTENT(asArray, points, bounds);
    REQUIRE_DERIVATIVES_CONSISTENT(asTuple, points, bounds);
  }

  SECTION("function pointers, std::function and const-qualified results") {
    const auto fromPointer = mbkin::timeFunction(&freeUserFunction);
    REQUIRE(fromPointer(3.0).f == 9.0);
    REQUIRE(fromPointer(3.0).df == 6.0);
    REQUIRE(fromPointer(3.0).ddf == 2.0);
    const std::function<std::array<double, 3>(double)> wrapped = [](double t) {
      return std::array<double, 3>{-t, -1.0, 0.0};
    };
    const auto fromStdFunction = mbkin::timeFunction(wrapped);
    REQUIRE(fromStdFunction(2.0).f == -2.0);
    REQUIRE(fromStdFunction(2.0).df == -1.0);
    // Wrapping a library time function is allowed and changes nothing.
    const auto wrappedHarmonic = mbkin::timeFunction(mbkin::harmonic(1.0, 2.0));
    REQUIRE(wrappedHarmonic(0.25).f == mbkin::harmonic(1.0, 2.0)(0.25).f);
  }

  SECTION("non-finite results are passed on, not thrown") {
    const auto bad = mbkin::timeFunction([](double) { return mbkin::TimeValue{kNaN, kInf, 0.0}; });
    mbkin::TimeValue v;
    REQUIRE_NOTHROW(v = bad(1.0));
    REQUIRE(std::isnan(v.f));
    REQUIRE(std::isinf(v.df));
  }
}

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

TEST_CASE("non-finite construction parameters are rejected", "[time_functions][errors]") {
  REQUIRE_THROWS_AS(mbkin::constant(kNaN), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::constant(kNaN), Contains("mbkin::constant") && Contains("'c'") &&
                                                 Contains("must be finite") && Contains("nan"));

  REQUIRE_THROWS_AS(mbkin::linear(kInf, 1.0), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::linear(kInf, 1.0), Contains("'f0'") && Contains("inf"));
  REQUIRE_THROWS_WITH(mbkin::linear(0.0, -kInf), Contains("'rate'") && Contains("-inf"));

  REQUIRE_THROWS_AS(mbkin::polynomial({1.0, kNaN}), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::polynomial({1.0, 2.0, kNaN}), Contains("'coefficients[2]'") && Contains("nan"));

  REQUIRE_THROWS_AS(mbkin::smoothStep(kNaN, 0.0, 1.0, 1.0), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::smoothStep(kNaN, 0.0, 1.0, 1.0), Contains("mbkin::smoothStep") && Contains("'t0'"));
  REQUIRE_THROWS_WITH(mbkin::smoothStep(0.0, kInf, 1.0, 1.0), Contains("'f0'"));
  REQUIRE_THROWS_WITH(mbkin::smoothStep(0.0, 0.0, kNaN, 1.0), Contains("'t1'"));
  REQUIRE_THROWS_WITH(mbkin::smoothStep(0.0, 0.0, 1.0, -kInf), Contains("'f1'"));

  REQUIRE_THROWS_AS(mbkin::harmonic(kNaN, 1.0), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::harmonic(kNaN, 1.0), Contains("mbkin::harmonic") && Contains("'amplitude'"));
  REQUIRE_THROWS_WITH(mbkin::harmonic(1.0, kInf), Contains("'omega'"));
  REQUIRE_THROWS_WITH(mbkin::harmonic(1.0, 1.0, kNaN), Contains("'phase'"));
  REQUIRE_THROWS_WITH(mbkin::harmonic(1.0, 1.0, 0.0, kNaN), Contains("'offset'"));

  REQUIRE_THROWS_AS(mbkin::SplineEnd::clamped(kNaN, 0.0), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::SplineEnd::clamped(kNaN, 0.0), Contains("'slope0'"));
  REQUIRE_THROWS_WITH(mbkin::SplineEnd::clamped(0.0, kInf), Contains("'slope1'"));
}

TEST_CASE("invalid polynomial and smooth step are rejected", "[time_functions][errors]") {
  REQUIRE_THROWS_AS(mbkin::polynomial({}), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::polynomial({}), Contains("at least one coefficient"));

  REQUIRE_THROWS_AS(mbkin::smoothStep(2.0, 0.0, 1.0, 1.0), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::smoothStep(2.0, 0.0, 1.0, 1.0),
                      Contains("t1 must be greater than t0") && Contains("t0 = 2") && Contains("t1 = 1"));
  REQUIRE_THROWS_AS(mbkin::smoothStep(1.5, 0.0, 1.5, 1.0), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::smoothStep(1.5, 0.0, 1.5, 1.0), Contains("t0 = 1.5 and t1 = 1.5"));
  REQUIRE_THROWS_WITH(mbkin::smoothStep(-1e308, 0.0, 1e308, 1.0), Contains("overflows"));
}

TEST_CASE("invalid spline data are rejected", "[time_functions][errors]") {
  using V = std::vector<double>;
  REQUIRE_THROWS_AS(mbkin::cubicSpline(V{1.0}, V{2.0}), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{1.0}, V{2.0}), Contains("at least 2 knots, but got 1"));
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{}, V{}), Contains("at least 2 knots, but got 0"));

  REQUIRE_THROWS_AS(mbkin::cubicSpline(V{0, 1, 2, 3}, V{0, 1, 2}), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{0, 1, 2, 3}, V{0, 1, 2}),
                      Contains("same size") && Contains("4 times and 3 values"));

  REQUIRE_THROWS_AS(mbkin::cubicSpline(V{0, 1, 2, 2}, V{0, 1, 2, 3}), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{0, 1, 2, 2}, V{0, 1, 2, 3}),
                      Contains("mbkin::cubicSpline: knot times must be strictly increasing, but t[3] = 2 "
                               "follows t[2] = 2"));
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{0, 3, 1}, V{0, 1, 2}), Contains("t[2] = 1 follows t[1] = 3"));
  // Nearly equal knots must stay distinguishable in the message.
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{0, 0.1 + 0.2, 0.3}, V{0, 1, 2}),
                      Contains("t[2] = 0.3 follows t[1] = 0.30000000000000004"));

  REQUIRE_THROWS_AS(mbkin::cubicSpline(V{0, kNaN, 2}, V{0, 1, 2}), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{0, kNaN, 2}, V{0, 1, 2}),
                      Contains("knot time t[1] must be finite, but is nan"));
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{0, 1, kInf}, V{0, 1, 2}), Contains("t[2]") && Contains("inf"));
  REQUIRE_THROWS_AS(mbkin::cubicSpline(V{0, 1, 2}, V{0, -kInf, 2}), mbkin::ModelError);
  REQUIRE_THROWS_WITH(mbkin::cubicSpline(V{0, 1, 2}, V{0, -kInf, 2}),
                      Contains("knot value y[1] must be finite, but is -inf"));
}

TEST_CASE("evaluation at non-finite or out-of-range times throws TimeRangeError", "[time_functions][errors]") {
  const mbkin::CubicSpline spline = mbkin::cubicSpline({0.0, 1.0}, {0.0, 1.0});
  const auto user = mbkin::timeFunction([](double t) { return mbkin::TimeValue{t, 1.0, 0.0}; });
  for (const double t : {kNaN, kInf, -kInf}) {
    INFO("t = " << t);
    REQUIRE_THROWS_AS(mbkin::constant(1.0)(t), mbkin::TimeRangeError);
    REQUIRE_THROWS_AS(mbkin::linear(1.0, 2.0)(t), mbkin::TimeRangeError);
    REQUIRE_THROWS_AS(mbkin::polynomial({1.0, 2.0})(t), mbkin::TimeRangeError);
    REQUIRE_THROWS_AS(mbkin::smoothStep(0.0, 0.0, 1.0, 1.0)(t), mbkin::TimeRangeError);
    REQUIRE_THROWS_AS(mbkin::harmonic(1.0, 1.0)(t), mbkin::TimeRangeError);
    REQUIRE_THROWS_AS(spline(t), mbkin::TimeRangeError);
    REQUIRE_THROWS_AS(user(t), mbkin::TimeRangeError);
  }
  REQUIRE_THROWS_WITH(mbkin::harmonic(1.0, 1.0)(kNaN),
                      Contains("mbkin::Harmonic") && Contains("time t must be finite, but is nan"));
  REQUIRE_THROWS_WITH(spline(-kInf), Contains("time t must be finite, but is -inf"));
  REQUIRE_THROWS_WITH(user(kInf), Contains("mbkin::UserFunction") && Contains("inf"));
  REQUIRE_THROWS_AS(spline(1.5), mbkin::TimeRangeError);
  REQUIRE_THROWS_WITH(spline(1.5), Contains("t = 1.5") && Contains("[0, 1]"));
}
