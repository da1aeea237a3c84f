// SparseLUPolicy on its own, against Eigen's dense LU as the oracle: the structural plan, the
// sparser plan that leaves out the entries that were zero at the analysis, and the switch between
// them when such an entry stops being zero.
#include <catch2/catch.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <mbkin/linalg/sparse_policy.hpp>

using mbkin::SparseLUPolicy;

namespace {

struct Entry {
  int row, col;
};

// A sparse, well-conditioned n x n test matrix: a dominant diagonal and a few random off-diagonal
// entries per row. `zeroed` pattern entries are set to exactly 0 (they stay in the pattern).
struct TestMatrix {
  int n = 0;
  std::vector<Entry> pattern;
  std::vector<Entry> zeroed;
  Eigen::MatrixXd J;
};

TestMatrix makeMatrix(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> col(0, n - 1);
  TestMatrix m;
  m.n = n;
  m.J = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXi inPattern = Eigen::MatrixXi::Zero(n, n);
  for (int r = 0; r < n; ++r) {
    m.J(r, r) = 4.0 + u(rng);
    m.pattern.push_back({r, r});
    for (int k = 0; k < 4; ++k) {
      const int c = col(rng);
      if (c == r || inPattern(r, c)) continue;
      inPattern(r, c) = 1;
      m.J(r, c) = u(rng);
      m.pattern.push_back({r, c});
      if (k % 2 == 0) {  // every other off-diagonal entry is a structural entry that is 0 now
        m.J(r, c) = 0.0;
        m.zeroed.push_back({r, c});
      }
    }
  }
  return m;
}

double solveError(const SparseLUPolicy& p, const Eigen::MatrixXd& J, const Eigen::VectorXd& b) {
  Eigen::VectorXd x;
  p.solve(b, x);
  const Eigen::VectorXd ref = J.partialPivLu().solve(b);
  return (x - ref).lpNorm<Eigen::Infinity>() / ref.lpNorm<Eigen::Infinity>();
}

}  // namespace

TEST_CASE("SparseLUPolicy: the sparser plan solves like a dense LU, and gives way when a zero fills in",
          "[linalg][sparse]") {
  TestMatrix m = makeMatrix(40, 7u);
  REQUIRE(m.zeroed.size() > 10);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(m.n, -1.0, 2.0);

  SparseLUPolicy p;
  p.setPattern(m.n, m.pattern);
  REQUIRE(p.factorize(m.J) > 0.0);
  CHECK(p.numericZeros() == static_cast<int>(m.zeroed.size()));
  CHECK(p.numericPlanActive());
  CHECK(p.refactorOperations() <= p.structuralRefactorOperations());
  CHECK(solveError(p, m.J, b) <= 1e-13);

  SECTION("a left-out entry that becomes non-zero moves the factorization to the structural plan") {
    const Entry e = m.zeroed[m.zeroed.size() / 2];
    m.J(e.row, e.col) = 0.75;
    REQUIRE(p.factorize(m.J) > 0.0);
    CHECK_FALSE(p.numericPlanActive());
    CHECK(solveError(p, m.J, b) <= 1e-13);
    // ... and back once it is zero again, without a new analysis
    m.J(e.row, e.col) = 0.0;
    REQUIRE(p.factorize(m.J) > 0.0);
    CHECK(p.numericPlanActive());
    CHECK(p.analyses() == 1);
    CHECK(solveError(p, m.J, b) <= 1e-13);
  }
  SECTION("round-off-sized left-out entries keep the sparser plan and change nothing visible") {
    for (const Entry& e : m.zeroed) m.J(e.row, e.col) = 1e-27;
    REQUIRE(p.factorize(m.J) > 0.0);
    CHECK(p.numericPlanActive());
    CHECK(solveError(p, m.J, b) <= 1e-13);
  }
  SECTION("a left-out entry just above the drift bound is not left out") {
    const double largest = m.J.cwiseAbs().maxCoeff();
    m.J(m.zeroed[0].row, m.zeroed[0].col) = 10.0 * SparseLUPolicy::kNegligibleDrift * largest;
    REQUIRE(p.factorize(m.J) > 0.0);
    CHECK_FALSE(p.numericPlanActive());
  }
  SECTION("NaN in a left-out entry is not taken for zero") {
    m.J(m.zeroed[0].row, m.zeroed[0].col) = std::numeric_limits<double>::quiet_NaN();
    const double rc = p.factorize(m.J);
    CHECK_FALSE(p.numericPlanActive());
    // either reported as unusable or solved with the NaN in play: never a finite answer passed off
    Eigen::VectorXd x;
    p.solve(b, x);
    CHECK((!(rc > 0.0) || !x.allFinite()));
  }
  SECTION("useNumericZeros(false) keeps to the structural plan") {
    p.useNumericZeros(false);
    REQUIRE(p.factorize(m.J) > 0.0);
    CHECK(p.numericZeros() == 0);
    CHECK_FALSE(p.numericPlanActive());
    CHECK(p.refactorOperations() == p.structuralRefactorOperations());
    CHECK(solveError(p, m.J, b) <= 1e-13);
  }
  SECTION("a copy keeps working after the original is gone") {
    SparseLUPolicy* original = new SparseLUPolicy(p);
    SparseLUPolicy copy(*original);
    delete original;
    CHECK(copy.numericPlanActive());
    CHECK(solveError(copy, m.J, b) <= 1e-13);
    REQUIRE(copy.factorize(m.J) > 0.0);
    CHECK(solveError(copy, m.J, b) <= 1e-13);
  }
}

TEST_CASE("SparseLUPolicy: many random sparse matrices against the dense LU", "[linalg][sparse]") {
  for (unsigned seed = 1; seed <= 30; ++seed) {
    const TestMatrix m = makeMatrix(10 + static_cast<int>(seed), seed);
    SparseLUPolicy p;
    p.setPattern(m.n, m.pattern);
    REQUIRE(p.factorize(m.J) > 0.0);
    Eigen::VectorXd b = Eigen::VectorXd::Ones(m.n);
    b[0] = -3.0;
    INFO("seed " << seed);
    CHECK(solveError(p, m.J, b) <= 1e-13);
    // products over the pattern agree with the dense product
    Eigen::VectorXd y;
    p.multiply(m.J, b, y);
    CHECK((y - m.J * b).lpNorm<Eigen::Infinity>() <= 1e-14 * (m.J * b).lpNorm<Eigen::Infinity>() + 1e-300);
  }
}

namespace {
// What an in-place evaluation does: every pattern entry of J to where jacobianSlots() says.
void writeInPlace(SparseLUPolicy& p, const TestMatrix& m) {
  const auto slots = p.jacobianSlots();
  for (std::size_t e = 0; e < m.pattern.size(); ++e) slots.first[slots.second[e]] = m.J(m.pattern[e].row, m.pattern[e].col);
}
}  // namespace

TEST_CASE("SparseLUPolicy: Phi_q written straight into the factors solves like a dense LU", "[linalg][sparse]") {
  TestMatrix m = makeMatrix(40, 11u);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(m.n, 2.0, -1.0);
  SparseLUPolicy p;
  p.setPattern(m.n, m.pattern);

  // before the first analysis the policy cannot factorize in place: it asks for the matrix
  writeInPlace(p, m);
  CHECK(p.factorizeInPlace() == SparseLUPolicy::kNeedsMatrix);
  Eigen::VectorXd x;
  p.solve(b, x);
  CHECK_FALSE(x.allFinite());  // and there are no factors to solve with
  REQUIRE(p.factorize(m.J) > 0.0);
  REQUIRE(p.numericPlanActive());

  // from then on, in place along the sparser plan, with the answers of the dense LU
  for (int round = 0; round < 3; ++round) {
    for (const Entry& e : m.pattern)
      if (e.row != e.col && m.J(e.row, e.col) != 0.0) m.J(e.row, e.col) *= 0.9;  // a new Phi_q, same zeros
    writeInPlace(p, m);
    REQUIRE(p.factorizeInPlace() > 0.0);
    CHECK(p.numericPlanActive());
    CHECK(solveError(p, m.J, b) <= 1e-13);
  }
  CHECK(p.analyses() == 1);

  SECTION("a left-out entry that fills in moves to the structural plan, and back when it vanishes") {
    const Entry e = m.zeroed[m.zeroed.size() / 3];
    m.J(e.row, e.col) = -0.5;
    writeInPlace(p, m);
    REQUIRE(p.factorizeInPlace() > 0.0);
    CHECK_FALSE(p.numericPlanActive());
    CHECK(solveError(p, m.J, b) <= 1e-13);
    writeInPlace(p, m);  // now written to the structural storage
    REQUIRE(p.factorizeInPlace() > 0.0);
    CHECK_FALSE(p.numericPlanActive());
    CHECK(solveError(p, m.J, b) <= 1e-13);
    m.J(e.row, e.col) = 0.0;
    writeInPlace(p, m);  // structural storage; the left-out entries are found negligible again
    REQUIRE(p.factorizeInPlace() > 0.0);
    CHECK(solveError(p, m.J, b) <= 1e-13);
    writeInPlace(p, m);  // ... so the next one goes to the sparser plan
    REQUIRE(p.factorizeInPlace() > 0.0);
    CHECK(p.numericPlanActive());
    CHECK(solveError(p, m.J, b) <= 1e-13);
    CHECK(p.analyses() == 1);
  }
  SECTION("a zero pivot in place asks for the matrix, and the dense path reports the singular matrix") {
    for (const Entry& e : m.pattern)
      if (e.row == 0 || e.col == 0) m.J(e.row, e.col) = 0.0;  // row and column 0 vanish
    writeInPlace(p, m);
    CHECK(p.factorizeInPlace() == SparseLUPolicy::kNeedsMatrix);
    CHECK(p.factorize(m.J) == 0.0);
  }
  SECTION("NaN anywhere in place is never passed off as factors") {
    const Entry e = m.pattern[m.pattern.size() / 2];
    m.J(e.row, e.col) = std::numeric_limits<double>::quiet_NaN();
    writeInPlace(p, m);
    CHECK(p.factorizeInPlace() == SparseLUPolicy::kNeedsMatrix);
    p.solve(b, x);
    CHECK_FALSE(x.allFinite());
  }
  SECTION("a NaN in a left-out entry is not taken for zero") {
    m.J(m.zeroed[0].row, m.zeroed[0].col) = std::numeric_limits<double>::quiet_NaN();
    writeInPlace(p, m);
    const double rc = p.factorizeInPlace();
    CHECK_FALSE(p.numericPlanActive());
    CHECK(rc == SparseLUPolicy::kNeedsMatrix);
  }
}
