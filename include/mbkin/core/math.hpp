#pragma once
/// \file
/// \brief Small fixed-size vector algebra shared by bodies and constraints.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "config.hpp"

namespace mbkin {

/// \brief A 3-vector in double precision (global or body-fixed, as the name says).
using Vec3 = Eigen::Vector3d;
/// \brief A 3x3 matrix in double precision (rotation matrices, G and B of an Euler sequence).
using Mat3 = Eigen::Matrix3d;

/// \brief Unit vector along body or global x.
inline const Vec3 axisX{1.0, 0.0, 0.0};
/// \brief Unit vector along body or global y.
inline const Vec3 axisY{0.0, 1.0, 0.0};
/// \brief Unit vector along body or global z.
inline const Vec3 axisZ{0.0, 0.0, 1.0};

/// \brief The skew-symmetric matrix \f$\tilde a\f$ with \f$\tilde a\, b = a \times b\f$.
inline Mat3 skew(const Vec3& a) {
  Mat3 m;
  m << 0.0, -a.z(), a.y(),  //
      a.z(), 0.0, -a.x(),   //
      -a.y(), a.x(), 0.0;
  return m;
}

/// \brief True when every coefficient of \p m is finite (neither NaN nor infinite).
template <class Derived>
bool allFinite(const Eigen::DenseBase<Derived>& m) {
  return m.allFinite();
}

/// \brief A unit vector perpendicular to \p a (which need not be unit length).
///
/// The choice is deterministic: it depends on \p a alone, so that two bodies whose joint axes coincide
/// in body coordinates get coinciding reference vectors. It crosses \p a with the coordinate axis that
/// is least parallel to it.
inline Vec3 perpendicular(const Vec3& a) {
  const Vec3 ax = a.cwiseAbs();
  Vec3 e = Vec3::Zero();
  if (ax.x() <= ax.y() && ax.x() <= ax.z()) {
    e.x() = 1.0;
  } else if (ax.y() <= ax.z()) {
    e.y() = 1.0;
  } else {
    e.z() = 1.0;
  }
  return a.cross(e).normalized();
}

}  // namespace mbkin
