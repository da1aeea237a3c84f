#pragma once
// A linear-algebra policy over SuiteSparse KLU: a peer for the backhoe_step benchmark only (issue #7
// asks for mbkin's own elimination and a well-kept library measured side by side). Not part of the
// library: mbkin does not depend on SuiteSparse.
//
// KLU analyses the pattern once (BTF, then AMD on each block), factorizes with partial pivoting the
// first time (klu_factor), and refactorizes with the same pivots afterwards (klu_refactor), which is
// how it is meant to be used for a sequence of matrices of one pattern (circuit simulation). The
// pattern it gets:
//   - KluPolicy(true), the default: the pattern entries that are not zero in the first Jacobian it
//     factorizes (mbkin's sparse policy leaves out the same numeric zeros, but checks at every
//     refactorization that they stay negligible; this peer does not check, which only favours it);
//   - KluPolicy(false): the whole compile-time pattern (489 entries for the backhoe), as for a
//     spatial model without numeric zeros.
// The condition estimate is KLU's klu_rcond (min |u_kk| / max |u_kk|), the same indicator as the
// sparse policy's pivot ratio. The Jacobian comes as the dense matrix the solver evaluates (the
// policy interface's factorize(J)); the entries are gathered from it into KLU's column storage.
#include <Eigen/Core>
#include <klu.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

class KluPolicy {
 public:
  static constexpr const char* kName = "klu";
  // as mbkin's sparse policy: refactorize at the converged pose rather than refine with stale factors
  static constexpr bool kCheapFactorization = true;

  explicit KluPolicy(bool dropZeros = true) : dropZeros_(dropZeros) { klu_defaults(&common_); }
  // a policy carries its settings into the solver; the KLU objects are made there (setPattern)
  KluPolicy(const KluPolicy& o) : KluPolicy(o.dropZeros_) {}
  KluPolicy(KluPolicy&& o) noexcept : KluPolicy(o.dropZeros_) {}
  KluPolicy& operator=(const KluPolicy&) = delete;
  ~KluPolicy() { release(); }

  template <class Entries>
  void setPattern(int n, const Entries& entries) {
    release();
    n_ = n;
    pattern_.clear();
    for (const auto& e : entries) pattern_.emplace_back(e.row, e.col);
    x_.resize(n);
  }
  void resize(int n) {  // no pattern: every entry
    std::vector<Entry> all;
    for (int c = 0; c < n; ++c)
      for (int r = 0; r < n; ++r) all.push_back({r, c});
    setPattern(n, all);
  }

  double factorize(const Eigen::MatrixXd& J) {
    factored_ = false;
    if (!symbolic_ && !analyse(J)) return 0.0;
    for (std::size_t p = 0; p < dense_.size(); ++p) ax_[p] = J.data()[dense_[p]];
    if (numeric_ && !klu_refactor(ap_.data(), ai_.data(), ax_.data(), symbolic_, numeric_, &common_)) {
      klu_free_numeric(&numeric_, &common_);  // the kept pivots failed: pivot afresh
    }
    if (!numeric_) numeric_ = klu_factor(ap_.data(), ai_.data(), ax_.data(), symbolic_, &common_);
    if (!numeric_) return 0.0;
    if (!klu_rcond(symbolic_, numeric_, &common_) || !std::isfinite(common_.rcond)) return 0.0;
    factored_ = common_.rcond > 0.0;
    return common_.rcond;
  }

  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) const {
    x = b;
    if (!factored_ || !klu_solve(symbolic_, numeric_, n_, 1, x.data(), &common_))
      x.setConstant(std::numeric_limits<double>::quiet_NaN());
  }

  double invert(const Eigen::MatrixXd& J) {
    const double rc = factorize(J);
    if (rc <= 0.0) return rc;
    inverse_.resize(n_, n_);
    for (int j = 0; j < n_; ++j) {
      x_.setZero();
      x_[j] = 1.0;
      klu_solve(symbolic_, numeric_, n_, 1, x_.data(), &common_);
      inverse_.col(j) = x_;
    }
    return rc;
  }
  void applyInverse(const Eigen::VectorXd& b, Eigen::VectorXd& x) const { x.noalias() = inverse_ * b; }
  void multiply(const Eigen::MatrixXd& A, const Eigen::VectorXd& x, Eigen::VectorXd& y) const { y.noalias() = A * x; }
  void multiply(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, Eigen::MatrixXd& C) const { C.noalias() = A * B; }

  int nonZeros() const { return static_cast<int>(dense_.size()); }

 private:
  struct Entry {
    int row, col;
    Entry(int r, int c) : row(r), col(c) {}
  };

  // Column storage of the pattern (without the zeros of J when dropZeros_), and KLU's analysis.
  bool analyse(const Eigen::MatrixXd& J) {
    std::vector<std::vector<int>> rows(static_cast<std::size_t>(n_));
    for (const Entry& e : pattern_)
      if (!dropZeros_ || J(e.row, e.col) != 0.0) rows[static_cast<std::size_t>(e.col)].push_back(e.row);
    ap_.assign(static_cast<std::size_t>(n_) + 1, 0);
    ai_.clear();
    dense_.clear();
    for (int c = 0; c < n_; ++c) {
      std::vector<int>& r = rows[static_cast<std::size_t>(c)];
      std::sort(r.begin(), r.end());
      for (int i : r) {
        ai_.push_back(i);
        dense_.push_back(static_cast<std::size_t>(c) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(i));
      }
      ap_[static_cast<std::size_t>(c) + 1] = static_cast<int>(ai_.size());
    }
    ax_.assign(ai_.size(), 0.0);
    symbolic_ = klu_analyze(n_, ap_.data(), ai_.data(), &common_);
    return symbolic_ != nullptr;
  }
  void release() {
    if (numeric_) klu_free_numeric(&numeric_, &common_);
    if (symbolic_) klu_free_symbolic(&symbolic_, &common_);
    factored_ = false;
  }

  bool dropZeros_;
  int n_ = 0;
  std::vector<Entry> pattern_;
  std::vector<int> ap_, ai_;
  std::vector<std::size_t> dense_;  // where each stored entry sits in the dense J (column-major)
  std::vector<double> ax_;
  klu_symbolic* symbolic_ = nullptr;
  klu_numeric* numeric_ = nullptr;
  mutable klu_common common_{};
  bool factored_ = false;
  Eigen::VectorXd x_;
  Eigen::MatrixXd inverse_;
};
