// The reduction of a device batch's chosen outputs (mbkin/opencl/batch.hpp, DeviceBatchSolver::
// setOutputs): per column the smallest and the largest value over the poses the device solved
// (status 0), and the pose where each is reached, the smallest pose index among equal values. That is
// a total order on (value, pose), so the result does not depend on how the poses are grouped (chunks,
// work-groups, the order of the merges); no sums. NaN values are left out. It needs MBKIN_NOUT (the
// columns of a pose, out[p MBKIN_NOUT + c]) from the generated part before it (batchOutputsSource).
//
// Each work-item scans the poses first + id, first + id + size, ... below end; each work-group merges
// its work-items' extremes in local memory and writes those of every column c to
// partial[((slot + group) MBKIN_NOUT + c) 4 + (0: min, 1: its pose, 2: max, 3: its pose)] (pose -1:
// none). The host merges the groups by the same rule. The local size must be MBKIN_RL.

#define MBKIN_RL 64

// whether (v, i) comes before (m, mi) as a minimum (w 0) or a maximum (w 1); i or mi < 0: no value
inline int mbkin_env_takes(double v, double i, double m, double mi, int w) {
  if (!(i >= 0.0) || isnan(v)) return 0;
  if (mi < 0.0) return 1;
  return (w == 0 ? v < m : v > m) || (v == m && i < mi);
}

kernel void mbkin_batch_envelope(const int first, const int end, global const double* out,
                                 global const int* status, global double* partial, const int slot) {
  local double lv[MBKIN_RL], li[MBKIN_RL];
  const int lid = get_local_id(0), grp = get_group_id(0), stride = get_global_size(0);
  for (int c = 0; c < MBKIN_NOUT; ++c)
    for (int w = 0; w < 2; ++w) {
      double m = 0.0, mi = -1.0;
      for (int p = first + (int)get_global_id(0); p < end; p += stride) {
        if (status[p] != 0) continue;
        const double v = out[(size_t)p * MBKIN_NOUT + c];
        if (mbkin_env_takes(v, (double)p, m, mi, w)) {
          m = v;
          mi = (double)p;
        }
      }
      lv[lid] = m;
      li[lid] = mi;
      barrier(CLK_LOCAL_MEM_FENCE);
      for (int h = MBKIN_RL / 2; h > 0; h /= 2) {
        if (lid < h && mbkin_env_takes(lv[lid + h], li[lid + h], lv[lid], li[lid], w)) {
          lv[lid] = lv[lid + h];
          li[lid] = li[lid + h];
        }
        barrier(CLK_LOCAL_MEM_FENCE);
      }
      if (lid == 0) {
        global double* o = partial + ((size_t)(slot + grp) * MBKIN_NOUT + c) * 4 + 2 * w;
        o[0] = lv[0];
        o[1] = li[0];
      }
      barrier(CLK_LOCAL_MEM_FENCE);
    }
}

// Histograms of chosen columns over the poses the device solved: histogram h counts column column[h]
// over the bins of edges[edgeAt[h] .. edgeAt[h + 1]) (m edges: bin i is [e_i, e_i+1), the last closed)
// into counts[countAt[h] + 0] (below e_0), counts[countAt[h] + 1 + i] (bin i) and
// counts[countAt[h] + m] (above e_m-1). Integer counts: the same whatever the order of the increments.
// One work-item a pose, p from the global offset below end.
kernel void mbkin_batch_histogram(const int end, global const double* out, global const int* status,
                                  const int histograms, global const int* column, global const int* edgeAt,
                                  global const double* edges, global const int* countAt,
                                  global uint* counts) {
  const int p = get_global_id(0);
  if (p >= end || status[p] != 0) return;
  for (int h = 0; h < histograms; ++h) {
    const double v = out[(size_t)p * MBKIN_NOUT + column[h]];
    if (isnan(v)) continue;
    global const double* e = edges + edgeAt[h];
    const int m = edgeAt[h + 1] - edgeAt[h];
    int slot;
    if (v < e[0]) {
      slot = 0;
    } else if (v > e[m - 1]) {
      slot = m;
    } else {
      int lo = 0, hi = m - 1;  // e[lo] <= v <= e[hi]
      while (hi - lo > 1) {
        const int mid = (lo + hi) / 2;
        if (v < e[mid])
          hi = mid;
        else
          lo = mid;
      }
      slot = 1 + lo;
    }
    atomic_inc(counts + countAt[h] + slot);
  }
}
