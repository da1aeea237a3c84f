// The batched kinematics kernel (mbkin/opencl/batch.hpp): one work-item solves one pose, the whole
// Newton iteration, then the velocity and acceleration equations, in private memory. It needs the
// generated part: MBKIN_NQ (coordinates), MBKIN_NV (packed LU entries), MBKIN_NJ (Jacobian pattern
// entries), MBKIN_ND (driver values per pose, 3 per driver: f, f', f''), MBKIN_NG (model numbers
// read per pose from geoIn, for geometry variants; 0 when every number is a literal), mbkin_eval_pj, mbkin_eval_nu,
// mbkin_eval_gamma, mbkin_lu, mbkin_lu_solve, mbkin_pivot_ratio, mbkin_save_pattern and
// mbkin_residual_ok.
//
// The position is checked by its own residual (Phi at the converged q), whatever the quality of the
// fixed pivots; the velocity and acceleration by the residual of their linear equations against the
// Jacobian's own entries. Status codes: 0 solved; 1 no convergence; 3 non-finite values; 4 the fixed
// pivot sequence is not trustworthy at this pose (large growth, a zero pivot, a tiny pivot ratio, or
// a velocity or acceleration residual above its bound). The host solves every pose whose status is
// not 0 again with KinematicSolver, which pivots afresh and words the failure.

inline double mbkin_max_abs(const double* x, int n) {
  double m = 0.0;
  for (int i = 0; i < n; ++i) {
    const double a = fabs(x[i]);
    if (!(a <= m)) m = a;  // NaN propagates
  }
  return m;
}

kernel void mbkin_batch_solve(const int count, global const double* drvIn, global const double* guess,
                              const int guessStride, global const double* geoIn, const int geoStride,
                              const double residualTolerance, const double stepTolerance,
                              const int maxIterations, const double pivotRatioLimit,
                              const double solveTolerance, global double* qOut,
                              global double* qdOut, global double* qddOut, global int* statusOut,
                              global int* iterationsOut, global double* residualOut) {
  const int p = get_global_id(0);
  if (p >= count) return;
  double q[MBKIN_NQ], phi[MBKIN_NQ], dq[MBKIN_NQ], qdd[MBKIN_NQ], invd[MBKIN_NQ], v[MBKIN_NV], jv[MBKIN_NJ];
  double drv[MBKIN_ND + 1], geo[MBKIN_NG + 1];
  for (int i = 0; i < MBKIN_ND; ++i) drv[i] = drvIn[(size_t)p * MBKIN_ND + i];
  for (int i = 0; i < MBKIN_NG; ++i) geo[i] = geoIn[(size_t)p * (size_t)geoStride + i];
  global const double* g = guess + (size_t)p * (size_t)guessStride;
  for (int i = 0; i < MBKIN_NQ; ++i) q[i] = g[i];
  int status = 0, it = 0;
  double res = 0.0, last = 0.0;
  for (;;) {
    mbkin_eval_pj(q, drv, geo, phi, v);
    res = mbkin_max_abs(phi, MBKIN_NQ);
    if (!isfinite(res)) { status = 3; break; }
    if (res <= residualTolerance && last <= stepTolerance) break;
    if (it == maxIterations) { status = 1; break; }
    if (mbkin_lu(v, invd) || !(mbkin_pivot_ratio(v) >= pivotRatioLimit)) { status = 4; break; }
    mbkin_lu_solve(v, invd, phi, dq);
    last = mbkin_max_abs(dq, MBKIN_NQ);
    if (!isfinite(last)) { status = 3; break; }
    for (int i = 0; i < MBKIN_NQ; ++i) q[i] -= dq[i];
    ++it;
  }
  global double* qo = qOut + (size_t)p * MBKIN_NQ;
  global double* qdo = qdOut + (size_t)p * MBKIN_NQ;
  global double* qddo = qddOut + (size_t)p * MBKIN_NQ;
  for (int i = 0; i < MBKIN_NQ; ++i) qo[i] = q[i];
  if (status == 0) {
    // the Jacobian of the converged q is in v: keep its entries, factorize it afresh for both solves
    mbkin_save_pattern(v, jv);
    if (mbkin_lu(v, invd) || !(mbkin_pivot_ratio(v) >= pivotRatioLimit)) status = 4;
  }
  if (status == 0) {
    mbkin_eval_nu(q, drv, geo, phi);
    mbkin_lu_solve(v, invd, phi, dq);  // dq holds qd
    if (!mbkin_residual_ok(jv, dq, phi, solveTolerance)) status = 4;
    mbkin_eval_gamma(q, dq, drv, geo, phi);
    mbkin_lu_solve(v, invd, phi, qdd);
    if (!mbkin_residual_ok(jv, qdd, phi, solveTolerance)) status = 4;
    if (!isfinite(mbkin_max_abs(dq, MBKIN_NQ)) || !isfinite(mbkin_max_abs(qdd, MBKIN_NQ))) status = 3;
  }
  for (int i = 0; i < MBKIN_NQ; ++i) {
    qdo[i] = status == 0 ? dq[i] : 0.0;
    qddo[i] = status == 0 ? qdd[i] : 0.0;
  }
  statusOut[p] = status;
  iterationsOut[p] = it;
  residualOut[p] = res;
}
