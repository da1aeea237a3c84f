// Drivers (relative rotation, absolute coordinate) against finite differences of their own residuals,
// closed forms at constructed poses, and their construction checks. The distance driver is tested
// with the distance primitive in tests/constraints/primitives.test.cpp.

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <limits>
#include <mbkin/drivers/drivers.hpp>

#include "../support/finite_difference.hpp"

using namespace mbkin;
using namespace mbkin::fdtest;
using Catch::Matchers::Contains;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const Vec3 kNaNVec(0.0, 0.0, kNaN);
const Vec3 kZero = Vec3::Zero();

/// theta(t) with theta', theta'' nonzero, so that every time term of nu and gamma is exercised.
Harmonic randomAngle(Random& r) {
  return harmonic(r.uniform(0.3, 0.8), r.uniform(0.8, 1.6), r.uniform(-kPi, kPi), r.uniform(-kPi, kPi));
}


/// The rotation whose columns are \p f, \p h x f, \p h (f, h unit and perpendicular).
Mat3 triad(const Vec3& f, const Vec3& h) {
  Mat3 m;
  m.col(0) = f;
  m.col(1) = h.cross(f);
  m.col(2) = h;
  return m;
}

/// Checks Phi = sin(alpha - theta(t)) for driver \p c whose (unit) axis and reference in body i are
/// \p hi, \p fi and whose (unit) reference in body j is \p fj, perpendicular to the unit vector \p hj
/// of body j that should align with hi. Body j is placed rotated by alpha about hi relative to body i:
/// A_j = A_i R(hi, alpha) M with M taking the triad (fj, hj x fj, hj) of j onto (fi, hi x fi, hi) of i.
/// The rotations are built with Eigen's AngleAxis and set directly as BodyState::A.
template <class C>
void checkRotationClosedForm(const C& c, const Vec3& hi, const Vec3& fi, const Vec3& hj, const Vec3& fj, Random& rnd) {
  using BI = typename C::BodyI;
  using BJ = typename C::BodyJ;
  REQUIRE(std::abs(hi.norm() - 1.0) < 1e-14);
  REQUIRE(std::abs(fj.dot(hj)) < 1e-14);
  const Mat3 m = triad(fi, hi) * triad(fj, hj).transpose();
  for (int n = 0; n < 5; ++n) {
    const double alpha = rnd.uniform(-kPi, kPi), t = rnd.uniform(0.0, 3.0);
    const Mat3 relative = Eigen::AngleAxisd(alpha, hi).toRotationMatrix() * m;  // body j in body i coordinates
    BodyState i, j;
    if constexpr (kIsGround<BJ>) {
      i.A = relative.transpose();  // then A_j = A_i relative = I, as ground requires
    } else {
      if constexpr (!kIsGround<BI>) i.A = rnd.rotation();
      j.A = i.A * relative;
    }
    i.r = kIsGround<BI> ? Vec3::Zero() : rnd.vector();
    j.r = kIsGround<BJ> ? Vec3::Zero() : rnd.vector();
    ConstraintRows<1> out;
    c.evaluate(i, j, t, kEvalPhi, out);
    CAPTURE(c.label(), alpha, t, c.angle(t).f);
    CHECK(out.phi[0] == Approx(std::sin(alpha - c.angle(t).f)).margin(1e-14));
  }
}

}  // namespace

TEMPLATE_TEST_CASE("RotationDriver: derivatives match finite differences", "[drivers]", Euler313, Cardan123) {
  Random rnd(301u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    {
      INFO("one axis for both bodies");
      checkRandomConstraints(rnd, [&](Random& r) {
        auto c = RotationDriver(bi, bj, r.axis(), randomAngle(r));
        STATIC_REQUIRE(decltype(c)::kIsDriver);
        return c;
      });
    }
    {
      INFO("axis in each body");
      checkRandomConstraints(rnd,
                             [&](Random& r) { return RotationDriver(bi, bj, r.axis(), r.axis(), randomAngle(r)); });
    }
    {
      INFO("axis and references given");
      checkRandomConstraints(rnd, [&](Random& r) {
        const Vec3 hi = r.axis();
        return RotationDriver(bi, bj, hi, r.notParallelTo(hi), r.axis(), randomAngle(r));
      });
    }
  });
}

TEMPLATE_TEST_CASE("RotationDriver: Phi = sin(alpha - theta) at a pose rotated by alpha", "[drivers]", Euler313,
                   Cardan123) {
  Random rnd(302u);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    for (int n = 0; n < kPoses; ++n) {
      {
        INFO("one axis for both bodies");
        const Vec3 h = rnd.axis();
        const Vec3 hu = h.normalized(), f = perpendicular(hu);
        checkRotationClosedForm(RotationDriver(bi, bj, h, randomAngle(rnd)), hu, f, hu, f, rnd);
      }
      {
        INFO("axis in each body");
        const Vec3 hi = rnd.axis(), hj = rnd.axis();
        const Vec3 hiu = hi.normalized(), hju = hj.normalized();
        checkRotationClosedForm(RotationDriver(bi, bj, hi, hj, randomAngle(rnd)), hiu, perpendicular(hiu), hju,
                                perpendicular(hju), rnd);
      }
      {
        INFO("axis and references given");
        const Vec3 hi = rnd.axis(), fi = rnd.notParallelTo(hi), fj = rnd.axis();
        const Vec3 hiu = hi.normalized();
        // the driver uses the part of f_i perpendicular to h_i, and f_j as given (normalized)
        const Vec3 fiu = (fi - fi.dot(hiu) * hiu).normalized(), fju = fj.normalized();
        checkRotationClosedForm(RotationDriver(bi, bj, hi, fi, fj, randomAngle(rnd)), hiu, fiu, perpendicular(fju), fju,
                                rnd);
      }
    }
  });
}

TEMPLATE_TEST_CASE("CoordinateDriver: derivatives match finite differences for every coordinate", "[drivers]", Euler313,
                   Cardan123) {
  using B = Body<0, TestType>;
  Random rnd(303u);
  for (Coordinate which :
       {Coordinate::x, Coordinate::y, Coordinate::z, Coordinate::phi1, Coordinate::phi2, Coordinate::phi3}) {
    const int k = static_cast<int>(which);
    INFO("coordinate " << k);
    checkRandomConstraints(rnd, [&](Random& r) {
      auto c = CoordinateDriver(B{}, which, randomAngle(r));
      STATIC_REQUIRE(decltype(c)::kIsDriver);
      STATIC_REQUIRE(std::is_same_v<typename decltype(c)::BodyI, Ground>);
      CHECK(c.coordinate() == k);
      return c;
    });

    // closed form: Phi = q_k - f(t), Phi_q = e_k, nu = f', gamma = f''
    for (int n = 0; n < 5; ++n) {
      const auto f = randomAngle(rnd);
      const auto c = CoordinateDriver(B{}, which, f);
      const Motion m = randomMotion<B>(rnd);
      const double t = rnd.uniform(0.0, 3.0);
      ConstraintRows<1> out;
      c.evaluate(BodyState{}, stateOf<B>(m, 0.0), t, kEvalAll, out);
      CHECK(out.phi[0] == Approx(m.q[k] - f(t).f).margin(1e-15));
      Eigen::Matrix<double, 1, 6> row = Eigen::Matrix<double, 1, 6>::Zero();
      row[k] = 1.0;
      CHECK(out.Jj == row);
      CHECK(out.Ji.isZero(0.0));
      CHECK(out.nu[0] == f(t).df);
      CHECK(out.gamma[0] == f(t).ddf);
    }
  }
}

TEST_CASE("RotationDriver: zero-length and non-finite axes and references are rejected by name", "[drivers]") {
  const Body<0> b0;
  const Body<1> b1;
  const Vec3 h(0.0, 0.0, 3.0), f(1.0, 0.5, 0.0);
  const auto th = linear(0.0, 1.0);
  REQUIRE_THROWS_AS(RotationDriver(b0, b1, kZero, th), ModelError);
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, kZero, th),
                      Contains("RotationDriver") && Contains("axis") && Contains("zero length"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, kNaNVec, th), Contains("RotationDriver") && Contains("axis"));

  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, kZero, h, th),
                      Contains("RotationDriver") && Contains("axis h_i") && Contains("zero length"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, h, kZero, th),
                      Contains("RotationDriver") && Contains("axis h_j") && Contains("zero length"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, kNaNVec, h, th), Contains("RotationDriver") && Contains("axis h_i"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, h, kNaNVec, th), Contains("RotationDriver") && Contains("axis h_j"));

  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, kZero, f, f, th), Contains("RotationDriver") && Contains("axis h_i"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, kNaNVec, f, f, th), Contains("RotationDriver") && Contains("axis h_i"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, h, kNaNVec, f, th),
                      Contains("RotationDriver") && Contains("reference f_i"));
  // a reference f_i along the axis has no perpendicular part
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, h, -2.0 * h, f, th),
                      Contains("RotationDriver") && Contains("reference f_i"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, h, f, kZero, th), Contains("RotationDriver") && Contains("reference f_j"));
  REQUIRE_THROWS_WITH(RotationDriver(b0, b1, h, f, kNaNVec, th),
                      Contains("RotationDriver") && Contains("reference f_j"));
  REQUIRE_NOTHROW(RotationDriver(b0, b1, h, f, f, th));
}

TEST_CASE("CoordinateDriver: an out-of-range coordinate is rejected", "[drivers]") {
  // Coordinate is an enum class over int, so a cast can produce a value outside x .. phi3.
  for (int bad : {-1, 6, 42}) {
    CAPTURE(bad);
    REQUIRE_THROWS_AS(CoordinateDriver(Body<0>{}, static_cast<Coordinate>(bad), constant(0.0)), ModelError);
    REQUIRE_THROWS_WITH(CoordinateDriver(Body<0>{}, static_cast<Coordinate>(bad), constant(0.0)),
                        Contains("CoordinateDriver") && Contains("coordinate"));
  }
  CHECK(CoordinateDriver(Body<3>{}, Coordinate::phi2, constant(0.0)).label() == "CoordinateDriver (ground - body 3)");
}
