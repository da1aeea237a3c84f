#pragma once
/// \file
/// \brief Driving constraints \f$\Phi^D(q, t) = 0\f$: relative rotation about a joint axis and an
///        absolute coordinate as functions of time. The distance driver (a hydraulic cylinder) is
///        Distance with a time function (constraints/primitives.hpp).

#include <cmath>

#include "../constraints/constraint_base.hpp"
#include "../time/time_functions.hpp"

namespace mbkin {

/// \brief Relative rotation driver: the angle of body j about the axis h_i of body i follows theta(t).
///
/// The angle is measured from the reference f_i of i to the reference f_j of j, right-handed about h_i.
/// With g_i = h_i x f_i the equation is
/// \f$\Phi = \cos\theta(t)\, g_i^T f_j - \sin\theta(t)\, f_i^T f_j\f$, which equals
/// \f$\sin(\theta_{actual} - \theta(t))\f$ when the joint keeps the axes aligned: a combination of two
/// dot-1 conditions with time-dependent weights, well conditioned at the solution. It is meant to
/// sit beside a revolute (or cylindrical) joint that keeps the axes aligned.
template <class BI, class BJ, class F_>
class RotationDriver : public ConstraintBase<RotationDriver<BI, BJ, F_>, BI, BJ> {
  static_assert(kIsTimeFunction<F_>, "mbkin: the angle of a RotationDriver must be a time function "
                                     "(constant, linear, smoothStep, cubicSpline, timeFunction(...))");

 public:
  static constexpr int kEquations = 1;                    ///< one scalar equation
  static constexpr const char* kKind = "RotationDriver";  ///< kind, for messages
  /// \brief Entry-level pattern: a weighted pair of dot-1 rows, angles only.
  static constexpr unsigned columnMaskI(int /*k*/) { return kAngleColumns; }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int /*k*/) { return kAngleColumns; }
  static constexpr bool kIsDriver = true;                 ///< a driving constraint

  /// \brief Same axis \p h in both body frames; references from mbkin::perpendicular(h).
  RotationDriver(BI bi, BJ bj, const Vec3& h, F_ theta) : RotationDriver(bi, bj, h, h, std::move(theta)) {}
  /// \brief Axis \p hi in body i and \p hj in body j; references from mbkin::perpendicular().
  RotationDriver(BI bi, BJ bj, const Vec3& hi, const Vec3& hj, F_ theta)
      : RotationDriver(bi, bj, hi, perpendicularChecked(hi, "axis h_i"), perpendicularChecked(hj, "axis h_j"),
                       std::move(theta)) {}
  /// \param hi the axis in body i, \param fi reference in body i, \param fj reference in body j
  ///        (each perpendicular to the joint axis), \param theta the angle theta(t) in radians
  RotationDriver(BI, BJ, const Vec3& hi, const Vec3& fi, const Vec3& fj, F_ theta) : theta_(std::move(theta)) {
    const Vec3 h = detail::unitAxis(hi, "axis h_i", kKind);
    fi_ = detail::unitAxis(fi - fi.dot(h) * h, "reference f_i (its part perpendicular to h_i)", kKind);
    gi_ = h.cross(fi_);
    fj_ = detail::unitAxis(fj, "reference f_j", kKind);
  }

  /// \brief This driver's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = RotationDriver<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>, F_>;
  /// \brief The same driver between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit RotationDriver(const RotationDriver<OI, OJ, F_>& o) : theta_(o.theta_), fi_(o.fi_), gi_(o.gi_), fj_(o.fj_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double t, unsigned flags, ConstraintRows<1>& out) const {
    const TimeValue th = theta_(t);
    const double c = std::cos(th.f), s = std::sin(th.f);
    // time derivatives of the weights c = cos(theta) and s = sin(theta)
    const double cd = -s * th.df, sd = c * th.df;
    const double cdd = -c * th.df * th.df - s * th.ddf, sdd = -s * th.df * th.df + c * th.ddf;
    const auto f = detail::vectorTerms<BI>(i, fi_, flags), g = detail::vectorTerms<BI>(i, gi_, flags);
    const auto fj = detail::vectorTerms<BJ>(j, fj_, flags);
    ConstraintRows<2> d;  // row 0: g_i.f_j, row 1: f_i.f_j
    detail::dot1Row(d, 0, g, fj, flags | kEvalPhi);
    detail::dot1Row(d, 1, f, fj, flags | kEvalPhi);
    if (flags & kEvalPhi) out.phi[0] = c * d.phi[0] - s * d.phi[1];
    if (flags & kEvalJacobian) {
      out.Ji = c * d.Ji.row(0) - s * d.Ji.row(1);
      out.Jj = c * d.Jj.row(0) - s * d.Jj.row(1);
    }
    if (flags & kEvalNu) out.nu[0] = -(cd * d.phi[0] - sd * d.phi[1]);
    if (flags & kEvalGamma) {
      // Phi'' = c D0'' + 2 c' D0' + c'' D0 - (s D1'' + 2 s' D1' + s'' D1); D' = a_i'.a_j + a_i.a_j'
      const double d0dot = g.ad.dot(fj.a) + g.a.dot(fj.ad);
      const double d1dot = f.ad.dot(fj.a) + f.a.dot(fj.ad);
      out.gamma[0] = c * d.gamma[0] - s * d.gamma[1] - 2.0 * cd * d0dot + 2.0 * sd * d1dot - cdd * d.phi[0] +
                     sdd * d.phi[1];
    }
  }
  /// \brief The prescribed angle, rate and its rate at time \p t.
  TimeValue angle(double t) const { return theta_(t); }
  /// \brief Names equation \p k of this driver.
  static const char* equationName(int /*k*/) { return "rotation angle"; }
  /// \brief The body-fixed data (f_i, g_i, f_j), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(fi_, gi_, fj_); }

 private:
  static Vec3 perpendicularChecked(const Vec3& h, const char* what) {
    return perpendicular(detail::unitAxis(h, what, kKind));
  }
  template <class, class, class>
  friend class RotationDriver;
  F_ theta_;
  Vec3 fi_, gi_, fj_;
};

/// \brief The coordinates of a body, for CoordinateDriver: x, y, z and the three Euler angles.
enum class Coordinate : int { x = 0, y = 1, z = 2, phi1 = 3, phi2 = 4, phi3 = 5 };

/// \brief Absolute-coordinate driver: one coordinate of a body follows f(t), \f$q_k - f(t) = 0\f$.
template <class B, class F_>
class CoordinateDriver : public ConstraintBase<CoordinateDriver<B, F_>, Ground, B> {
  static_assert(!kIsGround<B>, "mbkin: a CoordinateDriver drives a moving body, not Ground");
  static_assert(kIsTimeFunction<F_>, "mbkin: the value of a CoordinateDriver must be a time function "
                                     "(constant, linear, smoothStep, cubicSpline, timeFunction(...))");

 public:
  static constexpr int kEquations = 1;                      ///< one scalar equation
  static constexpr const char* kKind = "CoordinateDriver";  ///< kind, for messages
  static constexpr bool kIsDriver = true;                   ///< a driving constraint

  /// \param which the driven coordinate of body \p B, \param value its prescribed value f(t)
  CoordinateDriver(B, Coordinate which, F_ value) : k_(static_cast<int>(which)), value_(std::move(value)) {
    if (k_ < 0 || k_ > 5) throw ModelError("mbkin::CoordinateDriver: the coordinate index must be 0..5");
  }

  /// \brief This driver's twin on the canonical body (see detail::CanonicalBody).
  using Canonical = CoordinateDriver<detail::CanonicalBody<B, 1>, F_>;
  /// \brief The same driver on another body of the same sequence (how System makes the twin).
  template <class O>
  explicit CoordinateDriver(const CoordinateDriver<O, F_>& o) : k_(o.k_), value_(o.value_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  ///
  /// Body i of this constraint is Ground; body j is the driven body.
  void evaluate(const BodyState& /*ground*/, const BodyState& j, double t, unsigned flags,
                ConstraintRows<1>& out) const {
    const TimeValue v = value_(t);
    if (flags & kEvalPhi) out.phi[0] = (k_ < 3 ? j.r[k_] : j.phi[k_ - 3]) - v.f;
    if (flags & kEvalJacobian) {
      out.Ji.setZero();
      out.Jj.setZero();
      out.Jj(0, k_) = 1.0;
    }
    if (flags & kEvalNu) out.nu[0] = v.df;
    if (flags & kEvalGamma) out.gamma[0] = v.ddf;
  }
  /// \brief The index 0..5 of the driven coordinate within its body.
  int coordinate() const { return k_; }
  /// \brief Names equation \p k of this driver.
  static const char* equationName(int /*k*/) { return "coordinate q_k - f(t)"; }

 private:
  template <class, class>
  friend class CoordinateDriver;
  int k_;
  F_ value_;
};

}  // namespace mbkin
