// gemm_opencl: C = A B and y = A x in double precision through mbkin's OpenCL kernels and, when found,
// CLBlast's DGEMM and DGEMV on the same device, in the same run. Each timing covers enqueue to finish
// of a batch of products (so launch latency counts, for both): one benchmark iteration is one batch
// (counter batch), and GFLOP/s and us_per_product are per product.
//
// Names: <op>/<backend>[/<variant>]/<n>/<mode>, where
//   op       gemm (n x n times n x n, GFLOP/s = 2 n^3 / time) or gemv (n x n times an n-vector, 2 n^2)
//   backend  mbkin-cpu, mbkin-gpu (with the kernel variant: naive, rowwise, tiled, regblock; gemv has
//            one kernel and no variant), clblast-cpu, clblast-gpu
//   mode     resident: operands and result stay in device buffers, only the kernel is timed;
//            transfer: every product also writes its inputs from host memory (blocking writes,
//            pageable Eigen storage) and reads its result back (blocking read), as a caller with
//            host matrices pays.
// Results are checked against the host (entries sampled as the tuner does) and reported as
// max_rel_err; a wrong result fails the benchmark. applyInverse/<backend>/66 times the policies'
// Newton-step product x = J^{-1} b for n = 66 with J^{-1} kept on the device (b there, x back).
//
//   gemm_opencl [--devices=cpu,gpu] [--sizes=8,16,32,64,66,128,132,256,512,1024,2048,4096]
//               [--gemv-sizes=66] [--modes=resident,transfer]
//               [--variants=naive,rowwise,tiled,regblock] [--tuning-file=PATH] [--no-clblast]
//               [--batch-seconds=0.005] [--max-seconds=3] [Google Benchmark flags, e.g. --benchmark_out=x.json]
//
// --max-seconds: a product predicted (from the same backend at a smaller n, n^3 scaling) to take
// longer is skipped with a message saying so, so that the slow baselines do not eat the run.
//
// The mbkin kernels take their parameters from the tuning file (run mbkin_opencl_tune first), else
// from the defaults; the parameters used are in each benchmark's label.
#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/opencl/opencl.hpp>

#include <benchmark/benchmark.h>

#include "cli.hpp"

#ifdef MBKIN_HAVE_CLBLAST
#include <clblast.h>
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace {

using namespace mbkin::opencl;
using Mat = Eigen::MatrixXd;

using mbkin_bench::split;

struct Device {
  std::string tag;  // "cpu" or "gpu"
  std::shared_ptr<Runtime> rt;
  std::unique_ptr<Blas> blas;
};

struct Operands {
  Mat A, B;
  cl::Buffer a, b, c;
};

std::map<std::string, Device>& devices() {
  static std::map<std::string, Device> d;
  return d;
}

TuningCache& tuning() {
  static TuningCache c;
  return c;
}

double batchSeconds = 0.005;
double maxSeconds = 3.0;

// Seconds per product measured so far, per backend ("gpu/regblock"), with the size: a product
// predicted (n^3 scaling) to take longer than maxSeconds is skipped, and says so.
std::map<std::string, std::pair<int, double>>& measured() {
  static std::map<std::string, std::pair<int, double>> m;
  return m;
}

bool tooSlow(benchmark::State& state, const std::string& backend, int n) {
  auto it = measured().find(backend);
  if (it == measured().end() || it->second.first >= n) return false;
  const double r = double(n) / it->second.first;
  const double predicted = it->second.second * r * r * r;
  if (predicted <= maxSeconds) return false;
  state.SkipWithError(("skipped: predicted " + std::to_string(predicted) + " s per product (from n = " +
                       std::to_string(it->second.first) + "), over --max-seconds")
                          .c_str());
  return true;
}

// Host matrices per size (the same for every backend), device copies per device and padded shape.
Operands& operands(Device& dev, int n, int Mp, int Np, int Kp) {
  static std::map<int, std::pair<Mat, Mat>> host;
  static std::map<std::tuple<std::string, int, int, int, int>, Operands> resident;
  auto key = std::make_tuple(dev.tag, n, Mp, Np, Kp);
  auto it = resident.find(key);
  if (it != resident.end()) return it->second;
  auto h = host.find(n);
  if (h == host.end()) {
    std::mt19937 rng(1234u + static_cast<unsigned>(n));
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Mat A(n, n), B(n, n);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = u(rng);
    for (Eigen::Index i = 0; i < B.size(); ++i) B.data()[i] = u(rng);
    h = host.emplace(n, std::make_pair(std::move(A), std::move(B))).first;
  }
  // matrices of other sizes on this device are dropped first: n = 4096 needs 384 MiB
  for (auto r = resident.begin(); r != resident.end();)
    r = std::get<0>(r->first) == dev.tag && std::get<1>(r->first) != n ? resident.erase(r) : std::next(r);
  Operands o;
  o.A = h->second.first;
  o.B = h->second.second;
  o.a = dev.rt->allocate(std::size_t(Mp) * Kp * sizeof(double));
  o.b = dev.rt->allocate(std::size_t(Kp) * Np * sizeof(double));
  o.c = dev.rt->allocate(std::size_t(Mp) * Np * sizeof(double));
  detail::writeMatrix(dev.rt->queue(), o.a, o.A, Mp);
  detail::writeMatrix(dev.rt->queue(), o.b, o.B, Kp);
  return resident.emplace(key, std::move(o)).first->second;
}

// Fills a result buffer with NaN, so that an entry the product does not write fails the check.
void poison(Device& dev, const cl::Buffer& buf, std::size_t count, double value = std::numeric_limits<double>::quiet_NaN()) {
  detail::check(dev.rt->queue().enqueueFillBuffer(buf, value, 0, count * sizeof(double)), ErrorKind::Runtime, "poison the result");
}

// Times `run` (which enqueues one product, or does one whole round trip) in batches; `check`, called
// after the warm-up product, returns its relative error. Reports GFLOP/s (flops per product).
template <class Run, class Check>
void timeProducts(benchmark::State& state, const std::string& backend, Device& dev, int n, double flops, Run&& run,
                  Check&& check) {
  using clock = std::chrono::steady_clock;
  // warm-up: builds programs, and measures how many products make a batch
  auto t0 = clock::now();
  run();
  dev.rt->finish();
  const double first = std::chrono::duration<double>(clock::now() - t0).count();
  const double err = check();
  const int batch = std::max(1, std::min(200, static_cast<int>(batchSeconds / std::max(first, 1e-7))));
  double total = 0.0;
  std::int64_t products = 0;
  // one iteration is one batch (its Time is the batch's); GFLOP/s and us_per_product are per product
  for (auto _ : state) {
    t0 = clock::now();
    for (int r = 0; r < batch; ++r) run();
    dev.rt->finish();
    const double t = std::chrono::duration<double>(clock::now() - t0).count();
    state.SetIterationTime(t);
    total += t;
    products += batch;
  }
  state.counters["GFLOP/s"] = benchmark::Counter(flops * double(products) / total * 1e-9);
  state.counters["us_per_product"] = benchmark::Counter(total / double(products) * 1e6);
  state.SetItemsProcessed(products);
  measured()[backend] = {n, total / double(products)};
  state.counters["max_rel_err"] = benchmark::Counter(err);
  state.counters["batch"] = benchmark::Counter(batch);
  if (!(err <= 1e-12)) state.SkipWithError(("wrong result: relative error " + std::to_string(err)).c_str());
}

// The product's error from C in host memory (sampled entries, as the tuner checks).
double gemmError(const Operands& o, const Mat& C) {
  std::mt19937 rng(99u);
  return detail::productError(o.A, o.B, C, false, rng);
}

double gemmFlops(int n) { return 2.0 * n * double(n) * n; }

void mbkinGemm(benchmark::State& state, std::string tag, GemmVariant v, int n, bool transfer) {
  try {
    Device& dev = devices().at(tag);
    const std::string backend = tag + "/" + toString(v) + (transfer ? "/transfer" : "/resident");
    if (tooSlow(state, backend, n)) return;
    const GemmConfig cfg = chooseConfig(&tuning(), v, dev.rt->info(), Precision::Double, n);
    const GemmMultiples mu = multiples(cfg);
    const int Mp = roundUp(roundUp(n, mu.m), mu.ld), Np = roundUp(n, mu.n), Kp = roundUp(n, mu.k);
    const int lda = leadingDimension(n, mu.m, mu.ld, dev.rt->info(), Precision::Double),
              ldb = leadingDimension(n, mu.k, 1, dev.rt->info(), Precision::Double);
    Operands& o = operands(dev, n, lda, Np, ldb);
    dev.blas->prepare(cfg);
    state.SetLabel(cfg.describe() + " lda=" + std::to_string(lda));
    cl::CommandQueue& q = dev.rt->queue();
    poison(dev, o.c, std::size_t(lda) * Np);
    Mat C(n, n);
    // the padding of A and B stays zero: a transfer writes the n x n block only
    auto product = [&] { dev.blas->gemm(cfg, Mp, Np, Kp, o.a, lda, o.b, ldb, o.c, lda); };
    if (transfer) {
      timeProducts(
          state, backend, dev, n, gemmFlops(n),
          [&] {
            detail::writeMatrix(q, o.a, o.A, lda);
            detail::writeMatrix(q, o.b, o.B, ldb);
            product();
            detail::readMatrix(q, o.c, C, lda);
          },
          [&] { return gemmError(o, C); });
    } else {
      timeProducts(state, backend, dev, n, gemmFlops(n), product, [&] {
        detail::readMatrix(q, o.c, C, lda);
        return gemmError(o, C);
      });
    }
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

// The policy's product of the Newton step (x = J^{-1} b with J^{-1} kept on the device): the whole
// round trip per call, b there and x back, against EigenPolicy on the host.
template <class Policy>
void applyInverse(benchmark::State& state, Policy policy, int n) {
  try {
    std::mt19937 rng(5u);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Eigen::MatrixXd J(n, n);
    for (Eigen::Index i = 0; i < J.size(); ++i) J.data()[i] = u(rng);
    J.diagonal().array() += 4.0;
    Eigen::VectorXd b(n), x(n);
    for (int i = 0; i < n; ++i) b[i] = u(rng);
    policy.resize(n);
    if (!(policy.invert(J) > 0.0)) throw std::runtime_error("singular test matrix");
    policy.applyInverse(b, x);  // warm-up
    for (auto _ : state) {
      policy.applyInverse(b, x);
      benchmark::DoNotOptimize(x.data());
    }
    state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * double(n) * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

#ifdef MBKIN_HAVE_CLBLAST
void clblastGemm(benchmark::State& state, std::string tag, int n, bool transfer) {
  try {
    Device& dev = devices().at(tag);
    const std::string backend = tag + "/clblast" + (transfer ? "/transfer" : "/resident");
    if (tooSlow(state, backend, n)) return;
    Operands& o = operands(dev, n, n, n, n);
    cl::CommandQueue& queue = dev.rt->queue();
    cl_command_queue q = queue();
    state.SetLabel("CLBlast DGEMM, column-major, no transposes");
    poison(dev, o.c, std::size_t(n) * n);
    Mat C(n, n);
    auto product = [&] {
      const auto s = clblast::Gemm<double>(clblast::Layout::kColMajor, clblast::Transpose::kNo, clblast::Transpose::kNo,
                                           std::size_t(n), std::size_t(n), std::size_t(n), 1.0, o.a(), 0, std::size_t(n),
                                           o.b(), 0, std::size_t(n), 0.0, o.c(), 0, std::size_t(n), &q, nullptr);
      if (s != clblast::StatusCode::kSuccess)
        throw std::runtime_error("CLBlast Gemm failed with status " + std::to_string(static_cast<int>(s)));
    };
    if (transfer) {
      timeProducts(
          state, backend, dev, n, gemmFlops(n),
          [&] {
            detail::writeMatrix(queue, o.a, o.A, n);
            detail::writeMatrix(queue, o.b, o.B, n);
            product();
            detail::readMatrix(queue, o.c, C, n);
          },
          [&] { return gemmError(o, C); });
    } else {
      timeProducts(state, backend, dev, n, gemmFlops(n), product, [&] {
        detail::readMatrix(queue, o.c, C, n);
        return gemmError(o, C);
      });
    }
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}
#endif

// y = A x for the paper's product: A an inverted, well-conditioned n x n matrix (the kept J^{-1}), x the
// right-hand side. The device buffers are allocated per benchmark; every transfer moves A, x and y.
struct GemvOperands {
  Mat A, x;
  cl::Buffer a, xb, y;
};

GemvOperands gemvOperands(Device& dev, int n) {
  std::mt19937 rng(77u + static_cast<unsigned>(n));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat J(n, n);
  for (Eigen::Index i = 0; i < J.size(); ++i) J.data()[i] = u(rng);
  J.diagonal().array() += 4.0;
  GemvOperands o;
  o.A = J.inverse();
  o.x = Mat(n, 1);
  for (int i = 0; i < n; ++i) o.x(i, 0) = u(rng);
  o.a = dev.rt->allocate(std::size_t(n) * n * sizeof(double));
  o.xb = dev.rt->allocate(std::size_t(n) * sizeof(double));
  o.y = dev.rt->allocate(std::size_t(n) * sizeof(double));
  detail::writeMatrix(dev.rt->queue(), o.a, o.A, n);
  detail::writeMatrix(dev.rt->queue(), o.xb, o.x, n);
  poison(dev, o.y, std::size_t(n));
  return o;
}

// The largest error of y against the host's product, relative to sum_j |a_ij x_j|.
double gemvError(const GemvOperands& o, const Mat& y) {
  const Mat ref = o.A * o.x, mag = o.A.cwiseAbs() * o.x.cwiseAbs();
  if (!y.allFinite()) return std::numeric_limits<double>::infinity();
  return ((y - ref).cwiseAbs().array() / mag.array().max(1e-300)).maxCoeff();
}

// Times one GEMV `product` on resident operands, or as a round trip (A and x there, y back).
template <class Product>
void timeGemv(benchmark::State& state, const std::string& backend, Device& dev, GemvOperands& o, int n, bool transfer,
              Product&& product) {
  cl::CommandQueue& q = dev.rt->queue();
  Mat y(n, 1);
  const double flops = 2.0 * n * double(n);
  auto check = [&] {
    if (!transfer) detail::readMatrix(q, o.y, y, n);
    return gemvError(o, y);
  };
  if (transfer) {
    timeProducts(
        state, backend, dev, n, flops,
        [&] {
          detail::writeMatrix(q, o.a, o.A, n);
          detail::writeMatrix(q, o.xb, o.x, n);
          product();
          detail::readMatrix(q, o.y, y, n);
        },
        check);
  } else {
    timeProducts(state, backend, dev, n, flops, product, check);
  }
}

void mbkinGemv(benchmark::State& state, std::string tag, int n, bool transfer) {
  try {
    Device& dev = devices().at(tag);
    const GemvConfig cfg = chooseGemvConfig(&tuning(), dev.rt->info(), Precision::Double, n);
    GemvOperands o = gemvOperands(dev, n);
    state.SetLabel("gemv " + cfg.describe());
    timeGemv(state, "gemv/" + tag + (transfer ? "/transfer" : "/resident"), dev, o, n, transfer,
             [&] { dev.blas->gemv(cfg, n, n, o.a, n, o.xb, o.y); });
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}

#ifdef MBKIN_HAVE_CLBLAST
void clblastGemv(benchmark::State& state, std::string tag, int n, bool transfer) {
  try {
    Device& dev = devices().at(tag);
    GemvOperands o = gemvOperands(dev, n);
    // CLBlast's DGEMV computes beta * y even for beta = 0, so a NaN there would stay: zeros instead
    // (an unwritten y then fails the check with a relative error of 1)
    poison(dev, o.y, std::size_t(n), 0.0);
    cl_command_queue q = dev.rt->queue()();
    state.SetLabel("CLBlast DGEMV, column-major, no transpose");
    timeGemv(state, "gemv/" + tag + "/clblast" + (transfer ? "/transfer" : "/resident"), dev, o, n, transfer, [&] {
      const auto s = clblast::Gemv<double>(clblast::Layout::kColMajor, clblast::Transpose::kNo, std::size_t(n), std::size_t(n),
                                           1.0, o.a(), 0, std::size_t(n), o.xb(), 0, 1, 0.0, o.y(), 0, 1, &q, nullptr);
      if (s != clblast::StatusCode::kSuccess)
        throw std::runtime_error("CLBlast Gemv failed with status " + std::to_string(static_cast<int>(s)));
    });
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
  }
}
#endif

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> wantDevices;
  std::vector<int> sizes{8, 16, 32, 64, 66, 128, 132, 256, 512, 1024, 2048, 4096};
  std::vector<int> gemvSizes{66};
  std::vector<bool> modes{false, true};  // resident, transfer
  std::vector<GemmVariant> variants{GemmVariant::Naive, GemmVariant::Rowwise, GemmVariant::Tiled, GemmVariant::RegBlock};
  std::string tuningFile = TuningCache::defaultPath();
  bool clblast = true;
  std::vector<char*> rest{argv[0]};
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&](const char* key) { return mbkin_bench::optionValue(argv[i], key); };
      if (const char* v = value("devices")) {
        wantDevices = split(v);
      } else if (const char* v = value("sizes")) {
        sizes.clear();
        for (const auto& s : split(v)) sizes.push_back(std::stoi(s));
      } else if (const char* v = value("gemv-sizes")) {
        gemvSizes.clear();
        for (const auto& s : split(v)) gemvSizes.push_back(std::stoi(s));
      } else if (const char* v = value("modes")) {
        modes.clear();
        for (const auto& s : split(v)) {
          if (s != "resident" && s != "transfer") throw std::runtime_error("unknown mode '" + s + "' (resident, transfer)");
          modes.push_back(s == "transfer");
        }
      } else if (const char* v = value("variants")) {
        variants.clear();
        for (const auto& s : split(v)) variants.push_back(parseGemmVariant(s));
      } else if (const char* v = value("tuning-file")) {
        tuningFile = v;
      } else if (const char* v = value("batch-seconds")) {
        batchSeconds = std::stod(v);
      } else if (const char* v = value("max-seconds")) {
        maxSeconds = std::stod(v);
      } else if (a == "--no-clblast") {
        clblast = false;
      } else {
        rest.push_back(argv[i]);
      }
    }
    tuning() = TuningCache::load(tuningFile);
    // every CPU and GPU device there is, unless --devices names some
    const std::vector<std::pair<std::string, DeviceType>> kinds{{"cpu", DeviceType::Cpu}, {"gpu", DeviceType::Gpu}};
    for (const auto& [tag, type] : kinds) {
      if (!wantDevices.empty() && std::find(wantDevices.begin(), wantDevices.end(), tag) == wantDevices.end()) continue;
      try {
        Device d;
        d.tag = tag;
        d.rt = Runtime::shared(DeviceSelector::withType(type));
        d.blas = std::make_unique<Blas>(d.rt, Precision::Double);
        const DeviceInfo& info = d.rt->info();
        benchmark::AddCustomContext("mbkin-" + tag + " device",
                                    info.key() + " (" + info.version + ", driver " + info.driverVersion + ")");
        devices().emplace(tag, std::move(d));
      } catch (const Error& e) {
        if (!wantDevices.empty()) throw;
        std::cerr << "gemm_opencl: no " << tag << " device: " << e.what() << "\n";
      }
    }
    benchmark::AddCustomContext("tuning file", tuningFile);
  } catch (const std::exception& e) {
    std::cerr << "gemm_opencl: " << e.what() << "\n";
    return 1;
  }
  // smaller sizes first within a backend, so that --max-seconds can predict the larger ones
  std::sort(sizes.begin(), sizes.end());
  auto mode = [](bool transfer) { return std::string(transfer ? "/transfer" : "/resident"); };
  auto unit = [](int n) { return n >= 256 ? benchmark::kMillisecond : benchmark::kMicrosecond; };
  for (const auto& [tag, dev] : devices()) {
    for (int n : gemvSizes)
      for (bool t : modes) {
        benchmark::RegisterBenchmark(("gemv/mbkin-" + tag + "/" + std::to_string(n) + mode(t)).c_str(), mbkinGemv, tag, n, t)
            ->UseManualTime()
            ->Unit(benchmark::kMicrosecond);
#ifdef MBKIN_HAVE_CLBLAST
        if (clblast)
          benchmark::RegisterBenchmark(("gemv/clblast-" + tag + "/" + std::to_string(n) + mode(t)).c_str(), clblastGemv, tag,
                                       n, t)
              ->UseManualTime()
              ->Unit(benchmark::kMicrosecond);
#endif
      }
    for (int n : sizes) {
      for (GemmVariant v : variants)
        for (bool t : modes)
          benchmark::RegisterBenchmark(("gemm/mbkin-" + tag + "/" + toString(v) + "/" + std::to_string(n) + mode(t)).c_str(),
                                       mbkinGemm, tag, v, n, t)
              ->UseManualTime()
              ->Unit(unit(n));
#ifdef MBKIN_HAVE_CLBLAST
      if (clblast)
        for (bool t : modes)
          benchmark::RegisterBenchmark(("gemm/clblast-" + tag + "/" + std::to_string(n) + mode(t)).c_str(), clblastGemm, tag, n,
                                       t)
              ->UseManualTime()
              ->Unit(unit(n));
#endif
    }
  }
  (void)clblast;
  benchmark::RegisterBenchmark("applyInverse/eigen/66", [](benchmark::State& st) { applyInverse(st, mbkin::EigenPolicy(), 66); })
      ->Unit(benchmark::kMicrosecond);
  for (const auto& [tag, dev] : devices()) {
    benchmark::RegisterBenchmark(("applyInverse/mbkin-" + tag + "/66").c_str(), [t = tag](benchmark::State& st) {
      mbkin::opencl::PolicyOptions o;
      o.device.type = t == "gpu" ? DeviceType::Gpu : DeviceType::Cpu;
      applyInverse(st, mbkin::OpenCLPolicy(o), 66);
    })->Unit(benchmark::kMicrosecond);
  }
  int argc2 = static_cast<int>(rest.size());
  benchmark::Initialize(&argc2, rest.data());
  if (benchmark::ReportUnrecognizedArguments(argc2, rest.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
