#pragma once
/// \file
/// \brief The pivot search shared by SparseLUPolicy and the batch elimination plans: Markowitz
///        ordering with threshold partial pivoting on the values of a matrix, over a fixed pattern.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace mbkin::detail {

/// \brief Chooses the pivot sequence of an LU factorization of the n x n matrix whose pattern is
///        \p s (dense column-major flags) and whose values are \p w (read on the pattern only).
///
/// At each step the candidate with the least Markowitz cost (r - 1)(c - 1) among those at least
/// \p threshold times the largest remaining entry of their column is taken (ties: the larger
/// magnitude). On return \p s holds the pattern with the fill, \p w the eliminated values, and
/// pivot k is (prow[k], pcol[k]).
/// \return the number of pivots chosen: n, or the step that found no non-zero candidate (singular)
inline int markowitzPivots(int n, std::vector<char>& s, Eigen::MatrixXd& w, double threshold, std::vector<int>& prow,
                            std::vector<int>& pcol) {
  const auto idx = [n](int r, int c) { return static_cast<std::size_t>(c) * n + static_cast<std::size_t>(r); };
  std::vector<char> rowDone(n, 0), colDone(n, 0);
  std::vector<int> rowCount(n), colCount(n);
  prow.assign(n, -1);
  pcol.assign(n, -1);
  for (int k = 0; k < n; ++k) {
    std::fill(rowCount.begin(), rowCount.end(), 0);
    std::fill(colCount.begin(), colCount.end(), 0);
    for (int c = 0; c < n; ++c) {
      if (colDone[c]) continue;
      for (int r = 0; r < n; ++r)
        if (!rowDone[r] && s[idx(r, c)]) {
          ++rowCount[r];
          ++colCount[c];
        }
    }
    int br = -1, bc = -1;
    long best = std::numeric_limits<long>::max();
    double bestMag = 0.0;
    for (int c = 0; c < n; ++c) {
      if (colDone[c]) continue;
      double colMax = 0.0;
      for (int r = 0; r < n; ++r)
        if (!rowDone[r] && s[idx(r, c)]) colMax = std::max(colMax, std::abs(w(r, c)));
      if (!(colMax > 0.0)) continue;
      for (int r = 0; r < n; ++r) {
        if (rowDone[r] || !s[idx(r, c)]) continue;
        const double mag = std::abs(w(r, c));
        if (mag < threshold * colMax) continue;
        const long cost = static_cast<long>(rowCount[r] - 1) * static_cast<long>(colCount[c] - 1);
        if (cost < best || (cost == best && mag > bestMag)) {
          best = cost;
          bestMag = mag;
          br = r;
          bc = c;
        }
      }
    }
    if (br < 0) return k;  // no non-zero candidate left: singular
    prow[k] = br;
    pcol[k] = bc;
    rowDone[br] = 1;
    colDone[bc] = 1;
    const double piv = w(br, bc);
    for (int r = 0; r < n; ++r) {
      if (rowDone[r] || !s[idx(r, bc)]) continue;
      const double l = (w(r, bc) /= piv);
      for (int c = 0; c < n; ++c) {
        if (colDone[c] || !s[idx(br, c)]) continue;
        s[idx(r, c)] = 1;  // fill
        w(r, c) -= l * w(br, c);
      }
    }
  }
  return n;
}

}  // namespace mbkin::detail
