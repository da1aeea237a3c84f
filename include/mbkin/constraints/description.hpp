#pragma once
/// \file
/// \brief One description per constraint type: a constraint's equations written once, as a stack of
///        Haug's primitives over its body-fixed data, from which every form of it is derived.
///
/// A constraint type describes itself by a *shape*: a body-independent struct that holds the
/// constraint's numbers (points and vectors in body coordinates, a ratio, a fixed length) and a
/// static member template
///
/// \code
///   template <class X> static constexpr void describe(X& x) {
///     x.spherical(x.point(x.i, &Revolute::si), x.point(x.j, &Revolute::sj));   // rows 0-2
///     const auto h = x.vector(x.j, &Revolute::hj);
///     x.dot1(x.vector(x.i, &Revolute::fi), h);                                  // row 3
///     x.dot1(x.vector(x.i, &Revolute::gi), h);                                  // row 4
///   }
/// \endcode
///
/// The numbers are named by pointers to members, so the description reads no object: the same text
/// is walked by
///  - RowWriter: the C++ evaluation of \f$\Phi\f$, \f$\Phi_q\f$, \f$\nu\f$, \f$\gamma\f$ into ConstraintRows,
///  - MaskWriter, at compile time: the entry-level sparsity pattern (column masks of every row),
///  - mbkin/opencl/batch_source.hpp: the OpenCL C form of the device batch, and the list of model
///    numbers that geometry variants may change.
/// A joint that is a stack of existing primitives therefore needs no hand-written OpenCL C and no
/// hand-written masks (docs/extending.md).
///
/// The primitives (Haug 1989, Sect. 9.4; theory.md):
///  - `spherical(P_i, P_j)`: 3 rows, \f$P_j - P_i = 0\f$;
///  - `dot1(a_i, a_j)`: 1 row, \f$a_i^T a_j = 0\f$;
///  - `dot2(a_i, P_i, P_j)`: 1 row, \f$a_i^T (P_j - P_i) = 0\f$;
///  - `distance(P_i, P_j, l)`: 1 row, \f$d^T d - l^2 = 0\f$ (l a model number or the driven value);
///  - `rotation(f_i, g_i, f_j, theta)`: 1 row, \f$\cos\theta\, g_i^T f_j - \sin\theta\, f_i^T f_j = 0\f$;
///  - `linear(v, c_1, q_1, ..., c_n, q_n)`: 1 row, \f$\sum_k c_k q_k - v = 0\f$ over coordinates of the two bodies.
/// Vectors and points come from `x.vector(side, &Shape::member)` and `x.point(side, &Shape::member)`
/// (`x.vector(side, &Shape::matrix, column)` for a column of a Mat3 member), where side is `x.i` or
/// `x.j`; coordinates from `x.coordinate(side, k)`; numbers from `x.number(&Shape::member)` (or
/// `x.number(&Shape::vector, component)`); the driven value of a driver (value, rate and second rate of
/// its time function at t) from `x.driven()`, a fixed one from `x.fixed(&Shape::member)` (or
/// `x.bounded(&Shape::member, &Shape::lo, &Shape::hi)`, checked against a range at evaluation).

#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <stdexcept>
#include <type_traits>

#include "constraint_base.hpp"
#include "../time/input.hpp"
#include "../time/time_functions.hpp"

namespace mbkin {

/// \brief Names body i of a constraint in its description (`x.i`).
struct BodyISide {};
/// \brief Names body j of a constraint in its description (`x.j`).
struct BodyJSide {};

/// \brief Coordinate \p K (0..5: x, y, z, phi1, phi2, phi3) of a body, known at compile time: in a
///        description, `x.coordinate(x.j, coordinateAt<2>)` is z of body j with an exact mask.
template <int K>
struct CoordinateAt : std::integral_constant<int, K> {
  static_assert(K >= 0 && K < 6, "mbkin: a body has six coordinates, 0..5 (x, y, z, phi1, phi2, phi3)");
};
/// \brief See CoordinateAt.
template <int K>
inline constexpr CoordinateAt<K> coordinateAt{};

namespace detail {

/// \brief A point or vector term of body i (Side 0) or j (Side 1): the side travels in the type, so
///        that a description that hands a primitive its terms in the wrong order does not compile.
template <class T, int Side>
struct Sided : T {
  using T::T;
};
/// \brief A coordinate of body i (Side 0) or j (Side 1) in a description: its value and column;
///        \p K is the column when known at compile time, -1 when it is a number of the shape.
template <int Side, int K = -1>
struct CoordinateTerm {
  double value = 0.0;  ///< q (the C++ evaluation only)
  int column = K;      ///< 0..5 within the body's six
};

/// \brief True when \p S declares itself a driver (`static constexpr bool kIsDriver = true`).
template <class S, class = void>
struct ShapeIsDriver : std::false_type {};
template <class S>
struct ShapeIsDriver<S, std::void_t<decltype(S::kIsDriver)>> : std::bool_constant<S::kIsDriver> {};

/// \brief True when the driver shape \p S takes the pose's inputs: `drive(double t, const InputFrame* inputs)`
///        (the built-in drivers); a user-written shape with `drive(double t)` alone is called without them.
template <class S, class = void>
struct DriveTakesInputs : std::false_type {};
template <class S>
struct DriveTakesInputs<
    S, std::void_t<decltype(std::declval<const S&>().drive(0.0, static_cast<const InputFrame*>(nullptr)))>>
    : std::true_type {};

/// \brief The driven value of driver shape \p s at \p t for the pose whose inputs are \p inputs (null:
///        none): `s.drive(t, inputs)`, or `s.drive(t)` for a shape that takes no inputs.
template <class S>
TimeValue driveAt(const S& s, double t, const InputFrame* inputs) {
  if constexpr (DriveTakesInputs<S>::value) {
    return s.drive(t, inputs);
  } else {
    (void)inputs;
    return s.drive(t);
  }
}

/// \brief "length 1.95 m is outside the admissible range [1.396, 1.896] m".
MBKIN_NOINLINE inline std::string lengthRangeMessage(double l, double lo, double hi) {
  std::ostringstream s;
  s.precision(10);
  s << "length " << l << " m is outside the admissible range [" << lo << ", " << hi << "] m";
  return s.str();
}

/// \brief Row \p k of a distance condition \f$d^T d - l^2 = 0\f$, \f$d = P_j - P_i\f$ (Haug 1989, eq. 9.4.8; as a driver eq. 9.5.2).
///
/// \f$\nu = 2 l \dot l\f$ and \f$\gamma = -2\dot d^T\dot d - 2 d^T(b_j - b_i) + 2(\dot l^2 + l\ddot l)\f$.
/// At d = 0 the row of \f$\Phi_q\f$ vanishes: the evaluation says so by name rather than leave a
/// singular Jacobian.
template <int M, class SI, class SJ>
void distanceRow(ConstraintRows<M>& out, int k, const PointTerms<SI>& pi, const PointTerms<SJ>& pj, const TimeValue& l,
                 unsigned flags) {
  const Vec3 d = sub(pj.P, pi.P);
  const double dd2 = dot(d, d);
  if ((flags & kEvalJacobian) && !(dd2 > 0.0))
    throw DomainError("the two points coincide (d = 0), where the distance constraint is degenerate");
  if (flags & kEvalPhi) out.phi[k] = dd2 - l.f * l.f;
  if (flags & kEvalJacobian) {
    setRow3(out.Ji, k, 0, scale(-2.0, d));
    setRow3(out.Ji, k, 3, scale(-2.0, angleRow<SI>(pi.G, cross(pi.s, d))));
    setRow3(out.Jj, k, 0, scale(2.0, d));
    setRow3(out.Jj, k, 3, scale(2.0, angleRow<SJ>(pj.G, cross(pj.s, d))));
  }
  if (flags & kEvalNu) out.nu[k] = 2.0 * l.f * l.df;
  if (flags & kEvalGamma) {
    const Vec3 dd = sub(pj.Pd, pi.Pd);
    out.gamma[k] = -2.0 * dot(dd, dd) - 2.0 * dot(d, sub(pj.b, pi.b)) + 2.0 * (l.df * l.df + l.f * l.ddf);
  }
}

/// \brief Row \p k of the rotation condition \f$\cos\theta\, g_i^T f_j - \sin\theta\, f_i^T f_j = 0\f$:
///        two dot-1 conditions with time-dependent weights (drivers.hpp, RotationDriver).
template <int M, class SI, class SJ>
void rotationRow(ConstraintRows<M>& out, int k, const VectorTerms<SI>& f, const VectorTerms<SI>& g,
                 const VectorTerms<SJ>& fj, const TimeValue& th, unsigned flags) {
  const double c = std::cos(th.f), s = std::sin(th.f);
  // time derivatives of the weights c = cos(theta) and s = sin(theta)
  const double cd = -s * th.df, sd = c * th.df;
  const double cdd = -c * th.df * th.df - s * th.ddf, sdd = -s * th.df * th.df + c * th.ddf;
  ConstraintRows<2> d;  // row 0: g_i.f_j, row 1: f_i.f_j
  dot1Row(d, 0, g, fj, flags | kEvalPhi);
  dot1Row(d, 1, f, fj, flags | kEvalPhi);
  if (flags & kEvalPhi) out.phi[k] = c * d.phi[0] - s * d.phi[1];
  if (flags & kEvalJacobian) {
    for (int col = 0; col < 6; ++col) {
      out.Ji(k, col) = c * d.Ji(0, col) - s * d.Ji(1, col);
      out.Jj(k, col) = c * d.Jj(0, col) - s * d.Jj(1, col);
    }
  }
  if (flags & kEvalNu) out.nu[k] = -(cd * d.phi[0] - sd * d.phi[1]);
  if (flags & kEvalGamma) {
    // Phi'' = c D0'' + 2 c' D0' + c'' D0 - (s D1'' + 2 s' D1' + s'' D1); D' = a_i'.a_j + a_i.a_j'
    const double d0dot = dot(g.ad, fj.a) + dot(g.a, fj.ad);
    const double d1dot = dot(f.ad, fj.a) + dot(f.a, fj.ad);
    out.gamma[k] = c * d.gamma[0] - s * d.gamma[1] - 2.0 * cd * d0dot + 2.0 * sd * d1dot - cdd * d.phi[0] +
                   sdd * d.phi[1];
  }
}

/// \brief The C++ evaluation of a description: walks Shape::describe() and writes the rows of
///        \f$\Phi\f$, \f$\Phi_q\f$, \f$\nu\f$ and \f$\gamma\f$ that \p flags asks for, primitive by primitive
///        (Haug's formulas in constraint_base.hpp), into \p out.
///
/// \tparam S the shape, \tparam BI, BJ the bodies (only their Euler sequences matter)
template <class S, class BI, class BJ, int M>
class RowWriter {
  using SI = RateSequenceOf<BI>;
  using SJ = RateSequenceOf<BJ>;

 public:
  static constexpr BodyISide i{};  ///< body i
  static constexpr BodyJSide j{};  ///< body j

  /// \p inputs: the input values of the pose (SystemData::inputs), which the driver's time function
  /// may read (Input); null for none.
  RowWriter(const S& s, const BodyState& bi, const BodyState& bj, double t, unsigned flags, ConstraintRows<M>& out,
            const InputFrame* inputs = nullptr)
      : s_(s), bi_(bi), bj_(bj), t_(t), inputs_(inputs), flags_(flags), out_(out) {}

  // ---- terms ----
  Sided<PointTerms<SI>, 0> point(BodyISide, Vec3 S::*m) const { return {bi_, s_.*m, flags_}; }
  Sided<PointTerms<SJ>, 1> point(BodyJSide, Vec3 S::*m) const { return {bj_, s_.*m, flags_}; }
  Sided<VectorTerms<SI>, 0> vector(BodyISide, Vec3 S::*m) const { return {bi_, s_.*m, flags_}; }
  Sided<VectorTerms<SJ>, 1> vector(BodyJSide, Vec3 S::*m) const { return {bj_, s_.*m, flags_}; }
  Sided<VectorTerms<SI>, 0> vector(BodyISide, Mat3 S::*m, int c) const { return {bi_, column(s_.*m, c), flags_}; }
  Sided<VectorTerms<SJ>, 1> vector(BodyJSide, Mat3 S::*m, int c) const { return {bj_, column(s_.*m, c), flags_}; }
  CoordinateTerm<0> coordinate(BodyISide, int S::*k) const { return {coordinateOf(bi_, s_.*k), s_.*k}; }
  CoordinateTerm<1> coordinate(BodyJSide, int S::*k) const { return {coordinateOf(bj_, s_.*k), s_.*k}; }
  template <int K>
  CoordinateTerm<0, K> coordinate(BodyISide, CoordinateAt<K>) const { return {coordinateOf(bi_, K), K}; }
  template <int K>
  CoordinateTerm<1, K> coordinate(BodyJSide, CoordinateAt<K>) const { return {coordinateOf(bj_, K), K}; }
  double number(double S::*m) const { return s_.*m; }
  double number(Vec3 S::*m, int c) const { return (s_.*m)[c]; }
  static constexpr double number(double v) { return v; }
  /// The driver's value, rate and second rate at t for the pose's inputs: S::drive(t, inputs), or
  /// S::drive(t) for a shape that takes no inputs (detail::driveAt).
  TimeValue driven() const { return driveAt(s_, t_, inputs_); }
  /// A fixed value (rates zero).
  TimeValue fixed(double S::*m) const { return TimeValue{s_.*m, 0.0, 0.0}; }
  /// A fixed value that must lie in [lo, hi] (both members of the shape): outside, the evaluation
  /// fails with a DomainError naming the value and the range.
  TimeValue bounded(double S::*m, double S::*lo, double S::*hi) const {
    const double v = s_.*m;
    if (!(v >= s_.*lo && v <= s_.*hi)) throw DomainError(lengthRangeMessage(v, s_.*lo, s_.*hi));
    return TimeValue{v, 0.0, 0.0};
  }

  // ---- primitives ----
  void spherical(const Sided<PointTerms<SI>, 0>& pi, const Sided<PointTerms<SJ>, 1>& pj) {
    sphericalRows(out_, next(3), pi, pj, flags_);
  }
  void dot1(const Sided<VectorTerms<SI>, 0>& ai, const Sided<VectorTerms<SJ>, 1>& aj) {
    dot1Row(out_, next(1), ai, aj, flags_);
  }
  void dot2(const Sided<VectorTerms<SI>, 0>& ai, const Sided<PointTerms<SI>, 0>& pi,
            const Sided<PointTerms<SJ>, 1>& pj) {
    dot2Row(out_, next(1), ai, pi, pj, flags_);
  }
  void distance(const Sided<PointTerms<SI>, 0>& pi, const Sided<PointTerms<SJ>, 1>& pj, const TimeValue& l) {
    distanceRow(out_, next(1), pi, pj, l, flags_);
  }
  void rotation(const Sided<VectorTerms<SI>, 0>& f, const Sided<VectorTerms<SI>, 0>& g,
                const Sided<VectorTerms<SJ>, 1>& fj, const TimeValue& th) {
    rotationRow(out_, next(1), f, g, fj, th, flags_);
  }
  /// \f$\sum_k c_k q_k - v\f$: linear in q, so its \f$\gamma\f$ is \f$\ddot v\f$ and \f$\nu = \dot v\f$.
  template <class... T>
  void linear(const TimeValue& v, const T&... terms) {
    static_assert(sizeof...(T) % 2 == 0, "mbkin: linear(v, c1, q1, c2, q2, ...) takes coefficient-coordinate pairs");
    const int k = next(1);
    if (flags_ & kEvalPhi) out_.phi[k] = sumTerms(terms...) - v.f;
    if (flags_ & kEvalJacobian) {
      for (int col = 0; col < 6; ++col) out_.Ji(k, col) = out_.Jj(k, col) = 0.0;
      addColumns(k, terms...);
    }
    if (flags_ & kEvalNu) out_.nu[k] = v.df;
    if (flags_ & kEvalGamma) out_.gamma[k] = v.ddf;
  }

 private:
  int next(int rows) {
    const int k = row_;
    row_ += rows;
    return k;
  }
  static double coordinateOf(const BodyState& b, int k) { return k < 3 ? b.r[k] : b.phi[k - 3]; }
  static double sumTerms() { return 0.0; }
  template <class C, int Side, int K, class... T>
  static double sumTerms(const C& c, const CoordinateTerm<Side, K>& q, const T&... rest) {
    return c * q.value + sumTerms(rest...);
  }
  void addColumns(int) {}
  template <class C, int Side, int K, class... T>
  void addColumns(int k, const C& c, const CoordinateTerm<Side, K>& q, const T&... rest) {
    if constexpr (Side == 0)
      out_.Ji(k, q.column) += c;
    else
      out_.Jj(k, q.column) += c;
    addColumns(k, rest...);
  }

  const S& s_;
  const BodyState& bi_;
  const BodyState& bj_;
  double t_;
  const InputFrame* inputs_;
  unsigned flags_;
  ConstraintRows<M>& out_;
  int row_ = 0;
};

/// \brief What a description's terms are to MaskWriter: the side alone.
template <int Side>
struct SideOnly {};

/// \brief Walks a description at compile time and records which of the six columns of each body
///        every row can touch: the entry-level Jacobian pattern, derived from the primitives.
template <class S, int M>
struct MaskWriter {
  static constexpr BodyISide i{};
  static constexpr BodyJSide j{};
  unsigned maskI[M > 0 ? M : 1] = {};
  unsigned maskJ[M > 0 ? M : 1] = {};
  int rows = 0;  ///< rows described so far (must end at M)

  constexpr SideOnly<0> point(BodyISide, Vec3 S::*) const { return {}; }
  constexpr SideOnly<1> point(BodyJSide, Vec3 S::*) const { return {}; }
  constexpr SideOnly<0> vector(BodyISide, Vec3 S::*) const { return {}; }
  constexpr SideOnly<1> vector(BodyJSide, Vec3 S::*) const { return {}; }
  constexpr SideOnly<0> vector(BodyISide, Mat3 S::*, int) const { return {}; }
  constexpr SideOnly<1> vector(BodyJSide, Mat3 S::*, int) const { return {}; }
  constexpr CoordinateTerm<0> coordinate(BodyISide, int S::*) const { return {}; }
  constexpr CoordinateTerm<1> coordinate(BodyJSide, int S::*) const { return {}; }
  template <int K>
  constexpr CoordinateTerm<0, K> coordinate(BodyISide, CoordinateAt<K>) const { return {}; }
  template <int K>
  constexpr CoordinateTerm<1, K> coordinate(BodyJSide, CoordinateAt<K>) const { return {}; }
  constexpr double number(double S::*) const { return 0.0; }
  constexpr double number(Vec3 S::*, int) const { return 0.0; }
  static constexpr double number(double v) { return v; }
  constexpr TimeValue driven() const { return {}; }
  constexpr TimeValue fixed(double S::*) const { return {}; }
  constexpr TimeValue bounded(double S::*, double S::*, double S::*) const { return {}; }

  constexpr void spherical(SideOnly<0>, SideOnly<1>) {
    for (int k = 0; k < 3; ++k) set(rows + k, sphericalColumns(k), sphericalColumns(k));
    rows += 3;
  }
  constexpr void dot1(SideOnly<0>, SideOnly<1>) { set(rows++, kAngleColumns, kAngleColumns); }
  constexpr void dot2(SideOnly<0>, SideOnly<0>, SideOnly<1>) { set(rows++, kAllColumns, kAllColumns); }
  constexpr void distance(SideOnly<0>, SideOnly<1>, const TimeValue&) { set(rows++, kAllColumns, kAllColumns); }
  constexpr void rotation(SideOnly<0>, SideOnly<0>, SideOnly<1>, const TimeValue&) {
    set(rows++, kAngleColumns, kAngleColumns);
  }
  template <class... T>
  constexpr void linear(const TimeValue&, const T&... terms) {
    (addTerm(rows, terms), ...);
    ++rows;
  }

 private:
  constexpr void set(int k, unsigned mi, unsigned mj) {
    if (k < M) {
      maskI[k] |= mi;
      maskJ[k] |= mj;
    }
  }
  template <class C>
  constexpr void addTerm(int, const C&) {}  // a coefficient
  template <int Side, int K>
  constexpr void addTerm(int k, const CoordinateTerm<Side, K>&) {
    // a column given by a number of the shape may be any of the six
    const unsigned m = K >= 0 ? (1u << K) : kAllColumns;
    set(k, Side == 0 ? m : 0u, Side == 1 ? m : 0u);
  }
};

/// \brief The column masks of shape \p S, computed once at compile time from its description.
template <class S>
struct ShapeMasks {
  static constexpr int M = S::kEquations;
  static constexpr MaskWriter<S, M> compute() {
    MaskWriter<S, M> x{};
    S::describe(x);
    return x;
  }
  static constexpr MaskWriter<S, M> value = compute();
  static_assert(value.rows == M,
                "mbkin: a constraint's description writes a different number of rows than its kEquations: "
                "spherical() writes 3 rows, every other primitive 1");
};

/// \brief How System evaluates a described constraint: through its shape alone, with canonical
///        bodies (the same Euler sequences, Ground kept), so that every constraint of one shape and
///        pair of sequences shares one out-of-line function whatever its body numbers.
template <class S, class BI, class BJ>
struct ShapeKernel {
  using Object = S;  ///< what the kernel reads
  using BodyI = BI;
  using BodyJ = BJ;
  static constexpr int kEquations = S::kEquations;
  static constexpr bool kIsDriver = ShapeIsDriver<S>::value;
  static constexpr unsigned columnMaskI(int k) { return ShapeMasks<S>::value.maskI[k]; }
  static constexpr unsigned columnMaskJ(int k) { return ShapeMasks<S>::value.maskJ[k]; }
  /// \p inputs: the pose's input values, for the driver's time function (null: none).
  static void evaluate(const S& s, const BodyState& i, const BodyState& j, double t, unsigned flags,
                       ConstraintRows<S::kEquations>& out, const InputFrame* inputs = nullptr) {
    RowWriter<S, BI, BJ, S::kEquations> x(s, i, j, t, flags, out, inputs);
    S::describe(x);
  }
};

/// \brief How System evaluates a constraint type written by hand (evaluate() and column masks of
///        its own, no description): through the constraint itself.
template <class C>
struct OwnKernel {
  using Object = C;
  using BodyI = typename C::BodyI;
  using BodyJ = typename C::BodyJ;
  static constexpr int kEquations = C::kEquations;
  static constexpr bool kIsDriver = C::kIsDriver;
  static constexpr unsigned columnMaskI(int k) { return C::columnMaskI(k); }
  static constexpr unsigned columnMaskJ(int k) { return C::columnMaskJ(k); }
  /// A hand-written type reads no input values: \p inputs is not passed on.
  static void evaluate(const C& c, const BodyState& i, const BodyState& j, double t, unsigned flags,
                       ConstraintRows<C::kEquations>& out, const InputFrame* /*inputs*/ = nullptr) {
    c.evaluate(i, j, t, flags, out);
  }
};

/// \brief True when constraint type \p C is described (has a `Shape` with describe()).
template <class C, class = void>
struct IsDescribed : std::false_type {};
template <class C>
struct IsDescribed<C, std::void_t<typename C::Shape>> : std::true_type {};

/// \brief The kernel System evaluates constraint type \p C through.
template <class C, bool = IsDescribed<C>::value>
struct KernelOf {
  using type = OwnKernel<C>;
};
template <class C>
struct KernelOf<C, true> {
  using type = ShapeKernel<typename C::Shape, CanonicalBody<typename C::BodyI, 0>, CanonicalBody<typename C::BodyJ, 1>>;
};

}  // namespace detail

/// \brief True when constraint type \p C has a description (a `Shape`), which every form of it is
///        derived from; a type written by hand (evaluate() and masks) runs on the CPU paths only.
template <class C>
inline constexpr bool kIsDescribed = detail::IsDescribed<C>::value;

/// \brief The base of a described constraint type: the bodies, the name (ConstraintBase), the shape
///        \p S (the constraint's numbers and its description), and everything derived from the
///        description: the column masks, evaluate(), the equation count and kind.
///
/// A constraint type is then a few lines (joints.hpp):
/// \code
///   template <class BI, class BJ>
///   class Planar : public Described<Planar<BI, BJ>, BI, BJ, shapes::Planar> {
///    public:
///     Planar(BI, BJ, const Vec3& si, const Vec3& sj, const Vec3& hi, const Vec3& hj)
///         : Planar::Described(shapes::Planar(si, sj, hi, hj)) {}
///   };
/// \endcode
template <class Derived, class BI, class BJ, class S>
class Described : public ConstraintBase<Derived, BI, BJ>, public S {
 public:
  using Shape = S;                                            ///< the body-independent description
  static constexpr int kEquations = S::kEquations;            ///< equations, from the shape
  static constexpr const char* kKind = S::kKind;              ///< kind, for messages
  static constexpr bool kIsDriver = detail::ShapeIsDriver<S>::value;  ///< a driving constraint
  /// \brief Which of the six columns of body i row \p k can touch, derived from the description.
  static constexpr unsigned columnMaskI(int k) { return detail::ShapeMasks<S>::value.maskI[k]; }
  /// \brief The same for body j.
  static constexpr unsigned columnMaskJ(int k) { return detail::ShapeMasks<S>::value.maskJ[k]; }

  /// \brief Writes \f$\Phi\f$, its Jacobian blocks, \f$\nu\f$ and \f$\gamma\f$ as \p flags asks, from the description;
  ///        a driver's time function reads the pose's input values \p inputs (null: none; Input then
  ///        gives its fallback).
  void evaluate(const BodyState& i, const BodyState& j, double t, unsigned flags, ConstraintRows<kEquations>& out,
                const detail::InputFrame* inputs = nullptr) const {
    detail::ShapeKernel<S, BI, BJ>::evaluate(*this, i, j, t, flags, out, inputs);
  }
  /// \brief The shape: the constraint's numbers and description.
  const S& shape() const { return *this; }

 protected:
  /// \param s the constraint's shape (numbers checked by its constructor)
  explicit Described(S s) : S(std::move(s)) {}
};

}  // namespace mbkin
