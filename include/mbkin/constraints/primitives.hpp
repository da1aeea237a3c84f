#pragma once
/// \file
/// \brief Haug's four spatial constraint primitives as constraint types: dot-1, dot-2, spherical
///        and distance (Haug 1989, Sect. 9.4). Joints (joints.hpp) are stacks of these.

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "constraint_base.hpp"
#include "../time/time_functions.hpp"

namespace mbkin {

/// \brief Dot-1: a body-fixed vector of i stays perpendicular to one of j, \f$a_i^T a_j = 0\f$.
template <class BI, class BJ>
class Dot1 : public ConstraintBase<Dot1<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 1;             ///< one scalar equation
  static constexpr const char* kKind = "Dot1";     ///< kind, for messages
  /// \brief Entry-level pattern: dot-1 rows involve the angles only.
  static constexpr unsigned columnMaskI(int /*k*/) { return kAngleColumns; }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int /*k*/) { return kAngleColumns; }

  /// \param ai vector fixed in body i (body coordinates), \param aj vector fixed in body j
  Dot1(BI, BJ, const Vec3& ai, const Vec3& aj) : ai_(ai), aj_(aj) {
    detail::unitAxis(ai, "vector a_i", kKind);  // finite and not zero; kept unnormalized
    detail::unitAxis(aj, "vector a_j", kKind);
  }

  /// \brief This constraint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Dot1<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same constraint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Dot1(const Dot1<OI, OJ>& o) : ai_(o.ai_), aj_(o.aj_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<1>& out) const {
    detail::dot1Row(out, 0, detail::vectorTerms<BI>(i, ai_, flags), detail::vectorTerms<BJ>(j, aj_, flags), flags);
  }
  /// \brief Names equation \p k of this constraint.
  static const char* equationName(int /*k*/) { return "dot-1 a_i.a_j"; }
  /// \brief The body-fixed data (a_i, a_j), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(ai_, aj_); }

 private:
  template <class, class>
  friend class Dot1;
  Vec3 ai_, aj_;
};

/// \brief Dot-2: a body-fixed vector of i stays perpendicular to the vector from a point of i to a
///        point of j, \f$a_i^T d_{ij} = 0\f$.
template <class BI, class BJ>
class Dot2 : public ConstraintBase<Dot2<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 1;          ///< one scalar equation
  static constexpr const char* kKind = "Dot2";  ///< kind, for messages

  /// \param ai vector fixed in i, \param si point of i, \param sj point of j (body coordinates)
  Dot2(BI, BJ, const Vec3& ai, const Vec3& si, const Vec3& sj) : ai_(ai), si_(si), sj_(sj) {
    detail::unitAxis(ai, "vector a_i", kKind);  // finite and not zero; kept unnormalized
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
  }

  /// \brief This constraint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Dot2<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same constraint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Dot2(const Dot2<OI, OJ>& o) : ai_(o.ai_), si_(o.si_), sj_(o.sj_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<1>& out) const {
    detail::dot2Row(out, 0, detail::vectorTerms<BI>(i, ai_, flags), detail::pointTerms<BI>(i, si_, flags),
                    detail::pointTerms<BJ>(j, sj_, flags), flags);
  }
  /// \brief Names equation \p k of this constraint.
  static const char* equationName(int /*k*/) { return "dot-2 a_i.d_ij"; }
  /// \brief The body-fixed data (a_i, s_i, s_j), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(ai_, si_, sj_); }

 private:
  template <class, class>
  friend class Dot2;
  Vec3 ai_, si_, sj_;
};

/// \brief Spherical joint: a point of i and a point of j coincide, \f$d_{ij} = 0\f$ (three equations).
template <class BI, class BJ>
class Spherical : public ConstraintBase<Spherical<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 3;               ///< three scalar equations
  static constexpr const char* kKind = "Spherical";  ///< kind, for messages
  /// \brief Entry-level pattern: spherical row k involves position column k and the angles.
  static constexpr unsigned columnMaskI(int k) { return sphericalColumns(k); }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int k) { return sphericalColumns(k); }

  /// \param si joint point in body i, \param sj joint point in body j (body coordinates)
  Spherical(BI, BJ, const Vec3& si, const Vec3& sj) : si_(si), sj_(sj) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
  }

  /// \brief This joint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Spherical<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same joint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Spherical(const Spherical<OI, OJ>& o) : si_(o.si_), sj_(o.sj_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<3>& out) const {
    detail::sphericalRows(out, 0, detail::pointTerms<BI>(i, si_, flags), detail::pointTerms<BJ>(j, sj_, flags), flags);
  }
  /// \brief Names equation \p k of this constraint.
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z"};
    return names[k];
  }
  /// \brief The body-fixed data (s_i, s_j), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(si_, sj_); }

 private:
  template <class, class>
  friend class Spherical;
  Vec3 si_, sj_;
};

/// \brief Distance constraint, or distance driver when the length depends on time:
///        \f$d_{ij}^T d_{ij} - l(t)^2 = 0\f$ between a point of i and a point of j.
///
/// With a time-dependent l(t) it models a hydraulic cylinder of pin-to-pin length l(t). The
/// constraint is degenerate where the points coincide (d = 0): l must stay positive.
///
/// \tparam F_ a time function (see time_functions.hpp), Constant for a fixed distance
template <class BI, class BJ, class F_ = Constant>
class Distance : public ConstraintBase<Distance<BI, BJ, F_>, BI, BJ> {
  static_assert(kIsTimeFunction<F_>, "mbkin: the length of a Distance must be a number or a time function "
                                     "(constant, linear, smoothStep, cubicSpline, timeFunction(...))");

 public:
  static constexpr int kEquations = 1;                                               ///< one scalar equation
  static constexpr bool kIsDriver = !std::is_same_v<F_, Constant>;                  ///< driven when l depends on t
  static constexpr const char* kKind = kIsDriver ? "DistanceDriver" : "Distance";  ///< kind, for messages

  /// \param si point of i, \param sj point of j (body coordinates), \param length the distance l(t)
  Distance(BI, BJ, const Vec3& si, const Vec3& sj, F_ length) : si_(si), sj_(sj), length_(std::move(length)) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
  }
  /// \brief A fixed distance \p length (must be positive).
  template <class F = F_, std::enable_if_t<std::is_same_v<F, Constant>, int> = 0>
  Distance(BI bi, BJ bj, const Vec3& si, const Vec3& sj, double length)
      // checked before constant() sees it, which would reject NaN and inf with a plain invalid_argument
      : Distance(bi, bj, si, sj,
                 constant(length > 0.0 && std::isfinite(length)
                              ? length
                              : throw ModelError("mbkin::Distance: the length must be positive and finite"))) {}

  /// \brief This constraint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Distance<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>, F_>;
  /// \brief The same constraint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Distance(const Distance<OI, OJ, F_>& o)
      : si_(o.si_), sj_(o.sj_), length_(o.length_), min_(o.min_), max_(o.max_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  ///
  /// \f$\nu = 2 l \dot l\f$ and
  /// \f$\gamma = -2\dot d^T\dot d - 2 d^T(b_j - b_i) + 2(\dot l^2 + l\ddot l)\f$.
  void evaluate(const BodyState& i, const BodyState& j, double t, unsigned flags, ConstraintRows<1>& out) const {
    const auto pi = detail::pointTerms<BI>(i, si_, flags);
    const auto pj = detail::pointTerms<BJ>(j, sj_, flags);
    const TimeValue l = length_(t);
    if (!(l.f >= min_ && l.f <= max_)) throw std::domain_error(rangeMessage(l.f));
    const Vec3 d = pj.P - pi.P;
    // at d = 0 the row of Phi_q vanishes: say so by name rather than leave a singular Jacobian
    if ((flags & kEvalJacobian) && !(d.squaredNorm() > 0.0))
      throw std::domain_error("the two points coincide (d = 0), where the distance constraint is degenerate");
    if (flags & kEvalPhi) out.phi[0] = d.dot(d) - l.f * l.f;
    if (flags & kEvalJacobian) {
      out.Ji.template head<3>() = -2.0 * d.transpose();
      out.Ji.template tail<3>() = -2.0 * detail::angleRow<detail::RateSequenceOf<BI>>(pi.G, pi.s.cross(d));
      out.Jj.template head<3>() = 2.0 * d.transpose();
      out.Jj.template tail<3>() = 2.0 * detail::angleRow<detail::RateSequenceOf<BJ>>(pj.G, pj.s.cross(d));
    }
    if (flags & kEvalNu) out.nu[0] = 2.0 * l.f * l.df;
    if (flags & kEvalGamma) {
      const Vec3 dd = pj.Pd - pi.Pd;
      out.gamma[0] = -2.0 * dd.dot(dd) - 2.0 * d.dot(pj.b - pi.b) + 2.0 * (l.df * l.df + l.f * l.ddf);
    }
  }
  /// \brief The prescribed length, rate and its rate at time \p t.
  TimeValue length(double t) const { return length_(t); }
  /// \brief Names equation \p k of this constraint.
  static const char* equationName(int /*k*/) { return "distance d.d - l^2"; }
  /// \brief The body-fixed data (s_i, s_j), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(si_, sj_); }

  /// \brief Returns a copy that accepts only lengths in [\p lo, \p hi] (a cylinder's stroke).
  ///
  /// Asking for a length outside the range (or a non-finite one) makes the evaluation fail with a
  /// message that names the length and the range; the solvers report it as Status::InvalidInput with
  /// this constraint's label and the time.
  Distance withRange(double lo, double hi) const {
    if (!(std::isfinite(lo) && std::isfinite(hi) && 0.0 < lo && lo <= hi))
      throw ModelError("mbkin::" + std::string(kKind) + ": a length range needs finite 0 < lo <= hi");
    Distance copy = *this;
    copy.min_ = lo;
    copy.max_ = hi;
    return copy;
  }
  /// \brief The admissible lengths: [0, inf) unless withRange() narrowed it.
  std::pair<double, double> range() const { return {min_, max_}; }

 private:
  MBKIN_NOINLINE std::string rangeMessage(double l) const {
    std::ostringstream s;
    s.precision(10);
    s << "length " << l << " m is outside the admissible range [" << min_ << ", " << max_ << "] m";
    return s.str();
  }
  template <class, class, class>
  friend class Distance;
  Vec3 si_, sj_;
  F_ length_;
  double min_ = 0.0, max_ = std::numeric_limits<double>::infinity();
};

/// \brief A fixed distance given as a number.
template <class BI, class BJ>
Distance(BI, BJ, const Vec3&, const Vec3&, double) -> Distance<BI, BJ, Constant>;
/// \brief Lets `{x, y, z}` points and an integer length deduce.
template <class BI, class BJ>
Distance(BI, BJ, const Vec3&, const Vec3&, int) -> Distance<BI, BJ, Constant>;

/// \brief A distance driver: the distance between a point of i and a point of j follows \p length(t),
///        a hydraulic cylinder of pin-to-pin length l(t).
template <class BI, class BJ, class F>
Distance<BI, BJ, std::decay_t<F>> DistanceDriver(BI bi, BJ bj, const Vec3& si, const Vec3& sj, F&& length) {
  return Distance<BI, BJ, std::decay_t<F>>(bi, bj, si, sj, std::forward<F>(length));
}

}  // namespace mbkin
