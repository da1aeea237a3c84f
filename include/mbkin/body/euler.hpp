#pragma once
/// \file
/// \brief Euler-angle sequences: rotation matrix, angular-velocity maps and their rates.

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "../core/error.hpp"
#include "../core/math.hpp"

namespace mbkin {

/// \brief An Euler-angle sequence of rotations about body axes \p I_, then \p J_, then \p K_
///        (0 = x, 1 = y, 2 = z): \f$A = R_I(\phi_1)\, R_J(\phi_2)\, R_K(\phi_3)\f$.
///
/// The sequence is a compile-time property of a body type. Proper Euler sequences (I = K, for
/// example 3-1-3) are singular where \f$\sin\phi_2 = 0\f$; Cardan sequences (all axes different,
/// for example 1-2-3) where \f$\cos\phi_2 = 0\f$. At a singularity the three angle rates cannot
/// represent every angular velocity (G loses rank); see docs/theory.md.
///
/// \tparam I_ axis of the first rotation (0, 1 or 2)
/// \tparam J_ axis of the second rotation, different from I_
/// \tparam K_ axis of the third rotation, different from J_
template <int I_, int J_, int K_>
struct EulerSequence {
  static_assert(I_ >= 0 && I_ < 3 && J_ >= 0 && J_ < 3 && K_ >= 0 && K_ < 3,
                "mbkin: an Euler sequence names axes 0 (x), 1 (y) or 2 (z)");
  static_assert(I_ != J_ && J_ != K_,
                "mbkin: consecutive rotations of an Euler sequence must be about different axes");

  static constexpr int kFirst = I_;   ///< axis of the first rotation
  static constexpr int kSecond = J_;  ///< axis of the second rotation
  static constexpr int kThird = K_;   ///< axis of the third rotation
  /// \brief True for proper Euler sequences (first axis = last axis), false for Cardan sequences.
  static constexpr bool kProper = (I_ == K_);

  /// \brief The elementary rotation about coordinate axis \p axis by \p angle.
  static Mat3 elementary(int axis, double angle) { return elementary(axis, std::cos(angle), std::sin(angle)); }
  /// \brief The elementary rotation about coordinate axis \p axis by the angle of cosine \p c and sine \p s.
  static Mat3 elementary(int axis, double c, double s) {
    Mat3 r = diagonalMatrix(1.0);
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    r(a, a) = c;
    r(a, b) = -s;
    r(b, a) = s;
    r(b, b) = c;
    return r;
  }

  /// \brief A and G together, in one pass: each elementary rotation mixes two columns of the product
  ///        so far, and the columns of G are read off on the way (about half the work of rotation()
  ///        and globalRateMatrix() apart).
  static void rotationAndRates(const Vec3& phi, Mat3& A, Mat3& G) {
    const Vec3 c(std::cos(phi[0]), std::cos(phi[1]), std::cos(phi[2]));
    const Vec3 s(std::sin(phi[0]), std::sin(phi[1]), std::sin(phi[2]));
    rotationAndRates(c, s, A, G);
  }
  /// \brief A and G from the cosines \p c and sines \p s of the three angles.
  static void rotationAndRates(const Vec3& c, const Vec3& s, Mat3& A, Mat3& G) {
    A = elementary(I_, c[0], s[0]);
    setColumn(G, 0, unitVector(I_));
    setColumn(G, 1, column(A, J_));
    rotateColumns(A, J_, c[1], s[1]);
    setColumn(G, 2, column(A, K_));
    rotateColumns(A, K_, c[2], s[2]);
  }

  /// \brief The rotation matrix A that maps body-fixed vectors to global ones.
  static Mat3 rotation(const Vec3& phi) {
    return mul(mul(elementary(I_, phi[0]), elementary(J_, phi[1])), elementary(K_, phi[2]));
  }

  /// \brief M <- M R_axis(angle): only the two columns other than \p axis change.
  static void rotateColumns(Mat3& M, int axis, double angle) { rotateColumns(M, axis, std::cos(angle), std::sin(angle)); }
  /// \brief M <- M R_axis: the rotation by the angle of cosine \p c and sine \p s.
  static void rotateColumns(Mat3& M, int axis, double c, double s) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    // both columns read before either is written, as the packet code Eigen's column expressions gave
    const Vec3 ca = column(M, a), cb = column(M, b);
    setColumn(M, a, Vec3(c * ca[0] + s * cb[0], c * ca[1] + s * cb[1], c * ca[2] + s * cb[2]));
    setColumn(M, b, Vec3(c * cb[0] - s * ca[0], c * cb[1] - s * ca[1], c * cb[2] - s * ca[2]));
  }

  /// \brief The columns of G: the global directions of the three rotation axes.
  ///
  /// \f$\omega = G(\phi)\,\dot\phi\f$ with \f$g_1 = e_I\f$, \f$g_2 = R_I(\phi_1) e_J\f$,
  /// \f$g_3 = R_I(\phi_1) R_J(\phi_2) e_K\f$.
  static Mat3 globalRateMatrix(const Vec3& phi) {
    const Mat3 r1 = elementary(I_, phi[0]);
    const Mat3 r12 = mul(r1, elementary(J_, phi[1]));
    Mat3 g;
    setColumn(g, 0, unitVector(I_));
    setColumn(g, 1, column(r1, J_));
    setColumn(g, 2, column(r12, K_));
    return g;
  }

  /// \brief B = A^T G, the map from angle rates to the body-fixed angular velocity.
  static Mat3 bodyRateMatrix(const Vec3& phi) { return mulT(rotation(phi), globalRateMatrix(phi)); }

  /// \brief \f$\dot G\,\dot\phi\f$: the part of the angular acceleration that is quadratic in the rates,
  ///        \f$\alpha = G\ddot\phi + \dot G\dot\phi\f$.
  ///
  /// \f$\dot g_2 = (g_1\dot\phi_1)\times g_2\f$ and \f$\dot g_3 = (g_1\dot\phi_1 + g_2\dot\phi_2)\times g_3\f$,
  /// since each axis is carried by the rotations before it.
  ///
  /// \p g must be this sequence's G: its first column is \f$e_I\f$ and its second has no I
  /// component, and the products with those zeros and ones are left out (exact: the same bits as
  /// the full products).
  static Vec3 rateBias(const Mat3& g, const Vec3& phid) {
    constexpr int a1 = (I_ + 1) % 3, a2 = (I_ + 2) % 3;
    Vec3 w12, g12;  // g_1 phid_1 + g_2 phid_2, and g_1 x g_2 = e_I x g_2
    w12[I_] = phid[0];
    w12[a1] = g(a1, 1) * phid[1];
    w12[a2] = g(a2, 1) * phid[1];
    g12[I_] = 0.0;
    g12[a1] = -g(a2, 1);
    g12[a2] = g(a1, 1);
    return add(scale(phid[1] * phid[0], g12), scale(phid[2], cross(w12, column(g, 2))));
  }

  /// \brief \f$\omega = G\dot\phi\f$ for this sequence's G, without the products with the zeros and
  ///        the one of its first two columns (the same bits as the full product).
  static Vec3 angularVelocity(const Mat3& g, const Vec3& phid) {
    constexpr int a1 = (I_ + 1) % 3, a2 = (I_ + 2) % 3;
    Vec3 w;
    w[I_] = phid[0] + g(I_, 2) * phid[2];
    w[a1] = g(a1, 1) * phid[1] + g(a1, 2) * phid[2];
    w[a2] = g(a2, 1) * phid[1] + g(a2, 2) * phid[2];
    return w;
  }

  /// \brief \f$|\det G|\f$, equal to \f$|\sin\phi_2|\f$ (proper) or \f$|\cos\phi_2|\f$ (Cardan):
  ///        zero at the sequence's singularity.
  static double singularityMeasure(const Vec3& phi) {
    return kProper ? std::abs(std::sin(phi[1])) : std::abs(std::cos(phi[1]));
  }
};

/// \brief The 3-1-3 (z-x-z) proper Euler sequence; suits links that turn about their body z axis.
using Euler313 = EulerSequence<2, 0, 2>;
/// \brief The 1-2-3 (x-y-z) Cardan sequence; singular where the middle angle is +-90 degrees.
using Cardan123 = EulerSequence<0, 1, 2>;
/// \brief The 3-2-1 (z-y-x) Cardan sequence (yaw, pitch, roll).
using Cardan321 = EulerSequence<2, 1, 0>;

/// \brief Detects an EulerSequence type.
template <class T>
struct IsEulerSequence : std::false_type {};
template <int I, int J, int K>
struct IsEulerSequence<EulerSequence<I, J, K>> : std::true_type {};

/// \brief An Euler-angle sequence at run time: the axes (0 = x, 1 = y, 2 = z) of the three rotations.
struct EulerAxes {
  int first = 2;   ///< axis of the first rotation
  int second = 0;  ///< axis of the second rotation
  int third = 2;   ///< axis of the third rotation (Euler 3-1-3 by default, as Body's)

  /// \brief The axes of compile-time sequence \p S (Euler313, Cardan123, ...).
  template <class S>
  static constexpr EulerAxes of() {
    return EulerAxes{S::kFirst, S::kSecond, S::kThird};
  }
  /// \brief True for a sequence of axes 0..2 whose consecutive rotations differ.
  constexpr bool valid() const {
    return first >= 0 && first < 3 && second >= 0 && second < 3 && third >= 0 && third < 3 && first != second &&
           second != third;
  }
  /// \brief "Euler313" for a proper sequence (first axis = last), "Cardan123" otherwise (axes 1-based).
  std::string name() const {
    std::string s = first == third ? "Euler" : "Cardan";
    for (int a : {first, second, third}) s += static_cast<char>('1' + a);
    return s;
  }
  /// \brief The sequence named \p text: "Euler313", "Cardan123" (as name() writes them), or the bare
  ///        digits "313"; throws ModelError, naming the accepted forms, for anything else.
  static EulerAxes parse(const std::string& text) {
    std::string digits = text;
    if (text.rfind("Euler", 0) == 0 || text.rfind("Cardan", 0) == 0) digits = text.substr(text[0] == 'E' ? 5 : 6);
    EulerAxes a{-1, -1, -1};
    if (digits.size() == 3 && std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '1' && c <= '3'; }))
      a = EulerAxes{digits[0] - '1', digits[1] - '1', digits[2] - '1'};
    const bool named = text == digits || text == a.name();
    if (!a.valid() || !named)
      throw ModelError("mbkin: '" + text +
                       "' is not an Euler sequence: write \"Euler313\", \"Euler323\", ... for a proper sequence, "
                       "\"Cardan123\", \"Cardan321\", ... for a Cardan (Tait-Bryan) one, or the three axes "
                       "as digits (1 = x, 2 = y, 3 = z) with consecutive axes different");
    return a;
  }
  friend constexpr bool operator==(const EulerAxes& a, const EulerAxes& b) {
    return a.first == b.first && a.second == b.second && a.third == b.third;
  }
  friend constexpr bool operator!=(const EulerAxes& a, const EulerAxes& b) { return !(a == b); }
};

}  // namespace mbkin
