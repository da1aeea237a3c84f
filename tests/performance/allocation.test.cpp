// No heap allocation inside a kinematic step after warm-up: every operator new of the process is
// counted, and the count must not move while the solver steps along a trajectory.
// GCC flags free() in the replaced operator delete as mismatched; the replacement pairs malloc/free.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include <mbkin/mbkin.hpp>

namespace {
std::atomic<long> gAllocations{0};
std::atomic<bool> gCounting{false};
}  // namespace

// With the linker's --wrap (tests/CMakeLists.txt), calls to malloc & co. from this executable's code
// land here; __real_* are the C library's.
extern "C" {
void* __real_malloc(std::size_t);
void* __real_calloc(std::size_t, std::size_t);
void* __real_realloc(void*, std::size_t);
int __real_posix_memalign(void**, std::size_t, std::size_t);
void* __real_aligned_alloc(std::size_t, std::size_t);
static void countOne() {
  if (gCounting.load(std::memory_order_relaxed)) gAllocations.fetch_add(1, std::memory_order_relaxed);
}
void* __wrap_malloc(std::size_t n) {
  countOne();
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t n, std::size_t s) {
  countOne();
  return __real_calloc(n, s);
}
void* __wrap_realloc(void* p, std::size_t n) {
  countOne();
  return __real_realloc(p, n);
}
int __wrap_posix_memalign(void** p, std::size_t a, std::size_t n) {
  countOne();
  return __real_posix_memalign(p, a, n);
}
void* __wrap_aligned_alloc(std::size_t a, std::size_t n) {
  countOne();
  return __real_aligned_alloc(a, n);
}
}

void* operator new(std::size_t size) {
  countOne();
  if (void* p = __real_malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using namespace mbkin;

namespace {

constexpr Ground ground;
constexpr Body<0, Cardan123> crank;
constexpr Body<1, Cardan123> coupler;
constexpr Body<2, Cardan123> rocker;
constexpr double a = 0.05, b = 0.15, c = 0.09, d = 0.12;

auto makeFourBar() {
  return makeSystem(Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                    Spherical(crank, coupler, {a, 0, 0}, {0, 0, 0}),
                    Universal(coupler, rocker, {b, 0, 0}, {c, 0, 0}, axisY, axisZ),
                    Revolute(ground, rocker, {d, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                    RotationDriver(ground, crank, axisZ, linear(0.5, 10.0)));
}

Eigen::VectorXd fourBarGuess() {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(18);
  setCoordinates(crank, q, {0, 0, 0}, {0, 0, 0.5});
  setCoordinates(coupler, q, {a * std::cos(0.5), a * std::sin(0.5), 0}, {0, 0, 0.3});
  setCoordinates(rocker, q, {d, 0, 0}, {0, 0, 1.6});
  return q;
}

// Steps a simulation; counts allocations in every step after the first `warmup` ones.
template <class Policy>
long allocationsAfterWarmup(NewtonStep step, int warmup, int steps) {
  const auto sys = makeFourBar();
  SolverOptions opt;
  opt.step = step;
  KinematicSolver<decltype(sys), Policy> solver(sys, opt);
  gAllocations = 0;
  int k = 0;
  const SolveReport rep = solver.simulate(fourBarGuess(), TimeGrid{0.0, (steps - 1) * 1e-3, 1e-3}, [&](const State&) {
    if (++k == warmup) gCounting = true;
  });
  gCounting = false;
  REQUIRE(rep);
  REQUIRE(k == steps);
  return gAllocations.load();
}

}  // namespace

TEST_CASE("the counting allocator sees allocations", "[allocation]") {
  gAllocations = 0;
  gCounting = true;
  {
    Eigen::VectorXd v(1000);  // Eigen: malloc
    v.setZero();
    std::vector<int> w(10);   // the standard library: operator new
  }
  gCounting = false;
  CHECK(gAllocations.load() >= 2);
}

TEMPLATE_TEST_CASE("no heap allocation in a kinematic step after warm-up", "[allocation]", SparseLUPolicy,
                   ClassicalPolicy, EigenPolicy) {
  const NewtonStep step = GENERATE(NewtonStep::LUSolve, NewtonStep::InverseJacobian);
  CAPTURE(TestType::kName, static_cast<int>(step));
  CHECK(allocationsAfterWarmup<TestType>(step, 10, 400) == 0);
}

TEST_CASE("SparseLUPolicy switches between its plans without allocating", "[allocation]") {
  // a 4 x 4 pattern with two entries that are zero at the analysis
  struct Entry {
    int row, col;
  };
  const std::vector<Entry> pattern = {{0, 0}, {1, 1}, {2, 2}, {3, 3}, {0, 2}, {2, 1}, {3, 0}, {1, 3}};
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(4, 4);
  J(0, 0) = 4.0;
  J(1, 1) = 3.0;
  J(2, 2) = 5.0;
  J(3, 3) = 2.0;
  J(0, 2) = 1.0;
  J(2, 1) = -1.0;  // (3, 0) and (1, 3) stay zero: left out of the sparser plan
  SparseLUPolicy p;
  p.setPattern(4, pattern);
  REQUIRE(p.factorize(J) > 0.0);
  REQUIRE(p.numericPlanActive());
  Eigen::VectorXd b = Eigen::VectorXd::Ones(4), x(4);
  p.solve(b, x);
  gAllocations = 0;
  gCounting = true;
  J(3, 0) = 0.5;  // the structural plan
  const double rc1 = p.factorize(J);
  const bool structural = !p.numericPlanActive();
  p.solve(b, x);
  J(3, 0) = 0.0;  // back to the sparser plan
  const double rc2 = p.factorize(J);
  const bool numeric = p.numericPlanActive();
  p.solve(b, x);
  gCounting = false;
  CHECK(rc1 > 0.0);
  CHECK(rc2 > 0.0);
  CHECK(structural);
  CHECK(numeric);
  CHECK(p.analyses() == 1);
  CHECK(gAllocations.load() == 0);
  CHECK((J * x - b).lpNorm<Eigen::Infinity>() <= 1e-14);
}
