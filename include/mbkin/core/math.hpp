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

// The 3-vector and 3x3 operations of the kernels, written out on coefficients. Eigen's expression
// templates give the same arithmetic (the same operations in the same order, so the same bits), but
// every distinct expression type (a block of a row, a transposed product, a scaled sum) instantiates
// Eigen's DenseBase and MatrixBase class templates anew: with the few functions below, the kernels
// of a system compile in a fraction of the time (docs/design.md, "Compile time").

/// \brief \f$a^T b\f$.
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
/// \brief \f$a \times b\f$.
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return Vec3(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]);
}
/// \brief \f$a + b\f$.
inline Vec3 add(const Vec3& a, const Vec3& b) { return Vec3(a[0] + b[0], a[1] + b[1], a[2] + b[2]); }
/// \brief \f$a - b\f$.
inline Vec3 sub(const Vec3& a, const Vec3& b) { return Vec3(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }
/// \brief \f$s a\f$.
inline Vec3 scale(double s, const Vec3& a) { return Vec3(s * a[0], s * a[1], s * a[2]); }
/// \brief \p v divided by its length (\p v itself when it is zero, as Eigen's normalized()).
inline Vec3 normalized(const Vec3& v) {
  const double n2 = dot(v, v);
  if (!(n2 > 0.0)) return v;
  const double n = std::sqrt(n2);
  return Vec3(v[0] / n, v[1] / n, v[2] / n);
}
/// \brief \f$|v|\f$.
inline double norm(const Vec3& v) { return std::sqrt(dot(v, v)); }

/// \brief \f$d I\f$: the identity for d = 1, zero for d = 0.
inline Mat3 diagonalMatrix(double d) {
  Mat3 m;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) m(i, j) = i == j ? d : 0.0;
  return m;
}
/// \brief The coordinate axis \p k (0 = x, 1 = y, 2 = z).
inline Vec3 unitVector(int k) { return Vec3(k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0); }
/// \brief Column \p c of \p m.
inline Vec3 column(const Mat3& m, int c) { return Vec3(m(0, c), m(1, c), m(2, c)); }
/// \brief \f$M v\f$.
inline Vec3 mul(const Mat3& m, const Vec3& v) {
  return Vec3(m(0, 0) * v[0] + m(0, 1) * v[1] + m(0, 2) * v[2], m(1, 0) * v[0] + m(1, 1) * v[1] + m(1, 2) * v[2],
              m(2, 0) * v[0] + m(2, 1) * v[1] + m(2, 2) * v[2]);
}
/// \brief \f$M^T v\f$.
inline Vec3 mulT(const Mat3& m, const Vec3& v) {
  return Vec3(m(0, 0) * v[0] + m(1, 0) * v[1] + m(2, 0) * v[2], m(0, 1) * v[0] + m(1, 1) * v[1] + m(2, 1) * v[2],
              m(0, 2) * v[0] + m(1, 2) * v[1] + m(2, 2) * v[2]);
}

/// \brief \f$A B\f$.
inline Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 c;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) c(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return c;
}
/// \brief \f$A^T B\f$.
inline Mat3 mulT(const Mat3& a, const Mat3& b) {
  Mat3 c;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) c(i, j) = a(0, i) * b(0, j) + a(1, i) * b(1, j) + a(2, i) * b(2, j);
  return c;
}
/// \brief Sets column \p c of \p m to \p v.
inline void setColumn(Mat3& m, int c, const Vec3& v) {
  m(0, c) = v[0];
  m(1, c) = v[1];
  m(2, c) = v[2];
}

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
  const double x = std::abs(a[0]), y = std::abs(a[1]), z = std::abs(a[2]);
  Vec3 e(0.0, 0.0, 0.0);
  if (x <= y && x <= z) {
    e[0] = 1.0;
  } else if (y <= z) {
    e[1] = 1.0;
  } else {
    e[2] = 1.0;
  }
  return normalized(cross(a, e));
}

}  // namespace mbkin
