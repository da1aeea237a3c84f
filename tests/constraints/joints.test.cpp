// Joints (revolute, universal, cylindrical, translational, fixed) against finite differences of their
// own residuals, and their construction checks.

#include <catch2/catch.hpp>
#include <limits>
#include <mbkin/constraints/joints.hpp>

#include "../support/finite_difference.hpp"

using namespace mbkin;
using namespace mbkin::fdtest;
using Catch::Matchers::Contains;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const Vec3 kNaNVec(kNaN, 0.0, 1.0);
const Vec3 kZero = Vec3::Zero();


}  // namespace

TEMPLATE_TEST_CASE("Revolute: derivatives match finite differences", "[constraints][joints]", Euler313, Cardan123) {
  Random rnd(201u);
  STATIC_REQUIRE(!Revolute<Ground, Body<0>>::kIsDriver);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    checkRandomConstraints(rnd,
                           [&](Random& r) { return Revolute(bi, bj, r.vector(), r.vector(), r.axis(), r.axis()); });
  });
}

TEMPLATE_TEST_CASE("Universal: derivatives match finite differences", "[constraints][joints]", Euler313, Cardan123) {
  Random rnd(202u);
  STATIC_REQUIRE(!Universal<Ground, Body<0>>::kIsDriver);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    checkRandomConstraints(rnd,
                           [&](Random& r) { return Universal(bi, bj, r.vector(), r.vector(), r.axis(), r.axis()); });
  });
}

TEMPLATE_TEST_CASE("Cylindrical: derivatives match finite differences", "[constraints][joints]", Euler313, Cardan123) {
  Random rnd(203u);
  STATIC_REQUIRE(!Cylindrical<Ground, Body<0>>::kIsDriver);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    checkRandomConstraints(rnd,
                           [&](Random& r) { return Cylindrical(bi, bj, r.vector(), r.vector(), r.axis(), r.axis()); });
  });
}

TEMPLATE_TEST_CASE("Translational: derivatives match finite differences", "[constraints][joints]", Euler313,
                   Cardan123) {
  Random rnd(204u);
  STATIC_REQUIRE(!Translational<Ground, Body<0>>::kIsDriver);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    {
      INFO("references derived from the axes");
      checkRandomConstraints(
          rnd, [&](Random& r) { return Translational(bi, bj, r.vector(), r.vector(), r.axis(), r.axis()); });
    }
    {
      INFO("references given");
      checkRandomConstraints(rnd, [&](Random& r) {
        const Vec3 hi = r.axis(), hj = r.axis();
        const Vec3 ri = r.notParallelTo(hi), rj = r.notParallelTo(hj);
        return Translational(bi, bj, r.vector(), r.vector(), hi, hj, ri, rj);
      });
    }
  });
}

TEMPLATE_TEST_CASE("Fixed: derivatives match finite differences", "[constraints][joints]", Euler313, Cardan123) {
  Random rnd(205u);
  STATIC_REQUIRE(!Fixed<Ground, Body<0>>::kIsDriver);
  forEachPairing<TestType>([&](auto bi, auto bj) {
    {
      INFO("body frames as joint triads");
      checkRandomConstraints(rnd, [&](Random& r) { return Fixed(bi, bj, r.vector(), r.vector()); });
    }
    {
      INFO("joint triads given");
      checkRandomConstraints(
          rnd, [&](Random& r) { return Fixed(bi, bj, r.vector(), r.vector(), r.rotation(), r.rotation()); });
    }
  });
}

TEST_CASE("Joints: zero-length and non-finite axes and points are rejected by name", "[constraints][joints]") {
  const Body<0> b0;
  const Body<1> b1;
  const Vec3 s(0.1, 0.2, 0.3), h(0.0, 0.0, 2.0);

  SECTION("Revolute") {
    REQUIRE_THROWS_AS(Revolute(b0, b1, s, s, kZero, h), ModelError);
    REQUIRE_THROWS_WITH(Revolute(b0, b1, s, s, kZero, h),
                        Contains("Revolute") && Contains("axis h_i") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Revolute(b0, b1, s, s, h, kZero),
                        Contains("Revolute") && Contains("axis h_j") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Revolute(b0, b1, s, s, kNaNVec, h), Contains("Revolute") && Contains("axis h_i"));
    REQUIRE_THROWS_WITH(Revolute(b0, b1, s, s, h, kNaNVec), Contains("Revolute") && Contains("axis h_j"));
    REQUIRE_THROWS_WITH(Revolute(b0, b1, kNaNVec, s, h, h), Contains("Revolute") && Contains("point s_i"));
    REQUIRE_THROWS_WITH(Revolute(b0, b1, s, kNaNVec, h, h), Contains("Revolute") && Contains("point s_j"));
  }
  SECTION("Universal") {
    REQUIRE_THROWS_AS(Universal(b0, b1, s, s, kZero, h), ModelError);
    REQUIRE_THROWS_WITH(Universal(b0, b1, s, s, kZero, h),
                        Contains("Universal") && Contains("axis h_i") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Universal(b0, b1, s, s, h, kZero),
                        Contains("Universal") && Contains("axis h_j") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Universal(b0, b1, s, s, kNaNVec, h), Contains("Universal") && Contains("axis h_i"));
    REQUIRE_THROWS_WITH(Universal(b0, b1, s, s, h, kNaNVec), Contains("Universal") && Contains("axis h_j"));
    REQUIRE_THROWS_WITH(Universal(b0, b1, kNaNVec, s, h, h), Contains("Universal") && Contains("point s_i"));
    REQUIRE_THROWS_WITH(Universal(b0, b1, s, kNaNVec, h, h), Contains("Universal") && Contains("point s_j"));
  }
  SECTION("Cylindrical") {
    REQUIRE_THROWS_AS(Cylindrical(b0, b1, s, s, kZero, h), ModelError);
    REQUIRE_THROWS_WITH(Cylindrical(b0, b1, s, s, kZero, h),
                        Contains("Cylindrical") && Contains("axis h_i") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Cylindrical(b0, b1, s, s, h, kZero),
                        Contains("Cylindrical") && Contains("axis h_j") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Cylindrical(b0, b1, s, s, kNaNVec, h), Contains("Cylindrical") && Contains("axis h_i"));
    REQUIRE_THROWS_WITH(Cylindrical(b0, b1, s, s, h, kNaNVec), Contains("Cylindrical") && Contains("axis h_j"));
    REQUIRE_THROWS_WITH(Cylindrical(b0, b1, kNaNVec, s, h, h), Contains("Cylindrical") && Contains("point s_i"));
    REQUIRE_THROWS_WITH(Cylindrical(b0, b1, s, kNaNVec, h, h), Contains("Cylindrical") && Contains("point s_j"));
  }
  SECTION("Translational") {
    const Vec3 r(1.0, 0.0, 0.0);
    REQUIRE_THROWS_AS(Translational(b0, b1, s, s, kZero, h), ModelError);
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, kZero, h),
                        Contains("Translational") && Contains("axis h_i") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, h, kZero),
                        Contains("Translational") && Contains("axis h_j") && Contains("zero length"));
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, kNaNVec, h), Contains("Translational") && Contains("axis h_i"));
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, h, kNaNVec), Contains("Translational") && Contains("axis h_j"));
    REQUIRE_THROWS_WITH(Translational(b0, b1, kNaNVec, s, h, h), Contains("Translational") && Contains("point s_i"));
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, kNaNVec, h, h), Contains("Translational") && Contains("point s_j"));
    // given references
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, h, h, kZero, r),
                        Contains("Translational") && Contains("reference r_i"));
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, h, h, r, kZero),
                        Contains("Translational") && Contains("reference r_j"));
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, h, h, kNaNVec, r),
                        Contains("Translational") && Contains("reference r_i"));
    REQUIRE_THROWS_AS(Translational(b0, b1, s, s, h, h, -3.0 * h, r), ModelError);
    REQUIRE_THROWS_WITH(Translational(b0, b1, s, s, h, h, -3.0 * h, r),
                        Contains("Translational") && Contains("reference r_i") && Contains("parallel"));
    REQUIRE_NOTHROW(Translational(b0, b1, s, s, h, h, Vec3(1.0, 1.0, 5.0), r));
  }
  SECTION("Fixed") {
    REQUIRE_THROWS_AS(Fixed(b0, b1, kNaNVec, s), ModelError);
    REQUIRE_THROWS_WITH(Fixed(b0, b1, kNaNVec, s), Contains("Fixed") && Contains("point s_i"));
    REQUIRE_THROWS_WITH(Fixed(b0, b1, s, kNaNVec), Contains("Fixed") && Contains("point s_j"));
    const Mat3 rot = Eigen::AngleAxisd(0.7, Vec3(1.0, 2.0, 3.0).normalized()).toRotationMatrix();
    Mat3 scaled = 2.0 * rot, sheared = rot, withNaN = rot;
    sheared(0, 1) += 1e-6;
    withNaN(2, 2) = kNaN;
    for (const Mat3& bad : {scaled, sheared, withNaN}) {
      CAPTURE(bad);
      REQUIRE_THROWS_AS(Fixed(b0, b1, s, s, bad, rot), ModelError);
      REQUIRE_THROWS_WITH(Fixed(b0, b1, s, s, bad, rot), Contains("Fixed") && Contains("orthonormal"));
      REQUIRE_THROWS_WITH(Fixed(b0, b1, s, s, rot, bad), Contains("Fixed") && Contains("orthonormal"));
    }
    REQUIRE_NOTHROW(Fixed(b0, b1, s, s, rot, rot.transpose()));
  }
}

TEST_CASE("Joints: labels name the kind, the user's name and the bodies", "[constraints][joints]") {
  const Vec3 s(0.1, 0.2, 0.3), h(0.0, 0.0, 1.0);
  CHECK(Revolute(Ground{}, Body<0>{}, s, s, h, h).named("boom pin").label() == "Revolute 'boom pin' (ground - body 0)");
  CHECK(Fixed(Body<2>{}, Ground{}, s, s).label() == "Fixed (body 2 - ground)");
}
