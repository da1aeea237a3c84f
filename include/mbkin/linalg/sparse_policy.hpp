#pragma once
/// \file
/// \brief The sparse linear-algebra policy: LU over the compile-time pattern of \f$\Phi_q\f$, with the
///        ordering and fill analysed once and numeric refactorizations that reuse them.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "condition.hpp"
#include "elimination.hpp"
#include "markowitz.hpp"

namespace mbkin {

/// \brief Sparse LU for the Jacobian of a System, exploiting the entry pattern the compiler knows.
///
/// The solver hands the pattern over once (setPattern). The first factorize() runs the analysis:
/// Markowitz ordering with threshold partial pivoting (|pivot| >= kPivotThreshold of the largest
/// candidate in its column) on the actual values. It fixes the row and column permutations and the
/// fill of L and U, and compiles the elimination into flat lists of positions in a packed array of
/// the factors. Every later factorize() is a numeric refactorization along that fixed pivot sequence:
/// no search, no allocation, only the multiply-adds of the fill pattern.
/// When a refactorization shows element growth (a multiplier above kGrowthLimit) or a zero pivot,
/// the analysis is redone at the current values: stability is checked, not assumed.
///
/// Entries of the compile-time pattern that are zero when the analysis runs (a planar mechanism
/// modelled in 3D has many: every out-of-plane term, which round-off keeps at 1e-26 or so rather
/// than exactly 0) get a second, sparser plan that leaves them out. "Zero" means at most
/// kNegligible times the largest entry of the analysed Jacobian at the analysis; later, the sum of
/// their magnitudes must stay below kNegligibleDrift times that entry (the margin keeps an entry
/// that hovers near the first bound from flipping plans): leaving them out perturbs Phi_q a hundred
/// times less than the factorization's own round-off (about 1e-16 relative) does. Each
/// refactorization first checks that those entries are still that small; if so it runs the sparser
/// plan (the backhoe: 115 multiply-adds instead of 817), otherwise the structural plan, which is
/// valid for every value. Neither case allocates. useNumericZeros(false) keeps to the structural plan.
///
/// Products with \f$\Phi_q\f$ (the residual of iterative refinement) run over the pattern too.
/// Same members as EigenPolicy, plus setPattern(); dense policies simply lack it.
/// (A class template only so that its member functions, and the Eigen code they use, are compiled
/// in the units that call them rather than in every unit that includes this header; use the
/// alias SparseLUPolicy.)
template <class = void>
class BasicSparseLUPolicy {
 public:
  /// \brief The policy's name, as the command-line tools and benchmarks spell it.
  static constexpr const char* kName = "sparse";
  /// \brief Threshold of the partial pivoting in the analysis.
  static constexpr double kPivotThreshold = 0.1;
  /// \brief A refactorization whose largest multiplier exceeds this triggers a new analysis.
  static constexpr double kGrowthLimit = 1e3;
  /// \brief Entries at most this times the largest entry of the analysed Jacobian count as zero.
  static constexpr double kNegligible = 1e-20;
  /// \brief ... and keep counting as zero while the sum of their magnitudes stays below this times that entry.
  static constexpr double kNegligibleDrift = 1e-18;
  /// \brief A refactorization costs about what a solve does: the solver refactorizes at the converged
  ///        position instead of refining the velocity and acceleration solves against older factors.
  static constexpr bool kCheapFactorization = true;

  /// \brief Prepares for n x n systems with a dense pattern (when no pattern is given).
  void resize(int n) {
    std::vector<std::pair<int, int>> all;
    for (int c = 0; c < n; ++c)
      for (int r = 0; r < n; ++r) all.emplace_back(r, c);
    setStructure(n, all);
  }

  /// \brief Takes the structural pattern of \f$\Phi_q\f$: any range of entries with members row, col.
  template <class Entries>
  void setPattern(int n, const Entries& entries) {
    std::vector<std::pair<int, int>> rc;
    for (const auto& e : entries) rc.emplace_back(e.row, e.col);
    setStructure(n, rc);
  }

  /// \brief LU-factorizes \p J (only its pattern entries are read).
  /// \return an estimate of the reciprocal condition number of \p J (0 when singular)
  double factorize(const Eigen::MatrixXd& J) {
    factored_ = false;
    handedOut_ = Handed::None;
    if (!analysed_ || !refactorWithBestPlan(J)) {
      if (!analyse(J)) return 0.0;
    }
    factored_ = true;
    preferNumeric_ = numericActive_;
    return conditionEstimate(J);
  }

  /// \brief The policy takes \f$\Phi_q\f$ straight into its factor storage: the solver has the
  ///        system write the pattern's entries where jacobianSlots() says, then calls
  ///        factorizeInPlace(). No dense matrix is written or read on that path.
  static constexpr bool kFactorsInPlace = true;
  /// \brief factorizeInPlace() could not factorize without the dense \f$\Phi_q\f$: before the first
  ///        analysis, when the pivot sequence fails (a zero pivot, growth: the analysis must be
  ///        redone) and when the condition estimate needs the norm of \f$\Phi_q\f$ (a pivot ratio
  ///        below 1e-6). The caller then evaluates \f$\Phi_q\f$ densely and calls factorize().
  static constexpr double kNeedsMatrix = -1.0;

  /// \brief Where the next evaluation must write \f$\Phi_q\f$: entry n of the pattern (in the order
  ///        setPattern() received it) goes to first[second[n]]. The storage is the factors' own, so
  ///        the kept factors are gone from here on, until factorizeInPlace() or factorize().
  ///
  /// The storage belongs to the plan the last factorization found usable: the sparser one while
  /// the numeric zeros hold (the entries it leaves out land in a contiguous sink, where
  /// factorizeInPlace() checks them), else the structural one. Before the first analysis, a
  /// staging area.
  std::pair<double*, const int*> jacobianSlots() {
    factored_ = false;
    if (!analysed_) {
      handedOut_ = Handed::Staging;
      return {staging_.data(), stagingIndex_.data()};
    }
    Plan& p = (preferNumeric_ && !dropped_.empty()) ? numeric_ : structural_;
    handedOut_ = (&p == &numeric_) ? Handed::Numeric : Handed::Structural;
    return {p.values.data(), p.target.data()};
  }

  /// \brief LU-factorizes the \f$\Phi_q\f$ that was written into jacobianSlots(), in place.
  /// \return the reciprocal condition estimate, or kNeedsMatrix (see there; then call factorize()).
  ///
  /// Along the sparser plan when the entries it leaves out are still negligible (their sum, read
  /// from the sink in one pass); otherwise the entries move to the structural plan's storage, which
  /// is valid for every value, and the next evaluation writes there, until a structural
  /// refactorization finds the left-out entries negligible again.
  double factorizeInPlace() {
    factored_ = false;
    const Handed handed = handedOut_;
    handedOut_ = Handed::None;
    if (!analysed_ || handed == Handed::None || handed == Handed::Staging) return kNeedsMatrix;
    bool ok;
    if (handed == Handed::Numeric && sinkNegligible()) {
      numericActive_ = true;
      ok = numeric_.refactorInPlace();
    } else {
      if (handed == Handed::Numeric) {  // the left-out entries grew: to the structural storage
        for (std::size_t e = 0; e < numeric_.target.size(); ++e)
          structural_.values[structural_.target[e]] = numeric_.values[numeric_.target[e]];
        preferNumeric_ = false;
      } else if (!dropped_.empty()) {
        preferNumeric_ = droppedNegligible(structural_.values.data(), droppedEntries_.data(), structural_.target.data());
      }
      numericActive_ = false;
      ok = structural_.refactorInPlace();
    }
    if (!ok) return kNeedsMatrix;
    const Plan& p = active();
    const double ratio = p.pivotMin / p.pivotMax;
    if (!(ratio > kRatioShortcut)) return kNeedsMatrix;
    factored_ = true;
    return std::min(1.0, ratio);
  }

  /// \brief Whether entries that are exactly zero at the analysis may be left out (default true);
  ///        takes effect at the next analysis.
  void useNumericZeros(bool on) {
    numericZeros_ = on;
    analysed_ = false;
  }

  /// \brief x = J^{-1} b with the factors of the last factorize().
  /// After a factorization that failed (returned 0), x is all NaN: there are no factors to use.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
    if (!factored_) {
      x.setConstant(n_, std::numeric_limits<double>::quiet_NaN());
      return;
    }
    active().solve(b, y_, z_, x);  // y_, z_ are private: never b or x, which may be one vector
  }

  /// \brief x = J^{-T} b with the factors of the last factorize() (all NaN without factors).
  void solveTransposed(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
    if (!factored_) {
      x.setConstant(n_, std::numeric_limits<double>::quiet_NaN());
      return;
    }
    active().solveTransposed(b, hw_, x);
  }

  /// \brief Computes and keeps the dense J^{-1} (n sparse solves), for applyInverse().
  double invert(const Eigen::MatrixXd& J) {
    const double rc = factorize(J);
    if (rc <= 0.0) return rc;
    inverse_.resize(n_, n_);
    hx_.setZero();
    for (int j = 0; j < n_; ++j) {
      hx_[j] = 1.0;
      solve(hx_, hy_);
      inverse_.col(j) = hy_;
      hx_[j] = 0.0;
    }
    return rc;
  }

  /// \brief x = J^{-1} b by the kept inverse.
  void applyInverse(const Eigen::VectorXd& b, Eigen::VectorXd& x) const { x.noalias() = inverse_ * b; }

  /// \brief y = A x over the pattern of \f$\Phi_q\f$ when A has the pattern's shape, dense otherwise.
  void multiply(const Eigen::MatrixXd& A, const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
    if (A.rows() != n_ || A.cols() != n_) {
      y.noalias() = A * x;
      return;
    }
    y.resize(n_);
    const double* a = A.data();
    for (int r = 0; r < n_; ++r) {
      double s = 0.0;
      for (int e = rowStart_[r]; e < rowStart_[r + 1]; ++e) s += a[rowEntry_[e]] * x[rowCol_[e]];
      y[r] = s;
    }
  }

  /// \brief C = A B (dense; the sparse policy has no business with general products).
  void multiply(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, Eigen::MatrixXd& C) const { C.noalias() = A * B; }

  /// \brief Non-zeros of L + U of the plan the last factorization used (fill and the diagonal
  ///        included, the unit diagonal of L not).
  int factorNonZeros() const { return active().packed; }
  /// \brief Structural non-zeros of the pattern of \f$\Phi_q\f$.
  int patternNonZeros() const { return static_cast<int>(rowEntry_.size()); }
  /// \brief Pattern entries that were exactly zero at the analysis (left out by the sparser plan).
  int numericZeros() const { return static_cast<int>(dropped_.size()); }
  /// \brief True when the last factorization ran the sparser plan (the numeric zeros held).
  bool numericPlanActive() const { return analysed_ && numericActive_ && !dropped_.empty(); }
  /// \brief How many times the analysis (ordering and pivoting) ran.
  int analyses() const { return analyses_; }
  /// \brief Multiply-adds of one numeric refactorization with the plan the last factorization used.
  long refactorOperations() const { return static_cast<long>(active().updTarget.size()); }
  /// \brief Multiply-adds of one refactorization with the structural plan.
  long structuralRefactorOperations() const { return static_cast<long>(structural_.updTarget.size()); }


 private:
  // One elimination plan: a pivot sequence, the layout of the packed factors, and the position lists
  // that the refactorization and the solves replay.
  struct Plan {
    int n = 0;
    std::vector<int> prow, pcol;                        // pivot k is J(prow[k], pcol[k])
    std::vector<int> diag, lRowStart, lCol, uStart, uCol;  // the packed factors' layout: L and U row by row
    std::vector<int> lStart, lColPos, lRow;  // L column by column: the packed positions and rows of its entries
    std::vector<int> uColJ;  // the columns of U as columns of J (the solve's column permutation folded in)
    std::vector<int> fill, scatterFrom, scatterTo, updTarget;
    struct Update {  // what the refactorization reads of a pivot that updates later rows, in one place
      int diag, urow, width, l0, l1;  // its packed diagonal, U row (start, width), L column (lColPos range)
    };
    std::vector<Update> updates;  // the pivots whose L column and U row both have entries, in order
    std::vector<double> values;  // L, then U, then the diagonal (`packed` in all); then the sink of left-out entries
    std::vector<double> invDiag;
    std::vector<int> target;     // where pattern entry n lives in `values` (in the sink when left out)
    int packed = 0;
    double pivotMin = 0.0, pivotMax = 0.0;  // smallest and largest |u_kk| of the last refactorization

    // Numeric LU along the fixed pivot sequence; false when it shows growth (a multiplier above
    // kGrowthLimit), a zero pivot or a non-finite factor.
    //
    // L is kept unscaled: its packed entries are those of L D (D = diag(U)), the column of each
    // pivot as elimination left it, and the solves divide by the pivot once per column instead of
    // the factorization once per entry. Only pivots whose L column and U row are both non-empty
    // update anything (`updates`); their multipliers l = a_ik / u_kk live in registers, with the
    // largest |l| kept on the way for the growth check. The L columns of the other pivots (an empty
    // U row) take part in no update, so their size is no growth: the solve's product with them is a
    // triangular solve, backward stable for any size of its entries. A U row holds one to three
    // entries for most pivots of a mechanism's Jacobian, so those widths have their own loops with
    // the row in registers: the update of one L entry is then a few multiply-adds at listed
    // positions, with no inner loop. (No update of step k writes into row k of U or column k of L,
    // so holding them in registers is exact.) Finiteness is checked in one flat pass over the
    // factors at the end (a sum, which NaN and inf propagate into).
    bool refactor(const double* a) {
      double* v = values.data();
      {
        const int* from = scatterFrom.data();
        const int* to = scatterTo.data();
        const std::size_t m = scatterFrom.size();
        std::size_t e = 0;
        for (; e + 4 <= m; e += 4) {
          const double a0 = a[from[e]], a1 = a[from[e + 1]], a2 = a[from[e + 2]], a3 = a[from[e + 3]];
          v[to[e]] = a0;
          v[to[e + 1]] = a1;
          v[to[e + 2]] = a2;
          v[to[e + 3]] = a3;
        }
        for (; e < m; ++e) v[to[e]] = a[from[e]];
      }
      return refactorInPlace();
    }

    // The same on the entries already in `values` (written there through `target`).
    bool refactorInPlace() {
      double* v = values.data();
      {
        const int* fl = fill.data();
        const std::size_t m = fill.size();
        std::size_t e = 0;
        for (; e + 4 <= m; e += 4) {
          v[fl[e]] = 0.0;
          v[fl[e + 1]] = 0.0;
          v[fl[e + 2]] = 0.0;
          v[fl[e + 3]] = 0.0;
        }
        for (; e < m; ++e) v[fl[e]] = 0.0;
      }
      const int* t = updTarget.data();
      const int* cp = lColPos.data();
      const int* dg = diag.data();
      double growth = 0.0;  // the largest |multiplier|; NaN is caught by the sum below
      for (const Update& st : updates) {
        const double piv = v[st.diag];
        if (!(std::abs(piv) > 0.0)) return false;
        const double inv = 1.0 / piv;
        const double* __restrict__ urow = v + st.urow;
        const int width = st.width;
        const int e0 = st.l0, e1 = st.l1;  // the pivot's column of L: positions cp[e0..e1)
        switch (width) {
          case 1: {
            const double u0 = urow[0];
            for (int e = e0; e < e1; ++e, t += 1) {
              const double l = v[cp[e]] * inv;
              growth = std::max(growth, std::abs(l));
              v[t[0]] -= l * u0;
            }
            break;
          }
          case 2: {
            const double u0 = urow[0], u1 = urow[1];
            for (int e = e0; e < e1; ++e, t += 2) {
              const double l = v[cp[e]] * inv;
              growth = std::max(growth, std::abs(l));
              v[t[0]] -= l * u0;
              v[t[1]] -= l * u1;
            }
            break;
          }
          case 3: {
            const double u0 = urow[0], u1 = urow[1], u2 = urow[2];
            for (int e = e0; e < e1; ++e, t += 3) {
              const double l = v[cp[e]] * inv;
              growth = std::max(growth, std::abs(l));
              v[t[0]] -= l * u0;
              v[t[1]] -= l * u1;
              v[t[2]] -= l * u2;
            }
            break;
          }
          default:
            for (int e = e0; e < e1; ++e, t += width) {
              const double l = v[cp[e]] * inv;
              growth = std::max(growth, std::abs(l));
              for (int u = 0; u < width; ++u) v[t[u]] -= l * urow[u];
            }
        }
      }
      // the diagonal is stored last and contiguously: its reciprocals, and the extreme pivots for
      // the condition estimate, as vectorized array operations (Eigen's packets)
      const Eigen::Map<const Eigen::ArrayXd> d(v + dg[0], n);
      Eigen::Map<Eigen::ArrayXd>(invDiag.data(), n) = d.inverse();
      pivotMin = d.abs().minCoeff();
      pivotMax = d.abs().maxCoeff();
      if (!(pivotMin > 0.0) || !(growth <= kGrowthLimit)) return false;
      // the finiteness of every factor: a sum (vectorized, in independent chains), which NaN and
      // inf propagate into; a NaN pivot, which the extremes above may skip, is caught here too
      return std::isfinite(Eigen::Map<const Eigen::ArrayXd>(v, packed).sum());
    }

    // x = J^{-1} b with the factors: y = L^{-1} P b, x = Q U^{-1} y. Both sweeps go row by row
    // with the sum in a register; the row permutation is read where b is read and the column
    // permutation folded into U's column list (uColJ), so that neither costs a pass. \p y and \p z
    // are work vectors (y and y_k / u_kk, in pivot order); \p x may be \p b.
    void solve(const Eigen::VectorXd& b, Eigen::VectorXd& y, Eigen::VectorXd& z, Eigen::VectorXd& x) const {
      y.resize(n);
      z.resize(n);
      const double* v = values.data();
      const double* bb = b.data();
      double* yy = y.data();
      double* zz = z.data();
      const int* lrs = lRowStart.data();
      const int* lc = lCol.data();
      const int* pr = prow.data();
      const double* idg = invDiag.data();
      for (int i = 0; i < n; ++i) {  // L = (L D) D^{-1}: the packed L D, times z_j = y_j / u_jj
        double sum = bb[pr[i]];
        const int e1 = lrs[i + 1];
        for (int e = lrs[i]; e < e1; ++e) sum -= v[e] * zz[lc[e]];
        yy[i] = sum;
        zz[i] = sum * idg[i];
      }
      x.resize(n);
      double* xx = x.data();
      const int* ucol = uColJ.data();
      const int* us = uStart.data();
      const int* pc = pcol.data();
      const int u00 = us[0];
      for (int k = n - 1; k >= 0; --k) {
        double sum = yy[k];
        const int u1 = us[k + 1];
        for (int u = us[k]; u < u1; ++u) sum -= v[u] * xx[ucol[u - u00]];
        xx[pc[k]] = sum * idg[k];
      }
    }

    // z = J^{-T} b: with J = P^T L U Q^T, J^T = Q U^T L^T P.
    void solveTransposed(const Eigen::VectorXd& b, Eigen::VectorXd& w, Eigen::VectorXd& z) const {
      const double* v = values.data();
      for (int k = 0; k < n; ++k) w[k] = b[pcol[k]];
      for (int k = 0; k < n; ++k) {  // U^T: forward, row k of U scatters into later entries
        w[k] *= invDiag[k];
        for (int u = uStart[k]; u < uStart[k + 1]; ++u) w[uCol[static_cast<std::size_t>(u - uStart[0])]] -= v[u] * w[k];
      }
      for (int k = n - 1; k >= 0; --k) {  // L^T = D^{-1} (L D)^T: backward
        double s = 0.0;
        for (int e = lStart[k]; e < lStart[k + 1]; ++e)
          s += v[lColPos[static_cast<std::size_t>(e)]] * w[lRow[static_cast<std::size_t>(e)]];
        w[k] -= s * invDiag[k];
      }
      z.resize(n);
      for (int k = 0; k < n; ++k) z[prow[k]] = w[k];
    }
  };

  // the plan of the kept factors
  const Plan& active() const { return numericActive_ ? numeric_ : structural_; }

  std::size_t dense(int r, int c) const { return static_cast<std::size_t>(c) * n_ + static_cast<std::size_t>(r); }

  void setStructure(int n, const std::vector<std::pair<int, int>>& rc) {
    n_ = n;
    structure_.assign(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
    for (const auto& [r, c] : rc) structure_[dense(r, c)] = 1;
    rowStart_.assign(static_cast<std::size_t>(n) + 1, 0);
    rowEntry_.clear();
    rowCol_.clear();
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c)
        if (structure_[dense(r, c)]) {
          rowEntry_.push_back(static_cast<int>(dense(r, c)));
          rowCol_.push_back(c);
        }
      rowStart_[static_cast<std::size_t>(r) + 1] = static_cast<int>(rowEntry_.size());
    }
    entries_ = rc;
    staging_.assign(rc.size(), 0.0);
    stagingIndex_.resize(rc.size());
    for (std::size_t e = 0; e < rc.size(); ++e) stagingIndex_[e] = static_cast<int>(e);
    handedOut_ = Handed::None;
    y_.resize(n);
    z_.resize(n);
    hx_.resize(n);
    hy_.resize(n);
    hz_.resize(n);
    hw_.resize(n);
    analysed_ = false;
    factored_ = false;
    numericActive_ = false;
  }

  // The sparser plan when the numeric zeros of the analysis still hold, else the structural one.
  bool refactorWithBestPlan(const Eigen::MatrixXd& J) {
    const double* a = J.data();
    if (!dropped_.empty()) {
      // The sum of the dropped entries' magnitudes (a bound on the perturbation the sparser plan
      // makes), in four independent chains: one chain is latency-bound. NaN and inf make it fail.
      const int* dr = dropped_.data();
      const std::size_t m = dropped_.size();
      double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
      std::size_t e = 0;
      for (; e + 4 <= m; e += 4) {
        s0 += std::abs(a[dr[e]]);
        s1 += std::abs(a[dr[e + 1]]);
        s2 += std::abs(a[dr[e + 2]]);
        s3 += std::abs(a[dr[e + 3]]);
      }
      for (; e < m; ++e) s0 += std::abs(a[dr[e]]);
      const bool zeros = (s0 + s1) + (s2 + s3) <= negligible_;
      if (zeros && numeric_.refactor(a)) {
        numericActive_ = true;
        return true;
      }
    }
    numericActive_ = false;
    return structural_.refactor(a);
  }

  // Builds the structural plan and, when pattern entries of J are exactly zero, the sparser one.
  bool analyse(const Eigen::MatrixXd& J) {
    ++analyses_;
    analysed_ = false;
    numericActive_ = false;
    dropped_.clear();
    if (!plan(J, structure_, structural_)) return false;
    if (numericZeros_) {
      std::vector<char> s = structure_;
      std::vector<int> zeros;
      double largest = 0.0;
      for (std::size_t e = 0; e < s.size(); ++e)
        if (s[e]) largest = std::max(largest, std::abs(J.data()[e]));
      negligible_ = kNegligibleDrift * largest;
      for (std::size_t e = 0; e < s.size(); ++e)
        if (s[e] && std::abs(J.data()[e]) <= kNegligible * largest) {
          s[e] = 0;
          zeros.push_back(static_cast<int>(e));
        }
      if (!zeros.empty() && plan(J, s, numeric_)) {
        dropped_ = std::move(zeros);
        droppedEntries_.clear();
        for (std::size_t e = 0; e < entries_.size(); ++e)
          if (!s[dense(entries_[e].first, entries_[e].second)]) droppedEntries_.push_back(static_cast<int>(e));
      }
    }
    analysed_ = true;
    if (refactorWithBestPlan(J)) return true;
    analysed_ = false;
    return false;
  }

  // Markowitz pivoting with a threshold on the values of J over the pattern s; records the pivot
  // sequence and fill, and compiles the elimination into position lists over the packed factors.
  bool plan(const Eigen::MatrixXd& J, std::vector<char> s, Plan& p) const {
    const int n = n_;
    Eigen::MatrixXd w = Eigen::MatrixXd::Zero(n, n);
    const std::vector<char> pattern = s;
    for (int c = 0; c < n; ++c)
      for (int r = 0; r < n; ++r)
        if (s[dense(r, c)]) w(r, c) = J(r, c);
    if (detail::markowitzPivots(n, s, w, kPivotThreshold, p.prow, p.pcol) < n) return false;
    compile(s, pattern, p);
    return true;
  }

  // Lays out the factors in pivot positions (detail::layOutFactors: L row by row, U row by row,
  // diagonal apart, the layout EliminationPlan has too) and records every position the
  // refactorization and the solves touch. s: the pattern with fill; pattern: the entries read from J.
  void compile(const std::vector<char>& s, const std::vector<char>& pattern, Plan& p) const {
    const int n = n_;
    p.n = n;
    detail::PackedLayout lay;
    detail::layOutFactors(n, s, p.prow, p.pcol, lay);
    const auto at = [&lay](int i, int j) { return lay.at(i, j); };
    const int next = lay.packed;
    p.diag = std::move(lay.diag);
    p.lRowStart = std::move(lay.lRowStart);
    p.lCol = std::move(lay.lCol);
    p.lStart = std::move(lay.lStart);
    p.lColPos = std::move(lay.lColPos);
    p.lRow = std::move(lay.lRow);
    p.uStart = std::move(lay.uStart);
    p.uCol = std::move(lay.uCol);
    p.uColJ.resize(p.uCol.size());
    for (std::size_t u = 0; u < p.uCol.size(); ++u) p.uColJ[u] = p.pcol[p.uCol[u]];
    p.updates.clear();
    for (int k = 0; k < n; ++k)
      if (p.lStart[k + 1] > p.lStart[k] && p.uStart[k + 1] > p.uStart[k])
        p.updates.push_back({p.diag[k], p.uStart[k], p.uStart[k + 1] - p.uStart[k], p.lStart[k], p.lStart[k + 1]});
    p.packed = next;
    p.invDiag.assign(static_cast<std::size_t>(n), 0.0);
    // where each entry of J goes, and which positions are fill (zeroed before the scatter)
    const std::vector<int>& rpos = lay.rowPivot;
    const std::vector<int>& cpos = lay.colPivot;
    p.scatterFrom.clear();
    p.scatterTo.clear();
    p.fill.clear();
    for (int c = 0; c < n; ++c)
      for (int r = 0; r < n; ++r) {
        if (!s[dense(r, c)]) continue;
        const int to = at(rpos[r], cpos[c]);
        if (pattern[dense(r, c)]) {
          p.scatterFrom.push_back(static_cast<int>(dense(r, c)));
          p.scatterTo.push_back(to);
        } else {
          p.fill.push_back(to);
        }
      }
    // where each pattern entry is written by an in-place evaluation: its packed position, or the
    // next slot of the sink after the factors when this plan leaves it out
    p.target.resize(entries_.size());
    int sink = next;
    for (std::size_t e = 0; e < entries_.size(); ++e) {
      const auto [r, c] = entries_[e];
      p.target[e] = pattern[dense(r, c)] ? at(rpos[r], cpos[c]) : sink++;
    }
    p.values.assign(static_cast<std::size_t>(sink), 0.0);
    // the elimination: for pivot k, each L entry (i, k) updates row i at the columns of U row k
    p.updTarget.clear();
    for (int k = 0; k < n; ++k)
      for (int e = p.lStart[k]; e < p.lStart[k + 1]; ++e) {
        const int i = p.lRow[static_cast<std::size_t>(e)];
        for (int u = p.uStart[k]; u < p.uStart[k + 1]; ++u) {
          const int j = p.uCol[static_cast<std::size_t>(u - p.uStart[0])];
          p.updTarget.push_back(at(i, j));
        }
      }
  }

  // The sink of the sparser plan (the left-out entries, contiguous after its factors) still
  // negligible: the sum of magnitudes (vectorized); NaN and inf fail.
  bool sinkNegligible() const {
    const int m = static_cast<int>(numeric_.values.size()) - numeric_.packed;
    return Eigen::Map<const Eigen::ArrayXd>(numeric_.values.data() + numeric_.packed, m).abs().sum() <= negligible_;
  }
  // The same for the left-out entries where the structural plan stores them.
  bool droppedNegligible(const double* v, const int* entries, const int* target) const {
    double sum[4] = {0.0, 0.0, 0.0, 0.0};
    const std::size_t m = droppedEntries_.size();
    std::size_t e = 0;
    for (; e + 4 <= m; e += 4)
      for (int c = 0; c < 4; ++c) sum[c] += std::abs(v[target[entries[e + c]]]);
    for (; e < m; ++e) sum[0] += std::abs(v[target[entries[e]]]);
    return (sum[0] + sum[1]) + (sum[2] + sum[3]) <= negligible_;
  }

  // Pivot ratio min|u_kk| / max|u_kk| as a cheap indicator; when it is small, Hager's 1-norm
  // estimate decides, so that a merely badly scaled matrix is not called singular.
  double conditionEstimate(const Eigen::MatrixXd& J) const {
    const Plan& p = active();
    const double lo = p.pivotMin, hi = p.pivotMax;  // of the refactorization that made the factors
    if (!(hi > 0.0) || !std::isfinite(lo)) return 0.0;
    const double ratio = lo / hi;
    if (ratio > kRatioShortcut) return std::min(1.0, ratio);
    double normJ = 0.0;
    for (int c = 0; c < n_; ++c) {
      double sum = 0.0;
      for (int r = 0; r < n_; ++r)
        if (structure_[dense(r, c)]) sum += std::abs(J(r, c));
      normJ = std::max(normJ, sum);
    }
    const double inv = detail::inverseNorm1([&](const Eigen::VectorXd& b, Eigen::VectorXd& x) { solve(b, x); },
                                            [&](const Eigen::VectorXd& b, Eigen::VectorXd& x) {
                                              p.solveTransposed(b, hw_, x);
                                            },
                                            hx_, hy_, hz_);
    return detail::reciprocal(normJ, inv);
  }

  static constexpr double kRatioShortcut = 1e-6;  // pivot ratios above this are the condition estimate
  // which storage jacobianSlots() handed out last
  enum class Handed { None, Staging, Structural, Numeric };

  int n_ = 0;
  std::vector<std::pair<int, int>> entries_;  // the pattern in the order setPattern() gave it
  std::vector<double> staging_;               // in-place writes before the first analysis
  std::vector<int> stagingIndex_;
  std::vector<int> droppedEntries_;           // pattern entries the sparser plan leaves out
  Handed handedOut_ = Handed::None;
  bool preferNumeric_ = false;                // the next in-place evaluation goes to the sparser plan
  bool analysed_ = false;
  bool factored_ = false;  // the last factorize() succeeded: the factors may be used
  int analyses_ = 0;
  bool numericZeros_ = true;
  std::vector<char> structure_;                    // pattern of J, dense flags
  std::vector<int> rowStart_, rowEntry_, rowCol_;  // pattern of J row by row, for products
  std::vector<int> dropped_;                       // dense positions of the numeric zeros
  double negligible_ = 0.0;                        // what still counts as zero: kNegligibleDrift max|J|
  Plan structural_, numeric_;
  bool numericActive_ = false;                     // the kept factors are the sparser plan's
  mutable Eigen::VectorXd y_, z_, hx_, hy_, hz_, hw_;  // work vectors: no allocation after setPattern
  Eigen::MatrixXd inverse_;
};

/// \brief The sparse policy (see BasicSparseLUPolicy).
using SparseLUPolicy = BasicSparseLUPolicy<>;

}  // namespace mbkin
