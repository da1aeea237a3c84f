// gemm_cpu: C = A B and y = A x in double precision on the host CPU, per backend, in one run:
//
//   classical  mbkin's ClassicalPolicy loops (C: the i-j-k triple loop; y: row times vector), one thread
//   threads    the same loops with the columns of C (rows of y) split over std::thread workers, one per
//              hardware thread; the workers are created once and woken per product (condition variable)
//   eigen      Eigen 3.4, `C.noalias() = A * B`, one thread (no OpenMP)
//   openblas   OpenBLAS cblas_dgemm / cblas_dgemv (optional peer, registered only when CMake found it),
//              with its own threads; the kernel it picked is in the context entry "openblas corename"
//
// Names: gemm/<backend>/<n> (square n x n times n x n) and gemv/<backend>/<n> (n x n times an n-vector:
// the paper's inverted 66 x 66 Jacobian times the right-hand side). Counter GFLOP/s = 2 n^3 (GEMM) or
// 2 n^2 (GEMV) * 1e-9 per wall-clock second (every benchmark uses real time: the threaded backends work on
// other threads). Every backend's result is checked against the classical loop once per size (every
// entry up to n = 512, 2048 sampled entries above) and the benchmark fails loudly if it is off by more
// than 1e-12 relative to sum |a_ik b_kj|; the error is the counter max_rel_err.
//
//   gemm_cpu [--sizes=8,16,...,4096] [--gemv-sizes=66] [--backends=classical,threads,eigen,openblas]
//            [--max-seconds=S] [--big-n=N] [Google Benchmark flags, e.g. --benchmark_out=x.json]
//
// --max-seconds: a product predicted (n^3 scaling from the same backend at the largest smaller n
// measured) to take longer than S is not run; the benchmark is reported as skipped, with the
// prediction. --big-n (default 2048): from this n on, the classical and threads benchmarks run exactly
// one iteration (classical at n = 4096 takes minutes), so their figure is a single measurement.
#include <mbkin/linalg/classical_policy.hpp>

#include <Eigen/Core>
#include <Eigen/LU>
#include <benchmark/benchmark.h>

#include "cli.hpp"

#ifdef MBKIN_HAVE_OPENBLAS
#include <cblas.h>
#endif

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#ifndef MBKIN_BENCHMARK_ARCH
#define MBKIN_BENCHMARK_ARCH "default (no -march)"
#endif

namespace {

using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;

using mbkin_bench::ints;
using mbkin_bench::split;

// A fixed set of workers, created once, that run job(worker, workers) together; the calling thread
// is worker 0, so a product costs one wake-up of workers - 1 threads and one join.
class Pool {
 public:
  explicit Pool(int workers) : size_(std::max(1, workers)) {
    for (int w = 1; w < size_; ++w) threads_.emplace_back([this, w] { loop(w); });
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }
  int size() const { return size_; }

  void run(const std::function<void(int, int)>& job) {
    {
      std::lock_guard<std::mutex> lock(m_);
      job_ = &job;
      pending_ = size_ - 1;
      ++generation_;
    }
    wake_.notify_all();
    job(0, size_);
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [this] { return pending_ == 0; });
  }

 private:
  void loop(int w) {
    long seen = 0;
    for (;;) {
      const std::function<void(int, int)>* job = nullptr;
      {
        std::unique_lock<std::mutex> lock(m_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        job = job_;
      }
      (*job)(w, size_);
      std::lock_guard<std::mutex> lock(m_);
      if (--pending_ == 0) done_.notify_one();
    }
  }

  int size_;
  std::vector<std::thread> threads_;
  std::mutex m_;
  std::condition_variable wake_, done_;
  const std::function<void(int, int)>* job_ = nullptr;
  long generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
};

Pool& pool() {
  static Pool p(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  return p;
}

// The classical i-j-k loop of ClassicalPolicy::multiply over the columns [j0, j1) of C.
void classicalColumns(const Mat& A, const Mat& B, Mat& C, Eigen::Index j0, Eigen::Index j1) {
  const Eigen::Index m = A.rows(), l = A.cols();
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = j0; j < j1; ++j) {
      double s = 0.0;
      for (Eigen::Index k = 0; k < l; ++k) s += A(i, k) * B(k, j);
      C(i, j) = s;
    }
}

// Row times vector over the rows [i0, i1) of y, as ClassicalPolicy::multiply(A, x, y).
void classicalRows(const Mat& A, const Vec& x, Vec& y, Eigen::Index i0, Eigen::Index i1) {
  const Eigen::Index n = A.cols();
  for (Eigen::Index i = i0; i < i1; ++i) {
    double s = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) s += A(i, j) * x[j];
    y[i] = s;
  }
}

std::pair<Eigen::Index, Eigen::Index> share(Eigen::Index n, int w, int workers) {
  return {n * w / workers, n * (w + 1) / workers};
}

using GemmFn = std::function<void(const Mat&, const Mat&, Mat&)>;
using GemvFn = std::function<void(const Mat&, const Vec&, Vec&)>;

std::map<std::string, GemmFn>& gemmBackends() {
  static std::map<std::string, GemmFn> b{
      {"classical", [](const Mat& A, const Mat& B, Mat& C) { mbkin::ClassicalPolicy().multiply(A, B, C); }},
      {"threads",
       [](const Mat& A, const Mat& B, Mat& C) {
         pool().run([&](int w, int workers) {
           const auto [j0, j1] = share(B.cols(), w, workers);
           classicalColumns(A, B, C, j0, j1);
         });
       }},
      {"eigen", [](const Mat& A, const Mat& B, Mat& C) { C.noalias() = A * B; }},
#ifdef MBKIN_HAVE_OPENBLAS
      {"openblas",
       [](const Mat& A, const Mat& B, Mat& C) {
         const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols()), l = static_cast<int>(A.cols());
         cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, n, m, l, 1.0, A.data(), n, B.data(), l, 0.0, C.data(), n);
       }},
#endif
  };
  return b;
}

std::map<std::string, GemvFn>& gemvBackends() {
  static std::map<std::string, GemvFn> b{
      {"classical", [](const Mat& A, const Vec& x, Vec& y) { mbkin::ClassicalPolicy().multiply(A, x, y); }},
      {"threads",
       [](const Mat& A, const Vec& x, Vec& y) {
         pool().run([&](int w, int workers) {
           const auto [i0, i1] = share(A.rows(), w, workers);
           classicalRows(A, x, y, i0, i1);
         });
       }},
      {"eigen", [](const Mat& A, const Vec& x, Vec& y) { y.noalias() = A * x; }},
#ifdef MBKIN_HAVE_OPENBLAS
      {"openblas",
       [](const Mat& A, const Vec& x, Vec& y) {
         const int n = static_cast<int>(A.rows()), m = static_cast<int>(A.cols());
         cblas_dgemv(CblasColMajor, CblasNoTrans, n, m, 1.0, A.data(), n, x.data(), 1, 0.0, y.data(), 1);
       }},
#endif
  };
  return b;
}

// Operands per size, the same for every backend (uniform in [-1, 1], fixed seeds).
Mat randomMatrix(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat M(rows, cols);
  for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = u(rng);
  return M;
}

// The largest error of C = A B against the classical loop's dot product, relative to sum |a_ik b_kj|
// (the scale of its rounding error): every entry up to n = 512, else 2048 random entries and the
// four corners. Entries that are not finite give +inf.
double gemmError(const Mat& A, const Mat& B, const Mat& C) {
  const Eigen::Index n = C.rows(), m = C.cols(), l = A.cols();
  auto at = [&](Eigen::Index i, Eigen::Index j) {
    double s = 0.0, mag = 0.0;
    for (Eigen::Index k = 0; k < l; ++k) {
      s += A(i, k) * B(k, j);
      mag += std::abs(A(i, k) * B(k, j));
    }
    const double e = std::abs(C(i, j) - s) / std::max(mag, 1e-300);
    return std::isfinite(C(i, j)) ? e : std::numeric_limits<double>::infinity();
  };
  double worst = 0.0;
  if (n * m <= 512 * 512) {
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < n; ++i) worst = std::max(worst, at(i, j));
    return worst;
  }
  std::mt19937 rng(7u);
  std::uniform_int_distribution<Eigen::Index> ri(0, n - 1), rj(0, m - 1);
  for (int s = 0; s < 2048; ++s) worst = std::max(worst, at(ri(rng), rj(rng)));
  for (auto [i, j] : {std::pair{Eigen::Index(0), Eigen::Index(0)}, {n - 1, 0}, {0, m - 1}, {n - 1, m - 1}})
    worst = std::max(worst, at(i, j));
  return worst;
}

double gemvError(const Mat& A, const Vec& x, const Vec& y) {
  Vec ref(A.rows());
  mbkin::ClassicalPolicy().multiply(A, x, ref);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const double mag = (A.row(i).transpose().cwiseAbs().cwiseProduct(x.cwiseAbs())).sum();
    const double e = std::abs(y[i] - ref[i]) / std::max(mag, 1e-300);
    worst = std::max(worst, std::isfinite(y[i]) ? e : std::numeric_limits<double>::infinity());
  }
  return worst;
}

double maxSeconds = 1e9;
int bigN = 2048;

// Seconds per product measured so far, per backend ("gemm/classical"), with the size.
std::map<std::string, std::pair<int, double>>& measured() {
  static std::map<std::string, std::pair<int, double>> m;
  return m;
}

bool tooSlow(benchmark::State& state, const std::string& backend, int n, int power) {
  auto it = measured().find(backend);
  if (it == measured().end() || it->second.first >= n) return false;
  const double predicted = it->second.second * std::pow(double(n) / it->second.first, power);
  if (predicted <= maxSeconds) return false;
  char msg[200];
  std::snprintf(msg, sizeof msg, "skipped: predicted %.1f s per product (from n = %d), over --max-seconds", predicted,
                it->second.first);
  state.SkipWithError(msg);
  return true;
}

constexpr double kTolerance = 1e-12;

void benchGemm(benchmark::State& state, const std::string& backend, int n) {
  const std::string key = "gemm/" + backend;
  if (tooSlow(state, key, n, 3)) return;
  const Mat A = randomMatrix(n, n, 1234u + static_cast<unsigned>(n)), B = randomMatrix(n, n, 4321u + static_cast<unsigned>(n));
  Mat C = Mat::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  const GemmFn& f = gemmBackends().at(backend);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  for (auto _ : state) {
    f(A, B, C);
    benchmark::DoNotOptimize(C.data());
    benchmark::ClobberMemory();
  }
  const double seconds = std::chrono::duration<double>(clock::now() - t0).count() / double(state.iterations());
  measured()[key] = {n, seconds};
  const double err = gemmError(A, B, C);
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * double(n) * n * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["max_rel_err"] = err;
  if (!(err <= kTolerance)) {
    std::fprintf(stderr, "gemm_cpu: WRONG RESULT %s n = %d: relative error %g\n", backend.c_str(), n, err);
    state.SkipWithError(("wrong result: relative error " + std::to_string(err)).c_str());
  }
}

void benchGemv(benchmark::State& state, const std::string& backend, int n) {
  const std::string key = "gemv/" + backend;
  if (tooSlow(state, key, n, 2)) return;
  // a well-conditioned matrix and its inverse: the paper's product is J^{-1} times the right-hand side
  Mat J = randomMatrix(n, n, 77u + static_cast<unsigned>(n));
  J.diagonal().array() += 4.0;
  const Mat Ji = J.inverse();
  const Vec b = randomMatrix(n, 1, 55u);
  Vec x = Vec::Constant(n, std::numeric_limits<double>::quiet_NaN());
  const GemvFn& f = gemvBackends().at(backend);
  for (auto _ : state) {
    f(Ji, b, x);
    benchmark::DoNotOptimize(x.data());
    benchmark::ClobberMemory();
  }
  const double err = gemvError(Ji, b, x);
  state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * double(n) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["max_rel_err"] = err;
  if (!(err <= kTolerance)) {
    std::fprintf(stderr, "gemm_cpu: WRONG RESULT gemv %s n = %d: relative error %g\n", backend.c_str(), n, err);
    state.SkipWithError(("wrong result: relative error " + std::to_string(err)).c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{8, 16, 32, 64, 66, 128, 132, 256, 512, 1024, 2048, 4096};
  std::vector<int> gemvSizes{66};
  std::vector<std::string> backends{"classical", "threads", "eigen", "openblas"};
  std::vector<char*> rest{argv[0]};
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&](const char* key) { return mbkin_bench::optionValue(argv[i], key); };
      if (const char* v = value("sizes")) {
        sizes = ints(v);
      } else if (const char* v = value("gemv-sizes")) {
        gemvSizes = ints(v);
      } else if (const char* v = value("backends")) {
        backends = split(v);
      } else if (const char* v = value("max-seconds")) {
        maxSeconds = std::stod(v);
      } else if (const char* v = value("big-n")) {
        bigN = std::stoi(v);
      } else {
        rest.push_back(argv[i]);
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "gemm_cpu: bad argument: " << e.what() << "\n";
    return 2;
  }
  // peers that were not built in are dropped with a note, unknown names are an error
  std::vector<std::string> use;
  for (const auto& b : backends) {
    if (gemmBackends().count(b)) {
      use.push_back(b);
    } else if (b == "openblas") {
      std::cerr << "gemm_cpu: built without OpenBLAS: the openblas backend is not registered\n";
    } else {
      std::cerr << "gemm_cpu: unknown backend '" << b << "' (classical, threads, eigen, openblas)\n";
      return 2;
    }
  }
  benchmark::AddCustomContext("threads backend workers", std::to_string(pool().size()));
  benchmark::AddCustomContext("compiled for", MBKIN_BENCHMARK_ARCH);
  benchmark::AddCustomContext("eigen SIMD", Eigen::SimdInstructionSetsInUse());
#ifdef MBKIN_HAVE_OPENBLAS
  benchmark::AddCustomContext("openblas corename", openblas_get_corename());
  benchmark::AddCustomContext("openblas config", openblas_get_config());
  benchmark::AddCustomContext("openblas threads", std::to_string(openblas_get_num_threads()));
#endif
  // smaller sizes first within a backend, so that --max-seconds can predict the larger ones
  std::sort(sizes.begin(), sizes.end());
  for (int n : gemvSizes)
    for (const auto& b : use)
      benchmark::RegisterBenchmark(("gemv/" + b + "/" + std::to_string(n)).c_str(), benchGemv, b, n)
          ->UseRealTime()
          ->Unit(benchmark::kMicrosecond);
  for (int n : sizes)
    for (const auto& b : use) {
      auto* bm = benchmark::RegisterBenchmark(("gemm/" + b + "/" + std::to_string(n)).c_str(), benchGemm, b, n)
                     ->UseRealTime()
                     ->Unit(n >= 256 ? benchmark::kMillisecond : benchmark::kMicrosecond);
      if (n >= bigN && (b == "classical" || b == "threads")) bm->Iterations(1);
    }
  int argc2 = static_cast<int>(rest.size());
  benchmark::Initialize(&argc2, rest.data());
  if (benchmark::ReportUnrecognizedArguments(argc2, rest.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
