// Compile-time facts of systems (counts, row offsets, the block pattern of Phi_q), the structural
// zeros of the assembled Jacobian, and the names used in messages.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <type_traits>

#include <mbkin/linalg/eigen_policy.hpp>
#include "../support/mechanisms.hpp"

using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {

using SliderCrankSystem = decltype(makeSliderCrank(SliderCrankGeometry{}, linear(0.0, 1.0)));
using FourBarSystem = decltype(makeFourBar(FourBarGeometry{}, linear(0.0, 1.0)));
using HookeSystem = decltype(makeHooke(HookeGeometry{}, linear(0.0, 1.0)));
using BoomSystem = decltype(makeBoom(linear(0.5, 0.1)));

template <std::size_t N>
constexpr bool sameOffsets(const std::array<int, N>& a, const std::array<int, N>& b) {
  for (std::size_t k = 0; k < N; ++k)
    if (a[k] != b[k]) return false;
  return true;
}

template <std::size_t N>
constexpr bool sameBlocks(const std::array<JacobianBlock, N>& a, const std::array<JacobianBlock, N>& b) {
  for (std::size_t k = 0; k < N; ++k)
    if (a[k].row != b[k].row || a[k].rows != b[k].rows || a[k].body != b[k].body) return false;
  return true;
}

// ---- slider-crank: Revolute(g, 0), Spherical(0, 1), Universal(1, 2), Translational(g, 2), driver(g, 0)
static_assert(SliderCrankSystem::kBodies == 3);
static_assert(SliderCrankSystem::kCoordinates == 18);
static_assert(SliderCrankSystem::kEquations == 18);
static_assert(SliderCrankSystem::kDriverEquations == 1);
static_assert(SliderCrankSystem::kDegreesOfFreedom == 1);
static_assert(SliderCrankSystem::kConstraintCount == 5);
static_assert(sameOffsets(SliderCrankSystem::kRowOffsets, std::array<int, 6>{0, 5, 8, 12, 17, 18}));
static_assert(SliderCrankSystem::kJacobianBlockCount == 7);
static_assert(sameBlocks(SliderCrankSystem::kJacobianBlocks,
                         std::array<JacobianBlock, 7>{{{0, 5, 0}, {5, 3, 0}, {5, 3, 1}, {8, 4, 1}, {8, 4, 2},
                                                       {12, 5, 2}, {17, 1, 0}}}));
static_assert(std::is_same_v<SliderCrankSystem::SequenceOf<2>, Cardan123>);

// ---- four-bar: Revolute(g, 0), Spherical(0, 1), Universal(1, 2), Revolute(g, 2), driver(g, 0)
static_assert(FourBarSystem::kBodies == 3);
static_assert(FourBarSystem::kCoordinates == 18);
static_assert(FourBarSystem::kEquations == 18);
static_assert(FourBarSystem::kDriverEquations == 1);
static_assert(FourBarSystem::kDegreesOfFreedom == 1);
static_assert(sameOffsets(FourBarSystem::kRowOffsets, std::array<int, 6>{0, 5, 8, 12, 17, 18}));
static_assert(FourBarSystem::kJacobianBlockCount == 7);
static_assert(sameBlocks(FourBarSystem::kJacobianBlocks,
                         std::array<JacobianBlock, 7>{{{0, 5, 0}, {5, 3, 0}, {5, 3, 1}, {8, 4, 1}, {8, 4, 2},
                                                       {12, 5, 2}, {17, 1, 0}}}));

// ---- Hooke pair: Revolute(g, 0), driver(g, 0), Universal(0, 1), Dot1(g, 1), Dot1(g, 1)
static_assert(HookeSystem::kBodies == 2);
static_assert(HookeSystem::kCoordinates == 12);
static_assert(HookeSystem::kEquations == 12);
static_assert(HookeSystem::kDriverEquations == 1);
static_assert(HookeSystem::kDegreesOfFreedom == 1);
static_assert(sameOffsets(HookeSystem::kRowOffsets, std::array<int, 6>{0, 5, 6, 10, 11, 12}));
static_assert(HookeSystem::kJacobianBlockCount == 6);
static_assert(sameBlocks(HookeSystem::kJacobianBlocks, std::array<JacobianBlock, 6>{{{0, 5, 0}, {5, 1, 0},
                                                                                       {6, 4, 0}, {6, 4, 1},
                                                                                       {10, 1, 1}, {11, 1, 1}}}));
static_assert(std::is_same_v<HookeSystem::SequenceOf<0>, Euler313>);
static_assert(std::is_same_v<HookeSystem::SequenceOf<1>, Cardan321>);

// ---- boom: a distance with a time function is a driver, a fixed distance is not
static_assert(BoomSystem::kBodies == 1 && BoomSystem::kEquations == 6 && BoomSystem::kDriverEquations == 1);
static_assert(BoomSystem::kDegreesOfFreedom == 1);
using FixedBoom = decltype(makeSystem(
    Revolute(boom::ground, boom::arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
    Distance(boom::ground, boom::arm, {0.5, 0, 0}, {0.3, 0, 0}, 0.6)));
static_assert(FixedBoom::kEquations == 6 && FixedBoom::kDriverEquations == 0 && FixedBoom::kDegreesOfFreedom == 0);
static_assert(!decltype(Distance(boom::ground, boom::arm, {0, 0, 0}, {1, 0, 0}, 1.0))::kIsDriver);
static_assert(decltype(DistanceDriver(boom::ground, boom::arm, {0, 0, 0}, {1, 0, 0}, linear(1, 0)))::kIsDriver);

// ---- two drivers, a coordinate driver among them: kDegreesOfFreedom counts what the joints leave
using TwoDriven = decltype(makeSystem(
    Cylindrical(boom::ground, boom::arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
    RotationDriver(boom::ground, boom::arm, axisZ, linear(0, 1)),
    CoordinateDriver(boom::arm, Coordinate::z, linear(0, 0.1))));
static_assert(TwoDriven::kEquations == 6 && TwoDriven::kDriverEquations == 2 && TwoDriven::kDegreesOfFreedom == 2);
static_assert(sameBlocks(TwoDriven::kJacobianBlocks,
                         std::array<JacobianBlock, 3>{{{0, 4, 0}, {4, 1, 0}, {5, 1, 0}}}));

/// A state with random positions and angles (and rates), far from any assembly.
Eigen::VectorXd randomVector(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

/// Evaluates at random states and checks that every entry outside kJacobianBlocks is exactly zero,
/// that every block has a nonzero entry, and that Phi_q matches central differences of Phi.
template <class Sys>
void checkStructure(const Sys& sys) {
  std::mt19937 rng(12345);
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> inside =
      Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(Sys::kEquations, Sys::kCoordinates, false);
  for (const JacobianBlock& b : Sys::kJacobianBlocks) inside.block(b.row, 6 * b.body, b.rows, 6).setConstant(true);
  typename Sys::Data data;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = randomVector(Sys::kCoordinates, rng), qd = randomVector(Sys::kCoordinates, rng);
    const double t = 0.1 * trial;
    sys.evaluate(q, qd, t, kEvalAll, data);
    int outsideNonzero = 0;
    for (int i = 0; i < Sys::kEquations; ++i)
      for (int j = 0; j < Sys::kCoordinates; ++j)
        if (!inside(i, j) && data.J(i, j) != 0.0) ++outsideNonzero;
    CHECK(outsideNonzero == 0);
    for (const JacobianBlock& b : Sys::kJacobianBlocks)
      CHECK(data.J.block(b.row, 6 * b.body, b.rows, 6).cwiseAbs().maxCoeff() > 0.0);
    CHECK(data.phi.allFinite());
    CHECK(data.nu.allFinite());
    CHECK(data.gamma.allFinite());

    // Phi_q against central differences of Phi (an independent oracle for the assembly)
    const double h = 1e-6;
    typename Sys::Data dp, dm;
    Eigen::MatrixXd fd(Sys::kEquations, Sys::kCoordinates);
    for (int j = 0; j < Sys::kCoordinates; ++j) {
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      sys.evaluate(qp, t, kEvalPhi, dp);
      sys.evaluate(qm, t, kEvalPhi, dm);
      fd.col(j) = (dp.phi - dm.phi) / (2 * h);
    }
    CHECK((fd - data.J).cwiseAbs().maxCoeff() <= 1e-7 * (1.0 + data.J.cwiseAbs().maxCoeff()));
    // nu = -Phi_t
    sys.evaluate(q, t + h, kEvalPhi, dp);
    sys.evaluate(q, t - h, kEvalPhi, dm);
    const Eigen::VectorXd phiT = (dp.phi - dm.phi) / (2 * h);
    CHECK((phiT + data.nu).cwiseAbs().maxCoeff() <= 1e-7);
  }
  // a second evaluation with fewer flags leaves the Jacobian as the last full one wrote it
  const Eigen::MatrixXd J = data.J;
  sys.evaluate(randomVector(Sys::kCoordinates, rng), 0.0, kEvalPhi, data);
  CHECK(data.J == J);
}

}  // namespace

TEST_CASE("system counts are also available at run time", "[system]") {
  CHECK(SliderCrankSystem::kBodies == 3);
  CHECK(SliderCrankSystem::kCoordinates == 18);
  CHECK(SliderCrankSystem::kRowOffsets.back() == SliderCrankSystem::kEquations);
  CHECK(HookeSystem::kJacobianBlocks.size() == 6u);
  CHECK(HookeSystem::kRowOffsets.size() == 6u);
  for (int row = 0; row < SliderCrankSystem::kEquations; ++row) {
    const int k = SliderCrankSystem::constraintOfRow(row);
    REQUIRE(k >= 0);
    CHECK(SliderCrankSystem::kRowOffsets[k] <= row);
    CHECK(row < SliderCrankSystem::kRowOffsets[k + 1]);
  }
  CHECK(SliderCrankSystem::constraintOfRow(18) == -1);
  CHECK(SliderCrankSystem::constraintOfRow(17) == 4);
  CHECK(SliderCrankSystem::constraintOfRow(12) == 3);
  CHECK(SliderCrankSystem::constraintOfRow(11) == 2);
}

TEST_CASE("entries of Phi_q outside the block pattern are exactly zero", "[system]") {
  SECTION("slider-crank") { checkStructure(makeSliderCrank(SliderCrankGeometry{0.05, 0.2, 0.02}, linear(0.3, 2.0))); }
  SECTION("four-bar") { checkStructure(makeFourBar(FourBarGeometry{}, polynomial({0.5, 4.0, 6.0}))); }
  SECTION("Hooke pair (Euler313 and Cardan321 bodies)") {
    checkStructure(makeHooke(HookeGeometry{0.5}, harmonic(0.4, 3.0, 0.1, 0.2)));
  }
  SECTION("boom with a cylinder") { checkStructure(makeBoom(linear(0.5, 0.1))); }
}

TEST_CASE("describeEquation, describeCoordinate and label name constraints and coordinates", "[system]") {
  const auto sys = makeSliderCrank(SliderCrankGeometry{}, linear(0.3, 2.0));
  CHECK(sys.describeEquation(0) == "Revolute 'crank pin' (ground - body 0), equation 1 of 5 (spherical x)");
  CHECK(sys.describeEquation(4) == "Revolute 'crank pin' (ground - body 0), equation 5 of 5 (dot-1 g_i.h_j)");
  CHECK(sys.describeEquation(5) == "Spherical 'crank ball' (body 0 - body 1), equation 1 of 3 (spherical x)");
  CHECK(sys.describeEquation(11) == "Universal 'rod cross' (body 1 - body 2), equation 4 of 4 (dot-1 h_i.h_j)");
  CHECK(sys.describeEquation(14) ==
        "Translational 'slider guide' (ground - body 2), equation 3 of 5 (dot-2 f_i.d_ij)");
  CHECK(sys.describeEquation(16) ==
        "Translational 'slider guide' (ground - body 2), equation 5 of 5 (dot-1 g_i.r_j)");
  CHECK(sys.describeEquation(17) ==
        "RotationDriver 'crank drive' (ground - body 0), equation 1 of 1 (rotation angle)");
  CHECK(sys.describeEquation(-1) == "no equation");
  CHECK(sys.describeEquation(18) == "no equation");

  CHECK(decltype(sys)::describeCoordinate(0) == "body 0 x");
  CHECK(decltype(sys)::describeCoordinate(7) == "body 1 y");
  CHECK(decltype(sys)::describeCoordinate(9) == "body 1 phi1");
  CHECK(decltype(sys)::describeCoordinate(16) == "body 2 phi2");
  CHECK(decltype(sys)::describeCoordinate(17) == "body 2 phi3");
  CHECK(decltype(sys)::describeCoordinate(18) == "no coordinate");
  CHECK(decltype(sys)::describeCoordinate(-1) == "no coordinate");

  CHECK(sys.label(0) == "Revolute 'crank pin' (ground - body 0)");
  CHECK(sys.label(4) == "RotationDriver 'crank drive' (ground - body 0)");
  CHECK(sys.label(5).empty());  // no such constraint
  const char* const names[] = {"crank pin", "crank ball", "rod cross", "slider guide", "crank drive"};
  for (int k = 0; k < 5; ++k) CHECK_THAT(sys.label(k), Contains(std::string("'") + names[k] + "'"));
  CHECK(sys.constraint<3>().name() == "slider guide");
  CHECK(sys.constraint<4>().label() == sys.label(4));

  // every row's description starts with its constraint's label
  for (int row = 0; row < 18; ++row)
    CHECK(sys.describeEquation(row).rfind(sys.label(decltype(sys)::constraintOfRow(row)), 0) == 0);

  SECTION("unnamed constraints are labelled by kind and bodies alone") {
    const auto plain = makeSystem(Revolute(boom::ground, boom::arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                                  DistanceDriver(boom::ground, boom::arm, {0.5, 0, 0}, {0.3, 0, 0}, linear(0.5, 0)));
    CHECK(plain.label(0) == "Revolute (ground - body 0)");
    CHECK(plain.label(1) == "DistanceDriver (ground - body 0)");
    CHECK(plain.describeEquation(5) == "DistanceDriver (ground - body 0), equation 1 of 1 (distance d.d - l^2)");
    CHECK(plain.constraint<0>().name().empty());
    // named() returns a named copy and leaves the original alone
    const auto pin = Revolute(boom::ground, boom::arm, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ);
    const auto namedPin = pin.named("boom pin");
    CHECK(pin.name().empty());
    CHECK(namedPin.label() == "Revolute 'boom pin' (ground - body 0)");
  }
  SECTION("the Hooke pair names its dot-1 bearings and the coordinate driver's equation") {
    const auto hs = makeHooke(HookeGeometry{}, linear(0, 1));
    CHECK(hs.describeEquation(10) == "Dot1 'output bearing n' (ground - body 1), equation 1 of 1 (dot-1 a_i.a_j)");
    CHECK(hs.describeEquation(5) == "RotationDriver 'input drive' (ground - body 0), equation 1 of 1 (rotation angle)");
    const auto sd = makeSliderDrivenSliderCrank(SliderCrankGeometry{}, linear(0.2, 0.1));
    CHECK(sd.describeEquation(17) ==
          "CoordinateDriver 'slider drive' (ground - body 2), equation 1 of 1 (coordinate q_k - f(t))");
    CHECK(sd.constraint<4>().coordinate() == 0);
  }
}

namespace {

// A joint written the way a user would write one: a spherical joint from the public interface
// (ConstraintBase, ConstraintRows, BodyState), with no description. System evaluates such a type
// through itself (detail::OwnKernel) rather than through a shape.
template <class BI, class BJ>
class UserBall : public ConstraintBase<UserBall<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 3;
  static constexpr const char* kKind = "UserBall";
  UserBall(BI, BJ, const Vec3& si, const Vec3& sj) : si_(si), sj_(sj) {}
  void evaluate(const BodyState& i, const BodyState& j, double, unsigned flags, ConstraintRows<3>& out) const {
    const Vec3 ai = i.A * si_, aj = j.A * sj_;
    if (flags & kEvalPhi) out.phi = (j.r + aj) - (i.r + ai);
    if (flags & kEvalJacobian) {  // d(A s')/dphi_k = g_k x (A s'); the rows start zeroed
      out.Ji.template leftCols<3>() = -Mat3::Identity();
      out.Jj.template leftCols<3>() = Mat3::Identity();
      for (int k = 0; k < 3; ++k) {
        out.Ji.col(3 + k) = -i.G.col(k).cross(ai);
        out.Jj.col(3 + k) = j.G.col(k).cross(aj);
      }
    }
    if (flags & kEvalGamma) out.gamma = i.W * ai - j.W * aj;  // nu stays zero: no time dependence
  }
  static const char* equationName(int) { return "user ball"; }

 private:
  Vec3 si_, sj_;
};

}  // namespace

TEMPLATE_TEST_CASE("a user-written constraint type (no description) solves like the built-in one", "[system]",
                   EigenPolicy, SparseLUPolicy) {
  using namespace slider_crank;
  const SliderCrankGeometry g{0.05, 0.2, 0.01};
  const auto theta = linear(0.3, 2.0);
  const auto builtIn = makeSliderCrank(g, theta);
  const auto user = makeSystem(
      Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
      UserBall(crank, rod, {g.r, 0, 0}, {0, 0, 0}).named("crank ball"),
      Universal(rod, slider, {g.l, 0, 0}, {0, 0, 0}, axisY, axisZ).named("rod cross"),
      Translational(ground, slider, {0, -g.e, 0}, {0, 0, 0}, axisX, axisX).named("slider guide"),
      RotationDriver(ground, crank, axisZ, theta).named("crank drive"));
  using UserSys = std::decay_t<decltype(user)>;
  STATIC_REQUIRE(!kIsDescribed<UserBall<Body<0, Cardan123>, Body<1, Cardan123>>>);
  STATIC_REQUIRE(kIsDescribed<Revolute<Ground, Body<0, Cardan123>>>);
  CHECK(user.describeEquation(5) == "UserBall 'crank ball' (body 0 - body 1), equation 1 of 3 (user ball)");

  KinematicSolver<std::decay_t<decltype(builtIn)>, TestType> a(builtIn);
  KinematicSolver<UserSys, TestType> b(user);
  const TimeGrid grid{0.0, 0.5, 0.01};
  const SimulationResult ra = a.simulate(sliderCrankGuess(g, 0.3), grid);
  const SimulationResult rb = b.simulate(sliderCrankGuess(g, 0.3), grid);
  REQUIRE(ra);
  REQUIRE(rb);
  REQUIRE(ra.steps.size() == rb.steps.size());
  for (std::size_t k = 0; k < ra.steps.size(); ++k) {
    INFO("step " << k);
    CHECK((ra.steps[k].q - rb.steps[k].q).lpNorm<Eigen::Infinity>() <= 1e-12);
    CHECK((ra.steps[k].qd - rb.steps[k].qd).lpNorm<Eigen::Infinity>() <= 1e-11);
    CHECK((ra.steps[k].qdd - rb.steps[k].qdd).lpNorm<Eigen::Infinity>() <= 1e-10);
  }
}
