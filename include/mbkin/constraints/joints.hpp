#pragma once
/// \file
/// \brief Spatial joints as stacks of Haug's primitives (Haug 1989, Sect. 9.4): revolute, universal,
///        cylindrical, translational, fixed and planar, and the gear and rack-and-pinion couplings.
///        The spherical joint is the spherical primitive (primitives.hpp).
///
/// Every joint takes its two bodies, then the joint point in each body's frame, then axes in each
/// body's frame. Perpendicular reference vectors that a joint needs are derived from the axes by
/// mbkin::perpendicular(), which depends on the axis alone: two bodies whose joint axes coincide in
/// body coordinates get coinciding references.
///
/// Each joint is a shape in mbkin::shapes (its numbers, their checks and its one description, from
/// which the C++ evaluation, the sparsity masks and the OpenCL C form are derived: description.hpp)
/// and a class template that names the bodies. docs/extending.md adds a joint the same way.

#include "primitives.hpp"

namespace mbkin {

namespace detail {
/// \brief The numbers of a coupling in a fixed ratio (Gear, RackPinion): a finite ratio other than zero
///        (\p law says what it relates) and a finite phase; otherwise a ModelError naming \p kind.
inline void checkCoupling(double ratio, double phase, const char* kind, const char* law) {
  if (!std::isfinite(ratio) || ratio == 0.0)
    throw ModelError(std::string("mbkin::") + kind + ": the ratio must be finite and not zero (" + law + ")");
  if (!std::isfinite(phase)) throw ModelError(std::string("mbkin::") + kind + ": the phase must be finite");
}
}  // namespace detail

namespace shapes {

/// \brief Revolute: spherical (3) at the joint point, and dot-1 of the references f_i, g_i of i
///        (perpendicular to the axis of i) with the axis h_j of j (2).
struct Revolute {
  static constexpr int kEquations = 5;              ///< 3 spherical + 2 dot-1
  static constexpr const char* kKind = "Revolute";  ///< kind, for messages
  Vec3 si, sj, hj, fi, gi;                          ///< points, the axis of j, the references of i
  Revolute(const Vec3& si_, const Vec3& sj_, const Vec3& hi, const Vec3& hj_)
      : si(si_), sj(sj_), hj(detail::unitAxis(hj_, "axis h_j", kKind)) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
    const Vec3 h = detail::unitAxis(hi, "axis h_i", kKind);
    fi = perpendicular(h);
    gi = cross(h, fi);
  }
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z", "dot-1 f_i.h_j",
                                        "dot-1 g_i.h_j"};
    return names[k];
  }
  /// \brief Spherical at the joint point; the axis of j perpendicular to both references of i.
  template <class X>
  static constexpr void describe(X& x) {
    x.spherical(x.point(x.i, &Revolute::si), x.point(x.j, &Revolute::sj));
    const auto h = x.vector(x.j, &Revolute::hj);
    x.dot1(x.vector(x.i, &Revolute::fi), h);
    x.dot1(x.vector(x.i, &Revolute::gi), h);
  }
};

/// \brief Universal: spherical (3) and dot-1 of the cross axes h_i, h_j (1).
struct Universal {
  static constexpr int kEquations = 4;               ///< 3 spherical + 1 dot-1
  static constexpr const char* kKind = "Universal";  ///< kind, for messages
  Vec3 si, sj, hi, hj;                               ///< points and cross axes
  Universal(const Vec3& si_, const Vec3& sj_, const Vec3& hi_, const Vec3& hj_)
      : si(si_), sj(sj_), hi(detail::unitAxis(hi_, "axis h_i", kKind)), hj(detail::unitAxis(hj_, "axis h_j", kKind)) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
  }
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z", "dot-1 h_i.h_j"};
    return names[k];
  }
  /// \brief Spherical at the joint point; the cross axes stay perpendicular.
  template <class X>
  static constexpr void describe(X& x) {
    x.spherical(x.point(x.i, &Universal::si), x.point(x.j, &Universal::sj));
    x.dot1(x.vector(x.i, &Universal::hi), x.vector(x.j, &Universal::hj));
  }
};

/// \brief The four equations shared by the cylindrical and translational joints: the axis of j stays
///        parallel to the axis of i (two dot-1) and the joint point of j stays on the axis line of i
///        (two dot-2).
struct AxisLine {
  Vec3 si, sj, hj, fi, gi;  ///< points on the axis, the axis of j, the references of i
  AxisLine(const Vec3& si_, const Vec3& sj_, const Vec3& hi, const Vec3& hj_, const char* kind)
      : si(si_), sj(sj_), hj(detail::unitAxis(hj_, "axis h_j", kind)) {
    detail::requireFinite(si_, "point s_i", kind);
    detail::requireFinite(sj_, "point s_j", kind);
    const Vec3 h = detail::unitAxis(hi, "axis h_i", kind);
    fi = perpendicular(h);
    gi = cross(h, fi);
  }
  static const char* equationName(int k) {
    static const char* const names[] = {"dot-1 f_i.h_j", "dot-1 g_i.h_j", "dot-2 f_i.d_ij", "dot-2 g_i.d_ij"};
    return names[k];
  }
  /// \brief Two dot-1 (axes parallel), two dot-2 (the point of j on the axis line of i).
  template <class X>
  static constexpr void describe(X& x) {
    const auto f = x.vector(x.i, &AxisLine::fi), g = x.vector(x.i, &AxisLine::gi);
    const auto h = x.vector(x.j, &AxisLine::hj);
    const auto pi = x.point(x.i, &AxisLine::si);
    const auto pj = x.point(x.j, &AxisLine::sj);
    x.dot1(f, h);
    x.dot1(g, h);
    x.dot2(f, pi, pj);
    x.dot2(g, pi, pj);
  }
};

/// \brief Cylindrical: the axis line (4).
struct Cylindrical : AxisLine {
  static constexpr int kEquations = 4;                 ///< 2 dot-1 + 2 dot-2
  static constexpr const char* kKind = "Cylindrical";  ///< kind, for messages
  Cylindrical(const Vec3& si_, const Vec3& sj_, const Vec3& hi, const Vec3& hj_)
      : AxisLine(si_, sj_, hi, hj_, kKind) {}
};

/// \brief Translational: the axis line (4) and a dot-1 that stops the rotation about the axis: the
///        reference r_j of j stays perpendicular to g_i = h_i x r_i, that is, parallel to r_i.
struct Translational : AxisLine {
  static constexpr int kEquations = 5;                   ///< cylindrical 4 + 1 dot-1
  static constexpr const char* kKind = "Translational";  ///< kind, for messages
  Vec3 gStop, rj;                                        ///< h_i x r_i (unit), the reference of j
  Translational(const Vec3& si_, const Vec3& sj_, const Vec3& hi, const Vec3& hj_, const Vec3& ri, const Vec3& rj_)
      : AxisLine(si_, sj_, hi, hj_, kKind) {
    const Vec3 h = detail::unitAxis(hi, "axis h_i", kKind);
    const Vec3 r = detail::unitAxis(ri, "reference r_i", kKind);
    rj = detail::unitAxis(rj_, "reference r_j", kKind);
    const Vec3 g = cross(h, r);
    if (!(norm(g) > 1e-9)) throw ModelError("mbkin::Translational: reference r_i is parallel to axis h_i");
    gStop = normalized(g);
  }
  static const char* equationName(int k) { return k < 4 ? AxisLine::equationName(k) : "dot-1 g_i.r_j"; }
  /// \brief The axis line, then the rotation stop.
  template <class X>
  static constexpr void describe(X& x) {
    AxisLine::describe(x);
    x.dot1(x.vector(x.i, &Translational::gStop), x.vector(x.j, &Translational::rj));
  }
};

/// \brief Fixed: spherical (3) and three dot-1 between the joint triads (u, v, w) of i and j:
///        u_i.v_j, v_i.w_j, w_i.u_j, which vanish when the triads coincide and are independent there.
struct Fixed {
  static constexpr int kEquations = 6;           ///< 3 spherical + 3 dot-1
  static constexpr const char* kKind = "Fixed";  ///< kind, for messages
  Vec3 si, sj;                                   ///< the joint point in body i and j
  Mat3 Ci, Cj;                                   ///< the joint triads (columns u, v, w)
  Fixed(const Vec3& si_, const Vec3& sj_, const Mat3& Ci_, const Mat3& Cj_) : si(si_), sj(sj_), Ci(Ci_), Cj(Cj_) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
    if (!orthonormal(Ci) || !orthonormal(Cj))
      throw ModelError("mbkin::Fixed: the joint triads must be finite orthonormal matrices");
  }
  /// \brief Finite, with \f$|M^T M - I|_F \le 10^{-9}\f$.
  static bool orthonormal(const Mat3& m) {
    const Mat3 p = mulT(m, m);
    double sum = 0.0;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) {
        if (!std::isfinite(m(r, c))) return false;
        const double e = p(r, c) - (r == c ? 1.0 : 0.0);
        sum += e * e;
      }
    return std::sqrt(sum) <= 1e-9;
  }
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z",
                                        "dot-1 u_i.v_j", "dot-1 v_i.w_j", "dot-1 w_i.u_j"};
    return names[k];
  }
  /// \brief Spherical at the joint point; column k of C_i perpendicular to column k + 1 of C_j.
  template <class X>
  static constexpr void describe(X& x) {
    x.spherical(x.point(x.i, &Fixed::si), x.point(x.j, &Fixed::sj));
    for (int k = 0; k < 3; ++k) x.dot1(x.vector(x.i, &Fixed::Ci, k), x.vector(x.j, &Fixed::Cj, (k + 1) % 3));
  }
};

/// \brief Planar: two dot-1 (the normals h_i, h_j stay parallel) and one dot-2 (the point of j stays
///        in the plane of i through its point).
struct Planar {
  static constexpr int kEquations = 3;            ///< 2 dot-1 + 1 dot-2
  static constexpr const char* kKind = "Planar";  ///< kind, for messages
  Vec3 si, sj, hi, hj, fi, gi;                    ///< points, normals, the references of i in its plane
  Planar(const Vec3& si_, const Vec3& sj_, const Vec3& hi_, const Vec3& hj_)
      : si(si_), sj(sj_), hi(detail::unitAxis(hi_, "normal h_i", kKind)), hj(detail::unitAxis(hj_, "normal h_j", kKind)) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
    fi = perpendicular(hi);
    gi = cross(hi, fi);
  }
  static const char* equationName(int k) {
    static const char* const names[] = {"dot-1 f_i.h_j", "dot-1 g_i.h_j", "dot-2 h_i.d_ij"};
    return names[k];
  }
  /// \brief The normals parallel; the point of j in the plane of i.
  template <class X>
  static constexpr void describe(X& x) {
    const auto h = x.vector(x.j, &Planar::hj);
    x.dot1(x.vector(x.i, &Planar::fi), h);
    x.dot1(x.vector(x.i, &Planar::gi), h);
    x.dot2(x.vector(x.i, &Planar::hi), x.point(x.i, &Planar::si), x.point(x.j, &Planar::sj));
  }
};

/// \brief Gear: \f$\phi_{3,j} - \rho\,\phi_{3,i} - c = 0\f$, the rotations of two gears about their
///        shafts (each body's third Euler-sequence axis, fixed in ground) in the ratio \f$\rho\f$.
struct Gear {
  static constexpr int kEquations = 1;          ///< one scalar equation
  static constexpr const char* kKind = "Gear";  ///< kind, for messages
  double ratio, minusRatio, phase;              ///< rho, -rho (the coefficient of phi_3 of i), c
  Gear(double ratio_, double phase_) : ratio(ratio_), minusRatio(-ratio_), phase(phase_) {
    detail::checkCoupling(ratio, phase, kKind, "theta_j = ratio theta_i");
  }
  static const char* equationName(int /*k*/) { return "gear phi3_j - ratio phi3_i - phase"; }
  /// \brief One linear row in the two spin angles.
  template <class X>
  static constexpr void describe(X& x) {
    x.linear(x.fixed(&Gear::phase), x.number(1.0), x.coordinate(x.j, coordinateAt<5>), x.number(&Gear::minusRatio),
             x.coordinate(x.i, coordinateAt<5>));
  }
};

/// \brief Rack and pinion: \f$u^T r_j - \rho\,\phi_{3,i} - c = 0\f$, the travel of the rack j along
///        the global direction u and the rotation of the pinion i about its shaft (its third
///        Euler-sequence axis, fixed in ground) in the ratio \f$\rho\f$ (metres per radian).
struct RackPinion {
  static constexpr int kEquations = 1;                ///< one scalar equation
  static constexpr const char* kKind = "RackPinion";  ///< kind, for messages
  Vec3 u;                                             ///< the rack's direction of travel (global, unit)
  double ratio, minusRatio, phase;                    ///< rho, -rho, c
  RackPinion(double ratio_, const Vec3& u_, double phase_)
      : u(detail::unitAxis(u_, "direction u", kKind)), ratio(ratio_), minusRatio(-ratio_), phase(phase_) {
    detail::checkCoupling(ratio, phase, kKind, "travel = ratio theta");
  }
  static const char* equationName(int /*k*/) { return "rack u.r_j - ratio phi3_i - phase"; }
  /// \brief One linear row: the rack's travel and the pinion's spin angle.
  template <class X>
  static constexpr void describe(X& x) {
    x.linear(x.fixed(&RackPinion::phase), x.number(&RackPinion::u, 0), x.coordinate(x.j, coordinateAt<0>),
             x.number(&RackPinion::u, 1), x.coordinate(x.j, coordinateAt<1>), x.number(&RackPinion::u, 2),
             x.coordinate(x.j, coordinateAt<2>), x.number(&RackPinion::minusRatio),
             x.coordinate(x.i, coordinateAt<5>));
  }
};

}  // namespace shapes

/// \brief Revolute joint: one relative rotation about a common axis through a common point.
///
/// Equations: spherical (3) at the joint point, and dot-1 of the two references f_i, g_i of i
/// (perpendicular to the axis of i) with the axis h_j of j (2). Five equations in all.
template <class BI, class BJ>
class Revolute : public Described<Revolute<BI, BJ>, BI, BJ, shapes::Revolute> {
 public:
  /// \param si,sj joint point in body i and body j, \param hi,hj joint axis in body i and body j
  Revolute(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : Revolute::Described(shapes::Revolute(si, sj, hi, hj)) {}
};

/// \brief Universal (Hooke) joint: a common point and two cross axes that stay perpendicular.
///
/// Equations: spherical (3) and dot-1 of the cross axes h_i, h_j (1). The axes must be perpendicular
/// in the assembled pose.
template <class BI, class BJ>
class Universal : public Described<Universal<BI, BJ>, BI, BJ, shapes::Universal> {
 public:
  /// \param si,sj joint point in body i and j, \param hi cross axis fixed in i, \param hj cross axis fixed in j
  Universal(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : Universal::Described(shapes::Universal(si, sj, hi, hj)) {}
};

/// \brief Cylindrical joint: relative translation along and rotation about a common axis.
///
/// Equations: two dot-1 (axes parallel) and two dot-2 (the point of j on the axis line of i).
template <class BI, class BJ>
class Cylindrical : public Described<Cylindrical<BI, BJ>, BI, BJ, shapes::Cylindrical> {
 public:
  /// \param si,sj a point on the joint axis in body i and j, \param hi,hj the axis in body i and j
  Cylindrical(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : Cylindrical::Described(shapes::Cylindrical(si, sj, hi, hj)) {}
};

/// \brief Translational (prismatic) joint: relative translation along a common axis only.
///
/// Equations: the cylindrical four, and a dot-1 that stops the rotation about the axis: the
/// reference r_j of j (perpendicular to its axis) stays perpendicular to g_i = h_i x r_i, that is,
/// parallel to the reference r_i of i.
template <class BI, class BJ>
class Translational : public Described<Translational<BI, BJ>, BI, BJ, shapes::Translational> {
 public:
  /// \brief References derived from the axes (they coincide when the axes coincide in body coordinates).
  Translational(BI bi, BJ bj, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : Translational(bi, bj, si, sj, hi, hj, perpendicular(hi), perpendicular(hj)) {}
  /// \param ri,rj reference vectors perpendicular to the axis in body i and j; they stay parallel.
  Translational(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj, const Vec3& ri,
                const Vec3& rj)
      : Translational::Described(shapes::Translational(si, sj, hi, hj, ri, rj)) {}
};

/// \brief Fixed (weld) joint: a common point and a locked relative orientation.
///
/// Equations: spherical (3) and three dot-1 between the joint triads (u, v, w) of i and j:
/// u_i.v_j, v_i.w_j, w_i.u_j, which vanish when the triads coincide and are independent there.
template <class BI, class BJ>
class Fixed : public Described<Fixed<BI, BJ>, BI, BJ, shapes::Fixed> {
 public:
  /// \brief The joint triads are the body frames: locked where the two body frames are parallel.
  Fixed(BI bi, BJ bj, const Vec3& si, const Vec3& sj) : Fixed(bi, bj, si, sj, diagonalMatrix(1.0), diagonalMatrix(1.0)) {}
  /// \param Ci,Cj orientation of the joint triad in body i and in body j (columns u, v, w; orthonormal)
  Fixed(BI, BJ, const Vec3& si, const Vec3& sj, const Mat3& Ci, const Mat3& Cj)
      : Fixed::Described(shapes::Fixed(si, sj, Ci, Cj)) {}
};

/// \brief Planar joint: body j slides on a plane of body i and turns about its normal (three
///        degrees of freedom).
///
/// Equations: the normals h_i, h_j stay parallel (two dot-1 with the references f_i, g_i of the
/// plane of i) and the point s_j of j stays in the plane of i through s_i (one dot-2).
template <class BI, class BJ>
class Planar : public Described<Planar<BI, BJ>, BI, BJ, shapes::Planar> {
 public:
  /// \param si a point of the plane in body i, \param sj the point of j that stays in it,
  /// \param hi,hj the plane's normal in body i and in body j
  Planar(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : Planar::Described(shapes::Planar(si, sj, hi, hj)) {}
};

/// \brief Gear coupling: gear j turns \p ratio times as far as gear i, \f$\theta_j = \rho\,\theta_i\f$
///        (\f$\rho = -R_i/R_j\f$ for an external mesh of pitch radii R_i, R_j, \f$+R_i/R_j\f$ for an
///        internal one).
///
/// Each gear's rotation is its third Euler angle \f$\phi_3\f$, which is exact and continuous over
/// any number of turns when the gear turns about a shaft fixed in ground that is the body's third
/// sequence axis (body z of Cardan123 or Euler313; docs/extending.md): model the gears so, each on
/// a revolute joint to ground. \p phase is \f$\phi_{3,j} - \rho\,\phi_{3,i}\f$ in the assembled pose.
template <class BI, class BJ>
class Gear : public Described<Gear<BI, BJ>, BI, BJ, shapes::Gear> {
  static_assert(!kIsGround<BI> && !kIsGround<BJ>, "mbkin: a Gear couples the rotations of two moving bodies");

 public:
  /// \param ratio \f$\rho\f$, \param phase \f$\phi_{3,j} - \rho\,\phi_{3,i}\f$ when assembled
  Gear(BI, BJ, double ratio, double phase = 0.0) : Gear::Described(shapes::Gear(ratio, phase)) {}
};

/// \brief Rack-and-pinion coupling: the rack j travels \p ratio metres along the global direction
///        \p u per radian the pinion i turns, \f$u^T r_j = \rho\,\phi_{3,i} + c\f$.
///
/// The pinion's rotation is its third Euler angle, as for Gear (a shaft fixed in ground along the
/// body's third sequence axis); the rack's travel is that of its frame's origin, so the rack sits
/// on a translational joint to ground along \p u. \p phase is \f$u^T r_j - \rho\,\phi_{3,i}\f$ in the
/// assembled pose.
template <class BI, class BJ>
class RackPinion : public Described<RackPinion<BI, BJ>, BI, BJ, shapes::RackPinion> {
  static_assert(!kIsGround<BI> && !kIsGround<BJ>, "mbkin: a RackPinion couples a moving pinion and a moving rack");

 public:
  /// \param ratio \f$\rho\f$ in m/rad (the pitch radius, signed), \param u the rack's direction of travel
  ///        in the global frame, \param phase \f$u^T r_j - \rho\,\phi_{3,i}\f$ when assembled
  RackPinion(BI, BJ, double ratio, const Vec3& u, double phase = 0.0)
      : RackPinion::Described(shapes::RackPinion(ratio, u, phase)) {}
};

}  // namespace mbkin
