// Every time function through the conformance suite: as the law of a coordinate, a rotation and a
// distance driver, so that its value, rate and second rate enter Phi, nu and gamma, which the suite
// checks against finite differences of Phi in time and along motions (the time function's
// derivatives included), and, with mbkin::opencl, the device form, whose driver values the host
// computes per pose from the same function.

#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <mbkin/constraints/primitives.hpp>
#include <mbkin/drivers/drivers.hpp>
#include <mbkin/time/input.hpp>
#include <mbkin/time/time_functions.hpp>

#include "../support/conformance.hpp"

using namespace mbkin;
using namespace mbkin::fdtest;

namespace {

/// Runs the suite with \p law as the time function of a coordinate driver (every coordinate), a
/// distance driver (offset to stay positive) and a rotation driver; the device form once, on the
/// rotation driver (a program compile per check: the kernel part is the drivers' own conformance).
template <class S, class F>
void checkLaw(Random& rnd, const F& law) {
  const Body<0, S> b;
  const Body<1, S> c;
  for (Coordinate k : {Coordinate::x, Coordinate::y, Coordinate::z, Coordinate::phi1, Coordinate::phi2,
                       Coordinate::phi3})
    checkRandomConstraints(rnd, [&](Random&) { return CoordinateDriver(b, k, law); });
  checkRandomConstraints(rnd, [&](Random& r) {
    return DistanceDriver(Ground{}, b, r.vector(), r.vector(), timeFunction([law](double t) {
                            const TimeValue v = law(t);
                            return TimeValue{3.0 + v.f, v.df, v.ddf};  // positive length
                          }));
  });
  checkConformance(rnd, [&](Random& r) { return RotationDriver(b, c, r.axis(), r.axis(), law); });
}

}  // namespace

// The suite's motions run at t0 in (0.2, 1.5) with difference stencils reaching 4 ms either side;
// a spline's third derivative jumps at its knots (it is C2), so its knots lie outside that window
// and each spline is checked on one of its pieces there: the knots' own continuity is
// tests/time/time_functions' business.
TEMPLATE_TEST_CASE("Time functions: conformance as driver laws", "[conformance][time]", Euler313, Cardan123) {
  Random rnd(703u);
  SECTION("constant") { checkLaw<TestType>(rnd, constant(0.4)); }
  SECTION("linear") { checkLaw<TestType>(rnd, linear(0.3, -0.7)); }
  SECTION("polynomial") { checkLaw<TestType>(rnd, polynomial({0.1, -0.4, 0.8, -0.3})); }
  SECTION("smoothStep") { checkLaw<TestType>(rnd, smoothStep(0.1, 0.2, 1.6, -0.5)); }
  SECTION("harmonic") { checkLaw<TestType>(rnd, harmonic(0.6, 2.5, 0.3, 0.1)); }
  SECTION("cubicSpline, clamped") {
    checkLaw<TestType>(rnd, cubicSpline({-0.5, 0.1, 1.6, 2.2}, {0.0, 0.4, -0.2, 0.3}));
  }
  SECTION("cubicSpline, natural") {
    checkLaw<TestType>(rnd, cubicSpline({0.0, 0.15, 1.55, 2.0}, {0.2, -0.3, 0.5, 0.0}, SplineEnd::natural()));
  }
  SECTION("timeFunction (a user's callable)") {
    checkLaw<TestType>(rnd, timeFunction([](double t) {
                         return std::array<double, 3>{std::cos(t), -std::sin(t), -std::cos(t)};
                       }));
  }
  SECTION("input (no inputs given: its fallback)") { checkLaw<TestType>(rnd, input(0, 0.25)); }
}
