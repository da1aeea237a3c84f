// Euler sequences against independent oracles: elementary rotations written out here, and finite
// differences of the sequence's own rotation matrix and rate matrix along angle paths.

#include <catch2/catch.hpp>
#include <cmath>
#include <mbkin/body/body.hpp>
#include <mbkin/body/euler.hpp>

#include "../support/finite_difference.hpp"

using namespace mbkin;
using namespace mbkin::fdtest;

namespace {

/// 1-2-1: a proper sequence other than 3-1-3, and one whose first axis is x.
using Euler121 = EulerSequence<0, 1, 0>;
/// 2-1-3: a Cardan sequence with a cyclic-odd axis order, unlike 1-2-3.
using Cardan213 = EulerSequence<1, 0, 2>;

Mat3 rx(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << 1, 0, 0,  //
      0, c, -s,  //
      0, s, c;
  return m;
}
Mat3 ry(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << c, 0, s,  //
      0, 1, 0,   //
      -s, 0, c;
  return m;
}
Mat3 rz(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 m;
  m << c, -s, 0,  //
      s, c, 0,    //
      0, 0, 1;
  return m;
}
Mat3 elementaryRotation(int axis, double a) { return axis == 0 ? rx(a) : axis == 1 ? ry(a) : rz(a); }

/// The axial vector of a (nearly) skew-symmetric matrix, from its skew part.
Vec3 axial(const Mat3& w) {
  const Mat3 s = 0.5 * (w - w.transpose());
  return Vec3(s(2, 1), s(0, 2), s(1, 0));
}

constexpr int kSamples = 40;

}  // namespace

TEMPLATE_TEST_CASE("Euler sequence: rotation is the product of elementary rotations and is proper orthogonal",
                   "[body][euler]", Euler313, Cardan123, Cardan321, Euler121, Cardan213) {
  using S = TestType;
  Random rnd(1313u);
  STATIC_REQUIRE(S::kProper == (S::kFirst == S::kThird));
  for (int n = 0; n < kSamples; ++n) {
    // any angles at all, singular or not: the rotation matrix is defined everywhere
    const Vec3 phi = rnd.vector(4.0);
    CAPTURE(phi.transpose());
    const Mat3 a = S::rotation(phi);
    const Mat3 expected = elementaryRotation(S::kFirst, phi[0]) * elementaryRotation(S::kSecond, phi[1]) *
                          elementaryRotation(S::kThird, phi[2]);
    CHECK(maxAbs(a - expected) <= 1e-14);
    CHECK(maxAbs(a.transpose() * a - Mat3::Identity()) <= 1e-14);
    CHECK(a.determinant() == Approx(1.0).margin(1e-14));
    for (int axis = 0; axis < 3; ++axis)
      CHECK(maxAbs(S::elementary(axis, phi[axis]) - elementaryRotation(axis, phi[axis])) <= 1e-15);
  }
}

TEMPLATE_TEST_CASE("Euler sequence: G and B map angle rates to the angular velocity of A(phi(t))", "[body][euler]",
                   Euler313, Cardan123, Cardan321, Euler121, Cardan213) {
  using S = TestType;
  Random rnd(2718u);
  for (int n = 0; n < kSamples; ++n) {
    const Vec3 phi0 = rnd.angles<S>();
    const Vec3 phid = rnd.vector(1.5), phidd = rnd.vector(1.5);
    CAPTURE(phi0.transpose(), phid.transpose(), phidd.transpose());
    const auto path = [&](double t) { return Vec3(phi0 + t * phid + 0.5 * t * t * phidd); };
    const Mat3 a = S::rotation(phi0);
    const Mat3 aDot = derivative([&](double t) { return Mat3(S::rotation(path(t))); });
    const double scale = 1.0 + phid.norm();

    // omega~ = Adot A^T must be skew-symmetric, and its axial vector is G phid.
    const Mat3 wGlobal = aDot * a.transpose();
    CHECK(maxAbs(wGlobal + wGlobal.transpose()) <= kTolerance1 * scale);
    const Mat3 g = S::globalRateMatrix(phi0);
    CAPTURE((g * phid).transpose(), axial(wGlobal).transpose());
    CHECK(maxAbs(g * phid - axial(wGlobal)) <= kTolerance1 * scale);

    // Body-fixed angular velocity: omega'~ = A^T Adot, omega' = B phid, and B = A^T G.
    const Mat3 wBody = a.transpose() * aDot;
    CHECK(maxAbs(wBody + wBody.transpose()) <= kTolerance1 * scale);
    const Mat3 b = S::bodyRateMatrix(phi0);
    CHECK(maxAbs(b * phid - axial(wBody)) <= kTolerance1 * scale);
    CHECK(maxAbs(b - a.transpose() * g) <= 1e-14);
  }
}

TEMPLATE_TEST_CASE("Euler sequence: rateBias is Gdot phid", "[body][euler]", Euler313, Cardan123, Cardan321, Euler121,
                   Cardan213) {
  using S = TestType;
  Random rnd(1618u);
  for (int n = 0; n < kSamples; ++n) {
    const Vec3 phi0 = rnd.angles<S>();
    const Vec3 phid = rnd.vector(1.5), phidd = rnd.vector(1.5);
    CAPTURE(phi0.transpose(), phid.transpose(), phidd.transpose());
    const Mat3 g0 = S::globalRateMatrix(phi0);
    const Vec3 bias = S::rateBias(g0, phid);
    const double scale = 1.0 + phid.squaredNorm() + phidd.norm();

    // d/dt [G(phi(t)) phid] along phi(t) = phi0 + t phid, with phid held fixed: that is Gdot phid.
    const Vec3 gDotPhid = derivative([&](double t) { return Vec3(S::globalRateMatrix(phi0 + t * phid) * phid); });
    CAPTURE(bias.transpose(), gDotPhid.transpose());
    CHECK(maxAbs(bias - gDotPhid) <= kTolerance1 * scale);

    // The angular acceleration along a path with angular accelerations: alpha = G phidd + Gdot phid.
    const Vec3 alpha = derivative([&](double t) {
      const Vec3 phi = phi0 + t * phid + 0.5 * t * t * phidd;
      return Vec3(S::globalRateMatrix(phi) * (phid + t * phidd));
    });
    CHECK(maxAbs(g0 * phidd + bias - alpha) <= kTolerance1 * scale);

    // The same acceleration seen through A: d/dt (axial(Adot A^T)), by differences of differences.
    const Vec3 alphaFromA = derivative(
        [&](double t) {
          const auto path = [&](double u) {
            const double tu = t + u;
            return Vec3(phi0 + tu * phid + 0.5 * tu * tu * phidd);
          };
          const Mat3 aDot = derivative([&](double u) { return Mat3(S::rotation(path(u))); });
          return axial(aDot * S::rotation(path(0.0)).transpose());
        },
        kStep2);
    CHECK(maxAbs(g0 * phidd + bias - alphaFromA) <= kTolerance2 * scale);
  }
}

TEMPLATE_TEST_CASE("Euler sequence: singularityMeasure is |det G| and vanishes at the documented angles",
                   "[body][euler]", Euler313, Cardan123, Cardan321, Euler121, Cardan213) {
  using S = TestType;
  Random rnd(4242u);
  for (int n = 0; n < kSamples; ++n) {
    const Vec3 phi = rnd.vector(4.0);
    CAPTURE(phi.transpose());
    CHECK(S::singularityMeasure(phi) == Approx(std::abs(S::globalRateMatrix(phi).determinant())).margin(1e-14));
    const Vec3 safe = rnd.angles<S>();
    // 0.35 rad from the singularity: |sin| or |cos| of the middle angle is at least sin(0.35)
    CHECK(S::singularityMeasure(safe) >= std::sin(0.35) - 1e-15);
  }
  // proper sequences: sin(phi2) = 0; Cardan sequences: cos(phi2) = 0
  const double singular[] = {S::kProper ? 0.0 : kPi / 2, S::kProper ? kPi : -kPi / 2, S::kProper ? -kPi : 3 * kPi / 2};
  for (double middle : singular) {
    const Vec3 phi(rnd.uniform(-kPi, kPi), middle, rnd.uniform(-kPi, kPi));
    CAPTURE(phi.transpose());
    CHECK(S::singularityMeasure(phi) <= 1e-15);
    CHECK(std::abs(S::globalRateMatrix(phi).determinant()) <= 1e-15);
    // there, the first and third rotation axes coincide (up to sign)
    const Mat3 g = S::globalRateMatrix(phi);
    CHECK(g.col(0).cross(g.col(2)).norm() <= 1e-15);
  }
}

// BodyState::setPositionNear updates sines and cosines by angle addition: it must agree with the
// exact path (std::sin, std::cos of the new angles) to about an ulp, cut its chains, and step aside
// for larger changes.
TEMPLATE_TEST_CASE("BodyState: setPositionNear agrees with setPosition to an ulp and cuts its chains", "[body][euler]",
                   Euler313, Cardan123, Euler121) {
  using S = TestType;
  Random rnd(777u);
  const Vec3 r0(0.1, -0.2, 0.3);
  for (int n = 0; n < kSamples; ++n) {
    const Vec3 phi0 = rnd.vector(4.0);
    for (const double size : {0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3, BodyState::kIncrementLimit}) {
      BodyState near, exact;
      near.setPosition<S>(r0, phi0);
      Vec3 phi = phi0;
      for (int step = 0; step < BodyState::kMaxIncrements; ++step) {
        phi += size * rnd.vector(1.0);  // each change at most `size` per angle
        near.setPositionNear<S>(r0, phi);
        exact.setPosition<S>(r0, phi);
        CAPTURE(phi0.transpose(), size, step);
        CHECK(near.increments == (size <= BodyState::kIncrementLimit ? step + 1 : 0));
        for (int k = 0; k < 3; ++k) {
          CHECK(std::abs(near.sinPhi[k] - std::sin(phi[k])) <= 5e-16);  // a few ulp after a chain of updates
          CHECK(std::abs(near.cosPhi[k] - std::cos(phi[k])) <= 5e-16);  // a few ulp after a chain of updates
        }
        CHECK(maxAbs(near.A - exact.A) <= 1e-15);
        CHECK(maxAbs(near.G - exact.G) <= 1e-15);
        CHECK(near.phi == phi);
      }
      // after kMaxIncrements updates the next call is exact again, whatever the change
      phi += size * rnd.vector(1.0);
      near.setPositionNear<S>(r0, phi);
      CHECK(near.increments == 0);
      CHECK(near.sinPhi == Vec3(std::sin(phi[0]), std::sin(phi[1]), std::sin(phi[2])));
    }
    // a change above the limit takes the exact path
    BodyState b;
    b.setPosition<S>(r0, phi0);
    const Vec3 far = phi0 + Vec3(2.0 * BodyState::kIncrementLimit, 0.0, 0.0);
    b.setPositionNear<S>(r0, far);
    CHECK(b.increments == 0);
    CHECK(b.cosPhi[0] == std::cos(far[0]));
  }
}
