// The device half of the conformance suite: the OpenCL C form of every built-in constraint type
// against its C++ form on the CPU OpenCL device (PoCL): Phi, every entry of Phi_q, nu and gamma to
// 1e-13 relative at random poses (tests/support/device_conformance.hpp).
//
// Coverage: every type and constructor in every body pairing (two moving bodies, ground - body,
// body - ground; Gear and RackPinion couple two moving bodies, both ways round) with the Euler
// sequences Euler313 and Cardan123; the third sequence of body/euler.hpp, Cardan321, with Fixed, Dot2,
// DistanceDriver, RotationDriver and Gear, which between them use every primitive of the
// descriptions (the sequence only changes the body states the generated code starts from); the
// distance driver with every kind of time function (the function is evaluated on
// the host, so the sweep runs in one pairing). Without mbkin::opencl in the build, or without an
// OpenCL CPU device with double precision, each test case prints why and exits with 77: CTest
// reports it as skipped (SKIP_RETURN_CODE 77), never as passed.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>
#include <mbkin/constraints/joints.hpp>
#include <mbkin/constraints/primitives.hpp>
#include <mbkin/drivers/drivers.hpp>
#include <mbkin/time/time_functions.hpp>

#include "../support/device_conformance.hpp"
#include "../support/finite_difference.hpp"

using namespace mbkin;
using namespace mbkin::fdtest;
using mbkin::devtest::checkDeviceForm;
using mbkin::devtest::deviceFormSummary;

namespace {


/// theta(t) with theta', theta'' nonzero, so that every time term of nu and gamma is exercised.
Harmonic randomAngle(Random& r) {
  return harmonic(r.uniform(0.3, 0.8), r.uniform(0.8, 1.6), r.uniform(-kPi, kPi), r.uniform(-kPi, kPi));
}

/// Knots around the test times [0.2, 1.5] with random values near \p mid.
std::vector<double> splineValues(Random& r, double mid) {
  return {mid + r.uniform(-0.3, 0.3), mid + r.uniform(-0.3, 0.3), mid + r.uniform(-0.3, 0.3),
          mid + r.uniform(-0.3, 0.3), mid + r.uniform(-0.3, 0.3)};
}
const std::vector<double> kSplineTimes = {0.0, 0.4, 0.8, 1.2, 1.7};

}  // namespace

// A proper Euler sequence and a Cardan sequence.
#define MBKIN_DEVICE_SEQUENCES Euler313, Cardan123

TEST_CASE("Device form: the comparison fails on a wrong Phi_q entry", "[conformance][!shouldfail]") {
  // a structurally zero entry off by 1e-12 (ten times the tolerance at this scale) must not pass
  mbkin::devtest::FormValues cpu(1, 1, 6, 0);
  cpu.phi = {0.5};
  cpu.jac = {0.0, 0.0, 0.0, 0.25, -0.5, 0.0};
  cpu.nu = {0.0};
  cpu.gamma = {-0.75};
  mbkin::devtest::FormValues dev = cpu;
  dev.jac[2] = 1.5e-12;
  mbkin::devtest::compareForms("a wrong Phi_q entry", dev, cpu, false);
}

TEST_CASE("Device form: the comparison fails on an unwritten gamma row", "[conformance][!shouldfail]") {
  // what the device leaves unwritten stays NaN, which must not pass
  mbkin::devtest::FormValues cpu(1, 1, 6, 0);
  cpu.phi = {0.5};
  cpu.jac = {0.0, 0.0, 0.0, 0.25, -0.5, 0.0};
  cpu.nu = {0.0};
  cpu.gamma = {0.0};
  mbkin::devtest::FormValues dev = cpu;
  dev.gamma[0] = std::numeric_limits<double>::quiet_NaN();
  mbkin::devtest::compareForms("an unwritten gamma row", dev, cpu, false);
}

TEMPLATE_TEST_CASE("Device form: Dot1", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1101u);
  forEachPairing<TestType>([&](auto bi, auto bj) { checkDeviceForm(Dot1(bi, bj, rnd.axis(), rnd.axis()), rnd); });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Dot2", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1102u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    const Vec3 a = rnd.axis(), si = rnd.vector(), sj = rnd.vector();
    checkDeviceForm(Dot2(bi, bj, a, si, sj), rnd);
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Spherical", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1103u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    const Vec3 si = rnd.vector(), sj = rnd.vector();
    checkDeviceForm(Spherical(bi, bj, si, sj), rnd);
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Distance (constant length)", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1104u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    const Vec3 si = rnd.vector(), sj = rnd.vector();
    const auto c = Distance(bi, bj, si, sj, rnd.uniform(0.5, 2.0));
    STATIC_REQUIRE(!decltype(c)::kIsDriver);
    checkDeviceForm(c, rnd);
  });
  WARN(deviceFormSummary());
}

namespace {

/// Checks a distance driver between \p bi and \p bj whose length follows \p length (the points drawn
/// first, so that the order in which \p rnd is used is fixed).
template <class BI, class BJ, class F>
void checkDistanceDriver(BI bi, BJ bj, Random& rnd, const char* kind, F length) {
  INFO("length(t): " << kind);
  const Vec3 si = rnd.vector(), sj = rnd.vector();
  const auto c = DistanceDriver(bi, bj, si, sj, std::move(length));
  // a constant length makes the plain Distance (no driver equation, the length a model number)
  STATIC_REQUIRE(decltype(c)::kIsDriver == !std::is_same_v<F, Constant>);
  checkDeviceForm(c, rnd);
}

/// A length with l' and l'' nonzero at every t: the terms 2 l l' (nu) and 2 (l'^2 + l l'') (gamma) matter.
Harmonic randomLength(Random& rnd) {
  const double amplitude = rnd.uniform(0.2, 0.5), omega = rnd.uniform(0.8, 1.6), phase = rnd.uniform(-1.0, 1.0);
  return harmonic(amplitude, omega, phase, 2.0);
}

}  // namespace

TEMPLATE_TEST_CASE("Device form: DistanceDriver", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1105u);
  forEachPairing<TestType>([&](auto bi, auto bj) { checkDistanceDriver(bi, bj, rnd, "harmonic", randomLength(rnd)); });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: DistanceDriver with every kind of time function", "[conformance][opencl]",
                   MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1113u);
  const Body<0, TestType> bi;
  const Body<1, TestType> bj;
  checkDistanceDriver(bi, bj, rnd, "constant", constant(rnd.uniform(0.5, 2.0)));
  {
    const double l0 = rnd.uniform(0.8, 1.5), rate = rnd.uniform(-0.3, 0.3);
    checkDistanceDriver(bi, bj, rnd, "linear", linear(l0, rate));
  }
  {
    const double c0 = rnd.uniform(1.0, 1.5), c1 = rnd.uniform(-0.5, 0.5), c2 = rnd.uniform(-0.5, 0.5);
    checkDistanceDriver(bi, bj, rnd, "polynomial", polynomial({c0, c1, c2, 0.2}));
  }
  {
    // the test times [0.2, 1.5] lie inside the transition, where l' and l'' are nonzero
    const double f0 = rnd.uniform(0.5, 1.0), f1 = rnd.uniform(1.2, 2.0);
    checkDistanceDriver(bi, bj, rnd, "smoothStep", smoothStep(0.0, f0, 2.0, f1));
  }
  checkDistanceDriver(bi, bj, rnd, "harmonic", randomLength(rnd));
  {
    const std::vector<double> values = splineValues(rnd, 1.5);
    checkDistanceDriver(bi, bj, rnd, "cubicSpline, clamped ends", cubicSpline(kSplineTimes, values));
  }
  {
    const std::vector<double> values = splineValues(rnd, 1.5);
    checkDistanceDriver(bi, bj, rnd, "cubicSpline, natural ends",
                        cubicSpline(kSplineTimes, values, SplineEnd::natural()));
  }
  {
    const double l0 = rnd.uniform(1.0, 1.5), w = rnd.uniform(0.5, 1.5);
    checkDistanceDriver(bi, bj, rnd, "timeFunction (a user callable)", timeFunction([l0, w](double t) {
                          return TimeValue{l0 + 0.2 * std::sin(w * t), 0.2 * w * std::cos(w * t),
                                           -0.2 * w * w * std::sin(w * t)};
                        }));
  }
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Revolute", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1106u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    const Vec3 si = rnd.vector(), sj = rnd.vector(), hi = rnd.axis(), hj = rnd.axis();
    checkDeviceForm(Revolute(bi, bj, si, sj, hi, hj), rnd);
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Universal", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1107u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    const Vec3 si = rnd.vector(), sj = rnd.vector(), hi = rnd.axis(), hj = rnd.axis();
    checkDeviceForm(Universal(bi, bj, si, sj, hi, hj), rnd);
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Cylindrical", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1108u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    const Vec3 si = rnd.vector(), sj = rnd.vector(), hi = rnd.axis(), hj = rnd.axis();
    checkDeviceForm(Cylindrical(bi, bj, si, sj, hi, hj), rnd);
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Translational", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1109u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    {
      INFO("references derived from the axes");
      const Vec3 si = rnd.vector(), sj = rnd.vector(), hi = rnd.axis(), hj = rnd.axis();
      checkDeviceForm(Translational(bi, bj, si, sj, hi, hj), rnd);
    }
    {
      INFO("references given");
      const Vec3 si = rnd.vector(), sj = rnd.vector(), hi = rnd.axis(), hj = rnd.axis();
      const Vec3 ri = rnd.notParallelTo(hi), rj = rnd.notParallelTo(hj);
      checkDeviceForm(Translational(bi, bj, si, sj, hi, hj, ri, rj), rnd);
    }
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Fixed", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1110u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    {
      INFO("body frames as joint triads (identity)");
      const Vec3 si = rnd.vector(), sj = rnd.vector();
      checkDeviceForm(Fixed(bi, bj, si, sj), rnd);
    }
    {
      INFO("random orthonormal joint triads");
      const Vec3 si = rnd.vector(), sj = rnd.vector();
      const Mat3 ci = rnd.rotation(), cj = rnd.rotation();
      checkDeviceForm(Fixed(bi, bj, si, sj, ci, cj), rnd);
    }
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: RotationDriver, every constructor", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1111u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    {
      INFO("one axis for both bodies");
      const Vec3 h = rnd.axis();
      const auto c = RotationDriver(bi, bj, h, randomAngle(rnd));
      STATIC_REQUIRE(decltype(c)::kIsDriver);
      checkDeviceForm(c, rnd);
    }
    {
      INFO("axis in each body");
      const Vec3 hi = rnd.axis(), hj = rnd.axis();
      checkDeviceForm(RotationDriver(bi, bj, hi, hj, randomAngle(rnd)), rnd);
    }
    {
      INFO("axis and references given");
      const Vec3 hi = rnd.axis(), fi = rnd.notParallelTo(hi), fj = rnd.axis();
      checkDeviceForm(RotationDriver(bi, bj, hi, fi, fj, randomAngle(rnd)), rnd);
    }
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Planar", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1115u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    const Vec3 si = rnd.vector(), sj = rnd.vector(), hi = rnd.axis(), hj = rnd.axis();
    checkDeviceForm(Planar(bi, bj, si, sj, hi, hj), rnd);
  });
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: Gear and RackPinion", "[conformance][opencl]", MBKIN_DEVICE_SEQUENCES) {
  Random rnd(1116u);
  const Body<0, TestType> a;
  const Body<1, TestType> b;
  {
    const double ratio = rnd.uniform(-3.0, -0.2), phase = rnd.uniform(-1.0, 1.0);
    checkDeviceForm(Gear(a, b, ratio, phase), rnd);
  }
  {
    const double ratio = rnd.uniform(0.2, 3.0), phase = rnd.uniform(-1.0, 1.0);
    checkDeviceForm(Gear(b, a, ratio, phase), rnd);
  }
  {
    const double ratio = rnd.uniform(-0.2, 0.2), phase = rnd.uniform(-1.0, 1.0);
    checkDeviceForm(RackPinion(a, b, ratio, rnd.axis(), phase), rnd);
  }
  {
    const double ratio = rnd.uniform(-0.2, 0.2), phase = rnd.uniform(-1.0, 1.0);
    checkDeviceForm(RackPinion(b, a, ratio, rnd.axis(), phase), rnd);
  }
  WARN(deviceFormSummary());
}

TEMPLATE_TEST_CASE("Device form: CoordinateDriver, every coordinate", "[conformance][opencl]",
                   MBKIN_DEVICE_SEQUENCES) {
  using B = Body<0, TestType>;
  Random rnd(1112u);
  for (Coordinate which :
       {Coordinate::x, Coordinate::y, Coordinate::z, Coordinate::phi1, Coordinate::phi2, Coordinate::phi3}) {
    INFO("coordinate " << static_cast<int>(which));
    const auto c = CoordinateDriver(B{}, which, randomAngle(rnd));
    STATIC_REQUIRE(decltype(c)::kIsDriver);
    checkDeviceForm(c, rnd);
  }
  WARN(deviceFormSummary());
}

TEST_CASE("Device form: Cardan321 with Fixed, Dot2, DistanceDriver, RotationDriver and Gear", "[conformance][opencl]") {
  // between them every primitive of the descriptions (spherical, dot-1, dot-2, distance, rotation, linear)
  Random rnd(1114u);
  {
    const double ratio = rnd.uniform(-3.0, -0.2), phase = rnd.uniform(-1.0, 1.0);
    checkDeviceForm(Gear(Body<0, Cardan321>{}, Body<1, Cardan321>{}, ratio, phase), rnd);
  }
  forEachPairing<Cardan321>([&](auto bi, auto bj) {
    {
      const Vec3 si = rnd.vector(), sj = rnd.vector();
      const Mat3 ci = rnd.rotation(), cj = rnd.rotation();
      checkDeviceForm(Fixed(bi, bj, si, sj, ci, cj), rnd);
    }
    {
      const Vec3 a = rnd.axis(), si = rnd.vector(), sj = rnd.vector();
      checkDeviceForm(Dot2(bi, bj, a, si, sj), rnd);
    }
    checkDistanceDriver(bi, bj, rnd, "harmonic", randomLength(rnd));
    {
      const Vec3 hi = rnd.axis(), fi = rnd.notParallelTo(hi), fj = rnd.axis();
      checkDeviceForm(RotationDriver(bi, bj, hi, fi, fj, randomAngle(rnd)), rnd);
    }
  });
  WARN(deviceFormSummary());
}
