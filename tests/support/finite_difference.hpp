#pragma once
/// \file
/// \brief Shared fixtures of the finite-difference tests: random body states and motions, fourth-order
///        difference stencils, and checkConstraint(), which compares everything a constraint writes
///        (Jacobian blocks, nu, gamma, flag handling, equation names) with differences of its own
///        residual Phi. Used by tests/body, tests/constraints and tests/drivers.
///
/// Step sizes and tolerances. The stencils are fourth order, so for a function of scale |f| whose
/// derivatives stay of order |f| (angles and velocities here are O(1)):
///  - first derivative, 5 points, step h1 = 1e-3: truncation h1^4/30 |f^(5)| ~ 3e-14, round-off
///    ~ 1.5 eps |f| / h1 ~ 3e-13. Tolerance kTolerance1 = 1e-8 of the scale is 30000 times that,
///    and still 1e-8 of any real mistake (a wrong or missing term is O(1) relative).
///  - second derivative, 5 points, step h2 = 2e-3: truncation h2^4/90 |f^(6)| ~ 2e-13 |f^(6)|
///    (|f^(6)| may reach a few hundred times |f| for rates of ~2 rad/s), round-off
///    ~ 5.3 eps |f| / h2^2 ~ 3e-10. Tolerance kTolerance2 = 1e-7 of the scale.
/// The plain central differences the brief suggests (h = 1e-6 and 1e-4) would need tolerances
/// 1e-7 and 1e-6; the higher-order stencils buy one to two digits of sharpness for free.
/// "Scale" is 1 + the largest magnitude among the quantities compared, so tolerances are relative
/// for large values and absolute near zero.

#include <Eigen/Geometry>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <mbkin/body/body.hpp>
#include <mbkin/constraints/constraint_base.hpp>
#include <mbkin/constraints/description.hpp>
#include <mbkin/system/runtime_system.hpp>
#include <random>
#include <string>
#include <type_traits>

namespace mbkin::fdtest {

/// \brief Coordinates (or rates) of one body: [x, y, z, phi1, phi2, phi3].
using Vec6 = Eigen::Matrix<double, 6, 1>;

/// \brief pi.
inline const double kPi = std::acos(-1.0);

/// \brief Step of the first-derivative stencil (see the file comment).
inline constexpr double kStep1 = 1e-3;
/// \brief Step of the second-derivative stencil (see the file comment).
inline constexpr double kStep2 = 2e-3;
/// \brief Relative tolerance of first derivatives.
inline constexpr double kTolerance1 = 1e-8;
/// \brief Relative tolerance of second derivatives.
inline constexpr double kTolerance2 = 1e-7;
/// \brief Random poses (each with fresh random body vectors) per constraint and body pairing.
inline constexpr int kPoses = 20;

/// \brief Fourth-order central first derivative of \p f at 0: f'(0) + O(h^4).
///
/// \p f may return a double or a fixed-size Eigen object.
template <class F>
auto derivative(const F& f, double h = kStep1) {
  using R = std::decay_t<decltype(f(0.0))>;
  const R r = (f(-2.0 * h) - 8.0 * f(-h) + 8.0 * f(h) - f(2.0 * h)) / (12.0 * h);
  return r;
}

/// \brief Fourth-order central second derivative of \p f at 0: f''(0) + O(h^4).
template <class F>
auto secondDerivative(const F& f, double h = kStep2) {
  using R = std::decay_t<decltype(f(0.0))>;
  const R r = (-f(-2.0 * h) + 16.0 * f(-h) - 30.0 * f(0.0) + 16.0 * f(h) - f(2.0 * h)) / (12.0 * h * h);
  return r;
}

/// \brief Largest absolute entry (0 for an empty object).
template <class Derived>
double maxAbs(const Eigen::MatrixBase<Derived>& m) {
  return m.size() == 0 ? 0.0 : m.cwiseAbs().maxCoeff();
}

/// \brief A seeded random source for poses, vectors and rotations (deterministic for a seed).
class Random {
 public:
  /// \brief A generator with the fixed seed \p seed.
  explicit Random(unsigned seed) : engine_(seed) {}

  /// \brief Uniform in [a, b).
  double uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(engine_); }

  /// \brief Each entry uniform in [-scale, scale).
  Vec3 vector(double scale = 1.0) {
    return Vec3(uniform(-scale, scale), uniform(-scale, scale), uniform(-scale, scale));
  }

  /// \brief A vector of length 0.5 .. 2 in a random direction: a usable axis that is not normalized, so
  ///        that constructors are seen to normalize.
  Vec3 axis() {
    Vec3 v;
    do {
      v = vector(1.0);
    } while (v.norm() < 0.3);
    return v.normalized() * uniform(0.5, 2.0);
  }

  /// \brief A random unit vector.
  Vec3 unit() { return axis().normalized(); }

  /// \brief An axis() at least 17 degrees from \p h (|sin| >= 0.3): a usable reference vector for
  ///        a joint or driver whose axis is \p h.
  Vec3 notParallelTo(const Vec3& h) {
    Vec3 v;
    do {
      v = axis();
    } while (v.normalized().cross(h.normalized()).norm() < 0.3);
    return v;
  }

  /// \brief A random rotation matrix (built with Eigen, not with mbkin).
  Mat3 rotation() { return Eigen::AngleAxisd(uniform(-kPi, kPi), unit()).toRotationMatrix(); }

  /// \brief Euler angles of sequence \p S at least 0.35 rad (20 degrees) from its singularity.
  template <class S>
  Vec3 angles() {
    const double margin = 0.35;
    double middle;
    if constexpr (S::kProper) {
      // singular at phi2 = 0, +-pi: take |phi2| in [margin, pi - margin], either sign
      middle = uniform(margin, kPi - margin) * (uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0);
    } else {
      // singular at phi2 = +-pi/2
      middle = uniform(-kPi / 2 + margin, kPi / 2 - margin);
    }
    return Vec3(uniform(-kPi, kPi), middle, uniform(-kPi, kPi));
  }

  /// \brief The underlying engine.
  std::mt19937& engine() { return engine_; }

 private:
  std::mt19937 engine_;
};

/// \brief A motion of one body, q(tau) = q + tau v + tau^2/2 w: coordinates, rates and accelerations at
///        tau = 0. All zero for Ground.
struct Motion {
  Vec6 q = Vec6::Zero();  ///< coordinates at tau = 0
  Vec6 v = Vec6::Zero();  ///< rates at tau = 0
  Vec6 w = Vec6::Zero();  ///< accelerations (constant along the motion)

  /// \brief Coordinates at \p tau.
  Vec6 at(double tau) const { return q + tau * v + 0.5 * tau * tau * w; }
  /// \brief Rates at \p tau.
  Vec6 rateAt(double tau) const { return v + tau * w; }
};

/// \brief A random motion of body \p B: position within 1.5 of the origin, nonsingular angles, rates
///        and accelerations of order 1. Ground gets the zero motion.
template <class B>
Motion randomMotion(Random& rnd) {
  Motion m;
  if constexpr (!kIsGround<B>) {
    m.q << rnd.vector(1.5), rnd.angles<typename B::Sequence>();
    m.v << rnd.vector(1.0), rnd.vector(1.0);
    m.w << rnd.vector(1.0), rnd.vector(1.0);
  }
  return m;
}

/// \brief The BodyState of body \p B at coordinates \p q and rates \p qd (Ground: the default state).
template <class B>
BodyState stateOf(const Vec6& q, const Vec6& qd) {
  BodyState s;
  if constexpr (!kIsGround<B>) {
    using S = typename B::Sequence;
    s.setPosition<S>(q.head<3>(), q.tail<3>());
    s.setVelocity<S>(qd.head<3>(), qd.tail<3>());
  }
  return s;
}

/// \brief The BodyState of body \p B at parameter \p tau of motion \p m.
template <class B>
BodyState stateOf(const Motion& m, double tau) {
  return stateOf<B>(m.at(tau), m.rateAt(tau));
}

/// \brief Calls \p f(bi, bj) with the three pairings of bodies of sequence \p S: two moving bodies,
///        ground - body and body - ground.
template <class S, class F>
void forEachPairing(F&& f) {
  f(Body<0, S>{}, Body<1, S>{});
  f(Ground{}, Body<0, S>{});
  f(Body<0, S>{}, Ground{});
}

/// \brief Evaluates \p c with bodies on motions \p mi, \p mj at parameter \p tau and time \p t.
template <class C>
ConstraintRows<C::kEquations> evaluateAt(const C& c, const Motion& mi, const Motion& mj, double tau, double t,
                                         unsigned flags) {
  ConstraintRows<C::kEquations> out;
  c.evaluate(stateOf<typename C::BodyI>(mi, tau), stateOf<typename C::BodyJ>(mj, tau), t, flags, out);
  return out;
}

/// \brief Checks every analytic quantity of constraint \p c at one random motion of its bodies:
///
///  - the Jacobian blocks of each moving body against differences of Phi in each of its 6 coordinates;
///  - nu against -dPhi/dt at fixed q;
///  - along q(tau) = q0 + tau v + tau^2/2 w, t = t0 + tau:
///    dPhi/dtau = Phi_q v - nu and gamma = Phi_q w - d2Phi/dtau2 (Phi_q qdd = gamma is our definition);
///  - that each flag alone gives the same numbers as kEvalAll;
///  - that the column masks (derived from the description) cover every entry the evaluation writes:
///    an entry outside them must be exactly zero;
///  - that the kernel System evaluates a described type through (its shape with canonical bodies,
///    shared by all constraints of that shape and pair of Euler sequences) gives the same numbers exactly;
///  - that every equation has a non-empty name.
template <class C>
void checkConstraint(const C& c, Random& rnd) {
  using BI = typename C::BodyI;
  using BJ = typename C::BodyJ;
  constexpr int M = C::kEquations;
  using Rows = ConstraintRows<M>;
  using VecM = Eigen::Matrix<double, M, 1>;

  const Motion mi = randomMotion<BI>(rnd), mj = randomMotion<BJ>(rnd);
  const double t0 = rnd.uniform(0.2, 1.5);
  INFO(c.label() << " at t = " << t0 << "\nq_i = " << mi.q.transpose() << "\nq_j = " << mj.q.transpose());

  const Rows full = evaluateAt(c, mi, mj, 0.0, t0, kEvalAll);
  const double scale =
      1.0 + std::max({maxAbs(full.phi), maxAbs(full.Ji), maxAbs(full.Jj), maxAbs(full.nu), maxAbs(full.gamma)});
  CAPTURE(scale);
  REQUIRE(full.phi.allFinite());
  REQUIRE(full.Ji.allFinite());
  REQUIRE(full.Jj.allFinite());
  REQUIRE(full.nu.allFinite());
  REQUIRE(full.gamma.allFinite());

  // Each flag alone computes the same numbers: no quantity may depend on another having been asked for.
  // Identical operations give identical doubles, so the comparison is exact.
  {
    const Rows p = evaluateAt(c, mi, mj, 0.0, t0, kEvalPhi);
    const Rows jac = evaluateAt(c, mi, mj, 0.0, t0, kEvalJacobian);
    const Rows n = evaluateAt(c, mi, mj, 0.0, t0, kEvalNu);
    const Rows g = evaluateAt(c, mi, mj, 0.0, t0, kEvalGamma);
    CHECK(p.phi == full.phi);
    CHECK(jac.Ji == full.Ji);
    CHECK(jac.Jj == full.Jj);
    CHECK(n.nu == full.nu);
    CHECK(g.gamma == full.gamma);
  }

  // The masks cover every entry written: an entry outside them is exactly zero (the sparse paths
  // never read it, so a non-zero there would be lost).
  for (int k = 0; k < M; ++k)
    for (int col = 0; col < 6; ++col) {
      INFO("row " << k << ", column " << col);
      if (!((C::columnMaskI(k) >> col) & 1u)) CHECK(full.Ji(k, col) == 0.0);
      if (!((C::columnMaskJ(k) >> col) & 1u)) CHECK(full.Jj(k, col) == 0.0);
    }

  // What System evaluates through (mbkin::detail::KernelOf): for a described type its shape with
  // canonical bodies, which must give the same numbers, exactly (the same operations).
  if constexpr (kIsDescribed<C>) {
    using K = typename mbkin::detail::KernelOf<C>::type;
    STATIC_REQUIRE(kIsGround<typename K::BodyI> == kIsGround<BI>);
    STATIC_REQUIRE(kIsGround<typename K::BodyJ> == kIsGround<BJ>);
    STATIC_REQUIRE(K::kEquations == M);
    STATIC_REQUIRE(K::kIsDriver == C::kIsDriver);
    Rows kr;
    K::evaluate(c.shape(), stateOf<BI>(mi, 0.0), stateOf<BJ>(mj, 0.0), t0, kEvalAll, kr);
    CHECK(kr.phi == full.phi);
    CHECK(kr.Ji == full.Ji);
    CHECK(kr.Jj == full.Jj);
    CHECK(kr.nu == full.nu);
    CHECK(kr.gamma == full.gamma);
    for (int k = 0; k < M; ++k) {
      CHECK(K::columnMaskI(k) == C::columnMaskI(k));
      CHECK(K::columnMaskJ(k) == C::columnMaskJ(k));
    }
    // What a RuntimeSystem evaluates through: the shape with bodies of unknown sequence, whose G is
    // used as a full matrix; the products with its exact zeros and ones change no bit.
    using RK = mbkin::detail::ShapeKernel<typename C::Shape, mbkin::detail::AnySequenceBody,
                                          mbkin::detail::AnySequenceBody>;
    Rows rr;
    RK::evaluate(c.shape(), stateOf<BI>(mi, 0.0), stateOf<BJ>(mj, 0.0), t0, kEvalAll, rr);
    CHECK(rr.phi == full.phi);
    CHECK(rr.Ji == full.Ji);
    CHECK(rr.Jj == full.Jj);
    CHECK(rr.nu == full.nu);
    CHECK(rr.gamma == full.gamma);
  }

  // Jacobian blocks, column by column, of the moving bodies (Ground's block is dropped by the system).
  for (int k = 0; k < 6; ++k) {
    INFO("coordinate " << k);
    if constexpr (!kIsGround<BI>) {
      const VecM col = derivative([&](double e) {
        Motion m = mi;
        m.q[k] += e;
        return VecM(evaluateAt(c, m, mj, 0.0, t0, kEvalPhi).phi);
      });
      CAPTURE(col.transpose(), full.Ji.col(k).transpose());
      CHECK(maxAbs(col - full.Ji.col(k)) <= kTolerance1 * scale);
    }
    if constexpr (!kIsGround<BJ>) {
      const VecM col = derivative([&](double e) {
        Motion m = mj;
        m.q[k] += e;
        return VecM(evaluateAt(c, mi, m, 0.0, t0, kEvalPhi).phi);
      });
      CAPTURE(col.transpose(), full.Jj.col(k).transpose());
      CHECK(maxAbs(col - full.Jj.col(k)) <= kTolerance1 * scale);
    }
  }

  // nu = -Phi_t at fixed q.
  {
    const VecM phiT = derivative([&](double e) { return VecM(evaluateAt(c, mi, mj, 0.0, t0 + e, kEvalPhi).phi); });
    CAPTURE(full.nu.transpose(), phiT.transpose());
    CHECK(maxAbs(full.nu + phiT) <= kTolerance1 * scale);
  }

  // Along the motion (time running with it): first and second total derivatives of Phi.
  {
    const auto phiPath = [&](double tau) { return VecM(evaluateAt(c, mi, mj, tau, t0 + tau, kEvalPhi).phi); };
    const VecM jv = full.Ji * mi.v + full.Jj * mj.v;
    const VecM jw = full.Ji * mi.w + full.Jj * mj.w;
    const VecM d1 = derivative(phiPath);
    const VecM d2 = secondDerivative(phiPath);
    const VecM gammaFd = jw - d2;
    CAPTURE(d1.transpose(), (jv - full.nu).transpose());
    CHECK(maxAbs(d1 - (jv - full.nu)) <= kTolerance1 * scale);
    CAPTURE(full.gamma.transpose(), gammaFd.transpose());
    CHECK(maxAbs(full.gamma - gammaFd) <= kTolerance2 * scale);
  }

  for (int k = 0; k < M; ++k) {
    const char* name = C::equationName(k);
    REQUIRE(name != nullptr);
    CHECK(std::string(name).size() > 0);
  }
}

/// \brief kPoses times: builds a constraint with fresh random data by \p make(rnd) and checks it at a
///        random motion with checkConstraint().
template <class Make>
void checkRandomConstraints(Random& rnd, Make&& make) {
  for (int pose = 0; pose < kPoses; ++pose) {
    INFO("pose " << pose);
    checkConstraint(make(rnd), rnd);
  }
}

}  // namespace mbkin::fdtest
