// Batched kinematics of the backhoe (issue #8): full poses (position, velocity, acceleration) per
// second against the batch size N, on every CPU core (BatchSolver, one KinematicSolver with the
// sparse LU per thread) and on an OpenCL device (DeviceBatchSolver, transfers included).
//
//   batch_kinematics --benchmark_out=batch.json --benchmark_out_format=json
//   MBKIN_BATCH_DEVICE=cpu batch_kinematics ...   # the OpenCL path on a CPU device (PoCL)
//   MBKIN_BATCH_LOCAL=128 batch_kinematics ...     # work-items per work-group (64 by default)
//
// Names: batch/<cpu|device>/<guess>/N. Every pose is a random set of cylinder lengths inside the
// strokes, with random rates and second rates. Guesses:
//   exact    per-pose guesses on the solution (the planar assembly): the predictor's best case
//   near     per-pose guesses 3 mm and 3 mrad off in every coordinate: a typical predictor
//   chain    (CPU) a serpentine grid in 1 cm steps, each pose from its neighbour's solution
//   nominal  one common guess at mid-stroke for every pose: a poor guess, many iterations
//   near_given_order (CPU) the near poses in their given, scattered order (BatchOptions::localityOrder
//            off): the baseline of the locality order
//   near_pageable (device) the near poses through pageable host memory: the baseline of the pinned
//            transfers
//   near_one_piece (device) the near poses pinned, but uploaded, solved and downloaded in one piece
//            (setChunk(0)): the baseline of the pipeline in chunks of 65,536 poses over three queues
//   tip_only (device) the near poses, but only the bucket tip's position and velocity come back (6
//            numbers a pose, computed on the device: DeviceBatchSolver::setOutputs) instead of q, qd
//            and qdd: against batch/device/near in the same run
//   tip_envelope (device) the near poses, only the extremes of those 6 columns over the batch come
//            back (and each pose's status, iterations and residual), reduced on the device
//   near_with_cpu (device) the near poses split between the device and the CPU cores beside it
//            (opencl::MultiDeviceBatchSolver, shares by measured rates): against batch/device/near
//   pin_variants the near poses, each on its own geometry variant (every pin and both links within
//            +-1 mm: a Monte-Carlo tolerance set), BatchVariants
//   samples_made (device) Monte-Carlo cylinder lengths (uniform inside the strokes, zero rates) as an
//            InputSamples description, the samples made on the device from (seed, pose) by Philox
//            (mbkin/batch/samples.hpp): nothing per pose crosses the bus up with the common guess
//   samples_uploaded (device) the very same samples made on the host by fillInputs() and solved as
//            BatchInputs (driver values evaluated on the host and uploaded): the baseline of
//            samples_made, in the same run; _near: both with per-pose guesses 3 mm off (uploaded in
//            both), without: one common guess at mid-stroke
//   schedule (CPU) the digging cycle (spline drivers) in 1 ms steps (back and forth), chained: each
//            pose from the one before by q + h qd + h^2/2 qdd, as a simulation does
// Counters: poses_per_s (the figure), newton_per_pose, host_poses (device poses the host redid),
// bytes_per_pose (what crosses the bus both ways), chunks.
//
// And the bus itself: bus/device/<write|read>_<pinned|pageable>/MiB, one buffer of that many MiB
// to (write) or from (read) the device, enqueue to finish; pinned: CL_MEM_ALLOC_HOST_PTR, mapped
// (what the batch's pinned transfers use), pageable: a std::vector. Counter GB_per_s (1e9 bytes).
#include <benchmark/benchmark.h>

#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/batch/samples.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "backhoe_model.hpp"

#ifdef MBKIN_BENCH_OPENCL
#include <mbkin/opencl/batch.hpp>
#include <mbkin/opencl/multi_batch.hpp>
#endif

namespace {

using namespace mbkin;
using Sys = backhoe::BackhoeSystem<Input, Input, Input>;

const Sys& model() {
  static const Sys sys = backhoe::makeBackhoe(input(0), input(1), input(2));
  return sys;
}

enum class Guess { Exact, Near, Chain, Nominal };

BatchInputs makeInputs(long N, Guess g) {
  using namespace backhoe::geometry;
  std::mt19937 rng(12345u);
  std::uniform_real_distribution<double> u(0.0, 1.0), r(-0.2, 0.2), e(-3e-3, 3e-3);
  const double lo[3] = {kBoomStroke.min + 0.02, kArmStroke.min + 0.02, kBucketWorkingMin + 0.02};
  const double hi[3] = {kBoomStroke.max - 0.02, kArmStroke.max - 0.02, kBucketStroke.max - 0.02};
  BatchInputs in;
  in.inputs.resize(3, N);
  in.inputRates.resize(3, N);
  in.inputAccelerations.resize(3, N);
  if (g == Guess::Chain) {
    // serpentine over a grid of 1 cm steps (45 x 60 x 35), the boom walked back and forth beyond that
    const int n3 = 35, n2 = 60;
    for (long k = 0; k < N; ++k) {
      const long i = k / (n2 * n3), rest = k % (n2 * n3), jj = rest / n3, kk = rest % n3;
      const long j = (i % 2 == 0) ? jj : n2 - 1 - jj;
      const long m = ((i * n2 + jj) % 2 == 0) ? kk : n3 - 1 - kk;
      const long b = i % 90 < 45 ? i % 90 : 89 - i % 90;
      in.inputs(0, k) = lo[0] + 0.01 * static_cast<double>(b);
      in.inputs(1, k) = lo[1] + 0.01 * static_cast<double>(j);
      in.inputs(2, k) = lo[2] + 0.01 * static_cast<double>(m);
    }
  } else {
    for (long k = 0; k < N; ++k)
      for (int c = 0; c < 3; ++c) in.inputs(c, k) = lo[c] + (hi[c] - lo[c]) * u(rng);
  }
  for (long k = 0; k < N; ++k)
    for (int c = 0; c < 3; ++c) {
      in.inputRates(c, k) = r(rng);
      in.inputAccelerations(c, k) = r(rng);
    }
  if (g == Guess::Exact || g == Guess::Near) {
    in.guesses.resize(backhoe::kCoordinates, N);
    for (long k = 0; k < N; ++k) {
      in.guesses.col(k) = backhoe::initialGuess(in.inputs(0, k), in.inputs(1, k), in.inputs(2, k));
      if (g == Guess::Near)
        for (int i = 0; i < backhoe::kCoordinates; ++i) in.guesses(i, k) += e(rng);
    }
  } else if (g == Guess::Chain) {
    in.guess = backhoe::initialGuess(in.inputs(0, 0), in.inputs(1, 0), in.inputs(2, 0));
  } else {
    in.guess = backhoe::initialGuess(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2]));
  }
  return in;
}

const BatchInputs& inputs(long N, Guess g) {
  static std::map<std::pair<long, int>, std::unique_ptr<BatchInputs>> cache;
  auto& slot = cache[{N, static_cast<int>(g)}];
  if (!slot) slot = std::make_unique<BatchInputs>(makeInputs(N, g));
  return *slot;
}

void report(benchmark::State& st, const BatchResult& res, long N) {
  long it = 0;
  for (int v : res.iterations) it += v;
  st.counters["poses_per_s"] = benchmark::Counter(static_cast<double>(N), benchmark::Counter::kIsIterationInvariantRate);
  st.counters["newton_per_pose"] = static_cast<double>(it) / static_cast<double>(std::max(1L, N));
  st.counters["failed"] = static_cast<double>(res.failed());
}

using Digging = backhoe::DiggingBackhoe;

void cpuSchedule(benchmark::State& st) {
  const long N = st.range(0);
  static const Digging sys = backhoe::makeDiggingBackhoe();
  BatchInputs in;
  in.times.resize(N);
  for (long k = 0; k < N; ++k) {  // 1 ms steps through the cycle, back and forth
    const long p = k % 20000;
    in.times[k] = 1e-3 * static_cast<double>(p <= 10000 ? p : 20000 - p);
  }
  in.guess = backhoe::initialGuess(1.676, 1.581, 1.459);
  BatchOptions opt;
  opt.guess = BatchGuess::Chain;
  BatchSolver<Digging> solver(sys, opt);
  st.counters["threads"] = solver.threadsFor(N);
  BatchResult res;
  solver.solve(in, res);
  for (auto _ : st) {
    solver.solve(in, res);
    benchmark::DoNotOptimize(res.qdd.data());
  }
  report(st, res, N);
}

void cpuBatch(benchmark::State& st, Guess g, bool ordered = true) {
  const long N = st.range(0);
  const BatchInputs& in = inputs(N, g);
  BatchOptions opt;
  opt.localityOrder = ordered;
  if (g == Guess::Chain) opt.guess = BatchGuess::Chain;
  BatchSolver<Sys> solver(model(), opt);
  st.counters["threads"] = solver.threadsFor(N);
  BatchResult res;
  solver.solve(in, res);  // warm-up: the solvers and their sparse analyses
  for (auto _ : st) {
    solver.solve(in, res);
    benchmark::DoNotOptimize(res.qdd.data());
  }
  report(st, res, N);
}

#ifdef MBKIN_BENCH_OPENCL
opencl::DeviceSelector deviceSelector() {
  const char* d = std::getenv("MBKIN_BATCH_DEVICE");
  return d && std::string(d) == "cpu" ? opencl::DeviceSelector::cpu() : opencl::DeviceSelector::gpu();
}
#endif

/// \brief N Monte-Carlo pin layouts of the backhoe (every pin and both links within +-1 mm).
const std::vector<Sys>& pinVariants(long N) {
  static std::map<long, std::unique_ptr<std::vector<Sys>>> cache;
  auto& slot = cache[N];
  if (!slot) {
    slot = std::make_unique<std::vector<Sys>>();
    std::mt19937 rng(777u);
    std::uniform_real_distribution<double> u(-1e-3, 1e-3);
    slot->reserve(static_cast<std::size_t>(N));
    for (long k = 0; k < N; ++k) {
      backhoe::PinLayout p;
      for (backhoe::PlanePoint* q : {&p.C, &p.D, &p.E, &p.F, &p.H, &p.G, &p.I, &p.K, &p.M, &p.L}) {
        q->x += u(rng);
        q->z += u(rng);
      }
      p.hLink += u(rng);
      p.sideLink += u(rng);
      slot->push_back(backhoe::makeBackhoe(p, input(0), input(1), input(2)));
    }
  }
  return *slot;
}

void cpuVariants(benchmark::State& st) {
  const long N = st.range(0);
  const BatchInputs& in = inputs(N, Guess::Near);
  const std::vector<Sys>& var = pinVariants(N);
  BatchSolver<Sys> solver(model());
  st.counters["threads"] = solver.threadsFor(N);
  BatchResult res;
  solver.solve(in, res, var);
  for (auto _ : st) {
    solver.solve(in, res, var);
    benchmark::DoNotOptimize(res.qdd.data());
  }
  report(st, res, N);
}

#ifdef MBKIN_BENCH_OPENCL
// Opens \p solver on the benchmark's device the first time (MBKIN_BATCH_LOCAL sets its work-group
// size); false, with the benchmark skipped and the reason, when the device cannot be opened.
bool openDevice(benchmark::State& st, std::unique_ptr<opencl::DeviceBatchSolver<Sys>>& solver) {
  try {
    if (!solver) {
      solver = std::make_unique<opencl::DeviceBatchSolver<Sys>>(model(), deviceSelector());
      if (const char* l = std::getenv("MBKIN_BATCH_LOCAL")) solver->setLocalSize(std::atoi(l));
    }
  } catch (const opencl::Error& e) {
    st.SkipWithError(e.what());
    return false;
  }
  return true;
}

// The device batch's timing summed over the benchmark's iterations, reported per iteration as
// counters us_<part> (and host_poses, chunks of the last call).
struct TimingSums {
  double driverValues = 0, upload = 0, kernel = 0, download = 0, host = 0;
  void add(const opencl::BatchTiming& t) {
    driverValues += t.driverValues;
    upload += t.upload;
    kernel += t.kernel;
    download += t.download;
    host += t.host;
  }
  void report(benchmark::State& st, const opencl::BatchTiming& last) const {
    const double n = static_cast<double>(st.iterations());
    st.counters["host_poses"] = static_cast<double>(last.hostPoses);
    st.counters["us_driver_values"] = 1e6 * driverValues / n;
    st.counters["us_upload"] = 1e6 * upload / n;
    st.counters["us_kernel"] = 1e6 * kernel / n;
    st.counters["us_download"] = 1e6 * download / n;
    st.counters["us_host"] = 1e6 * host / n;
    st.counters["chunks"] = static_cast<double>(last.chunks);
  }
};

// The bucket tip's position and velocity: what tip_only and tip_envelope ask for.
const Outputs& tipOutputs() {
  static const Outputs o = [] {
    Outputs t;
    t.addPoint("tip", backhoe::bucket.kId, backhoe::inBody(backhoe::geometry::kTip));
    return t;
  }();
  return o;
}
const std::vector<std::string> kTipColumns{"tip.x", "tip.y", "tip.z", "tip.vx", "tip.vy", "tip.vz"};

// mode 0: pinned, 1: pageable, 2: pin variants, 3: pinned in one piece (no pipeline), 4: only the
// tip's position and velocity back, 5: only their envelope back
void deviceBatch(benchmark::State& st, Guess g, int mode = 0) {
  const long N = st.range(0);
  const BatchInputs& in = inputs(N, g);
  const std::vector<Sys>* var = mode == 2 ? &pinVariants(N) : nullptr;
  static std::unique_ptr<opencl::DeviceBatchSolver<Sys>> solver;
  if (!openDevice(st, solver)) return;
  solver->setPinnedTransfers(mode != 1);
  solver->setChunk(mode == 3 ? 0 : opencl::DeviceBatchSolver<Sys>::kChunk);
  if (mode >= 4)
    solver->setOutputs(tipOutputs(), {kTipColumns, mode == 4, mode == 5});
  else
    solver->clearOutputs();
  const BatchVariants<Sys> variants = var ? BatchVariants<Sys>(*var) : BatchVariants<Sys>();
  BatchResult res;
  solver->solve(in, res, variants);  // warm-up: the kernel build, the buffers
  TimingSums sums;
  for (auto _ : st) {
    solver->solve(in, res, variants);
    sums.add(solver->timing());
    benchmark::DoNotOptimize(res.qdd.data());
  }
  report(st, res, N);
  sums.report(st, solver->timing());
  // up: the driver values (3 a driver), the guess, the varied model numbers; down: q, qd, qdd, the
  // status, the iterations and the residual
  const double upBytes = 8.0 * (3 * 3 + (in.guesses.size() > 0 ? Sys::kCoordinates : 0) + solver->variantNumbers() * (var ? 1 : 0));
  double downBytes = 8.0 * 3 * Sys::kCoordinates + 4 + 4 + 8;
  if (mode >= 4) {  // the chosen columns, or each chunk's work-groups' extremes (4 numbers a column)
    const double nc = static_cast<double>(kTipColumns.size());
    double partials = 0.0;
    const long chunk = static_cast<long>(opencl::DeviceBatchSolver<Sys>::kChunk);
    for (long b = 0; b < N; b += chunk) {
      const long len = std::min(chunk, N - b), L = opencl::DeviceBatchSolver<Sys>::kEnvelopeLocal;
      partials += static_cast<double>(std::max(1L, std::min<long>(opencl::DeviceBatchSolver<Sys>::kEnvelopeGroups, (len + L - 1) / L)));
    }
    downBytes = 4 + 4 + 8 + (mode == 4 ? 8.0 * nc : 8.0 * 4 * nc * partials / static_cast<double>(N));
  }
  st.counters["bytes_per_pose"] = upBytes + downBytes;
  st.SetLabel(solver->runtime().info().name + " / " + solver->runtime().info().driverVersion);
}

// The cylinder lengths of N poses as a description (uniform inside the strokes, as makeInputs), and
// the same samples made on the host with the guesses: per-pose 3 mm off (near) or one at mid-stroke.
struct SampleBatch {
  InputSamples spec;
  BatchInputs guesses;  // the guesses alone: what the made batch takes beside the description
  BatchInputs filled;   // the samples made on the host (fillInputs) with the same guesses
};
const SampleBatch& sampleBatch(long N, bool near) {
  static std::map<std::pair<long, bool>, std::unique_ptr<SampleBatch>> cache;
  auto& slot = cache[{N, near}];
  if (!slot) {
    using namespace backhoe::geometry;
    slot = std::make_unique<SampleBatch>();
    SampleBatch& b = *slot;
    b.spec = InputSamples{20261222u, N,
                          {SampleDistribution::uniform(kBoomStroke.min + 0.02, kBoomStroke.max - 0.02),
                           SampleDistribution::uniform(kArmStroke.min + 0.02, kArmStroke.max - 0.02),
                           SampleDistribution::uniform(kBucketWorkingMin + 0.02, kBucketStroke.max - 0.02)}};
    fillInputs(b.spec, b.filled);
    if (near) {
      std::mt19937 rng(54321u);
      std::uniform_real_distribution<double> e(-3e-3, 3e-3);
      b.filled.guesses.resize(backhoe::kCoordinates, N);
      for (long k = 0; k < N; ++k) {
        b.filled.guesses.col(k) = backhoe::initialGuess(b.filled.inputs(0, k), b.filled.inputs(1, k), b.filled.inputs(2, k));
        for (int i = 0; i < backhoe::kCoordinates; ++i) b.filled.guesses(i, k) += e(rng);
      }
      b.guesses.guesses = b.filled.guesses;
    } else {
      b.filled.guess = backhoe::initialGuess(0.5 * (kBoomStroke.min + kBoomStroke.max), 0.5 * (kArmStroke.min + kArmStroke.max),
                                             0.5 * (kBucketWorkingMin + kBucketStroke.max));
      b.guesses.guess = b.filled.guess;
    }
  }
  return *slot;
}

// The batch of sampleBatch(N, near), its samples made on the device (made) or on the host and uploaded.
void deviceSamples(benchmark::State& st, bool near, bool made) {
  const long N = st.range(0);
  const SampleBatch& b = sampleBatch(N, near);
  static std::unique_ptr<opencl::DeviceBatchSolver<Sys>> solver;
  if (!openDevice(st, solver)) return;
  BatchResult res;
  const auto once = [&] {
    if (made)
      solver->solve(b.spec, b.guesses, res);
    else
      solver->solve(b.filled, res);
  };
  once();  // warm-up: the kernels' build, the buffers
  if (!res.error.empty()) {
    st.SkipWithError(res.error.c_str());
    return;
  }
  TimingSums sums;
  for (auto _ : st) {
    once();
    sums.add(solver->timing());
    benchmark::DoNotOptimize(res.qdd.data());
  }
  report(st, res, N);
  sums.report(st, solver->timing());
  const double upBytes = 8.0 * ((made ? 0 : 3 * 3) + (near ? Sys::kCoordinates : 0));
  st.counters["bytes_per_pose"] = upBytes + 8.0 * 3 * Sys::kCoordinates + 4 + 4 + 8;
  st.SetLabel(solver->runtime().info().name + " / " + solver->runtime().info().driverVersion);
}

// The near poses split between the device and the CPU cores beside it (opencl::MultiDeviceBatchSolver,
// the CPU batch on all hardware threads but one): the shares follow the rates of the call before,
// so two warm-up calls settle them. Baseline: batch/device/near in the same run.
void deviceWithCpu(benchmark::State& st) {
  const long N = st.range(0);
  const BatchInputs& in = inputs(N, Guess::Near);
  static std::unique_ptr<opencl::MultiDeviceBatchSolver<Sys>> solver;
  try {
    if (!solver)
      solver = std::make_unique<opencl::MultiDeviceBatchSolver<Sys>>(
          model(), std::vector<std::shared_ptr<opencl::Runtime>>{opencl::Runtime::shared(deviceSelector())},
          BatchOptions{}, true);
  } catch (const opencl::Error& e) {
    st.SkipWithError(e.what());
    return;
  }
  BatchResult res;
  solver->solve(in, res);  // warm-up: the kernel build, the buffers, the first rates
  solver->solve(in, res);  // the shares by those rates
  for (auto _ : st) {
    solver->solve(in, res);
    benchmark::DoNotOptimize(res.qdd.data());
  }
  report(st, res, N);
  const auto& parts = solver->parts();
  st.counters["cpu_share"] = static_cast<double>(parts.back().count) / static_cast<double>(N);
  st.counters["device_poses_per_s"] = solver->rates().front();
  st.counters["cpu_poses_per_s"] = solver->rates().back();
  st.SetLabel(solver->names().front() + " + " + solver->names().back());
}

// One buffer of st.range(0) MiB to or from the device, enqueue to finish.
void bus(benchmark::State& st, bool write, bool pinned) {
  const std::size_t bytes = static_cast<std::size_t>(st.range(0)) << 20;
  std::shared_ptr<opencl::Runtime> rt;
  try {
    rt = opencl::Runtime::shared(deviceSelector());
  } catch (const opencl::Error& e) {
    st.SkipWithError(e.what());
    return;
  }
  cl::Buffer device = rt->allocate(bytes, write ? CL_MEM_READ_ONLY : CL_MEM_WRITE_ONLY);
  std::vector<double> pageable;
  std::unique_ptr<opencl::detail::PinnedStaging> staging;
  double* host = nullptr;
  if (pinned) {
    staging = std::make_unique<opencl::detail::PinnedStaging>(*rt);
    host = staging->ensure(bytes);
  } else {
    pageable.assign(bytes / sizeof(double), 1.0);
    host = pageable.data();
  }
  std::fill_n(host, bytes / sizeof(double), 1.0);  // touched: no first-touch page faults in the timing
  cl::CommandQueue& q = rt->queue();
  const auto once = [&] {
    const cl_int e = write ? q.enqueueWriteBuffer(device, CL_TRUE, 0, bytes, host)
                           : q.enqueueReadBuffer(device, CL_TRUE, 0, bytes, host);
    if (e != CL_SUCCESS) st.SkipWithError("the transfer failed");
  };
  once();  // warm-up
  for (auto _ : st) once();
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations()) * static_cast<std::int64_t>(bytes));
  st.counters["GB_per_s"] = benchmark::Counter(static_cast<double>(bytes) / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  st.SetLabel(rt->info().name);
}
#endif

void registerAll() {
  auto* sched = benchmark::RegisterBenchmark("batch/cpu/schedule", cpuSchedule);
  sched->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
  for (long N : {1L, 10L, 100L, 1000L, 10000L, 100000L}) sched->Arg(N);
  // the same near poses solved in the given (scattered) order: the baseline of BatchOptions::localityOrder
  auto* given = benchmark::RegisterBenchmark("batch/cpu/near_given_order",
                                             [](benchmark::State& st) { cpuBatch(st, Guess::Near, false); });
  given->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
  for (long N : {1000L, 10000L, 100000L}) given->Arg(N);
  auto* cv = benchmark::RegisterBenchmark("batch/cpu/pin_variants", cpuVariants);
  cv->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
  for (long N : {1000L, 10000L, 100000L}) cv->Arg(N);
#ifdef MBKIN_BENCH_OPENCL
  auto* pg = benchmark::RegisterBenchmark("batch/device/near_pageable",
                                          [](benchmark::State& st) { deviceBatch(st, Guess::Near, 1); });
  pg->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
  for (long N : {10000L, 100000L, 1000000L}) pg->Arg(N);
  auto* dv = benchmark::RegisterBenchmark("batch/device/pin_variants",
                                          [](benchmark::State& st) { deviceBatch(st, Guess::Near, 2); });
  dv->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
  for (long N : {1000L, 10000L, 100000L, 1000000L}) dv->Arg(N);
  auto* whole = benchmark::RegisterBenchmark("batch/device/near_one_piece",
                                             [](benchmark::State& st) { deviceBatch(st, Guess::Near, 3); });
  whole->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
  for (long N : {100000L, 1000000L}) whole->Arg(N);
  // device-made samples against the same samples uploaded, registered in pairs to run side by side
  for (const bool near : {false, true})
    for (const long N : {10000L, 100000L, 1000000L}) {
      if (near && N > 100000L) continue;  // per-pose guesses of a million poses: 0.5 GB twice
      for (const bool made : {true, false}) {
        const std::string name =
            std::string("batch/device/samples_") + (made ? "made" : "uploaded") + (near ? "_near" : "");
        auto* b = benchmark::RegisterBenchmark(name.c_str(),
                                               [near, made](benchmark::State& st) { deviceSamples(st, near, made); });
        b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2)->Arg(N);
      }
    }
  // chosen outputs against batch/device/near (registered below), in the same run
  for (const int mode : {4, 5}) {
    auto* b = benchmark::RegisterBenchmark(mode == 4 ? "batch/device/tip_only" : "batch/device/tip_envelope",
                                           [mode](benchmark::State& st) { deviceBatch(st, Guess::Near, mode); });
    b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
    for (long N : {100000L, 1000000L}) b->Arg(N);
  }
  auto* mixed = benchmark::RegisterBenchmark("batch/device/near_with_cpu", deviceWithCpu);
  mixed->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
  for (long N : {100000L, 1000000L}) mixed->Arg(N);
  for (const bool write : {true, false})
    for (const bool pinned : {true, false}) {
      const std::string name = std::string("bus/device/") + (write ? "write" : "read") + (pinned ? "_pinned" : "_pageable");
      auto* b = benchmark::RegisterBenchmark(name.c_str(), [write, pinned](benchmark::State& st) { bus(st, write, pinned); });
      b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
      for (long mib : {1L, 16L, 256L}) b->Arg(mib);
    }
#endif
  const std::pair<const char*, Guess> guesses[] = {
      {"exact", Guess::Exact}, {"near", Guess::Near}, {"chain", Guess::Chain}, {"nominal", Guess::Nominal}};
  for (const auto& [name, g] : guesses) {
    const Guess gg = g;
    auto* b = benchmark::RegisterBenchmark((std::string("batch/cpu/") + name).c_str(),
                                           [gg](benchmark::State& st) { cpuBatch(st, gg); });
    b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
    for (long N : {1L, 10L, 100L, 1000L, 10000L, 100000L}) b->Arg(N);
#ifdef MBKIN_BENCH_OPENCL
    if (gg == Guess::Chain) continue;
    auto* d = benchmark::RegisterBenchmark((std::string("batch/device/") + name).c_str(),
                                           [gg](benchmark::State& st) { deviceBatch(st, gg); });
    d->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(0.2);
    for (long N : {1L, 10L, 100L, 1000L, 10000L, 100000L, 1000000L}) d->Arg(N);
#endif
  }
}

}  // namespace

int main(int argc, char** argv) {
  registerAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
