#pragma once
/// \file
/// \brief A fixed sparse LU elimination of \f$\Phi_q\f$ as a plan: the pivot sequence, the fill and a
///        packed layout of the factors, chosen once on the host at a nominal pose, for code generators
///        that replay it pose after pose (mbkin/opencl/batch.hpp emits it as straight-line OpenCL C);
///        and the packed layout itself, which SparseLUPolicy lays its factors out by too.
///
/// The analysis is Markowitz ordering with threshold partial pivoting on the values of a nominal
/// Jacobian (markowitz.hpp), the choice SparseLUPolicy makes on its first factorization, and the
/// layout is the one its factors have (detail::layOutFactors). A plan replayed at another pose is
/// only as stable as its pivots are there: code that replays it must watch the growth of the
/// multipliers and hand a pose whose pivots degrade to a solver that can pivot again.

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "markowitz.hpp"

namespace mbkin {

namespace detail {

/// \brief Where the entries of LU factors live in one packed array, in pivot coordinates (i, j):
///        pivot k is the entry (prow[k], pcol[k]) of the original matrix, L is unit lower (below the
///        diagonal) and U the diagonal and above.
///
/// Layout: L row by row (row i's entries left of the diagonal, by column), then U row by row right
/// of the diagonal (by column), then the diagonal, contiguous. The same entries of L are listed
/// column by column too, for an elimination that goes pivot by pivot.
struct PackedLayout {
  int n = 0;       ///< matrix size
  int packed = 0;  ///< packed entries (L + U, fill and diagonal included)
  std::vector<int> rowPivot, colPivot;  ///< inverse permutations: rowPivot[prow[k]] = k, colPivot[pcol[k]] = k
  std::vector<int> position;   ///< n x n, pivot coordinates (column-major): packed position or -1
  std::vector<int> diag;       ///< packed position of pivot k
  std::vector<int> lRowStart;  ///< L row i occupies packed positions lRowStart[i] .. lRowStart[i + 1] - 1
  std::vector<int> lCol;       ///< ... and lCol[e] is the pivot column of packed L entry e (ascending in a row)
  std::vector<int> lStart;     ///< L column k is entries lStart[k] .. lStart[k + 1] - 1 of lRow and lColPos
  std::vector<int> lRow;       ///< pivot row of each entry of L, column by column (ascending in a column)
  std::vector<int> lColPos;    ///< packed position of each entry of L, column by column
  std::vector<int> uStart;     ///< U row k right of the diagonal occupies uStart[k] .. uStart[k + 1] - 1
  std::vector<int> uCol;       ///< pivot column of U entry u, at index u - uStart[0] (ascending in a row)

  /// \brief Packed position of pivot-coordinate entry (i, j), or -1 when structurally zero.
  int at(int i, int j) const { return position[static_cast<std::size_t>(j) * n + static_cast<std::size_t>(i)]; }
};

/// \brief Lays out the factors of the elimination with pivot sequence (\p prow, \p pcol) of an
///        n x n matrix whose pattern with the fill is \p s (dense column-major flags, as
///        markowitzPivots() leaves it). The one layout of SparseLUPolicy and of EliminationPlan.
inline void layOutFactors(int n, const std::vector<char>& s, const std::vector<int>& prow, const std::vector<int>& pcol,
                          PackedLayout& lay) {
  const auto dense = [n](int r, int c) { return static_cast<std::size_t>(c) * n + static_cast<std::size_t>(r); };
  const auto filled = [&](int i, int j) { return s[dense(prow[i], pcol[j])] != 0; };
  lay.n = n;
  lay.rowPivot.assign(n, 0);
  lay.colPivot.assign(n, 0);
  for (int k = 0; k < n; ++k) {
    lay.rowPivot[prow[k]] = k;
    lay.colPivot[pcol[k]] = k;
  }
  lay.position.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), -1);
  const auto at = [&](int i, int j) -> int& { return lay.position[dense(i, j)]; };
  int next = 0;
  lay.diag.assign(n, 0);
  lay.lRowStart.assign(n + 1, 0);
  lay.uStart.assign(n + 1, 0);
  lay.lCol.clear();
  lay.uCol.clear();
  for (int i = 0; i < n; ++i) {  // L, row i left of the diagonal
    lay.lRowStart[i] = next;
    for (int j = 0; j < i; ++j)
      if (filled(i, j)) {
        at(i, j) = next++;
        lay.lCol.push_back(j);
      }
  }
  lay.lRowStart[n] = next;
  lay.lStart.assign(n + 1, 0);  // the same entries column by column
  lay.lColPos.clear();
  lay.lRow.clear();
  for (int k = 0; k < n; ++k) {
    lay.lStart[k] = static_cast<int>(lay.lColPos.size());
    for (int i = k + 1; i < n; ++i)
      if (filled(i, k)) {
        lay.lColPos.push_back(at(i, k));
        lay.lRow.push_back(i);
      }
  }
  lay.lStart[n] = static_cast<int>(lay.lColPos.size());
  for (int k = 0; k < n; ++k) {  // U, row k right of the diagonal
    lay.uStart[k] = next;
    for (int j = k + 1; j < n; ++j)
      if (filled(k, j)) {
        at(k, j) = next++;
        lay.uCol.push_back(j);
      }
  }
  lay.uStart[n] = next;
  for (int k = 0; k < n; ++k) at(k, k) = lay.diag[k] = next++;
  lay.packed = next;
}

}  // namespace detail

/// \brief The elimination plan of an n x n sparse matrix with a fixed pattern.
///
/// Pivot k is the entry (prow[k], pcol[k]) of the original matrix; in pivot coordinates (i, j) the
/// factors L (unit lower, below the diagonal) and U (the diagonal and above) occupy the packed
/// positions at(i, j), laid out as SparseLUPolicy lays out its factors (detail::PackedLayout: L row
/// by row, then U row by row right of the diagonal, then the diagonal).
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
/// \throws ModelError when \p J is structurally or numerically singular on the pattern (the model
///         cannot be replayed from this nominal pose)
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
    throw ModelError("mbkin::analyseElimination: the matrix is singular at the nominal pose (pivot " +
                     std::to_string(k) + " of " + std::to_string(n) + " has no candidate)");
  detail::PackedLayout lay;
  detail::layOutFactors(n, s, p.prow, p.pcol, lay);
  p.rowPivot = std::move(lay.rowPivot);
  p.colPivot = std::move(lay.colPivot);
  p.position = std::move(lay.position);
  p.diag = std::move(lay.diag);
  p.values = lay.packed;
  p.lower.assign(n, {});
  p.upper.assign(n, {});
  for (int c = 0; c < n; ++c) {
    p.lower[c].assign(lay.lRow.begin() + lay.lStart[c], lay.lRow.begin() + lay.lStart[c + 1]);
    const int u0 = lay.uStart[c] - lay.uStart[0], u1 = lay.uStart[c + 1] - lay.uStart[0];
    p.upper[c].assign(lay.uCol.begin() + u0, lay.uCol.begin() + u1);
  }
  return p;
}

}  // namespace mbkin
