#pragma once
/// \file
/// \brief A fixed sparse LU elimination of \f$\Phi_q\f$ as a plan: the pivot sequence, the fill and a
///        packed layout of the factors, chosen once on the host at a nominal pose, for code generators
///        that replay it pose after pose (mbkin/opencl/batch.hpp emits it as straight-line OpenCL C).
///
/// The analysis is Markowitz ordering with threshold partial pivoting on the values of a nominal
/// Jacobian, the choice SparseLUPolicy makes on its first factorization. A plan replayed at another
/// pose is only as stable as its pivots are there: code that replays it must watch the growth of the
/// multipliers and hand a pose whose pivots degrade to a solver that can pivot again.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "../linalg/markowitz.hpp"

namespace mbkin {

/// \brief The elimination plan of an n x n sparse matrix with a fixed pattern.
///
/// Pivot k is the entry (prow[k], pcol[k]) of the original matrix; in pivot coordinates (i, j) the
/// factors L (unit lower, below the diagonal) and U (the diagonal and above) occupy the packed
/// positions at(i, j). Layout: L column by column, then U row by row right of the diagonal, then the
/// diagonal.
struct EliminationPlan {
  int n = 0;                       ///< matrix size
  int values = 0;                  ///< packed factor entries (L + U, fill included)
  std::vector<int> prow, pcol;     ///< the pivot sequence
  std::vector<int> rowPivot, colPivot;  ///< inverse permutations: rowPivot[prow[k]] = k
  std::vector<int> diag;           ///< packed position of pivot k
  std::vector<std::vector<int>> lower;  ///< lower[k]: pivot rows i > k with an L entry (i, k), ascending
  std::vector<std::vector<int>> upper;  ///< upper[k]: pivot columns j > k with a U entry (k, j), ascending
  std::vector<int> position;       ///< n x n, pivot coordinates (column-major), packed position or -1

  /// \brief Packed position of pivot-coordinate entry (i, j), or -1 when structurally zero.
  int at(int i, int j) const { return position[static_cast<std::size_t>(j) * n + static_cast<std::size_t>(i)]; }
  /// \brief Packed position of entry (row, col) of the original matrix, or -1.
  int ofEntry(int row, int col) const { return at(rowPivot[static_cast<std::size_t>(row)], colPivot[static_cast<std::size_t>(col)]); }
  /// \brief Multiply-adds of one numeric factorization.
  long updates() const {
    long u = 0;
    for (int k = 0; k < n; ++k) u += static_cast<long>(lower[k].size()) * static_cast<long>(upper[k].size());
    return u;
  }
};

/// \brief Analyses the pattern \p entries (a range of {row, col}) at the values of \p J: Markowitz
///        ordering with threshold partial pivoting (|pivot| >= \p threshold times the largest
///        candidate of its column), as SparseLUPolicy's analysis does.
/// \throws std::invalid_argument when \p J is structurally or numerically singular on the pattern
template <class Entries>
EliminationPlan analyseElimination(int n, const Entries& entries, const Eigen::MatrixXd& J, double threshold = 0.1) {
  const auto idx = [n](int r, int c) { return static_cast<std::size_t>(c) * n + static_cast<std::size_t>(r); };
  std::vector<char> s(static_cast<std::size_t>(n) * n, 0);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, n);
  for (const auto& e : entries) {
    s[idx(e.row, e.col)] = 1;
    w(e.row, e.col) = J(e.row, e.col);
  }
  EliminationPlan p;
  p.n = n;
  const int k = detail::markowitzPivots(n, s, w, threshold, p.prow, p.pcol);
  if (k < n)
    throw std::invalid_argument("mbkin::analyseElimination: the matrix is singular at the nominal pose (pivot " +
                                std::to_string(k) + " of " + std::to_string(n) + " has no candidate)");
  p.rowPivot.assign(n, 0);
  p.colPivot.assign(n, 0);
  for (int k = 0; k < n; ++k) {
    p.rowPivot[p.prow[k]] = k;
    p.colPivot[p.pcol[k]] = k;
  }
  p.position.assign(static_cast<std::size_t>(n) * n, -1);
  p.lower.assign(n, {});
  p.upper.assign(n, {});
  p.diag.assign(n, 0);
  const auto filled = [&](int i, int j) { return s[idx(p.prow[i], p.pcol[j])] != 0; };
  int next = 0;
  for (int k = 0; k < n; ++k)
    for (int i = k + 1; i < n; ++i)
      if (filled(i, k)) {
        p.position[idx(i, k)] = next++;
        p.lower[k].push_back(i);
      }
  for (int k = 0; k < n; ++k)
    for (int j = k + 1; j < n; ++j)
      if (filled(k, j)) {
        p.position[idx(k, j)] = next++;
        p.upper[k].push_back(j);
      }
  for (int k = 0; k < n; ++k) p.position[idx(k, k)] = p.diag[k] = next++;
  p.values = next;
  return p;
}

}  // namespace mbkin
