#pragma once
/// \file
/// \brief Per-body views of the system vectors q, qdot, qddot: position, rotation, velocities and
///        accelerations of a body and of points fixed in it.

#include <Eigen/Core>

#include "body.hpp"

namespace mbkin {

/// \brief Position, orientation, velocity and acceleration of one body at one instant.
struct BodyKinematics {
  Vec3 r{0.0, 0.0, 0.0};         ///< position of the body frame
  Vec3 angles{0.0, 0.0, 0.0};    ///< Euler angles
  Mat3 A = diagonalMatrix(1.0);  ///< rotation matrix, body to global
  Vec3 rd{0.0, 0.0, 0.0};        ///< velocity of the body frame
  Vec3 omega{0.0, 0.0, 0.0};     ///< global angular velocity
  Vec3 rdd{0.0, 0.0, 0.0};       ///< acceleration of the body frame
  Vec3 alpha{0.0, 0.0, 0.0};     ///< global angular acceleration

  /// \brief Global position of the body-fixed point \p s (body coordinates).
  Vec3 point(const Vec3& s) const { return add(r, mul(A, s)); }
  /// \brief Global velocity of the body-fixed point \p s.
  Vec3 pointVelocity(const Vec3& s) const { return add(rd, cross(omega, mul(A, s))); }
  /// \brief Global acceleration of the body-fixed point \p s.
  Vec3 pointAcceleration(const Vec3& s) const {
    const Vec3 g = mul(A, s);
    return add(add(rdd, cross(alpha, g)), cross(omega, cross(omega, g)));
  }
  /// \brief Global direction of the body-fixed vector \p a.
  Vec3 direction(const Vec3& a) const { return mul(A, a); }
};

/// \brief The kinematics of body \p b from the system vectors; qd and qdd may be empty (then zero).
template <int Id, class S>
BodyKinematics bodyKinematics(Body<Id, S>, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                              const Eigen::VectorXd& qdd) {
  BodyKinematics k;
  const auto at = [](const Eigen::VectorXd& v, int i) { return Vec3(v[i], v[i + 1], v[i + 2]); };
  k.r = at(q, 6 * Id);
  k.angles = at(q, 6 * Id + 3);
  k.A = S::rotation(k.angles);
  if (qd.size() >= 6 * Id + 6) {
    const Mat3 G = S::globalRateMatrix(k.angles);
    const Vec3 phid = at(qd, 6 * Id + 3);
    k.rd = at(qd, 6 * Id);
    k.omega = mul(G, phid);
    if (qdd.size() >= 6 * Id + 6) {
      k.rdd = at(qdd, 6 * Id);
      k.alpha = add(mul(G, at(qdd, 6 * Id + 3)), S::rateBias(G, phid));
    }
  }
  return k;
}

/// \brief The kinematics of Ground: at rest at the origin.
inline BodyKinematics bodyKinematics(Ground, const Eigen::VectorXd&, const Eigen::VectorXd&, const Eigen::VectorXd&) {
  return {};
}

/// \brief Sets the six coordinates of body \p b in q from a frame origin and Euler angles.
template <int Id, class S>
void setCoordinates(Body<Id, S>, Eigen::VectorXd& q, const Vec3& r, const Vec3& angles) {
  for (int k = 0; k < 3; ++k) {
    q[6 * Id + k] = r[k];
    q[6 * Id + 3 + k] = angles[k];
  }
}

}  // namespace mbkin
