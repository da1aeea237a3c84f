#pragma once
/// \file
/// \brief What every constraint shares: the rows it writes, its name, and the point and vector terms
///        from which Haug's primitives are built.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "../body/body.hpp"
#include "../core/error.hpp"

namespace mbkin {

/// \brief Which quantities a constraint evaluation must produce (bit flags, combined with |).
enum EvalFlags : unsigned {
  kEvalPhi = 1u,       ///< the residual \f$\Phi\f$
  kEvalJacobian = 2u,  ///< the Jacobian blocks \f$\Phi_{q_i}\f$, \f$\Phi_{q_j}\f$
  kEvalNu = 4u,        ///< the velocity right-hand side \f$\nu = -\Phi_t\f$
  kEvalGamma = 8u,     ///< the acceleration right-hand side \f$\gamma\f$ (needs velocity-level body state)
  kEvalAll = 15u,
  /// For System evaluations only: \f$\Phi_q\f$ entry by entry to where SystemData::jacobianTargets
  /// points (a sparse policy's factor storage) instead of into the dense SystemData::J. Constraints
  /// never see it: they are asked for kEvalJacobian.
  kEvalJacobianTargets = 16u
};

/// \brief The rows one constraint with \p M_ equations writes: residual, the Jacobian with respect to
///        the six coordinates of body i and of body j, nu and gamma.
///
/// Columns of Ji and Jj are ordered [x, y, z, phi1, phi2, phi3] of that body. The system scatters
/// them into the global \f$\Phi_q\f$; blocks of Ground are dropped.
///
/// The rows start uninitialised; the system clears the quantities an evaluation asks for (clear())
/// and nothing else: an evaluation of \f$\Phi\f$ alone is cheap enough that clearing the Jacobian
/// blocks it does not write would be a large part of it.
template <int M_>
struct ConstraintRows {
  Eigen::Matrix<double, M_, 1> phi;    ///< \f$\Phi\f$
  Eigen::Matrix<double, M_, 6> Ji;     ///< \f$\Phi_{q_i}\f$
  Eigen::Matrix<double, M_, 6> Jj;     ///< \f$\Phi_{q_j}\f$
  Eigen::Matrix<double, M_, 1> nu;     ///< \f$\nu = -\Phi_t\f$
  Eigen::Matrix<double, M_, 1> gamma;  ///< \f$\gamma\f$

  /// \brief Zero rows, everything cleared.
  ConstraintRows() { clear(kEvalAll); }
  /// \brief Rows whose quantities named in \p flags are zero and the others not initialised.
  explicit ConstraintRows(unsigned flags) { clear(flags); }
  /// \brief Sets the quantities named in \p flags to zero.
  void clear(unsigned flags) {
    if (flags & kEvalPhi) std::fill_n(phi.data(), M_, 0.0);
    if (flags & kEvalJacobian) {
      std::fill_n(Ji.data(), 6 * M_, 0.0);
      std::fill_n(Jj.data(), 6 * M_, 0.0);
    }
    if (flags & kEvalNu) std::fill_n(nu.data(), M_, 0.0);
    if (flags & kEvalGamma) std::fill_n(gamma.data(), M_, 0.0);
  }
};

/// \brief Column masks of the entry-level Jacobian pattern (bit c: column c of a body's six).
inline constexpr unsigned kAllColumns = 0x3Fu;
/// \brief The three angle columns: a dot-1 row, whose value depends on orientations alone.
inline constexpr unsigned kAngleColumns = 0x38u;
/// \brief Row k (0, 1, 2) of a spherical condition: position column k and the angle columns.
constexpr unsigned sphericalColumns(int k) { return (1u << k) | kAngleColumns; }

namespace detail {

/// \brief The Euler sequence of body type \p B, void for Ground (whose G is zero): what the term
///        types below know at compile time of a body's G.
template <class B, class = void>
struct RateSequence {
  using type = void;
};
template <class B>
struct RateSequence<B, std::void_t<typename B::Sequence>> {
  using type = typename B::Sequence;
};
/// \brief The Euler sequence of \p B (void for Ground).
template <class B>
using RateSequenceOf = typename RateSequence<B>::type;

/// \brief The body that stands for \p B in the kernel of a described constraint: Ground stays
///        Ground, a moving body becomes body \p N of the same Euler sequence.
///
/// Nothing in an evaluation depends on the body numbers, only on the sequences, so System evaluates
/// every described constraint through its shape with these bodies (description.hpp, ShapeKernel):
/// all constraints of one shape and pair of sequences share one function (docs/design.md,
/// "Evaluation kernels").
template <class B, int N>
struct CanonicalBodyOf {
  using type = Body<N, typename B::Sequence>;
};
template <int N>
struct CanonicalBodyOf<Ground, N> {
  using type = Ground;
};
/// \brief See CanonicalBodyOf.
template <class B, int N>
using CanonicalBody = typename CanonicalBodyOf<B, N>::type;

/// \brief \f$-\tilde a G\f$, column by column as \f$g_c \times a\f$ (cheaper than forming the skew matrix).
///
/// With the body's sequence \p S known (not void), the structure of G is used: its first column is
/// the coordinate axis \f$e_I\f$ of the first rotation and its second, \f$R_I(\phi_1)e_J\f$, has a
/// zero I component. The products with those zeros and ones are left out; they are exact, so the
/// result is the same to the last bit.
template <class S = void>
inline void jacobianOf(const Vec3& a, const Mat3& G, Mat3& out) {
  if constexpr (std::is_void_v<S>) {
    setColumn(out, 0, cross(column(G, 0), a));
    setColumn(out, 1, cross(column(G, 1), a));
    setColumn(out, 2, cross(column(G, 2), a));
  } else {
    constexpr int I = S::kFirst, a1 = (I + 1) % 3, a2 = (I + 2) % 3;
    out(I, 0) = 0.0;  // e_I x a
    out(a1, 0) = -a[a2];
    out(a2, 0) = a[a1];
    const double g1 = G(a1, 1), g2 = G(a2, 1);  // g_2 x a with g_2[I] = 0
    out(I, 1) = g1 * a[a2] - g2 * a[a1];
    out(a1, 1) = g2 * a[I];
    out(a2, 1) = -(g1 * a[I]);
    setColumn(out, 2, cross(column(G, 2), a));
  }
}

/// \brief The angle part of a scalar condition's Jacobian row, \f$(G^T c)^T\f$ (as a 3-vector).
///
/// A body-fixed vector a turns with the angles as \f$\partial a/\partial\phi_k = g_k \times a\f$, so
/// the derivative of a scalar \f$b^T a\f$ is \f$b^T(g_k \times a) = g_k^T(a \times b)\f$: the row is
/// \f$G^T(a \times b)\f$, one cross product and one 3x3 product instead of the matrix
/// \f$-\tilde a G\f$ and a vector-matrix product (Haug 1989, eqs. 9.4.2-9.4.6 rearranged). With the
/// body's sequence \p S known, the zeros and the one in the first two columns of G are left out
/// (see jacobianOf()).
template <class S = void>
inline Vec3 angleRow(const Mat3& G, const Vec3& c) {
  if constexpr (std::is_void_v<S>) {
    return mulT(G, c);
  } else {
    constexpr int I = S::kFirst, a1 = (I + 1) % 3, a2 = (I + 2) % 3;
    return Vec3(c[I], G(a1, 1) * c[a1] + G(a2, 1) * c[a2], dot(column(G, 2), c));
  }
}

/// \brief \f$-a\f$.
inline Vec3 negated(const Vec3& a) { return Vec3(-a[0], -a[1], -a[2]); }

/// \brief Writes \p v into row \p k, columns \p c .. c + 2, of a constraint's Jacobian block.
template <int M>
inline void setRow3(Eigen::Matrix<double, M, 6>& J, int k, int c, const Vec3& v) {
  J(k, c) = v[0];
  J(k, c + 1) = v[1];
  J(k, c + 2) = v[2];
}

/// \brief A body-fixed vector a' seen globally: \f$a = A a'\f$, its rate, the velocity-quadratic part
///        of its second derivative, and the body's G (the angle derivatives are \f$g_k \times a\f$).
///
/// Only what \p flags needs is computed: the velocity parts for kEvalGamma (the others stay
/// uninitialised and must not be read). \p S is the body's Euler sequence when the caller knows it
/// (see RateSequenceOf), so that the Jacobian rows can use the structure of G; void otherwise.
template <class S = void>
struct VectorTerms {
  using Sequence = S;  ///< the body's Euler sequence, or void
  Vec3 a, ad, b;
  const Mat3& G;
  VectorTerms(const BodyState& s, const Vec3& local, unsigned flags = kEvalAll) : a(mul(s.A, local)), G(s.G) {
    if (flags & kEvalGamma) {
      ad = cross(s.omega, a);
      b = mul(s.W, a);  // bias x a + omega x (omega x a)
    }
  }
};

/// \brief A body-fixed point P = r + A s': the global offset s, the point, its velocity, the
///        velocity-quadratic part of its acceleration, and the body's G.
///
/// Only what \p flags needs is computed, as for VectorTerms; \p S as there.
template <class S = void>
struct PointTerms {
  using Sequence = S;  ///< the body's Euler sequence, or void
  Vec3 s, P, Pd, b;
  const Mat3& G;
  PointTerms(const BodyState& st, const Vec3& local, unsigned flags = kEvalAll)
      : s(mul(st.A, local)), P(add(st.r, s)), G(st.G) {
    if (flags & kEvalGamma) {
      Pd = add(st.rd, cross(st.omega, s));
      b = mul(st.W, s);  // bias x s + omega x (omega x s)
    }
  }
};

/// \brief The terms of vector \p local fixed in body type \p B, with B's sequence known.
template <class B>
VectorTerms<RateSequenceOf<B>> vectorTerms(const BodyState& s, const Vec3& local, unsigned flags) {
  return VectorTerms<RateSequenceOf<B>>(s, local, flags);
}
/// \brief The terms of point \p local fixed in body type \p B, with B's sequence known.
template <class B>
PointTerms<RateSequenceOf<B>> pointTerms(const BodyState& s, const Vec3& local, unsigned flags) {
  return PointTerms<RateSequenceOf<B>>(s, local, flags);
}

/// \brief Writes row \p k of a dot-1 condition \f$a_i^T a_j = 0\f$ (Haug 1989, Sect. 9.4, eqs. 9.4.2-3).
///
/// \f$\partial/\partial\phi_i = (G_i^T(a_i \times a_j))^T\f$, \f$\partial/\partial\phi_j = -(G_j^T(a_i \times a_j))^T\f$,
/// \f$\gamma = -(b_i^T a_j + 2\dot a_i^T \dot a_j + a_i^T b_j)\f$.
template <int M, class SI, class SJ>
void dot1Row(ConstraintRows<M>& out, int k, const VectorTerms<SI>& ai, const VectorTerms<SJ>& aj, unsigned flags) {
  if (flags & kEvalPhi) out.phi[k] = dot(ai.a, aj.a);
  if (flags & kEvalJacobian) {
    const Vec3 c = cross(ai.a, aj.a);
    setRow3(out.Ji, k, 0, Vec3(0.0, 0.0, 0.0));
    setRow3(out.Ji, k, 3, angleRow<SI>(ai.G, c));
    setRow3(out.Jj, k, 0, Vec3(0.0, 0.0, 0.0));
    setRow3(out.Jj, k, 3, negated(angleRow<SJ>(aj.G, c)));
  }
  if (flags & kEvalNu) out.nu[k] = 0.0;
  if (flags & kEvalGamma) out.gamma[k] = -(dot(ai.b, aj.a) + 2.0 * dot(ai.ad, aj.ad) + dot(ai.a, aj.b));
}

/// \brief Writes row \p k of a dot-2 condition \f$a_i^T d_{ij} = 0\f$, \f$d_{ij} = P_j - P_i\f$ (Haug 1989, eqs. 9.4.4-6).
///
/// With \f$d = r_j + s_j - r_i - s_i\f$: \f$\partial/\partial\phi_i = (G_i^T(a_i \times (d + s_i)))^T\f$ and
/// \f$\partial/\partial\phi_j = (G_j^T(s_j \times a_i))^T\f$.
template <int M, class SI, class SJ>
void dot2Row(ConstraintRows<M>& out, int k, const VectorTerms<SI>& ai, const PointTerms<SI>& pi, const PointTerms<SJ>& pj,
             unsigned flags) {
  const Vec3 d = sub(pj.P, pi.P);
  if (flags & kEvalPhi) out.phi[k] = dot(ai.a, d);
  if (flags & kEvalJacobian) {
    setRow3(out.Ji, k, 0, negated(ai.a));
    setRow3(out.Ji, k, 3, angleRow<SI>(ai.G, cross(ai.a, add(d, pi.s))));
    setRow3(out.Jj, k, 0, ai.a);
    setRow3(out.Jj, k, 3, angleRow<SJ>(pj.G, cross(pj.s, ai.a)));
  }
  if (flags & kEvalNu) out.nu[k] = 0.0;
  if (flags & kEvalGamma) {
    const Vec3 dd = sub(pj.Pd, pi.Pd);
    out.gamma[k] = -(dot(ai.b, d) + 2.0 * dot(ai.ad, dd) + dot(ai.a, sub(pj.b, pi.b)));
  }
}

/// \brief Writes rows k..k+2 of the spherical condition \f$d_{ij} = P_j - P_i = 0\f$ (Haug 1989, Sect. 9.4).
template <int M, class SI, class SJ>
void sphericalRows(ConstraintRows<M>& out, int k, const PointTerms<SI>& pi, const PointTerms<SJ>& pj, unsigned flags) {
  if (flags & kEvalPhi)
    for (int r = 0; r < 3; ++r) out.phi[k + r] = pj.P[r] - pi.P[r];
  if (flags & kEvalJacobian) {
    Mat3 ji, jj;
    jacobianOf<SI>(pi.s, pi.G, ji);
    jacobianOf<SJ>(pj.s, pj.G, jj);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        out.Ji(k + r, c) = r == c ? -1.0 : 0.0;
        out.Ji(k + r, 3 + c) = -ji(r, c);
        out.Jj(k + r, c) = r == c ? 1.0 : 0.0;
        out.Jj(k + r, 3 + c) = jj(r, c);
      }
  }
  if (flags & kEvalNu)
    for (int r = 0; r < 3; ++r) out.nu[k + r] = 0.0;
  if (flags & kEvalGamma)
    for (int r = 0; r < 3; ++r) out.gamma[k + r] = pi.b[r] - pj.b[r];
}

/// \brief "Revolute 'boom pin' (ground - body 0)": a constraint's label from its kind, name and body
///        numbers (-1 for ground); the one text every constraint type's label() is (written once, not
///        compiled again for every type).
inline std::string constraintLabel(const char* kind, const std::string& name, int bodyI, int bodyJ) {
  std::string s = kind;
  if (!name.empty()) s += " '" + name + "'";
  return s + " (" + bodyName(bodyI) + " - " + bodyName(bodyJ) + ")";
}

/// \brief "body 2 phi3": coordinate \p index of a q of \p coordinates entries ("no coordinate" outside).
inline std::string coordinateName(int index, int coordinates) {
  static const char* const names[] = {"x", "y", "z", "phi1", "phi2", "phi3"};
  if (index < 0 || index >= coordinates) return "no coordinate";
  return "body " + std::to_string(index / 6) + " " + names[index % 6];
}

/// \brief "<label>, equation 4 of 5 (dot-1 f_i.h_j)".
inline std::string equationLabel(const std::string& label, int local, int equations, const char* equationName) {
  return label + ", equation " + std::to_string(local + 1) + " of " + std::to_string(equations) + " (" + equationName +
         ")";
}

/// \brief Throws ModelError unless every entry of \p v is finite.
inline void requireFinite(const Vec3& v, const std::string& what, const char* kind) {
  if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]))) throw ModelError(std::string("mbkin::") + kind + ": " + what + " has a non-finite entry");
}

/// \brief Returns \p v normalized; throws ModelError for a zero-length or non-finite axis.
inline Vec3 unitAxis(const Vec3& v, const std::string& what, const char* kind) {
  requireFinite(v, what, kind);
  const double n = norm(v);
  if (!(n > 1e-12)) throw ModelError(std::string("mbkin::") + kind + ": " + what + " has zero length");
  return Vec3(v[0] / n, v[1] / n, v[2] / n);
}

}  // namespace detail

/// \brief Common part of every constraint type: the two bodies it couples, and a name for messages.
///
/// \tparam Derived the constraint type (CRTP)
/// \tparam BodyI_ the first body (Body<...> or Ground)
/// \tparam BodyJ_ the second body
template <class Derived, class BodyI_, class BodyJ_>
class ConstraintBase {
  static_assert(IsBody<BodyI_>::value && IsBody<BodyJ_>::value,
                "mbkin: a joint or driver couples two bodies: pass Ground or Body<N> objects first");
  static_assert(BodyI_::kId != BodyJ_::kId,
                "mbkin: a joint or driver must couple two different bodies (or a body and Ground)");

 public:
  using BodyI = BodyI_;  ///< the first coupled body
  using BodyJ = BodyJ_;  ///< the second coupled body
  /// \brief False for joints, true for driving constraints (which depend on time); drivers shadow it.
  ///        A constraint with kIsDriver = false must not depend on t: the system takes its
  ///        \f$\nu = -\Phi_t\f$ as zero without evaluating it.
  static constexpr bool kIsDriver = false;

  /// \brief Which of the six columns [x y z phi1 phi2 phi3] of body i can be non-zero in row \p k
  ///        (bit c for column c): the entry-level sparsity pattern. Constraint types whose rows
  ///        leave columns structurally zero shadow these (Haug's dot-1 rows never involve r).
  static constexpr unsigned columnMaskI(int /*k*/) { return kAllColumns; }
  /// \brief The same for body j.
  static constexpr unsigned columnMaskJ(int /*k*/) { return kAllColumns; }

  /// \brief The user's name for this constraint ("boom pin"); empty when none was given.
  const std::string& name() const { return name_; }

  /// \brief Returns a copy carrying the name \p n, used in every message about this constraint.
  Derived named(std::string n) const {
    Derived copy = static_cast<const Derived&>(*this);
    copy.name_ = std::move(n);
    return copy;
  }

  /// \brief "Revolute 'boom pin' (ground - body 0)": the kind, the name and the bodies.
  std::string label() const { return detail::constraintLabel(Derived::kKind, name_, BodyI_::kId, BodyJ_::kId); }

 private:
  std::string name_;
};

}  // namespace mbkin
