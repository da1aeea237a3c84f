#pragma once
/// \file
/// \brief Compile-time body handles and the per-body kinematic state that constraints read.

#include <cmath>
#include <string>
#include <type_traits>

#include "euler.hpp"

namespace mbkin {

/// \brief The fixed global frame. Ground has no coordinates; joints to ground are written with it.
struct Ground {
  static constexpr int kId = -1;          ///< ground is not numbered among the moving bodies
  static constexpr int kCoordinates = 0;  ///< ground carries no coordinates
};

/// \brief A moving spatial body with coordinates \f$q_i = [r_i; \phi_i]\f$: the global position of its
///        frame and three Euler angles of the sequence \p Sequence_.
///
/// A body is a compile-time handle: it holds no data. Bodies are numbered 0, 1, 2 ... without gaps;
/// body \p Id_ owns coordinates 6 Id_ ... 6 Id_ + 5 of the system vector q.
///
/// \tparam Id_ the body's number, 0-based
/// \tparam Sequence_ the Euler-angle sequence, for example Euler313 (the default) or Cardan123
template <int Id_, class Sequence_ = Euler313>
struct Body {
  static_assert(Id_ >= 0, "mbkin: body numbers start at 0 (use Ground for the fixed frame)");
  static_assert(IsEulerSequence<Sequence_>::value,
                "mbkin: the second template argument of Body must be an EulerSequence such as Euler313");
  static constexpr int kId = Id_;           ///< the body's number
  static constexpr int kCoordinates = 6;    ///< x, y, z and three Euler angles
  using Sequence = Sequence_;               ///< the body's Euler-angle sequence
};

/// \brief True for Ground.
template <class B>
inline constexpr bool kIsGround = std::is_same_v<B, Ground>;

/// \brief Detects Body<...> and Ground.
template <class T>
struct IsBody : std::false_type {};
template <int Id, class S>
struct IsBody<Body<Id, S>> : std::true_type {};
template <>
struct IsBody<Ground> : std::true_type {};

/// \brief Everything a constraint needs to know of one body at one instant.
///
/// Position level: r, A, G. Velocity level: rd, omega (global angular velocity, \f$\omega = G\dot\phi\f$)
/// and bias \f$= \dot G\dot\phi\f$, so that the angular acceleration is \f$\alpha = G\ddot\phi + \text{bias}\f$.
/// For Ground every entry is zero except A = I.
struct BodyState {
  Vec3 r{0.0, 0.0, 0.0};            ///< global position of the body frame
  Vec3 phi{0.0, 0.0, 0.0};          ///< the three Euler angles
  Mat3 A = diagonalMatrix(1.0);     ///< rotation matrix, body to global
  Mat3 G = diagonalMatrix(0.0);     ///< angle rates to global angular velocity
  Vec3 rd{0.0, 0.0, 0.0};           ///< velocity of the body frame
  Vec3 omega{0.0, 0.0, 0.0};        ///< global angular velocity
  Vec3 bias{0.0, 0.0, 0.0};         ///< \f$\dot G\dot\phi\f$
  /// \brief \f$\tilde b + \tilde\omega\tilde\omega\f$ (b the bias): the velocity-quadratic part of the
  ///        second derivative of any body-fixed vector a is W a (\f$b \times a + \omega \times (\omega
  ///        \times a)\f$), one 3x3 product instead of two cross products per vector
  Mat3 W = diagonalMatrix(0.0);
  Vec3 cosPhi{1.0, 1.0, 1.0};  ///< cosines of the three angles
  Vec3 sinPhi{0.0, 0.0, 0.0};  ///< sines of the three angles
  int increments = kMaxIncrements;  ///< setPositionNear() updates since the last exact trigonometry

  /// \brief setPositionNear() updates the sines and cosines by the angle-addition formulas for at most
  ///        this many consecutive calls before it evaluates them afresh.
  static constexpr int kMaxIncrements = 4;
  /// \brief ... and only for angle changes of at most this (rad): a Newton correction (about 1e-9)
  ///        and the predictor of a simulation step (the angle rate times the step, 1e-3 for 1 rad/s
  ///        at 1 ms) are far below it.
  static constexpr double kIncrementLimit = 1e-2;

  /// \brief Position-level state of a body of sequence \p S at Euler angles \p angles, origin \p r0.
  template <class S>
  void setPosition(const Vec3& r0, const Vec3& angles) {
    r = r0;
    phi = angles;
    for (int k = 0; k < 3; ++k) {
      cosPhi[k] = std::cos(angles[k]);
      sinPhi[k] = std::sin(angles[k]);
    }
    increments = 0;
    S::rotationAndRates(cosPhi, sinPhi, A, G);
  }

  /// \brief The same as setPosition() for angles close to the present ones (the next Newton iterate,
  ///        the predicted pose of the next step), without the trigonometric functions.
  ///
  /// For a change \f$\delta\f$ of at most kIncrementLimit, \f$\sin(\phi + \delta) = \sin\phi +
  /// (\cos\phi\,\sin\delta - \sin\phi\,(1 - \cos\delta))\f$ with the series of \f$\sin\delta\f$ to
  /// \f$\delta^7\f$ and of \f$1 - \cos\delta\f$ to \f$\delta^8\f$: their remainders are below
  /// \f$\delta^9/9! < 3 \cdot 10^{-24}\f$, and the correction is rounded at its own, smaller scale, so
  /// the result is within about one unit in the last place of the correctly rounded value. The
  /// difference of the angles is exact in floating point (Sterbenz) when they are close, and rounded
  /// at the scale of the correction otherwise. Chains of updates are cut after kMaxIncrements, so
  /// that rounding cannot accumulate; larger changes take the exact path.
  template <class S>
  void setPositionNear(const Vec3& r0, const Vec3& angles) {
    const Vec3 d = angles - phi;
    const double largest = d.cwiseAbs().maxCoeff();
    if (increments >= kMaxIncrements || !(largest <= kIncrementLimit)) {
      setPosition<S>(r0, angles);
      return;
    }
    r = r0;
    phi = angles;
    // a Newton correction (|delta| <= 1e-4) needs the series only to delta^3 and delta^4 (remainder
    // below delta^5/5! < 1e-22); a predictor's change the longer ones
    const bool small = largest <= 1e-4;
    for (int k = 0; k < 3; ++k) {
      const double d2 = d[k] * d[k];
      const double sd = small ? d[k] - d[k] * d2 * (1.0 / 6.0)
                              : d[k] - d[k] * d2 * ((1.0 / 6.0) - d2 * ((1.0 / 120.0) - d2 * (1.0 / 5040.0)));
      const double cm = small ? d2 * (0.5 - d2 * (1.0 / 24.0))
                              : d2 * (0.5 - d2 * ((1.0 / 24.0) - d2 * ((1.0 / 720.0) - d2 * (1.0 / 40320.0))));
      const double c = cosPhi[k], s = sinPhi[k];
      sinPhi[k] = s + (c * sd - s * cm);
      cosPhi[k] = c - (s * sd + c * cm);
    }
    ++increments;
    S::rotationAndRates(cosPhi, sinPhi, A, G);
  }
  /// \brief Velocity-level state; call after setPosition.
  template <class S>
  void setVelocity(const Vec3& r0dot, const Vec3& phid) {
    rd = r0dot;
    omega = S::angularVelocity(G, phid);
    bias = S::rateBias(G, phid);
    // W = b~ + w w^T - |w|^2 I
    const double w2 = dot(omega, omega);
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) W(i, j) = omega[i] * omega[j];
    for (int k = 0; k < 3; ++k) W(k, k) -= w2;
    W(0, 1) -= bias[2];
    W(1, 0) += bias[2];
    W(0, 2) += bias[1];
    W(2, 0) -= bias[1];
    W(1, 2) -= bias[0];
    W(2, 1) += bias[0];
  }
};

/// \brief A short human-readable name of a body number, for error messages: "ground" (for -1, Ground's
///        kId) or "body 3".
inline std::string bodyName(int id) { return id < 0 ? std::string("ground") : "body " + std::to_string(id); }

/// \brief The same for a body type.
template <class B>
std::string bodyName() {
  return bodyName(B::kId);
}

}  // namespace mbkin
