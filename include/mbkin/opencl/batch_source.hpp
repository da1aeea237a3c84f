#pragma once
/// \file
/// \brief The system-specific OpenCL C of the batched kinematics kernel, generated from the
///        compile-time system type: every constraint's \f$\Phi\f$, \f$\Phi_q\f$, \f$\nu\f$ and
///        \f$\gamma\f$ as straight-line code with the model's numbers as literals, and a fixed sparse
///        LU elimination (an EliminationPlan) as straight-line multiply-adds.
///
/// Every constraint's OpenCL C form is derived from its one description (its shape's describe(),
/// constraints/description.hpp): detail::EmitContext walks it and BatchEmitter writes each of Haug's
/// primitives (spherical, dot-1, dot-2, distance, rotation, linear) as OpenCL C, the same row
/// formulas as the C++ RowWriter. The generic kernel text is kernels/batch_common.cl and
/// kernels/batch_newton.cl.
///
/// A RuntimeSystem gets the same text: each of its constraints is matched, once, to its shape type
/// among DeviceShapes (every built-in shape, the drivers with every built-in time function), and
/// that type's description is walked as for a compile-time constraint, with the bodies as numbers.
/// A constraint whose shape is not in the list (a user's own shape, a constraint object with an
/// evaluate() of its own) has no device form: ModelError, naming it.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "../analysis/outputs.hpp"
#include "../linalg/elimination.hpp"
#include "../constraints/joints.hpp"
#include "../constraints/primitives.hpp"
#include "../drivers/drivers.hpp"
#include "../system/runtime_system.hpp"
#include "../system/system.hpp"
#include "../time/any_function.hpp"
#include "../time/input.hpp"
#include "../time/time_functions.hpp"

namespace mbkin::opencl {

namespace detail {

/// \brief What the generated evaluation function computes.
enum class EmitMode {
  PhiJacobian,  ///< \f$\Phi\f$ into out[], \f$\Phi_q\f$ into the packed factor array v[]
  Nu,           ///< \f$\nu\f$ into out[]
  Gamma         ///< \f$\gamma\f$ into out[] (needs qd)
};

/// \brief A body-fixed vector seen globally in the generated code: a = A a', its rate, the
///        velocity-quadratic part of its second derivative, and the Jacobian columns G_c x a.
struct CLVector {
  int body = -1;
  std::string a, ad, b, j[3];
};
/// \brief A body-fixed point: s = A s', P = r + s, its velocity, the quadratic part of its
///        acceleration, and the Jacobian columns G_c x s.
struct CLPoint {
  int body = -1;
  std::string s, P, Pd, b, j[3];
};

/// \brief Writes the code of one evaluation function, constraint by constraint.
class BatchEmitter {
 public:
  /// \p geoSlots: for each model number of the geometry layout (batchGeometry()), its index in the
  /// per-pose geometry array geo[] of the kernel, or -1 for a literal; null: every number a literal.
  BatchEmitter(std::ostringstream& out, EmitMode mode, const EliminationPlan& plan,
               const std::vector<int>* geoSlots = nullptr)
      : o_(out), mode_(mode), plan_(&plan), values_(plan.values), written_(static_cast<std::size_t>(plan.values), 0),
        geo_(geoSlots) {}
  /// Writes \f$\Phi_q\f$ densely instead, row-major with \p cols columns: entry (r, c) to v[r cols + c]
  /// (the conformance tests compare it entry by entry with the C++ form).
  BatchEmitter(std::ostringstream& out, EmitMode mode, int rows, int cols)
      : o_(out), mode_(mode), values_(rows * cols), cols_(cols), written_(static_cast<std::size_t>(rows * cols), 0) {}

  /// \brief A double literal that OpenCL C reads as double.
  static std::string lit(double x) {
    if (!std::isfinite(x)) throw mbkin::ModelError("mbkin::opencl: a non-finite model parameter cannot be emitted");
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    std::string s(buf);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return "(" + s + ")";
  }
  static std::string comp(int k) { return k == 0 ? ".x" : (k == 1 ? ".y" : ".z"); }

  EmitMode mode() const { return mode_; }
  std::ostringstream& out() { return o_; }

  /// \brief A fresh temporary name.
  std::string tmp() { return "t" + std::to_string(next_++); }
  /// \brief Emits `const type name = expr;` and returns the name.
  std::string let(const std::string& expr, const char* type = "double3") {
    const std::string n = tmp();
    o_ << "  const " << type << " " << n << " = " << expr << ";\n";
    return n;
  }

  /// \brief Makes the next model numbers emitted those of index \p first, first + 1, ... in the
  ///        layout of batchGeometry() (the emit context sets it before each point, vector or number).
  void at(int first) { cursor_ = first; }
  /// \brief The next model number: its per-pose slot "geo[s]", or -1 (a literal).
  int nextSlot() {
    const int i = cursor_++;
    if (i < 0) throw mbkin::Error("mbkin::opencl: a model number without its place in the geometry layout");
    visited_ = std::max(visited_, i + 1);
    if (!geo_) return -1;
    if (i >= static_cast<int>(geo_->size()))
      throw mbkin::Error("mbkin::opencl: more model numbers than the geometry layout has");
    return (*geo_)[static_cast<std::size_t>(i)];
  }
  /// \brief A model number (a body-fixed coordinate, a constant length): a literal, or its slot of the
  ///        per-pose geometry array when it varies between the batch's geometry variants.
  std::string number(double x) {
    const int s = nextSlot();
    return s >= 0 ? "geo[" + std::to_string(s) + "]" : lit(x);
  }
  /// \brief One more than the largest index of a model number emitted.
  int visited() const { return visited_; }
  /// \brief The expressions of driver slot \p d's value, rate and second rate.
  static std::array<std::string, 3> driverSlot(int d) {
    return {"drv[" + std::to_string(3 * d) + "]", "drv[" + std::to_string(3 * d + 1) + "]",
            "drv[" + std::to_string(3 * d + 2) + "]"};
  }

  /// \brief The global form of the local vector \p v of body \p body (-1: ground, where A = I).
  std::string rotated(int body, const Vec3& v) {
    if (body < 0) {
      const std::string x = number(v.x()), y = number(v.y()), z = number(v.z());
      return "(double3)(" + x + ", " + y + ", " + z + ")";
    }
    std::string e;
    for (int c = 0; c < 3; ++c) {
      const int slot = nextSlot();
      const std::string col = "A[" + std::to_string(3 * body + c) + "]";
      std::string term;
      if (slot >= 0)
        term = "geo[" + std::to_string(slot) + "] * " + col;
      else if (v[c] == 0.0)
        continue;
      else
        term = v[c] == 1.0 ? col : (v[c] == -1.0 ? "-" + col : lit(v[c]) + " * " + col);
      e += e.empty() ? term : " + " + term;
    }
    return e.empty() ? "(double3)(0.0)" : e;
  }

  CLVector vector(int body, const Vec3& local) {
    CLVector t;
    t.body = body;
    t.a = let(rotated(body, local));
    if (body < 0) {
      t.ad = t.b = "(double3)(0.0)";
      return t;
    }
    const std::string B = std::to_string(body);
    if (mode_ == EmitMode::PhiJacobian)
      for (int c = 0; c < 3; ++c) t.j[c] = let("cross(G[" + std::to_string(3 * body + c) + "], " + t.a + ")");
    if (mode_ == EmitMode::Gamma) {
      t.ad = let("cross(w[" + B + "], " + t.a + ")");
      t.b = let("cross(bias[" + B + "], " + t.a + ") + cross(w[" + B + "], " + t.ad + ")");
    }
    return t;
  }

  CLPoint point(int body, const Vec3& local) {
    CLPoint t;
    t.body = body;
    t.s = let(rotated(body, local));
    if (body < 0) {
      t.P = t.s;
      t.Pd = t.b = "(double3)(0.0)";
      return t;
    }
    const std::string B = std::to_string(body);
    t.P = let("r[" + B + "] + " + t.s);
    if (mode_ == EmitMode::PhiJacobian)
      for (int c = 0; c < 3; ++c) t.j[c] = let("cross(G[" + std::to_string(3 * body + c) + "], " + t.s + ")");
    if (mode_ == EmitMode::Gamma) {
      const std::string ws = let("cross(w[" + B + "], " + t.s + ")");
      t.Pd = let("rd[" + B + "] + " + ws);
      t.b = let("cross(bias[" + B + "], " + t.s + ") + cross(w[" + B + "], " + ws + ")");
    }
    return t;
  }

  /// \brief Writes out[row] = expr.
  void row(int r, const std::string& expr) { o_ << "  out[" << r << "] = " << expr << ";\n"; }

  /// \brief Writes the Jacobian entry (row, column \p c of body \p body) into its packed position.
  void jac(int r, int body, int c, const std::string& expr) {
    if (body < 0 || mode_ != EmitMode::PhiJacobian) return;
    const int pos = plan_ ? plan_->ofEntry(r, 6 * body + c) : r * cols_ + 6 * body + c;
    if (pos < 0)
      throw mbkin::Error("mbkin::opencl: the generated Jacobian entry (" + std::to_string(r) + ", " +
                             std::to_string(6 * body + c) + ") is outside the system's pattern");
    written_[static_cast<std::size_t>(pos)] = 1;
    o_ << "  v[" << pos << "] = " << expr << ";\n";
  }

  /// \brief Zeroes every packed position that no constraint wrote (fill, and pattern entries that are
  ///        structurally zero in this constraint type's formulas).
  void zeroTheRest() {
    if (mode_ != EmitMode::PhiJacobian) return;
    for (int p = 0; p < values_; ++p)
      if (!written_[static_cast<std::size_t>(p)]) o_ << "  v[" << p << "] = 0.0;\n";
  }

  // ---- Haug's primitives (constraint_base.hpp: sphericalRows, dot1Row, dot2Row) ----

  void spherical(int r0, const CLPoint& pi, const CLPoint& pj) {
    if (mode_ == EmitMode::Nu) {
      for (int k = 0; k < 3; ++k) row(r0 + k, "0.0");
      return;
    }
    if (mode_ == EmitMode::Gamma) {
      const std::string g = let(pi.b + " - " + pj.b);
      for (int k = 0; k < 3; ++k) row(r0 + k, g + comp(k));
      return;
    }
    const std::string d = let(pj.P + " - " + pi.P);
    for (int k = 0; k < 3; ++k) {
      row(r0 + k, d + comp(k));
      jac(r0 + k, pi.body, k, "-1.0");
      jac(r0 + k, pj.body, k, "1.0");
      for (int c = 0; c < 3; ++c) {
        jac(r0 + k, pi.body, 3 + c, "-" + pi.j[c] + comp(k));
        jac(r0 + k, pj.body, 3 + c, pj.j[c] + comp(k));
      }
    }
  }

  void dot1(int r, const CLVector& ai, const CLVector& aj) {
    if (mode_ == EmitMode::Nu) return row(r, "0.0");
    if (mode_ == EmitMode::Gamma)
      return row(r, dot1Gamma(ai, aj));
    row(r, "dot(" + ai.a + ", " + aj.a + ")");
    for (int c = 0; c < 3; ++c) {
      jac(r, ai.body, 3 + c, "dot(" + aj.a + ", " + ai.j[c] + ")");
      jac(r, aj.body, 3 + c, "dot(" + ai.a + ", " + aj.j[c] + ")");
    }
  }
  static std::string dot1Gamma(const CLVector& ai, const CLVector& aj) {
    return "-(dot(" + ai.b + ", " + aj.a + ") + 2.0 * dot(" + ai.ad + ", " + aj.ad + ") + dot(" + ai.a + ", " + aj.b +
           "))";
  }

  void dot2(int r, const CLVector& ai, const CLPoint& pi, const CLPoint& pj) {
    if (mode_ == EmitMode::Nu) return row(r, "0.0");
    const std::string d = let(pj.P + " - " + pi.P);
    if (mode_ == EmitMode::Gamma) {
      const std::string dd = let(pj.Pd + " - " + pi.Pd);
      return row(r, "-(dot(" + ai.b + ", " + d + ") + 2.0 * dot(" + ai.ad + ", " + dd + ") + dot(" + ai.a + ", " + pj.b +
                        " - " + pi.b + "))");
    }
    row(r, "dot(" + ai.a + ", " + d + ")");
    for (int k = 0; k < 3; ++k) {
      jac(r, pi.body, k, "-" + ai.a + comp(k));
      jac(r, pj.body, k, ai.a + comp(k));
    }
    for (int c = 0; c < 3; ++c) {
      jac(r, pi.body, 3 + c, "dot(" + d + ", " + ai.j[c] + ") - dot(" + ai.a + ", " + pi.j[c] + ")");
      jac(r, pj.body, 3 + c, "dot(" + ai.a + ", " + pj.j[c] + ")");
    }
  }

  /// \brief Distance d.d - l^2 with l, l', l'' given as expressions.
  void distance(int r, const CLPoint& pi, const CLPoint& pj, const std::string& f, const std::string& df,
                const std::string& ddf) {
    if (mode_ == EmitMode::Nu) return row(r, "2.0 * " + f + " * " + df);
    const std::string d = let(pj.P + " - " + pi.P);
    if (mode_ == EmitMode::Gamma) {
      const std::string dd = let(pj.Pd + " - " + pi.Pd);
      return row(r, "-2.0 * dot(" + dd + ", " + dd + ") - 2.0 * dot(" + d + ", " + pj.b + " - " + pi.b + ") + 2.0 * (" +
                        df + " * " + df + " + " + f + " * " + ddf + ")");
    }
    row(r, "dot(" + d + ", " + d + ") - " + f + " * " + f);
    for (int k = 0; k < 3; ++k) {
      jac(r, pi.body, k, "-2.0 * " + d + comp(k));
      jac(r, pj.body, k, "2.0 * " + d + comp(k));
    }
    for (int c = 0; c < 3; ++c) {
      jac(r, pi.body, 3 + c, "-2.0 * dot(" + d + ", " + pi.j[c] + ")");
      jac(r, pj.body, 3 + c, "2.0 * dot(" + d + ", " + pj.j[c] + ")");
    }
  }

  /// \brief A linear row \f$\sum_k c_k q_k - v\f$: each term a coefficient expression and the
  ///        (body, column) of its coordinate (body -1, Ground: no coordinate, the term is dropped).
  void linear(int r, const std::string& v, const std::string& vd, const std::string& vdd,
              const std::vector<std::pair<std::string, std::array<int, 2>>>& terms) {
    if (mode_ == EmitMode::Nu) return row(r, vd);
    if (mode_ == EmitMode::Gamma) return row(r, vdd);
    std::string sum;
    for (const auto& [c, q] : terms) {
      if (q[0] < 0) continue;
      sum += (sum.empty() ? "" : " + ") + c + " * q[" + std::to_string(6 * q[0] + q[1]) + "]";
    }
    row(r, (sum.empty() ? std::string("0.0") : sum) + " - " + v);
    std::map<std::array<int, 2>, std::string> entries;  // a coordinate named twice: its coefficients add
    for (const auto& [c, q] : terms)
      if (q[0] >= 0) entries[q] += (entries[q].empty() ? "" : " + ") + c;
    for (const auto& [q, c] : entries) jac(r, q[0], q[1], c);
  }

  /// \brief The rotation driver cos(theta) g_i.f_j - sin(theta) f_i.f_j (drivers.hpp).
  void rotation(int r, const CLVector& f, const CLVector& g, const CLVector& fj, const std::string& th,
                const std::string& thd, const std::string& thdd) {
    const std::string c = let("cos(" + th + ")", "double"), s = let("sin(" + th + ")", "double");
    const std::string D0 = let("dot(" + g.a + ", " + fj.a + ")", "double");
    const std::string D1 = let("dot(" + f.a + ", " + fj.a + ")", "double");
    const std::string cd = "(-" + s + " * " + thd + ")", sd = "(" + c + " * " + thd + ")";
    if (mode_ == EmitMode::Nu) return row(r, "-(" + cd + " * " + D0 + " - " + sd + " * " + D1 + ")");
    if (mode_ == EmitMode::Gamma) {
      const std::string cdd = "(-" + c + " * " + thd + " * " + thd + " - " + s + " * " + thdd + ")";
      const std::string sdd = "(-" + s + " * " + thd + " * " + thd + " + " + c + " * " + thdd + ")";
      const std::string d0dot = "(dot(" + g.ad + ", " + fj.a + ") + dot(" + g.a + ", " + fj.ad + "))";
      const std::string d1dot = "(dot(" + f.ad + ", " + fj.a + ") + dot(" + f.a + ", " + fj.ad + "))";
      return row(r, c + " * " + dot1Gamma(g, fj) + " - " + s + " * " + dot1Gamma(f, fj) + " - 2.0 * " + cd + " * " +
                        d0dot + " + 2.0 * " + sd + " * " + d1dot + " - " + cdd + " * " + D0 + " + " + sdd + " * " + D1);
    }
    row(r, c + " * " + D0 + " - " + s + " * " + D1);
    for (int k = 0; k < 3; ++k) {
      jac(r, f.body, 3 + k, c + " * dot(" + fj.a + ", " + g.j[k] + ") - " + s + " * dot(" + fj.a + ", " + f.j[k] + ")");
      jac(r, fj.body, 3 + k, c + " * dot(" + g.a + ", " + fj.j[k] + ") - " + s + " * dot(" + f.a + ", " + fj.j[k] + ")");
    }
  }

 private:
  std::ostringstream& o_;
  EmitMode mode_;
  const EliminationPlan* plan_ = nullptr;  // null: the dense layout
  int values_ = 0, cols_ = 0;
  std::vector<char> written_;
  int next_ = 0;
  const std::vector<int>* geo_ = nullptr;
  int visited_ = 0, cursor_ = -1;
};

/// \brief Walks a constraint's description and records its model numbers (the body-fixed
///        coordinates of its points and vectors, fixed lengths, ratios), each by its place in the
///        shape: the layout of the per-pose geometry of geometry variants is these numbers, constraint
///        by constraint, in the order of their place in the shape, so that it does not depend on the
///        order in which C++ evaluates a call's arguments.
///
/// \tparam S the shape (a compile-time constraint's Shape, or a RuntimeSystem entry's shape)
template <class S>
class NumberWalk {
 public:
  static constexpr BodyISide i{};
  static constexpr BodyJSide j{};
  explicit NumberWalk(const S& s) : s_(s) {}

  template <class Side>
  int point(Side, Vec3 S::*m) { return add(&(s_.*m)[0], 3); }
  template <class Side>
  int vector(Side, Vec3 S::*m) { return add(&(s_.*m)[0], 3); }
  template <class Side>
  int vector(Side, Mat3 S::*m, int c) { return add(&(s_.*m)(0, c), 3); }
  template <class Side>
  int coordinate(Side, int S::*) { return 0; }
  template <class Side, int K>
  int coordinate(Side, CoordinateAt<K>) { return 0; }
  int number(double S::*m) { return add(&(s_.*m), 1); }
  int number(Vec3 S::*m, int c) { return add(&(s_.*m)[c], 1); }
  static int number(double) { return 0; }
  int driven() { return 0; }
  int fixed(double S::*m) { return add(&(s_.*m), 1); }
  int bounded(double S::*m, double S::*, double S::*) { return fixed(m); }
  template <class... A>
  void spherical(A&&...) {}
  template <class... A>
  void dot1(A&&...) {}
  template <class... A>
  void dot2(A&&...) {}
  template <class... A>
  void distance(A&&...) {}
  template <class... A>
  void rotation(A&&...) {}
  template <class... A>
  void linear(A&&...) {}

  /// \brief The numbers' byte offsets within the shape, ascending and each once.
  std::vector<std::ptrdiff_t> offsets() const {
    std::vector<std::ptrdiff_t> o;
    for (const auto& n : numbers_) o.push_back(n.first);
    std::sort(o.begin(), o.end());
    o.erase(std::unique(o.begin(), o.end()), o.end());
    return o;
  }
  /// \brief The numbers in the order of offsets().
  std::vector<double> values() const {
    std::vector<std::pair<std::ptrdiff_t, double>> n = numbers_;
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end(), [](const auto& a, const auto& b) { return a.first == b.first; }), n.end());
    std::vector<double> v;
    for (const auto& e : n) v.push_back(e.second);
    return v;
  }
  /// \brief The byte offset of \p p within the shape.
  std::ptrdiff_t offsetOf(const double* p) const {
    return reinterpret_cast<const char*>(p) - reinterpret_cast<const char*>(&s_);
  }

 private:
  int add(const double* p, int n) {
    for (int k = 0; k < n; ++k) numbers_.push_back({offsetOf(p + k), p[k]});
    return 0;
  }
  const S& s_;
  std::vector<std::pair<std::ptrdiff_t, double>> numbers_;
};

template <class B>
constexpr int bodyIndex() {
  return kIsGround<B> ? -1 : B::kId;
}


// ---- every constraint's OpenCL C form, from its description (constraints/description.hpp) ----

/// \brief Walks a constraint's description for the emitter (or the geometry collector): the terms
///        become OpenCL C expressions of the constraint's bodies, the primitives their rows.
///
/// The numbers of the shape are visited in the description's order, by the emitter and the
/// collector alike, which is what lets geometry variants replace them by slots of geo[].
///
/// \tparam S the shape; its bodies i and j are numbers (-1: Ground), from the constraint's body
///         types for a compile-time constraint (bodyIndex), from the entry for a RuntimeSystem's
template <class E, class S>
class EmitContext {
  using Point = decltype(std::declval<E&>().point(0, Vec3()));
  using Vector = decltype(std::declval<E&>().vector(0, Vec3()));

 public:
  static constexpr BodyISide i{};
  static constexpr BodyJSide j{};
  /// An expression of a body's coordinate q[6 b + k] (empty for Ground, whose coordinates are fixed).
  template <int Side>
  struct Coordinate {
    int body, column;
  };
  /// A time value as three expressions.
  struct Value {
    std::string f, df, ddf;
  };

  /// \p offsets: the shape's model numbers (NumberWalk::offsets()), the first of which has index
  /// \p base in the geometry layout; \p bodyI, \p bodyJ: the numbers of bodies i and j (-1: Ground).
  EmitContext(E& e, const S& s, int bodyI, int bodyJ, int r0, int driver, const std::vector<std::ptrdiff_t>& offsets,
              int base)
      : e_(e), s_(s), walk_(s), offsets_(offsets), kI(bodyI), kJ(bodyJ), base_(base), row_(r0), driver_(driver) {}

  Point point(BodyISide, Vec3 S::*m) { return at(&(s_.*m)[0]), e_.point(kI, s_.*m); }
  Point point(BodyJSide, Vec3 S::*m) { return at(&(s_.*m)[0]), e_.point(kJ, s_.*m); }
  Vector vector(BodyISide, Vec3 S::*m) { return at(&(s_.*m)[0]), e_.vector(kI, s_.*m); }
  Vector vector(BodyJSide, Vec3 S::*m) { return at(&(s_.*m)[0]), e_.vector(kJ, s_.*m); }
  Vector vector(BodyISide, Mat3 S::*m, int c) { return at(&(s_.*m)(0, c)), e_.vector(kI, (s_.*m).col(c)); }
  Vector vector(BodyJSide, Mat3 S::*m, int c) { return at(&(s_.*m)(0, c)), e_.vector(kJ, (s_.*m).col(c)); }
  Coordinate<0> coordinate(BodyISide, int S::*k) const { return {kI, s_.*k}; }
  Coordinate<1> coordinate(BodyJSide, int S::*k) const { return {kJ, s_.*k}; }
  template <int K>
  Coordinate<0> coordinate(BodyISide, CoordinateAt<K>) const { return {kI, K}; }
  template <int K>
  Coordinate<1> coordinate(BodyJSide, CoordinateAt<K>) const { return {kJ, K}; }
  std::string number(double S::*m) { return at(&(s_.*m)), e_.number(s_.*m); }
  std::string number(Vec3 S::*m, int c) { return at(&(s_.*m)[c]), e_.number((s_.*m)[c]); }
  static std::string number(double v) { return BatchEmitter::lit(v); }
  Value driven() {
    const auto v = e_.driverSlot(driver_);
    return {toString(v[0]), toString(v[1]), toString(v[2])};
  }
  Value fixed(double S::*m) { return {number(m), "0.0", "0.0"}; }
  // the range is the host's to check (its nominal and re-solved poses); the device reads the value
  Value bounded(double S::*m, double S::*, double S::*) { return fixed(m); }

  void spherical(const Point& pi, const Point& pj) { e_.spherical(next(3), pi, pj); }
  void dot1(const Vector& ai, const Vector& aj) { e_.dot1(next(1), ai, aj); }
  void dot2(const Vector& ai, const Point& pi, const Point& pj) { e_.dot2(next(1), ai, pi, pj); }
  void distance(const Point& pi, const Point& pj, const Value& l) { e_.distance(next(1), pi, pj, l.f, l.df, l.ddf); }
  void rotation(const Vector& f, const Vector& g, const Vector& fj, const Value& th) {
    e_.rotation(next(1), f, g, fj, th.f, th.df, th.ddf);
  }
  template <class... T>
  void linear(const Value& v, const T&... terms) {
    std::vector<std::pair<std::string, std::array<int, 2>>> list;
    collect(list, terms...);
    e_.linear(next(1), v.f, v.df, v.ddf, list);
  }

 private:
  static std::string toString(const std::string& s) { return s; }
  // the emitter's next numbers are those of the shape's number at p
  void at(const double* p) {
    const std::ptrdiff_t o = walk_.offsetOf(p);
    const auto it = std::lower_bound(offsets_.begin(), offsets_.end(), o);
    if (it == offsets_.end() || *it != o)
      throw mbkin::Error("mbkin::opencl: a model number the geometry walk did not see");
    e_.at(base_ + static_cast<int>(it - offsets_.begin()));
  }
  int next(int rows) {
    const int r = row_;
    row_ += rows;
    return r;
  }
  static void collect(std::vector<std::pair<std::string, std::array<int, 2>>>&) {}
  template <class Coef, int Side, class... T>
  static void collect(std::vector<std::pair<std::string, std::array<int, 2>>>& list, const Coef& c,
                      const Coordinate<Side>& q, const T&... rest) {
    list.push_back({toString(c), {q.body, q.column}});
    collect(list, rest...);
  }

  E& e_;
  const S& s_;
  NumberWalk<S> walk_;
  const std::vector<std::ptrdiff_t>& offsets_;
  const int kI, kJ;  // the bodies' numbers (-1: Ground)
  int base_, row_, driver_;
};

/// \brief The OpenCL C form of constraint \p c at row \p r0 (driver slot \p driver), or its model
///        numbers for the collector: derived from the constraint's description.
template <class C>
constexpr void requireDescription() {
  static_assert(kIsDescribed<C>,
                "mbkin::opencl: this constraint type has no description (a Shape with describe()), so the device "
                "batch cannot derive its OpenCL C form: write it as a shape of Haug's primitives (docs/extending.md), "
                "or solve the system with the CPU BatchSolver");
}
/// \brief Emits shape \p s between bodies \p bodyI and \p bodyJ (-1: Ground) at row \p r0 (driver
///        slot \p driver); its model numbers are those from index \p base of the geometry layout.
///        Returns how many it has.
template <class S>
int emitShape(BatchEmitter& e, const S& s, int bodyI, int bodyJ, int r0, int driver, int base) {
  NumberWalk<S> walk(s);
  S::describe(walk);
  const std::vector<std::ptrdiff_t> offsets = walk.offsets();
  EmitContext<BatchEmitter, S> x(e, s, bodyI, bodyJ, r0, driver, offsets, base);
  S::describe(x);
  return static_cast<int>(offsets.size());
}
/// \brief Appends the model numbers of shape \p s to \p out, in the order of their place in it.
template <class S>
void shapeNumbers(const S& s, std::vector<double>& out) {
  NumberWalk<S> walk(s);
  S::describe(walk);
  for (double v : walk.values()) out.push_back(v);
}
/// \brief Emits constraint \p c at row \p r0 (driver slot \p driver); its model numbers are those
///        from index \p base of the geometry layout. Returns how many it has.
template <class C>
int emitConstraint(BatchEmitter& e, const C& c, int r0, int driver, int base) {
  requireDescription<C>();
  if constexpr (kIsDescribed<C>) {
    return emitShape<typename C::Shape>(e, c, bodyIndex<typename C::BodyI>(), bodyIndex<typename C::BodyJ>(), r0,
                                        driver, base);
  } else {
    return 0;
  }
}

/// \brief The value, rate and second rate of driver shape \p s at \p t for the pose's input values
///        \p inputs (null: none) into \p out (its drive(), which also checks a cylinder's stroke); false
///        when the host solver would reject them (an exception, a length outside the stroke, a
///        non-finite value).
template <class S>
bool shapeDriverValue(const S& s, double t, const mbkin::detail::InputFrame* inputs, double* out) {
  try {
    const TimeValue v = mbkin::detail::driveAt(s, t, inputs);
    out[0] = v.f;
    out[1] = v.df;
    out[2] = v.ddf;
    return std::isfinite(v.f) && std::isfinite(v.df) && std::isfinite(v.ddf);
  } catch (...) {
    return false;
  }
}

}  // namespace detail

/// \brief A list of shape types (see DeviceShapes).
template <class... S>
struct ShapeList {
  static constexpr std::size_t kSize = sizeof...(S);  ///< how many
};

namespace detail {
template <class... L>
struct ConcatShapes;
template <class... A>
struct ConcatShapes<ShapeList<A...>> {
  using type = ShapeList<A...>;
};
template <class... A, class... B, class... R>
struct ConcatShapes<ShapeList<A...>, ShapeList<B...>, R...> : ConcatShapes<ShapeList<A..., B...>, R...> {};
/// The shapes of the drivers with time function \p F (and, for F = Constant, the fixed distance).
template <class F>
using DriverShapesWith = ShapeList<shapes::RotationDriver<F>, shapes::CoordinateDriver<F>, shapes::Distance<F>>;
}  // namespace detail

/// \brief The shapes whose constraints of a RuntimeSystem the device batch knows: every shape of
///        mbkin::shapes, the drivers' with every built-in time function (AnyTimeFunction, which a
///        model file's laws are, Constant, Linear, Polynomial, SmoothStep, Harmonic, CubicSpline and
///        Input: what toRuntimeSystem() of a compile-time system keeps). Each constraint is matched
///        to its shape type once (RuntimeSystem::shape<S>), and that type's description gives its
///        OpenCL C as for a compile-time constraint; a shape of one's own is added here
///        (docs/extending.md).
using DeviceShapes = typename detail::ConcatShapes<
    ShapeList<shapes::Revolute, shapes::Universal, shapes::Cylindrical, shapes::Translational, shapes::Fixed,
              shapes::Planar, shapes::Gear, shapes::RackPinion, shapes::Spherical, shapes::Dot1, shapes::Dot2>,
    detail::DriverShapesWith<AnyTimeFunction>, detail::DriverShapesWith<Constant>, detail::DriverShapesWith<Linear>,
    detail::DriverShapesWith<Polynomial>, detail::DriverShapesWith<SmoothStep>, detail::DriverShapesWith<Harmonic>,
    detail::DriverShapesWith<CubicSpline>, detail::DriverShapesWith<Input>>::type;

/// \brief True when shape type \p S is in the list \p List (DeviceShapes): a RuntimeSystem's
///        constraint of that shape has a device form.
template <class S, class List = DeviceShapes>
struct IsDeviceShape;
template <class S, class... L>
struct IsDeviceShape<S, ShapeList<L...>> : std::bool_constant<(std::is_same_v<S, L> || ...)> {};
/// \brief See IsDeviceShape.
template <class S>
inline constexpr bool kIsDeviceShape = IsDeviceShape<S>::value;

namespace detail {

/// \brief True for the run-time system type.
template <class Sys>
inline constexpr bool kIsRuntimeSystem = std::is_same_v<Sys, RuntimeSystem>;

/// \brief What the device batch does with one constraint of a RuntimeSystem, through the shape type
///        it was matched to (RuntimeDeviceFormOf): its OpenCL C, its model numbers, its driver value.
struct RuntimeDeviceForm {
  /// emitShape() of constraint k (bodies and all) at row r0, driver slot driver, numbers from base
  int (*emit)(BatchEmitter& e, const RuntimeSystem& sys, int k, int r0, int driver, int base);
  /// shapeNumbers() of constraint k
  void (*numbers)(const RuntimeSystem& sys, int k, std::vector<double>& out);
  /// shapeDriverValue() of constraint k (false for a joint, or a constraint of another shape)
  bool (*drive)(const RuntimeSystem& sys, int k, double t, const mbkin::detail::InputFrame* inputs, double* out);
};

/// \brief The RuntimeDeviceForm of shape type \p S.
template <class S>
struct RuntimeDeviceFormOf {
  static const S& shapeOf(const RuntimeSystem& sys, int k) {
    const S* s = sys.shape<S>(k);
    if (!s)
      throw mbkin::Error("mbkin::opencl: " + sys.label(k) + " is not of the shape its device form was chosen for");
    return *s;
  }
  static int emit(BatchEmitter& e, const RuntimeSystem& sys, int k, int r0, int driver, int base) {
    const std::pair<int, int> b = sys.bodiesOf(k);
    return emitShape(e, shapeOf(sys, k), b.first, b.second, r0, driver, base);
  }
  static void numbers(const RuntimeSystem& sys, int k, std::vector<double>& out) { shapeNumbers(shapeOf(sys, k), out); }
  static bool drive(const RuntimeSystem& sys, int k, double t, const mbkin::detail::InputFrame* inputs, double* out) {
    if constexpr (mbkin::detail::ShapeIsDriver<S>::value) {
      const S* s = sys.shape<S>(k);
      return s && shapeDriverValue(*s, t, inputs, out);
    } else {
      (void)sys, (void)k, (void)t, (void)inputs, (void)out;
      return false;
    }
  }
  static constexpr RuntimeDeviceForm kForm{&emit, &numbers, &drive};
};

/// \brief The device form of constraint \p k of \p sys: that of the first shape type of the list
///        that it is of, or null.
template <class... S>
const RuntimeDeviceForm* runtimeDeviceForm(const RuntimeSystem& sys, int k, ShapeList<S...>) {
  const RuntimeDeviceForm* f = nullptr;
  ((f = f ? f : (sys.shape<S>(k) ? &RuntimeDeviceFormOf<S>::kForm : nullptr)), ...);
  return f;
}

/// \brief The device forms of every constraint of \p sys, in row order.
/// \throws ModelError (its words begin with \p who) naming the first constraint whose shape is not in \p List
template <class List = DeviceShapes>
std::vector<const RuntimeDeviceForm*> runtimeDeviceForms(const RuntimeSystem& sys,
                                                         const std::string& who = "mbkin::opencl") {
  std::vector<const RuntimeDeviceForm*> forms;
  for (int k = 0; k < sys.constraintCount(); ++k) {
    const RuntimeDeviceForm* f = runtimeDeviceForm(sys, k, List{});
    if (!f)
      throw ModelError(who + ": constraint " + std::to_string(k) + ", " + sys.label(k) +
                       ", has no device form: the device batch knows the shapes of mbkin::opencl::DeviceShapes "
                       "(mbkin's shapes, its drivers with mbkin's time functions), not a shape of one's own or a "
                       "constraint object with an evaluate() of its own (for a driver whose law is of another "
                       "type, wrap the law in AnyTimeFunction). Solve this system with the CPU BatchSolver "
                       "(mbkin::BatchSolver<RuntimeSystem>), or add the shape type to mbkin::opencl::DeviceShapes "
                       "(mbkin/opencl/batch_source.hpp; docs/extending.md)");
    forms.push_back(f);
  }
  return forms;
}

/// \brief Appends the model numbers of every constraint of \p sys to \p out through its device forms \p forms.
inline void runtimeGeometry(const RuntimeSystem& sys, const std::vector<const RuntimeDeviceForm*>& forms,
                            std::vector<double>& out) {
  for (int k = 0; k < sys.constraintCount(); ++k) forms[static_cast<std::size_t>(k)]->numbers(sys, k, out);
}

/// \brief The structural pattern of \f$\Phi_q\f$: System::kJacobianEntries, or a RuntimeSystem's table().
template <class Sys>
mbkin::detail::PatternSpan jacobianPattern(const Sys& sys) {
  if constexpr (kIsRuntimeSystem<Sys>) {
    return sys.table().pattern;
  } else {
    (void)sys;
    return mbkin::detail::PatternSpan{Sys::kJacobianEntries.data(), Sys::kJacobianEntries.size()};
  }
}

/// \brief Emits the state of body \p b, whose Euler sequence is \p a: A and G (and its velocities
///        for gamma) from q (and qd).
inline void emitBody(std::ostringstream& o, EmitMode mode, int b, const EulerAxes& a) {
  o << "  mbkin_euler(" << a.first << ", " << a.second << ", " << a.third << ", q[" << 6 * b + 3 << "], q["
    << 6 * b + 4 << "], q[" << 6 * b + 5 << "], A + " << 3 * b << ", G + " << 3 * b << ");\n";
  o << "  r[" << b << "] = (double3)(q[" << 6 * b << "], q[" << 6 * b + 1 << "], q[" << 6 * b + 2 << "]);\n";
  if (mode == EmitMode::Gamma) {
    o << "  { const double3 pd = (double3)(qd[" << 6 * b + 3 << "], qd[" << 6 * b + 4 << "], qd[" << 6 * b + 5
      << "]);\n    w[" << b << "] = G[" << 3 * b << "] * pd.x + G[" << 3 * b + 1 << "] * pd.y + G[" << 3 * b + 2
      << "] * pd.z;\n    bias[" << b << "] = mbkin_rate_bias(G + " << 3 * b << ", pd);\n    rd[" << b
      << "] = (double3)(qd[" << 6 * b << "], qd[" << 6 * b + 1 << "], qd[" << 6 * b + 2 << "]); }\n";
  }
}

/// \brief Emits the body states every evaluation starts from: A and G of each body (and its
///        velocities for gamma) from q (and qd), each body by its Euler sequence (SystemFacts).
template <class Sys>
void emitBodies(const Sys& sys, std::ostringstream& o, EmitMode mode) {
  using Facts = mbkin::detail::SystemFacts<Sys>;
  const int nb = Facts::bodies(sys);
  o << "  double3 A[" << 3 * nb << "], G[" << 3 * nb << "], r[" << nb << "];\n";
  if (mode == EmitMode::Gamma) o << "  double3 w[" << nb << "], bias[" << nb << "], rd[" << nb << "];\n";
  for (int b = 0; b < nb; ++b) emitBody(o, mode, b, Facts::sequence(sys, b));
}

template <class Sys, std::size_t... Ks>
void collectConstraints(const Sys& sys, std::vector<double>& out, std::index_sequence<Ks...>) {
  const auto one = [&](const auto& c) {
    using C = std::decay_t<decltype(c)>;
    requireDescription<C>();
    if constexpr (kIsDescribed<C>) shapeNumbers<typename C::Shape>(c, out);
  };
  (one(sys.template constraint<Ks>()), ...);
}

template <class Sys, std::size_t... Ks>
void emitConstraints(const Sys& sys, BatchEmitter& e, std::index_sequence<Ks...>) {
  int driver = 0, base = 0;
  const auto one = [&](const auto& c, int offset) {
    using C = std::decay_t<decltype(c)>;
    e.out() << "  // " << c.label() << "\n  {\n";
    base += emitConstraint(e, c, offset, C::kIsDriver ? driver : -1, base);
    e.out() << "  }\n";
    if (C::kIsDriver) driver += C::kEquations;
  };
  (one(sys.template constraint<Ks>(), Sys::kRowOffsets[Ks]), ...);
}

/// \brief emitConstraints() of a RuntimeSystem: constraint by constraint through its device form.
inline void emitRuntimeConstraints(const RuntimeSystem& sys, const std::vector<const RuntimeDeviceForm*>& forms,
                                   BatchEmitter& e) {
  int driver = 0, base = 0;
  for (int k = 0; k < sys.constraintCount(); ++k) {
    const bool isDriver = sys.isDriver(k);
    e.out() << "  // " << sys.label(k) << "\n  {\n";
    base += forms[static_cast<std::size_t>(k)]->emit(e, sys, k, sys.rowOffset(k), isDriver ? driver : -1, base);
    e.out() << "  }\n";
    if (isDriver) driver += sys.rowOffset(k + 1) - sys.rowOffset(k);
  }
}

template <class Sys>
void emitEvaluation(const Sys& sys, const EliminationPlan* plan, EmitMode mode, std::ostringstream& o,
                    const std::vector<int>* geoSlots) {
  using Facts = mbkin::detail::SystemFacts<Sys>;
  switch (mode) {
    case EmitMode::PhiJacobian:
      o << "void mbkin_eval_pj(const double* q, const double* drv, const double* geo, double* out, double* v) {\n";
      break;
    case EmitMode::Nu:
      o << "void mbkin_eval_nu(const double* q, const double* drv, const double* geo, double* out) {\n";
      break;
    case EmitMode::Gamma:
      o << "void mbkin_eval_gamma(const double* q, const double* qd, const double* drv, const double* geo, "
           "double* out) {\n";
      break;
  }
  emitBodies(sys, o, mode);
  BatchEmitter e = plan ? BatchEmitter(o, mode, *plan, geoSlots)
                        : BatchEmitter(o, mode, Facts::equations(sys), Facts::coordinates(sys));
  if constexpr (kIsRuntimeSystem<Sys>)
    emitRuntimeConstraints(sys, runtimeDeviceForms(sys), e);
  else
    emitConstraints(sys, e, std::make_index_sequence<Sys::kConstraintCount>{});
  if (geoSlots && e.visited() != static_cast<int>(geoSlots->size()))
    throw mbkin::Error("mbkin::opencl: the geometry layout does not match the system's model numbers");
  e.zeroTheRest();
  o << "}\n\n";
}

/// \brief The fixed elimination as straight-line code: mbkin_lu (returns 1 on a zero pivot or a
///        multiplier above \p growthLimit), mbkin_lu_solve and mbkin_pivot_ratio.
inline void emitElimination(const EliminationPlan& p, double growthLimit, std::ostringstream& o) {
  o << "int mbkin_lu(double* v, double* invd) {\n  double growth = 0.0, inv, l;\n";
  for (int k = 0; k < p.n; ++k) {
    o << "  if (!(fabs(v[" << p.diag[k] << "]) > 0.0)) return 1;\n  inv = 1.0 / v[" << p.diag[k] << "];\n  invd[" << k
      << "] = inv;\n";
    for (int i : p.lower[k]) {
      const int li = p.at(i, k);
      o << "  l = v[" << li << "] * inv; v[" << li << "] = l; growth = fmax(growth, fabs(l));\n";
      for (int j : p.upper[k]) o << "  v[" << p.at(i, j) << "] -= l * v[" << p.at(k, j) << "];\n";
    }
  }
  o << "  return (growth <= " << BatchEmitter::lit(growthLimit) << ") ? 0 : 1;\n}\n\n";
  o << "void mbkin_lu_solve(const double* v, const double* invd, const double* b, double* x) {\n  double y["
    << p.n << "];\n";
  for (int k = 0; k < p.n; ++k) o << "  y[" << k << "] = b[" << p.prow[k] << "];\n";
  for (int k = 0; k < p.n; ++k)
    for (int i : p.lower[k]) o << "  y[" << i << "] -= v[" << p.at(i, k) << "] * y[" << k << "];\n";
  for (int k = p.n - 1; k >= 0; --k) {
    o << "  y[" << k << "] = (y[" << k << "]";
    for (int j : p.upper[k]) o << " - v[" << p.at(k, j) << "] * y[" << j << "]";
    o << ") * invd[" << k << "];\n";
  }
  for (int k = 0; k < p.n; ++k) o << "  x[" << p.pcol[k] << "] = y[" << k << "];\n";
  o << "}\n\n";
  o << "double mbkin_pivot_ratio(const double* v) {\n  double lo = fabs(v[" << p.diag[0] << "]), hi = lo;\n";
  for (int k = 1; k < p.n; ++k)
    o << "  lo = fmin(lo, fabs(v[" << p.diag[k] << "])); hi = fmax(hi, fabs(v[" << p.diag[k] << "]));\n";
  o << "  return hi > 0.0 ? lo / hi : 0.0;\n}\n\n";
}

/// \brief mbkin_save_pattern (the Jacobian's pattern entries out of the packed array, before the
///        factorization overwrites them) and mbkin_residual_ok, the check of a linear solve
///        \f$\|b - \Phi_q x\|_\infty \le\f$ tol \f$(\|b\|_\infty + \max|\Phi_q|\,\|x\|_\infty)\f$ over the pattern.
template <class Sys>
void emitResidualCheck(const Sys& sys, const EliminationPlan& p, std::ostringstream& o) {
  const mbkin::detail::PatternSpan pattern = jacobianPattern(sys);
  const JacobianEntry* entries = pattern.first;
  o << "#define MBKIN_NJ " << pattern.size() << "\n";
  o << "void mbkin_save_pattern(const double* v, double* jv) {\n";
  for (std::size_t e = 0; e < pattern.size(); ++e)
    o << "  jv[" << e << "] = v[" << p.ofEntry(entries[e].row, entries[e].col) << "];\n";
  o << "}\n\n";
  o << "int mbkin_residual_ok(const double* jv, const double* x, const double* b, double tol) {\n"
       "  double r = 0.0, bmax = 0.0, xmax = 0.0, jmax = 0.0, s;\n";
  o << "  for (int e = 0; e < MBKIN_NJ; ++e) jmax = fmax(jmax, fabs(jv[e]));\n";
  o << "  for (int i = 0; i < MBKIN_NQ; ++i) { bmax = fmax(bmax, fabs(b[i])); xmax = fmax(xmax, fabs(x[i])); }\n";
  int row = -1;
  for (std::size_t e = 0; e < pattern.size(); ++e) {
    if (entries[e].row != row) {
      if (row >= 0) o << "; r = fmax(r, fabs(s));\n";
      row = entries[e].row;
      o << "  s = b[" << row << "]";
    }
    o << " - jv[" << e << "] * x[" << entries[e].col << "]";
  }
  if (row >= 0) o << "; r = fmax(r, fabs(s));\n";
  o << "  return r <= tol * (bmax + jmax * xmax);\n}\n\n";
}

}  // namespace detail

/// \brief The model numbers of \p sys that the generated kernel reads (body-fixed coordinates of
///        every point and vector, fixed lengths, ratios), constraint by constraint and within one in
///        the order of their place in its shape (NumberWalk), into \p out.
///        Two systems of one type have the same count; where they differ, geometry variants differ.
/// \throws ModelError for a RuntimeSystem with a constraint of a shape not in DeviceShapes
template <class Sys>
void batchGeometry(const Sys& sys, std::vector<double>& out) {
  out.clear();
  if constexpr (detail::kIsRuntimeSystem<Sys>)
    detail::runtimeGeometry(sys, detail::runtimeDeviceForms(sys), out);
  else
    detail::collectConstraints(sys, out, std::make_index_sequence<Sys::kConstraintCount>{});
}

/// \brief The generated, system-specific part of the batch kernel for \p sys with the elimination
///        \p plan: the size macros, the three evaluation functions, the elimination (flagging
///        multipliers above \p growthLimit) and the residual check of the linear solves. With
///        \p geoSlots (one entry per model number of batchGeometry(), its index in the kernel's
///        per-pose geometry array or -1), those numbers are read from that array, the others stay
///        literals; MBKIN_NG is the array's length. A RuntimeSystem (Sys = RuntimeSystem) gets the
///        same text as the System it was made from (toRuntimeSystem()).
/// \throws ModelError for a RuntimeSystem with a constraint of a shape not in DeviceShapes
template <class Sys>
std::string batchSystemSource(const Sys& sys, const EliminationPlan& plan, double growthLimit,
                              const std::vector<int>* geoSlots = nullptr) {
  using Facts = mbkin::detail::SystemFacts<Sys>;
  int slots = 0;
  if (geoSlots)
    for (int s : *geoSlots) slots = std::max(slots, s + 1);
  std::ostringstream o;
  o << "// generated by mbkin/opencl/batch_source.hpp: " << Facts::bodies(sys) << " bodies, "
    << Facts::constraintCount(sys) << " constraints, " << detail::jacobianPattern(sys).size() << " Jacobian entries, "
    << plan.values << " LU entries, " << plan.updates() << " multiply-adds a factorization\n";
  o << "#define MBKIN_NQ " << Facts::coordinates(sys) << "\n#define MBKIN_NV " << plan.values
    << "\n#define MBKIN_ND " << 3 * Facts::driverEquations(sys) << "\n#define MBKIN_NG " << slots << "\n\n";
  detail::emitEvaluation(sys, &plan, detail::EmitMode::PhiJacobian, o, geoSlots);
  detail::emitEvaluation(sys, &plan, detail::EmitMode::Nu, o, geoSlots);
  detail::emitEvaluation(sys, &plan, detail::EmitMode::Gamma, o, geoSlots);
  detail::emitElimination(plan, growthLimit, o);
  detail::emitResidualCheck(sys, plan, o);
  return o.str();
}

/// \brief Why the device batch cannot compute output \p o ("" when it can): it computes every kind of
///        mbkin::Outputs (points, distances, angles, slides); a kind added there without a device
///        form here is refused by name.
inline std::string deviceOutputRefusal(const OutputQuantity& o) {
  switch (o.type) {
    case OutputQuantity::Type::Point:
    case OutputQuantity::Type::Distance:
    case OutputQuantity::Type::Angle:
    case OutputQuantity::Type::Slide:
      return "";
  }
  return "output '" + o.name + "' is of a kind the device batch does not compute; return q, qd and qdd and "
         "evaluate it on the host with mbkin::Outputs::evaluate";
}

/// \brief The chosen-outputs program of \p sys (without kernels/batch_common.cl before it and
///        kernels/batch_outputs.cl after it): mbkin_batch_outputs(count, q, qd, qdd, drv, status, out)
///        writes the columns \p columns (indices into outputs.columnNames()) of every pose p < count
///        whose status is 0 to out[p MBKIN_NOUT + k], NaN for the others; a pose with a NaN driver value
///        (one the host solves, batch.hpp) gets status 3 if it had 0. Each body's A, G, omega and
///        Gdot phidot come from q and qd as in the evaluation functions (emitBodies, mbkin_euler), each
///        body-fixed point and vector through the BatchEmitter as in the constraints, the accelerations
///        as in mbkin::Outputs: a point's rdd + (G phidd) x s + (Gdot phidot) x s + omega x (omega x s);
///        an angle atan2(g_i . f_j, f_i . f_j) in (-pi, pi] with its rates.
/// \throws mbkin::Error for an output the device does not compute (deviceOutputRefusal()) or a column
///         out of range
template <class Sys>
std::string batchOutputsSource(const Sys& sys, const Outputs& outputs, const std::vector<int>& columns) {
  using Facts = mbkin::detail::SystemFacts<Sys>;
  std::ostringstream o;
  o << "// generated by mbkin/opencl/batch_source.hpp: " << outputs.size() << " outputs, " << columns.size()
    << " of their " << outputs.columns() << " columns\n";
  o << "#define MBKIN_NQ " << Facts::coordinates(sys) << "\n#define MBKIN_ND " << 3 * Facts::driverEquations(sys)
    << "\n#define MBKIN_NOUT " << columns.size() << "\n\n";
  o << "kernel void mbkin_batch_outputs(const int count, global const double* qIn, global const double* qdIn,\n"
       "                                 global const double* qddIn, global const double* drvIn,\n"
       "                                 global int* status, global double* outputsOut) {\n"
       "  const int p = get_global_id(0);\n  if (p >= count) return;\n"
       "  global double* res = outputsOut + (size_t)p * MBKIN_NOUT;\n"
       "  int bad = status[p] != 0;\n"
       "  for (int i = 0; i < MBKIN_ND; ++i) bad = bad || isnan(drvIn[(size_t)p * MBKIN_ND + i]);\n"
       "  if (bad) {  // NaN driver values: a pose the host solves\n"
       "    if (status[p] == 0) status[p] = 3;\n"
       "    for (int i = 0; i < MBKIN_NOUT; ++i) res[i] = NAN;\n    return;\n  }\n"
       "  global const double* q = qIn + (size_t)p * MBKIN_NQ;\n"
       "  global const double* qd = qdIn + (size_t)p * MBKIN_NQ;\n"
       "  global const double* qdd = qddIn + (size_t)p * MBKIN_NQ;\n";
  detail::emitBodies(sys, o, detail::EmitMode::Gamma);
  o << "  double v[" << std::max(1, outputs.columns()) << "];\n";
  detail::BatchEmitter e(o, detail::EmitMode::Gamma, 0, 0);
  const std::string zero = "(double3)(0.0)";
  const auto I = [](int k) { return std::to_string(k); };
  const auto rdd = [&](int b) {
    return "(double3)(qdd[" + I(6 * b) + "], qdd[" + I(6 * b + 1) + "], qdd[" + I(6 * b + 2) + "])";
  };
  const auto gPhidd = [&](int b) {  // G phidd: alpha less its part Gdot phidot
    return "(G[" + I(3 * b) + "] * qdd[" + I(6 * b + 3) + "] + G[" + I(3 * b + 1) + "] * qdd[" + I(6 * b + 4) +
           "] + G[" + I(3 * b + 2) + "] * qdd[" + I(6 * b + 5) + "])";
  };
  struct Moving {
    std::string x, v, a;  // position, velocity, acceleration (a point), or a vector and its two rates
  };
  const auto point = [&](int b, const Vec3& s) {
    e.at(0);  // a literal: Outputs are not geometry variants' numbers
    const detail::CLPoint t = e.point(b, s);
    if (b < 0) return Moving{t.P, zero, zero};
    return Moving{t.P, t.Pd, e.let(rdd(b) + " + cross(" + gPhidd(b) + ", " + t.s + ") + " + t.b)};
  };
  const auto direction = [&](int b, const Vec3& a) {
    e.at(0);
    const detail::CLVector t = e.vector(b, a);
    if (b < 0) return Moving{t.a, zero, zero};
    return Moving{t.a, t.ad, e.let("cross(" + gPhidd(b) + ", " + t.a + ") + " + t.b)};
  };
  const int nb = Facts::bodies(sys);
  int c = 0;
  for (const OutputQuantity& q : outputs.quantities()) {
    const std::string why = deviceOutputRefusal(q);
    if (!why.empty()) throw mbkin::Error("mbkin::opencl: " + why);
    if (q.bodyI >= nb || q.bodyJ >= nb || q.bodyI < -1 || q.bodyJ < -1)
      throw mbkin::Error("mbkin::opencl: output '" + q.name + "' names body " + I(std::max(q.bodyI, q.bodyJ)) +
                         ", and the system has " + I(nb));
    const auto at = [&](int k) { return "  v[" + I(c + k) + "] = "; };
    o << "  // " << q.name << "\n  {\n";
    if (q.type == OutputQuantity::Type::Angle) {  // atan2(g_i . f_j, f_i . f_j), as Outputs::evaluate
      const Moving u = direction(q.bodyI, q.fi), g = direction(q.bodyI, q.gi), w = direction(q.bodyJ, q.fj);
      const auto dd = [&](const std::string& a, const std::string& b) { return "dot(" + a + ", " + b + ")"; };
      const std::string sn = e.let(dd(g.x, w.x), "double"), cs = e.let(dd(u.x, w.x), "double");
      const std::string sd = e.let(dd(g.v, w.x) + " + " + dd(g.x, w.v), "double");
      const std::string cd = e.let(dd(u.v, w.x) + " + " + dd(u.x, w.v), "double");
      const std::string sdd = e.let(dd(g.a, w.x) + " + 2.0 * " + dd(g.v, w.v) + " + " + dd(g.x, w.a), "double");
      const std::string cdd = e.let(dd(u.a, w.x) + " + 2.0 * " + dd(u.v, w.v) + " + " + dd(u.x, w.a), "double");
      const std::string r2 = e.let(sn + " * " + sn + " + " + cs + " * " + cs, "double");
      const std::string n = e.let(cs + " * " + sd + " - " + sn + " * " + cd, "double");
      o << at(0) << "atan2(" << sn << ", " << cs << ");\n  if (" << r2 << " > 0.0) {\n  " << at(1) << n << " / " << r2
        << ";\n  " << at(2) << "((" << cs << " * " << sdd << " - " << sn << " * " << cdd << ") * " << r2 << " - " << n
        << " * 2.0 * (" << sn << " * " << sd << " + " << cs << " * " << cd << ")) / (" << r2 << " * " << r2
        << ");\n  } else {\n  " << at(1) << "NAN;\n  " << at(2) << "NAN;\n  }\n";
    } else if (q.type == OutputQuantity::Type::Point) {
      const Moving m = point(q.bodyI, q.si);
      for (int k = 0; k < 3; ++k) {
        o << at(k) << m.x << detail::BatchEmitter::comp(k) << ";\n";
        o << at(3 + k) << m.v << detail::BatchEmitter::comp(k) << ";\n";
        o << at(6 + k) << m.a << detail::BatchEmitter::comp(k) << ";\n";
      }
    } else {
      const Moving pi = point(q.bodyI, q.si), pj = point(q.bodyJ, q.sj);
      const std::string d = e.let(pj.x + " - " + pi.x), dd = e.let(pj.v + " - " + pi.v),
                        ddd = e.let(pj.a + " - " + pi.a);
      if (q.type == OutputQuantity::Type::Distance) {
        const std::string l = e.let("sqrt(dot(" + d + ", " + d + "))", "double");
        o << at(0) << l << ";\n  if (" << l << " > 0.0) {\n  " << at(1) << "dot(" << d << ", " << dd << ") / " << l
          << ";\n  " << at(2) << "(dot(" << dd << ", " << dd << ") + dot(" << d << ", " << ddd << ") - v[" << c + 1
          << "] * v[" << c + 1 << "]) / " << l << ";\n  } else {\n  " << at(1) << "NAN;\n  " << at(2) << "NAN;\n  }\n";
      } else {  // a slide: h_i . (P_j - P_i) and its rates
        const Moving h = direction(q.bodyI, q.hi);
        o << at(0) << "dot(" << h.x << ", " << d << ");\n";
        o << at(1) << "dot(" << h.v << ", " << d << ") + dot(" << h.x << ", " << dd << ");\n";
        o << at(2) << "dot(" << h.a << ", " << d << ") + 2.0 * dot(" << h.v << ", " << dd << ") + dot(" << h.x
          << ", " << ddd << ");\n";
      }
    }
    o << "  }\n";
    c += Outputs::columnsOf(q);
  }
  for (std::size_t k = 0; k < columns.size(); ++k) {
    if (columns[k] < 0 || columns[k] >= c) throw mbkin::Error("mbkin::opencl: an output column out of range");
    o << "  res[" << k << "] = v[" << columns[k] << "];\n";
  }
  o << "}\n";
  return o.str();
}

/// \brief The three evaluation functions of \p sys as OpenCL C, every model number a literal, with
///        \f$\Phi_q\f$ written densely: mbkin_eval_pj(q, drv, geo, out, v) writes \f$\Phi\f$ into out[]
///        and \f$\Phi_q\f$ row-major (kEquations x kCoordinates) into v[], mbkin_eval_nu(q, drv, geo, out)
///        and mbkin_eval_gamma(q, qd, drv, geo, out) write \f$\nu\f$ and \f$\gamma\f$. drv holds value,
///        rate and second rate of each driver equation in row order; geo is not read. The text needs
///        kernels/batch_common.cl before it. What the conformance tests compare with the C++ form.
template <class Sys>
std::string denseEvaluationSource(const Sys& sys) {
  using Facts = mbkin::detail::SystemFacts<Sys>;
  std::ostringstream o;
  o << "#define MBKIN_NQ " << Facts::coordinates(sys) << "\n#define MBKIN_NE " << Facts::equations(sys)
    << "\n#define MBKIN_ND " << 3 * Facts::driverEquations(sys) << "\n\n";
  detail::emitEvaluation(sys, nullptr, detail::EmitMode::PhiJacobian, o, nullptr);
  detail::emitEvaluation(sys, nullptr, detail::EmitMode::Nu, o, nullptr);
  detail::emitEvaluation(sys, nullptr, detail::EmitMode::Gamma, o, nullptr);
  return o.str();
}

}  // namespace mbkin::opencl
