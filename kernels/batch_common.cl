// Helpers of the batched kinematics kernels (mbkin/opencl/batch.hpp): Euler-angle body states.
// The system-specific part (constraints, the fixed sparse elimination) is generated at run time and
// placed after this text; kernels/batch_newton.cl comes last.

#pragma OPENCL EXTENSION cl_khr_fp64 : enable

inline double3 mbkin_unit(int i) { return (double3)(i == 0 ? 1.0 : 0.0, i == 1 ? 1.0 : 0.0, i == 2 ? 1.0 : 0.0); }

// M <- M R_axis(angle): only the two columns other than axis change (EulerSequence::rotateColumns).
inline void mbkin_rotate_columns(double3* M, int axis, double angle) {
  const double c = cos(angle), s = sin(angle);
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const double3 ca = M[a], cb = M[b];
  M[a] = c * ca + s * cb;
  M[b] = c * cb - s * ca;
}

// A = R_I(p0) R_J(p1) R_K(p2) by columns, and the columns of G (omega = G phidot), in one pass
// (EulerSequence::rotationAndRates). I, J, K are literals at every call: the compiler folds them.
inline void mbkin_euler(int I, int J, int K, double p0, double p1, double p2, double3* A, double3* G) {
  A[0] = mbkin_unit(0);
  A[1] = mbkin_unit(1);
  A[2] = mbkin_unit(2);
  mbkin_rotate_columns(A, I, p0);
  G[0] = mbkin_unit(I);
  G[1] = A[J];
  mbkin_rotate_columns(A, J, p1);
  G[2] = A[K];
  mbkin_rotate_columns(A, K, p2);
}

// Gdot phidot (EulerSequence::rateBias).
inline double3 mbkin_rate_bias(const double3* G, double3 pd) {
  const double3 w12 = G[0] * pd.x + G[1] * pd.y;
  return pd.y * pd.x * cross(G[0], G[1]) + pd.z * cross(w12, G[2]);
}
