#pragma once
/// \file
/// \brief Spatial joints as stacks of Haug's primitives (Haug 1989, Sect. 9.4): revolute, universal,
///        cylindrical, translational and fixed. The spherical joint is the spherical primitive
///        (primitives.hpp).
///
/// Every joint takes its two bodies, then the joint point in each body's frame, then axes in each
/// body's frame. Perpendicular reference vectors that a joint needs are derived from the axes by
/// mbkin::perpendicular(), which depends on the axis alone: two bodies whose joint axes coincide in
/// body coordinates get coinciding references.

#include "primitives.hpp"

namespace mbkin {

/// \brief Revolute joint: one relative rotation about a common axis through a common point.
///
/// Equations: spherical (3) at the joint point, and dot-1 of the two references f_i, g_i of i
/// (perpendicular to the axis of i) with the axis h_j of j (2). Five equations in all.
template <class BI, class BJ>
class Revolute : public ConstraintBase<Revolute<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 5;              ///< 3 spherical + 2 dot-1
  static constexpr const char* kKind = "Revolute";  ///< kind, for messages
  /// \brief Entry-level pattern: spherical rows 0-2, then dot-1 rows (angles only).
  static constexpr unsigned columnMaskI(int k) { return k < 3 ? sphericalColumns(k) : kAngleColumns; }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int k) { return columnMaskI(k); }

  /// \param si,sj joint point in body i and body j, \param hi,hj joint axis in body i and body j
  Revolute(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : si_(si), sj_(sj), hj_(detail::unitAxis(hj, "axis h_j", kKind)) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
    const Vec3 h = detail::unitAxis(hi, "axis h_i", kKind);
    fi_ = perpendicular(h);
    gi_ = h.cross(fi_);
  }

  /// \brief This joint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Revolute<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same joint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Revolute(const Revolute<OI, OJ>& o) : si_(o.si_), sj_(o.sj_), hj_(o.hj_), fi_(o.fi_), gi_(o.gi_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<5>& out) const {
    detail::sphericalRows(out, 0, detail::pointTerms<BI>(i, si_, flags), detail::pointTerms<BJ>(j, sj_, flags), flags);
    const auto h = detail::vectorTerms<BJ>(j, hj_, flags);
    detail::dot1Row(out, 3, detail::vectorTerms<BI>(i, fi_, flags), h, flags);
    detail::dot1Row(out, 4, detail::vectorTerms<BI>(i, gi_, flags), h, flags);
  }
  /// \brief Names equation \p k of this joint.
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z", "dot-1 f_i.h_j",
                                        "dot-1 g_i.h_j"};
    return names[k];
  }
  /// \brief The body-fixed data (s_i, s_j, h_j, f_i, g_i), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(si_, sj_, hj_, fi_, gi_); }

 private:
  template <class, class>
  friend class Revolute;
  Vec3 si_, sj_, hj_, fi_, gi_;
};

/// \brief Universal (Hooke) joint: a common point and two cross axes that stay perpendicular.
///
/// Equations: spherical (3) and dot-1 of the cross axes h_i, h_j (1). The axes must be perpendicular
/// in the assembled pose.
template <class BI, class BJ>
class Universal : public ConstraintBase<Universal<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 4;               ///< 3 spherical + 1 dot-1
  static constexpr const char* kKind = "Universal";  ///< kind, for messages
  /// \brief Entry-level pattern: spherical rows 0-2, then dot-1 rows (angles only).
  static constexpr unsigned columnMaskI(int k) { return k < 3 ? sphericalColumns(k) : kAngleColumns; }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int k) { return columnMaskI(k); }

  /// \param si,sj joint point in body i and j, \param hi cross axis fixed in i, \param hj cross axis fixed in j
  Universal(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : si_(si), sj_(sj), hi_(detail::unitAxis(hi, "axis h_i", kKind)), hj_(detail::unitAxis(hj, "axis h_j", kKind)) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
  }

  /// \brief This joint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Universal<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same joint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Universal(const Universal<OI, OJ>& o) : si_(o.si_), sj_(o.sj_), hi_(o.hi_), hj_(o.hj_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<4>& out) const {
    detail::sphericalRows(out, 0, detail::pointTerms<BI>(i, si_, flags), detail::pointTerms<BJ>(j, sj_, flags), flags);
    detail::dot1Row(out, 3, detail::vectorTerms<BI>(i, hi_, flags), detail::vectorTerms<BJ>(j, hj_, flags), flags);
  }
  /// \brief Names equation \p k of this joint.
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z", "dot-1 h_i.h_j"};
    return names[k];
  }
  /// \brief The body-fixed data (s_i, s_j, h_i, h_j), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(si_, sj_, hi_, hj_); }

 private:
  template <class, class>
  friend class Universal;
  Vec3 si_, sj_, hi_, hj_;
};

namespace detail {

/// \brief The four equations shared by the cylindrical and translational joints: the axis of j stays
///        parallel to the axis of i (two dot-1) and the joint point of j stays on the axis line of i
///        (two dot-2).
struct AxisLine {
  Vec3 si, sj, hj, fi, gi;
  AxisLine(const Vec3& si_, const Vec3& sj_, const Vec3& hi, const Vec3& hj_, const char* kind)
      : si(si_), sj(sj_), hj(unitAxis(hj_, "axis h_j", kind)) {
    requireFinite(si_, "point s_i", kind);
    requireFinite(sj_, "point s_j", kind);
    const Vec3 h = unitAxis(hi, "axis h_i", kind);
    fi = perpendicular(h);
    gi = h.cross(fi);
  }
  template <class BI, class BJ, int M>
  void evaluate(const BodyState& i, const BodyState& j, unsigned flags, ConstraintRows<M>& out) const {
    const auto f = vectorTerms<BI>(i, fi, flags), g = vectorTerms<BI>(i, gi, flags);
    const auto h = vectorTerms<BJ>(j, hj, flags);
    const auto pi = pointTerms<BI>(i, si, flags);
    const auto pj = pointTerms<BJ>(j, sj, flags);
    dot1Row(out, 0, f, h, flags);
    dot1Row(out, 1, g, h, flags);
    dot2Row(out, 2, f, pi, pj, flags);
    dot2Row(out, 3, g, pi, pj, flags);
  }
  static const char* equationName(int k) {
    static const char* const names[] = {"dot-1 f_i.h_j", "dot-1 g_i.h_j", "dot-2 f_i.d_ij", "dot-2 g_i.d_ij"};
    return names[k];
  }
};

}  // namespace detail

/// \brief Cylindrical joint: relative translation along and rotation about a common axis.
///
/// Equations: two dot-1 (axes parallel) and two dot-2 (the point of j on the axis line of i).
template <class BI, class BJ>
class Cylindrical : public ConstraintBase<Cylindrical<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 4;                 ///< 2 dot-1 + 2 dot-2
  static constexpr const char* kKind = "Cylindrical";  ///< kind, for messages
  /// \brief Entry-level pattern: two dot-1 rows (angles only), then two dot-2 rows (all columns).
  static constexpr unsigned columnMaskI(int k) { return k < 2 || k == 4 ? kAngleColumns : kAllColumns; }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int k) { return columnMaskI(k); }

  /// \param si,sj a point on the joint axis in body i and j, \param hi,hj the axis in body i and j
  Cylindrical(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : line_(si, sj, hi, hj, kKind) {}

  /// \brief This joint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Cylindrical<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same joint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Cylindrical(const Cylindrical<OI, OJ>& o) : line_(o.line_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<4>& out) const {
    line_.template evaluate<BI, BJ>(i, j, flags, out);
  }
  /// \brief Names equation \p k of this joint.
  static const char* equationName(int k) { return detail::AxisLine::equationName(k); }
  /// \brief The body-fixed data (s_i, s_j, h_j, f_i, g_i), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(line_.si, line_.sj, line_.hj, line_.fi, line_.gi); }

 private:
  template <class, class>
  friend class Cylindrical;
  detail::AxisLine line_;
};

/// \brief Translational (prismatic) joint: relative translation along a common axis only.
///
/// Equations: the cylindrical four, and a dot-1 that stops the rotation about the axis: the
/// reference r_j of j (perpendicular to its axis) stays perpendicular to g_i = h_i x r_i, that is,
/// parallel to the reference r_i of i.
template <class BI, class BJ>
class Translational : public ConstraintBase<Translational<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 5;                   ///< cylindrical 4 + 1 dot-1
  static constexpr const char* kKind = "Translational";  ///< kind, for messages
  /// \brief Entry-level pattern: two dot-1 rows (angles only), then two dot-2 rows (all columns).
  static constexpr unsigned columnMaskI(int k) { return k < 2 || k == 4 ? kAngleColumns : kAllColumns; }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int k) { return columnMaskI(k); }

  /// \brief References derived from the axes (they coincide when the axes coincide in body coordinates).
  Translational(BI bi, BJ bj, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
      : Translational(bi, bj, si, sj, hi, hj, perpendicular(hi), perpendicular(hj)) {}
  /// \param ri,rj reference vectors perpendicular to the axis in body i and j; they stay parallel.
  Translational(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj, const Vec3& ri,
                const Vec3& rj)
      : line_(si, sj, hi, hj, kKind) {
    const Vec3 h = detail::unitAxis(hi, "axis h_i", kKind);
    const Vec3 r = detail::unitAxis(ri, "reference r_i", kKind);
    rj_ = detail::unitAxis(rj, "reference r_j", kKind);
    const Vec3 g = h.cross(r);
    if (!(g.norm() > 1e-9)) throw ModelError("mbkin::Translational: reference r_i is parallel to axis h_i");
    gi_ = g.normalized();
  }

  /// \brief This joint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Translational<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same joint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Translational(const Translational<OI, OJ>& o) : line_(o.line_), gi_(o.gi_), rj_(o.rj_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<5>& out) const {
    line_.template evaluate<BI, BJ>(i, j, flags, out);
    detail::dot1Row(out, 4, detail::vectorTerms<BI>(i, gi_, flags), detail::vectorTerms<BJ>(j, rj_, flags), flags);
  }
  /// \brief Names equation \p k of this joint.
  static const char* equationName(int k) { return k < 4 ? detail::AxisLine::equationName(k) : "dot-1 g_i.r_j"; }
  /// \brief The body-fixed data (s_i, s_j, h_j, f_i, g_i of the axis line; g_i, r_j of the rotation stop), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(line_.si, line_.sj, line_.hj, line_.fi, line_.gi, gi_, rj_); }

 private:
  template <class, class>
  friend class Translational;
  detail::AxisLine line_;
  Vec3 gi_, rj_;
};

/// \brief Fixed (weld) joint: a common point and a locked relative orientation.
///
/// Equations: spherical (3) and three dot-1 between the joint triads (u, v, w) of i and j:
/// u_i.v_j, v_i.w_j, w_i.u_j, which vanish when the triads coincide and are independent there.
template <class BI, class BJ>
class Fixed : public ConstraintBase<Fixed<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 6;           ///< 3 spherical + 3 dot-1
  static constexpr const char* kKind = "Fixed";  ///< kind, for messages
  /// \brief Entry-level pattern: spherical rows 0-2, then dot-1 rows (angles only).
  static constexpr unsigned columnMaskI(int k) { return k < 3 ? sphericalColumns(k) : kAngleColumns; }
  /// \brief Entry-level pattern of body j's block.
  static constexpr unsigned columnMaskJ(int k) { return columnMaskI(k); }

  /// \brief The joint triads are the body frames: locked where the two body frames are parallel.
  Fixed(BI bi, BJ bj, const Vec3& si, const Vec3& sj) : Fixed(bi, bj, si, sj, Mat3::Identity(), Mat3::Identity()) {}
  /// \param Ci,Cj orientation of the joint triad in body i and in body j (columns u, v, w; orthonormal)
  Fixed(BI, BJ, const Vec3& si, const Vec3& sj, const Mat3& Ci, const Mat3& Cj) : si_(si), sj_(sj), Ci_(Ci), Cj_(Cj) {
    detail::requireFinite(si, "point s_i", kKind);
    detail::requireFinite(sj, "point s_j", kKind);
    if (!Ci.allFinite() || !Cj.allFinite() || (Ci.transpose() * Ci - Mat3::Identity()).norm() > 1e-9 ||
        (Cj.transpose() * Cj - Mat3::Identity()).norm() > 1e-9)
      throw ModelError("mbkin::Fixed: the joint triads must be finite orthonormal matrices");
  }

  /// \brief This joint's twin between canonical bodies (see detail::CanonicalBody).
  using Canonical = Fixed<detail::CanonicalBody<BI, 0>, detail::CanonicalBody<BJ, 1>>;
  /// \brief The same joint between other bodies of the same kinds (how System makes the twin).
  template <class OI, class OJ>
  explicit Fixed(const Fixed<OI, OJ>& o) : si_(o.si_), sj_(o.sj_), Ci_(o.Ci_), Cj_(o.Cj_) {}

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks.
  void evaluate(const BodyState& i, const BodyState& j, double /*t*/, unsigned flags, ConstraintRows<6>& out) const {
    detail::sphericalRows(out, 0, detail::pointTerms<BI>(i, si_, flags), detail::pointTerms<BJ>(j, sj_, flags), flags);
    for (int k = 0; k < 3; ++k)
      detail::dot1Row(out, 3 + k, detail::vectorTerms<BI>(i, Ci_.col(k), flags),
                      detail::vectorTerms<BJ>(j, Cj_.col((k + 1) % 3), flags), flags);
  }
  /// \brief Names equation \p k of this joint.
  static const char* equationName(int k) {
    static const char* const names[] = {"spherical x", "spherical y", "spherical z",
                                        "dot-1 u_i.v_j", "dot-1 v_i.w_j", "dot-1 w_i.u_j"};
    return names[k];
  }
  /// \brief The body-fixed data (s_i, s_j, C_i, C_j), for code generators (mbkin/opencl/batch.hpp emits OpenCL C from it).
  auto geometry() const { return std::tie(si_, sj_, Ci_, Cj_); }

 private:
  template <class, class>
  friend class Fixed;
  Vec3 si_, sj_;
  Mat3 Ci_, Cj_;
};

}  // namespace mbkin
