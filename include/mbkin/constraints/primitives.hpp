#pragma once
/// \file
/// \brief Haug's four spatial constraint primitives as constraint types: dot-1, dot-2, spherical
///        and distance (Haug 1989, Sect. 9.4). Joints (joints.hpp) are stacks of these.
///
/// Each type is a shape (in mbkin::shapes: the body-fixed numbers, their checks and the one
/// description from which the C++ evaluation, the masks and the OpenCL C form are derived; see
/// description.hpp) and a thin class template that names the two bodies.

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "description.hpp"
#include "../time/input.hpp"
#include "../time/time_functions.hpp"

namespace mbkin {

namespace shapes {

/// \brief Dot-1: \f$a_i^T a_j = 0\f$, a body-fixed vector of i perpendicular to one of j.
struct Dot1 {
  static constexpr int kEquations = 1;          ///< one scalar equation
  static constexpr const char* kKind = "Dot1";  ///< kind, for messages
  Vec3 ai, aj;                                  ///< the vectors in body i and j (kept unnormalized)
  Dot1(const Vec3& ai_, const Vec3& aj_) : ai(ai_), aj(aj_) {
    detail::unitAxis(ai, "vector a_i", kKind);  // finite and not zero
    detail::unitAxis(aj, "vector a_j", kKind);
  }
  static const char* equationName(int /*k*/) { return "dot-1 a_i.a_j"; }
  /// \brief One dot-1 row.
  template <class X>
  static constexpr void describe(X& x) {
    x.dot1(x.vector(x.i, &Dot1::ai), x.vector(x.j, &Dot1::aj));
  }
};

/// \brief Dot-2: \f$a_i^T d_{ij} = 0\f$, a vector of i perpendicular to the vector from a point of
///        i to a point of j.
struct Dot2 {
  static constexpr int kEquations = 1;          ///< one scalar equation
  static constexpr const char* kKind = "Dot2";  ///< kind, for messages
  Vec3 ai, si, sj;                              ///< the vector of i, the points of i and j
  Dot2(const Vec3& ai_, const Vec3& si_, const Vec3& sj_) : ai(ai_), si(si_), sj(sj_) {
    detail::unitAxis(ai, "vector a_i", kKind);  // finite and not zero; kept unnormalized
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
  }
  static const char* equationName(int /*k*/) { return "dot-2 a_i.d_ij"; }
  /// \brief One dot-2 row.
  template <class X>
  static constexpr void describe(X& x) {
    x.dot2(x.vector(x.i, &Dot2::ai), x.point(x.i, &Dot2::si), x.point(x.j, &Dot2::sj));
  }
};

/// \brief Spherical: \f$d_{ij} = P_j - P_i = 0\f$ (three equations).
struct Spherical {
  static constexpr int kEquations = 3;               ///< three scalar equations
  static constexpr const char* kKind = "Spherical";  ///< kind, for messages
  Vec3 si, sj;                                       ///< the joint point in body i and j
  Spherical(const Vec3& si_, const Vec3& sj_) : si(si_), sj(sj_) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
  }
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z"};
    return names[k];
  }
  /// \brief The spherical primitive's three rows.
  template <class X>
  static constexpr void describe(X& x) {
    x.spherical(x.point(x.i, &Spherical::si), x.point(x.j, &Spherical::sj));
  }
};

/// \brief Distance \f$d^T d - l^2 = 0\f$ with a fixed l, or a distance driver with l = F(t).
template <class F>
struct Distance {
  static constexpr int kEquations = 1;                                               ///< one scalar equation
  static constexpr bool kIsDriver = !std::is_same_v<F, Constant>;                   ///< driven when l depends on t
  static constexpr const char* kKind = kIsDriver ? "DistanceDriver" : "Distance";  ///< kind, for messages
  Vec3 si, sj;                                            ///< the points of i and j
  F lengthFunction;                                       ///< l(t)
  double fixedLength = 0.0;                               ///< l, for a fixed distance
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();  ///< the admissible lengths
  Distance(const Vec3& si_, const Vec3& sj_, F l) : si(si_), sj(sj_), lengthFunction(std::move(l)) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
    if constexpr (!kIsDriver) fixedLength = lengthFunction(0.0).f;
  }
  static const char* equationName(int /*k*/) { return "distance d.d - l^2"; }
  /// \brief l, l' and l'' at \p t for the pose's input values \p inputs (read by an Input length;
  ///        null: none); a length outside [lo, hi] (or not finite) fails the evaluation with a
  ///        message that names the length and the range.
  TimeValue drive(double t, const detail::InputFrame* inputs = nullptr) const {
    const TimeValue l = detail::valueAt(lengthFunction, t, inputs);
    if (!(l.f >= lo && l.f <= hi)) throw DomainError(rangeMessage(l.f));
    return l;
  }
  /// \brief One distance row; the length is the driven value or the fixed number.
  template <class X>
  static constexpr void describe(X& x) {
    const auto pi = x.point(x.i, &Distance::si);
    const auto pj = x.point(x.j, &Distance::sj);
    if constexpr (kIsDriver)
      x.distance(pi, pj, x.driven());
    else
      x.distance(pi, pj, x.bounded(&Distance::fixedLength, &Distance::lo, &Distance::hi));
  }
  std::string rangeMessage(double l) const { return detail::lengthRangeMessage(l, lo, hi); }
};

}  // namespace shapes

/// \brief Dot-1: a body-fixed vector of i stays perpendicular to one of j, \f$a_i^T a_j = 0\f$.
template <class BI, class BJ>
class Dot1 : public Described<Dot1<BI, BJ>, BI, BJ, shapes::Dot1> {
 public:
  /// \param ai vector fixed in body i (body coordinates), \param aj vector fixed in body j
  Dot1(BI, BJ, const Vec3& ai, const Vec3& aj) : Dot1::Described(shapes::Dot1(ai, aj)) {}
};

/// \brief Dot-2: a body-fixed vector of i stays perpendicular to the vector from a point of i to a
///        point of j, \f$a_i^T d_{ij} = 0\f$.
template <class BI, class BJ>
class Dot2 : public Described<Dot2<BI, BJ>, BI, BJ, shapes::Dot2> {
 public:
  /// \param ai vector fixed in i, \param si point of i, \param sj point of j (body coordinates)
  Dot2(BI, BJ, const Vec3& ai, const Vec3& si, const Vec3& sj) : Dot2::Described(shapes::Dot2(ai, si, sj)) {}
};

/// \brief Spherical joint: a point of i and a point of j coincide, \f$d_{ij} = 0\f$ (three equations).
template <class BI, class BJ>
class Spherical : public Described<Spherical<BI, BJ>, BI, BJ, shapes::Spherical> {
 public:
  /// \param si joint point in body i, \param sj joint point in body j (body coordinates)
  Spherical(BI, BJ, const Vec3& si, const Vec3& sj) : Spherical::Described(shapes::Spherical(si, sj)) {}
};

/// \brief Distance constraint, or distance driver when the length depends on time:
///        \f$d_{ij}^T d_{ij} - l(t)^2 = 0\f$ between a point of i and a point of j.
///
/// With a time-dependent l(t) it models a hydraulic cylinder of pin-to-pin length l(t). The
/// constraint is degenerate where the points coincide (d = 0): l must stay positive.
///
/// \tparam F_ a time function (see time_functions.hpp), Constant for a fixed distance
template <class BI, class BJ, class F_ = Constant>
class Distance : public Described<Distance<BI, BJ, F_>, BI, BJ, shapes::Distance<F_>> {
  static_assert(kIsTimeFunction<F_>, "mbkin: the length of a Distance must be a number or a time function "
                                     "(constant, linear, smoothStep, cubicSpline, timeFunction(...))");
  using S = shapes::Distance<F_>;

 public:
  /// \param si point of i, \param sj point of j (body coordinates), \param length the distance l(t)
  Distance(BI, BJ, const Vec3& si, const Vec3& sj, F_ length) : Distance::Described(S(si, sj, std::move(length))) {}
  /// \brief A fixed distance \p length (must be positive).
  template <class F = F_, std::enable_if_t<std::is_same_v<F, Constant>, int> = 0>
  Distance(BI bi, BJ bj, const Vec3& si, const Vec3& sj, double length)
      // checked before constant() sees it, which would reject NaN and inf with a less specific message
      : Distance(bi, bj, si, sj,
                 constant(length > 0.0 && std::isfinite(length)
                              ? length
                              : throw ModelError("mbkin::Distance: the length must be positive and finite"))) {}

  /// \brief The prescribed length, rate and its rate at time \p t (an Input length: its fallback).
  TimeValue length(double t) const { return this->lengthFunction(t); }

  /// \brief Returns a copy that accepts only lengths in [\p lo, \p hi] (a cylinder's stroke).
  ///
  /// Asking for a length outside the range (or a non-finite one) makes the evaluation fail with a
  /// message that names the length and the range; the solvers report it as Status::InvalidInput with
  /// this constraint's label and the time (for a fixed distance too: its length is checked at
  /// every evaluation, so that a model with a length outside a stroke fails as a solve).
  Distance withRange(double lo, double hi) const {
    if (!(std::isfinite(lo) && std::isfinite(hi) && 0.0 < lo && lo <= hi))
      throw ModelError("mbkin::" + std::string(S::kKind) + ": a length range needs finite 0 < lo <= hi");
    Distance copy = *this;
    copy.lo = lo;
    copy.hi = hi;
    return copy;
  }
  /// \brief The admissible lengths: [0, inf) unless withRange() narrowed it.
  std::pair<double, double> range() const { return {this->lo, this->hi}; }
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
