#pragma once
/// \file
/// \brief Driving constraints \f$\Phi^D(q, t) = 0\f$: relative rotation about a joint axis and an
///        absolute coordinate as functions of time. The distance driver (a hydraulic cylinder) is
///        Distance with a time function (constraints/primitives.hpp).
///
/// A driver's shape has `kIsDriver = true` and a member `TimeValue drive(double t) const`: the
/// driven value with its exact rates at t, which the description reads as `x.driven()` (on the
/// device the host evaluates it per pose; description.hpp). The built-in drivers take the pose's
/// input values too, `drive(double t, const detail::InputFrame* inputs)`, for an Input time function.

#include <cmath>

#include "../constraints/description.hpp"
#include "../time/input.hpp"
#include "../time/time_functions.hpp"

namespace mbkin {

namespace shapes {

/// \brief Rotation driver: \f$\cos\theta(t)\, g_i^T f_j - \sin\theta(t)\, f_i^T f_j = 0\f$.
template <class F>
struct RotationDriver {
  static constexpr int kEquations = 1;                    ///< one scalar equation
  static constexpr const char* kKind = "RotationDriver";  ///< kind, for messages
  static constexpr bool kIsDriver = true;                 ///< a driving constraint
  F theta;                                                ///< the angle theta(t)
  Vec3 fi, gi, fj;                                        ///< the references of i (f_i, g_i = h_i x f_i) and of j
  RotationDriver(const Vec3& hi, const Vec3& fi_, const Vec3& fj_, F th) : theta(std::move(th)) {
    const Vec3 h = detail::unitAxis(hi, "axis h_i", kKind);
    fi = detail::unitAxis(sub(fi_, scale(dot(fi_, h), h)), "reference f_i (its part perpendicular to h_i)", kKind);
    gi = cross(h, fi);
    fj = detail::unitAxis(fj_, "reference f_j", kKind);
  }
  static const char* equationName(int /*k*/) { return "rotation angle"; }
  /// \brief theta, theta' and theta'' at \p t for the pose's input values \p inputs (null: none).
  TimeValue drive(double t, const detail::InputFrame* inputs = nullptr) const {
    return detail::valueAt(theta, t, inputs);
  }
  /// \brief cos(angle - theta) at the body states \p bi, \p bj: 1 where the driver holds its angle,
  ///        -1 on the equation's other root, the angle + pi (the row is sin(angle - theta)), where
  ///        Newton lands from a guess more than 90 degrees away.
  double rootCosine(const BodyState& bi, const BodyState& bj, double t, const detail::InputFrame* inputs) const {
    const double th = drive(t, inputs).f;
    const Vec3 f = mul(bi.A, fi), g = mul(bi.A, gi), h = mul(bj.A, fj);
    return std::cos(th) * dot(f, h) + std::sin(th) * dot(g, h);
  }
  /// \brief One rotation row.
  template <class X>
  static constexpr void describe(X& x) {
    x.rotation(x.vector(x.i, &RotationDriver::fi), x.vector(x.i, &RotationDriver::gi),
               x.vector(x.j, &RotationDriver::fj), x.driven());
  }
};

/// \brief Coordinate driver: \f$q_k - f(t) = 0\f$ for coordinate k of body j.
template <class F>
struct CoordinateDriver {
  static constexpr int kEquations = 1;                      ///< one scalar equation
  static constexpr const char* kKind = "CoordinateDriver";  ///< kind, for messages
  static constexpr bool kIsDriver = true;                   ///< a driving constraint
  int k;                                                    ///< the coordinate 0..5 of body j
  F value;                                                  ///< f(t)
  CoordinateDriver(int k_, F v) : k(k_), value(std::move(v)) {
    if (k < 0 || k > 5) throw ModelError("mbkin::CoordinateDriver: the coordinate index must be 0..5");
  }
  static const char* equationName(int /*k*/) { return "coordinate q_k - f(t)"; }
  /// \brief f, f' and f'' at \p t for the pose's input values \p inputs (null: none).
  TimeValue drive(double t, const detail::InputFrame* inputs = nullptr) const {
    return detail::valueAt(value, t, inputs);
  }
  /// \brief One linear row, q_k - f(t).
  template <class X>
  static constexpr void describe(X& x) {
    x.linear(x.driven(), x.number(1.0), x.coordinate(x.j, &CoordinateDriver::k));
  }
};

}  // namespace shapes

/// \brief Relative rotation driver: the angle of body j about the axis h_i of body i follows theta(t).
///
/// The angle is measured from the reference f_i of i to the reference f_j of j, right-handed about h_i.
/// With g_i = h_i x f_i the equation is
/// \f$\Phi = \cos\theta(t)\, g_i^T f_j - \sin\theta(t)\, f_i^T f_j\f$, which equals
/// \f$\sin(\theta_{actual} - \theta(t))\f$ when the joint keeps the axes aligned: a combination of two
/// dot-1 conditions with time-dependent weights, well conditioned at the solution. It is meant to
/// sit beside a revolute (or cylindrical) joint that keeps the axes aligned.
template <class BI, class BJ, class F_>
class RotationDriver : public Described<RotationDriver<BI, BJ, F_>, BI, BJ, shapes::RotationDriver<F_>> {
  static_assert(kIsTimeFunction<F_>, "mbkin: the angle of a RotationDriver must be a time function "
                                     "(constant, linear, smoothStep, cubicSpline, timeFunction(...))");
  using S = shapes::RotationDriver<F_>;

 public:
  /// \brief Same axis \p h in both body frames; references from mbkin::perpendicular(h).
  RotationDriver(BI bi, BJ bj, const Vec3& h, F_ theta) : RotationDriver(bi, bj, h, h, std::move(theta)) {}
  /// \brief Axis \p hi in body i and \p hj in body j; references from mbkin::perpendicular().
  RotationDriver(BI bi, BJ bj, const Vec3& hi, const Vec3& hj, F_ theta)
      : RotationDriver(bi, bj, hi, perpendicularChecked(hi, "axis h_i"), perpendicularChecked(hj, "axis h_j"),
                       std::move(theta)) {}
  /// \param hi the axis in body i, \param fi reference in body i, \param fj reference in body j
  ///        (each perpendicular to the joint axis), \param theta the angle theta(t) in radians
  RotationDriver(BI, BJ, const Vec3& hi, const Vec3& fi, const Vec3& fj, F_ theta)
      : RotationDriver::Described(S(hi, fi, fj, std::move(theta))) {}

  /// \brief The prescribed angle, rate and its rate at time \p t (an Input angle: its fallback).
  TimeValue angle(double t) const { return this->theta(t); }

 private:
  static Vec3 perpendicularChecked(const Vec3& h, const char* what) {
    return perpendicular(detail::unitAxis(h, what, S::kKind));
  }
};

/// \brief The coordinates of a body, for CoordinateDriver: x, y, z and the three Euler angles.
enum class Coordinate : int { x = 0, y = 1, z = 2, phi1 = 3, phi2 = 4, phi3 = 5 };

/// \brief Absolute-coordinate driver: one coordinate of a body follows f(t), \f$q_k - f(t) = 0\f$.
///
/// Body i of this constraint is Ground; body j is the driven body.
template <class B, class F_>
class CoordinateDriver : public Described<CoordinateDriver<B, F_>, Ground, B, shapes::CoordinateDriver<F_>> {
  static_assert(!kIsGround<B>, "mbkin: a CoordinateDriver drives a moving body, not Ground");
  static_assert(kIsTimeFunction<F_>, "mbkin: the value of a CoordinateDriver must be a time function "
                                     "(constant, linear, smoothStep, cubicSpline, timeFunction(...))");

 public:
  /// \param which the driven coordinate of body \p B, \param value its prescribed value f(t)
  CoordinateDriver(B, Coordinate which, F_ value)
      : CoordinateDriver::Described(shapes::CoordinateDriver<F_>(static_cast<int>(which), std::move(value))) {}

  /// \brief The index 0..5 of the driven coordinate within its body.
  int coordinate() const { return this->k; }
};

}  // namespace mbkin
