#pragma once
/// \file
/// \brief Batched kinematics on an OpenCL device: the whole Newton iteration, velocity and
///        acceleration of each pose in one work-item, with only the driver values (and guesses) in
///        and the poses out crossing the bus.
///
/// The kernel is generated for the system type (mbkin/opencl/batch_source.hpp) with the model's
/// numbers as literals, and the sparse LU of \f$\Phi_q\f$ as straight-line code along a pivot
/// sequence chosen once on the host at a nominal pose (mbkin/linalg/elimination.hpp). It is built
/// once per device and system through the Runtime's program cache. A RuntimeSystem gets the same
/// kernel as the System it could have been written as: each constraint's shape type is found once,
/// in DeviceShapes, and its description gives the code; a constraint of another shape is refused
/// when the solver is made (ModelError, naming it).
///
/// The host keeps the last word on every pose the device cannot vouch for: a pose whose driver
/// values cannot be evaluated (out of stroke, outside a spline, NaN), that does not converge, or
/// whose fixed pivots grow too much is solved again on the host by KinematicSolver with the sparse
/// policy, which pivots afresh and words its failure. So statuses and messages are the CPU's.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "../batch/batch_solver.hpp"
#include "../analysis/outputs.hpp"
#include "../batch/samples.hpp"
#include "../linalg/elimination.hpp"
#include "../linalg/sparse_policy.hpp"
#include "batch_source.hpp"
#include "clhpp.hpp"
#include "error.hpp"
#include <mbkin/opencl/kernel_sources.hpp>  // generated from kernels/*.cl
#include "runtime.hpp"
#include "samples.hpp"

namespace mbkin::opencl {

/// \brief Where the time of the last device batch went, in seconds (wall clock, host side).
struct BatchTiming {
  double driverValues = 0.0;  ///< evaluating every pose's driver values on the host
  double upload = 0.0;        ///< driver values and guesses to the device (with input samples: the sampling kernel)
  double kernel = 0.0;        ///< the kernel, enqueue to finish
  double download = 0.0;      ///< poses, statuses and residuals back
  double host = 0.0;          ///< poses solved again on the host
  Eigen::Index hostPoses = 0;  ///< how many poses the host solved again
  /// The chunks the poses crossed the bus and were solved in (DeviceBatchSolver::setChunk). With
  /// more than one, uploads, kernels and downloads overlap: kernel is their time together, from the
  /// first upload to the last pose copied out, and upload and download are 0.
  int chunks = 1;
};

/// \brief What a device batch with chosen outputs brings back (DeviceBatchSolver::setOutputs).
struct DeviceOutputOptions {
  /// The columns to compute, by name (Outputs::columnNames(): "tip.x", ..., "tip.az", "L", "L.rate",
  /// ...), in the order given; empty: every column of the outputs.
  std::vector<std::string> columns;
  bool perPose = true;    ///< every pose's chosen columns come back (BatchResult::outputs)
  bool envelope = false;  ///< their extremes over the solved poses, reduced on the device (BatchResult::envelope)
  /// \brief A histogram of a chosen column: bin i is [edges[i], edges[i + 1]), the last closed.
  struct Histogram {
    std::string column;         ///< one of the chosen columns
    std::vector<double> edges;  ///< 2 or more, finite, increasing
  };
  /// Histograms counted on the device with the envelope (OutputEnvelope::histograms; needs envelope).
  std::vector<Histogram> histograms = {};
};

namespace detail {

/// \brief Whether (\p v, pose \p i) comes before (\p m, pose \p mi) as a minimum (or, with \p max, a
///        maximum) of an OutputEnvelope: a smaller (larger) value, or the same value at a smaller
///        pose; a NaN value or a pose below 0 never does, and anything does before mi < 0 (none yet).
///        The rule of kernels/batch_outputs.cl.
inline bool envelopeTakes(double v, Eigen::Index i, double m, Eigen::Index mi, bool max) {
  if (i < 0 || std::isnan(v)) return false;
  if (mi < 0) return true;
  return (max ? v > m : v < m) || (v == m && i < mi);
}

/// \brief The slot of value \p v in a histogram of edges \p e (as kernels/batch_outputs.cl counts it):
///        0 below e[0], 1 + i in bin i, e.size() above the last edge; -1 for NaN (not counted).
inline int histogramSlot(const std::vector<double>& e, double v) {
  const int m = static_cast<int>(e.size());
  if (std::isnan(v)) return -1;
  if (v < e[0]) return 0;
  if (v > e[static_cast<std::size_t>(m - 1)]) return m;
  int lo = 0, hi = m - 1;
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    if (v < e[static_cast<std::size_t>(mid)])
      hi = mid;
    else
      lo = mid;
  }
  return 1 + lo;
}

/// \brief Adds \p n to slot \p slot (histogramSlot()) of \p h.
inline void histogramAdd(OutputHistogram& h, int slot, Eigen::Index n) {
  if (slot < 0) return;
  if (slot == 0)
    h.below += n;
  else if (slot > static_cast<int>(h.counts.size()))
    h.above += n;
  else
    h.counts[static_cast<std::size_t>(slot - 1)] += n;
}

/// \brief Merges value \p v of column \p c at pose \p i into \p e.
inline void envelopeMerge(OutputEnvelope& e, Eigen::Index c, double v, Eigen::Index i) {
  const std::size_t cc = static_cast<std::size_t>(c);
  if (envelopeTakes(v, i, e.min[c], e.argmin[cc], false)) {
    e.min[c] = v;
    e.argmin[cc] = i;
  }
  if (envelopeTakes(v, i, e.max[c], e.argmax[cc], true)) {
    e.max[c] = v;
    e.argmax[cc] = i;
  }
}

/// \brief The value, rate and second rate of driver \p c at \p t for the pose's input values \p inputs
///        (null: none) into \p out (its shape's drive(), which also checks a cylinder's stroke); false
///        when the host solver would reject them (an exception, a length outside the stroke, a
///        non-finite value).
template <class C>
bool driverValue(const C& c, double t, const mbkin::detail::InputFrame* inputs, double* out) {
  static_assert(kIsDescribed<C>, "mbkin::opencl: this driver type has no description (a Shape with describe() and "
                                 "drive(t)), so the device batch cannot evaluate it: see docs/extending.md");
  if constexpr (kIsDescribed<C>)
    return shapeDriverValue(c.shape(), t, inputs, out);
  else
    return false;
}

template <class Sys, std::size_t... Ks>
bool driverValues(const Sys& sys, double t, const mbkin::detail::InputFrame* inputs, double* out,
                  std::index_sequence<Ks...>) {
  bool ok = true;
  int d = 0;
  const auto one = [&](const auto& c) {
    using C = std::decay_t<decltype(c)>;
    if constexpr (C::kIsDriver) {
      ok = driverValue(c, t, inputs, out + 3 * d) && ok;
      ++d;
    }
  };
  (one(sys.template constraint<Ks>()), ...);
  return ok;
}

/// \brief Calls \p f with every constraint of the System \p sys, in order.
template <class Sys, class F, std::size_t... Ks>
void forEachConstraint(const Sys& sys, F&& f, std::index_sequence<Ks...>) {
  (f(sys.template constraint<Ks>()), ...);
}

/// \brief For device-generated inputs: whether driver shape \p s takes its value from an input slot
///        (its time function is Input), which, and the values it admits ([lo, hi], a cylinder's stroke).
template <class S>
bool inputDriver(const S& /*s*/, int& /*slot*/, double& /*lo*/, double& /*hi*/) {
  return false;
}
inline bool inputDriver(const shapes::RotationDriver<Input>& s, int& slot, double& /*lo*/, double& /*hi*/) {
  slot = s.theta.slot();
  return true;
}
inline bool inputDriver(const shapes::CoordinateDriver<Input>& s, int& slot, double& /*lo*/, double& /*hi*/) {
  slot = s.value.slot();
  return true;
}
inline bool inputDriver(const shapes::Distance<Input>& s, int& slot, double& lo, double& hi) {
  slot = s.lengthFunction.slot();
  lo = s.lo;
  hi = s.hi;
  return true;
}

/// \brief driverValues() of a RuntimeSystem, through the device forms \p forms of its constraints.
inline bool runtimeDriverValues(const RuntimeSystem& sys, const std::vector<const RuntimeDeviceForm*>& forms, double t,
                                const mbkin::detail::InputFrame* inputs, double* out) {
  bool ok = true;
  int d = 0;
  for (int k = 0; k < sys.constraintCount(); ++k)
    if (sys.isDriver(k)) {
      ok = forms[static_cast<std::size_t>(k)]->drive(sys, k, t, inputs, out + 3 * d) && ok;
      ++d;
    }
  return ok;
}

/// \brief The sizes of a System as constants (-1 for a RuntimeSystem, whose sizes are numbers).
template <class Sys, class = void>
struct DeviceSizes {
  static constexpr int kCoordinates = -1;
  static constexpr int kDriverValues = -1;
};
template <class Sys>
struct DeviceSizes<Sys, std::void_t<decltype(Sys::kCoordinates)>> {
  static constexpr int kCoordinates = Sys::kCoordinates;
  static constexpr int kDriverValues = 3 * Sys::kDriverEquations;
};

/// \brief A host buffer in pinned (page-locked) memory, CL_MEM_ALLOC_HOST_PTR, mapped for as long as it
///        lives: transfers from and to it run at the bus's DMA speed, where pageable memory goes
///        through the driver's own staging copy.
class PinnedStaging {
 public:
  explicit PinnedStaging(Runtime& rt) : rt_(rt) {}
  ~PinnedStaging() { release(); }
  PinnedStaging(const PinnedStaging&) = delete;
  PinnedStaging& operator=(const PinnedStaging&) = delete;

  /// \brief At least \p bytes of mapped pinned memory (grown by half again when too small).
  double* ensure(std::size_t bytes) {
    if (bytes <= bytes_ && ptr_) return ptr_;
    release();
    const std::size_t b = std::max(bytes, bytes_ + bytes_ / 2);
    buf_ = rt_.allocate(b, CL_MEM_ALLOC_HOST_PTR | CL_MEM_READ_WRITE);
    cl_int err = CL_SUCCESS;
    void* p = rt_.queue().enqueueMapBuffer(buf_, CL_TRUE, CL_MAP_READ | CL_MAP_WRITE, 0, b, nullptr, nullptr, &err);
    if (err != CL_SUCCESS || !p)
      throw Error(ErrorKind::OutOfMemory, "mbkin::opencl::DeviceBatchSolver: cannot map a pinned host buffer", err);
    ptr_ = static_cast<double*>(p);
    bytes_ = b;
    return ptr_;
  }
  double* data() const { return ptr_; }

 private:
  void release() {
    if (ptr_) {
      rt_.queue().enqueueUnmapMemObject(buf_, ptr_);
      rt_.queue().finish();
    }
    ptr_ = nullptr;
    buf_ = cl::Buffer();
  }
  Runtime& rt_;
  cl::Buffer buf_;
  double* ptr_ = nullptr;
  std::size_t bytes_ = 0;
};

/// \brief memcpy over \p threads threads for large blocks (the bus outruns one core's copy).
inline void parallelCopy(void* dst, const void* src, std::size_t bytes, int threads) {
  constexpr std::size_t kPerThread = std::size_t(4) << 20;
  const int t = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::max(1, threads)),
                                                       std::max<std::size_t>(1, bytes / kPerThread)));
  if (t <= 1) {
    if (bytes) std::memcpy(dst, src, bytes);
    return;
  }
  const auto part = [&](int w) {
    const std::size_t b = bytes * static_cast<std::size_t>(w) / static_cast<std::size_t>(t);
    const std::size_t e = bytes * static_cast<std::size_t>(w + 1) / static_cast<std::size_t>(t);
    std::memcpy(static_cast<char*>(dst) + b, static_cast<const char*>(src) + b, e - b);
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < t; ++w) pool.emplace_back(part, w);
  part(0);
  for (std::thread& th : pool) th.join();
}

}  // namespace detail

/// \brief Solves batches of independent poses of a System on an OpenCL device (see the file comment).
///
/// Same inputs and results as mbkin::BatchSolver (BatchInputs, BatchResult); BatchGuess::Chain is
/// not available on the device (the poses are solved in parallel), every pose starts from its given
/// guess. The Newton step is always the LU step.
///
/// \tparam Sys a System<...> of joints and drivers with OpenCL forms (all of mbkin's), or a
///         RuntimeSystem whose constraints are of the shapes of DeviceShapes (every built-in shape,
///         the drivers with every built-in time function: all that a model file makes)
template <class Sys>
class DeviceBatchSolver {
 public:
  /// \brief Number of coordinates of a pose (-1 for a RuntimeSystem: see size()).
  static constexpr int kSize = detail::DeviceSizes<Sys>::kCoordinates;
  /// \brief Driver values per pose, value, rate and second rate of each driver equation (-1 for a
  ///        RuntimeSystem: see driverValues()).
  static constexpr int kDriverValues = detail::DeviceSizes<Sys>::kDriverValues;
  /// \brief Work-items per work-group, unless setLocalSize() chose another.
  static constexpr int kLocalSize = 64;

  /// \brief A device batch solver on the device of \p runtime.
  /// \throws ModelError for a RuntimeSystem with a constraint whose shape is not in DeviceShapes (a
  ///         shape of one's own, a constraint object with an evaluate() of its own): its message names
  ///         the constraint; such a system is solved by the CPU BatchSolver
  DeviceBatchSolver(const Sys& system, std::shared_ptr<Runtime> runtime, BatchOptions options = {})
      : sys_(system),
        rt_(std::move(runtime)),
        opt_(options),
        host_(system, hostOptions(options)),
        n_(mbkin::detail::SystemFacts<Sys>::coordinates(system)),
        nd_(3 * mbkin::detail::SystemFacts<Sys>::driverEquations(system)) {
    if constexpr (detail::kIsRuntimeSystem<Sys>)
      forms_ = detail::runtimeDeviceForms(system, "mbkin::opencl::DeviceBatchSolver");
    requirePrecision(rt_->info(), Precision::Double);
  }
  /// \brief A device batch solver on the device \p selector chooses (a GPU by default).
  explicit DeviceBatchSolver(const Sys& system, const DeviceSelector& selector = DeviceSelector::gpu(),
                             BatchOptions options = {})
      : DeviceBatchSolver(system, Runtime::shared(selector), options) {}

  /// \brief Number of coordinates of a pose.
  int size() const { return n_; }
  /// \brief Driver values per pose (value, rate and second rate of each driver equation).
  int driverValues() const { return nd_; }

  /// \brief Fixes the elimination at the Jacobian of the pose solved from \p guess at time \p t
  ///        (with the input slots \p inputs, if the drivers read any) and builds the kernel.
  ///        solve() does this with its first pose when it has not been done.
  /// \return false when that pose cannot be solved on the host (nothing is prepared then)
  bool prepare(const Eigen::VectorXd& guess, double t = 0.0, const Eigen::VectorXd& inputs = Eigen::VectorXd()) {
    return prepareOn(sys_, guess, t, inputs);
  }

  /// \brief Solves every pose of \p in, pose k on its own geometry variant (see mbkin::BatchVariants):
  ///        the numbers that differ between the variants and the solver's system are read by the kernel
  ///        from a per-pose array (a second kernel, built when variants first come, and again when
  ///        more numbers vary than it reads); the others stay literals.
  BatchResult solve(const BatchInputs& in, const BatchVariants<Sys>& variants) {
    BatchResult out;
    solve(in, out, variants);
    return out;
  }

 private:
  bool prepareOn(const Sys& sys, const Eigen::VectorXd& guess, double t, const Eigen::VectorXd& inputs) {
    KinematicSolver<Sys, SparseLUPolicy> solver(sys, opt_.solver);
    State s;
    s.q = guess;
    if (inputs.size() > 0) solver.setInputs(inputs.data(), static_cast<int>(inputs.size()));
    const SolveReport rep = solver.solve(s, t);
    if (!rep) return false;
    plan_ = analyseElimination(n_, detail::jacobianPattern(sys), solver.data().J, SparseLUPolicy::kPivotThreshold);
    source_ = program(nullptr);
    kernel_ = rt_->kernel("mbkin_batch_solve", source_, "-cl-std=CL1.2");
    kernelGeo_ = cl::Kernel();
    geoSlots_.clear();
    geoCount_ = 0;
    prepared_ = true;
    return true;
  }

  std::string program(const std::vector<int>* geoSlots) const {
    const char* common = kernels::find("batch_common");
    const char* newton = kernels::find("batch_newton");
    if (!common || !newton) throw Error(ErrorKind::Runtime, "kernels/batch_common.cl or batch_newton.cl is not embedded");
    return std::string(common) + "\n" + batchSystemSource(sys_, plan_, kGrowthLimit, geoSlots) + "\n" + newton;
  }

 public:
  /// \brief Solves every pose of \p in.
  BatchResult solve(const BatchInputs& in) {
    BatchResult out;
    solve(in, out);
    return out;
  }

  /// \brief Solves every pose of \p in into \p out, on the geometry \p variants when they are given.
  /// \throws mbkin::opencl::Error when the device fails (out of memory, a launch failure)
  void solve(const BatchInputs& in, BatchResult& out, const BatchVariants<Sys>& variants = {}) {
    solveImpl(in, out, variants, nullptr);
  }

  /// \brief Solves the batch that \p samples describes, its input slots made on the device: pose k's
  ///        slot values are sample k of \p samples (mbkin/batch/samples.hpp), generated by the kernel
  ///        from (seed, k) beside the Newton kernel, so that only the description (and the guesses of
  ///        \p in) crosses the bus. \p in gives the guesses alone (one common guess or n x N), no
  ///        times and no inputs: every pose is at t = 0, with zero input rates. The poses equal those
  ///        that BatchSolver solves from fillInputs(samples, in) (the samples bit for bit the same,
  ///        the poses to round-off; docs/batch.md). Each driver whose time function is Input takes its
  ///        slot's sample (a cylinder's sample outside its stroke is answered by the host, with the
  ///        CPU's message); every other driver its value at t = 0. A RuntimeSystem's samples are made
  ///        on the host (fillInputs) and solved as any BatchInputs.
  BatchResult solve(const InputSamples& samples, const BatchInputs& in) {
    BatchResult out;
    solve(samples, in, out);
    return out;
  }
  /// \brief solve(samples, in) into \p out. A malformed description (checkSamples), times or inputs
  ///         in \p in, or a system that reads more input slots than \p samples describes, or reads them
  ///         through a time function other than Input, is a malformed batch (BatchResult::error).
  void solve(const InputSamples& samples, const BatchInputs& in, BatchResult& out) {
    const auto refuse = [&](const std::string& why) {
      timing_ = BatchTiming{};
      out.resize(n_, 0);
      out.error = "mbkin::opencl::DeviceBatchSolver: " + why;
    };
    const std::string bad = checkSamples(samples);
    if (!bad.empty()) return refuse(bad);
    if (in.times.size() > 0 || in.inputs.size() > 0 || in.inputRates.size() > 0 || in.inputAccelerations.size() > 0)
      return refuse("a batch of input samples takes its inputs from them: give only guesses beside them, no times "
                    "and no inputs");
    if (samples.count > 0x7fffffff) return refuse("more than 2^31 - 1 poses of input samples");
    if constexpr (detail::kIsRuntimeSystem<Sys>) {
      BatchInputs filled = in;  // the samples made on the host
      fillInputs(samples, filled);
      solveImpl(filled, out, {}, nullptr);
    } else {
      const std::string why = sampleDrivers(samples);
      if (!why.empty()) return refuse(why);
      solveImpl(in, out, {}, &samples);
    }
  }

 private:
  void solveImpl(const BatchInputs& in, BatchResult& out, const BatchVariants<Sys>& variants,
                 const InputSamples* spec) {
    timing_ = BatchTiming{};
    const Eigen::Index nv = spec ? spec->count : (variants.given() ? variants.size() : -1);
    const std::string badOptions = checkOptions(opt_);
    if (!badOptions.empty()) {
      out.resize(n_, 0);
      out.error = "mbkin::opencl::DeviceBatchSolver: " + badOptions;
      return;
    }
    const std::string bad = mbkin::detail::checkBatchShape(in, n_, nv);
    if (!bad.empty()) {
      out.resize(n_, 0);
      out.error = "mbkin::opencl::DeviceBatchSolver: " + bad;
      return;
    }
    const Eigen::Index N = mbkin::detail::batchSize(in, nv);
    const bool chosen = hasOutputs();  // chosen outputs instead of q, qd and qdd
    out.resize(chosen ? 0 : n_, N);
    if (chosen) beginOutputs(out, N);
    if (N == 0) return;
    const BatchVariants<Sys>* var = variants.given() ? &variants : nullptr;
    if (!prepared_) {
      for (Eigen::Index k = 0; k < std::min<Eigen::Index>(N, 8) && !prepared_; ++k) {
        const Eigen::VectorXd g = in.guesses.size() > 0 ? Eigen::VectorXd(in.guesses.col(k)) : in.guess;
        const double t = in.times.size() > 0 ? in.times[k] : 0.0;
        Eigen::VectorXd u = in.inputs.size() > 0 ? Eigen::VectorXd(in.inputs.col(k)) : Eigen::VectorXd();
        if (spec) {
          u.resize(spec->slotCount());
          fillSamples(*spec, k, 1, u.data());
        }
        if (!var) {
          prepareOn(sys_, g, t, u);
          continue;
        }
        try {  // the elimination is fixed at a pose of the first variant that assembles
          Sys scratch(sys_);
          const Sys& v = var->get(k, scratch);
          if (sameStructure(v)) prepareOn(v, g, t, u);
        } catch (const std::exception&) {
        }
      }
      if (!prepared_) {  // nothing to fix the elimination at: the host solves everything
        std::vector<Eigen::Index> all(static_cast<std::size_t>(N));
        for (Eigen::Index k = 0; k < N; ++k) all[static_cast<std::size_t>(k)] = k;
        if (chosen)
          hostOutputs(in, all, out, variants, spec);
        else if (spec)
          hostSamples(*spec, in, all, out);
        else
          host_.solveSubset(in, all, out, variants);
        timing_.hostPoses = N;
        return;
      }
    }
    using Clock = std::chrono::steady_clock;
    auto t0 = Clock::now();
    const auto lap = [&t0](double& into) {
      const auto t1 = Clock::now();
      into = std::chrono::duration<double>(t1 - t0).count();
      t0 = t1;
    };
    // driver values on the host (the time functions are C++): 3 numbers per driver equation
    const std::size_t drvCount = static_cast<std::size_t>(N) * std::max(1, nd_);
    hostOnly_.assign(static_cast<std::size_t>(N), 0);
    if (spec) {  // made on the device: no driver values on the host, none on the bus
      drvOut_ = nullptr;
    } else {
      if (pinned_) {
        if (!stDrv_) stDrv_ = std::make_unique<detail::PinnedStaging>(*rt_);
        drvOut_ = stDrv_->ensure(sizeof(double) * drvCount);
      } else {
        drv_.resize(drvCount);
        drvOut_ = drv_.data();
      }
      hostPass(in, N, var);
    }
    for (Eigen::Index k = 0; k < N; ++k) out.times[k] = in.times.size() > 0 ? in.times[k] : 0.0;
    lap(timing_.driverValues);

    const bool perPose = in.guesses.size() > 0;
    const std::size_t guessCount = perPose ? static_cast<std::size_t>(N) * n_ : static_cast<std::size_t>(n_);
    ensureBuffers(static_cast<std::size_t>(N), guessCount, var ? static_cast<std::size_t>(N) * geoCount_ : 1);
    if (spec) check(sampleKernel_.setArg(9, bDrv_), "sampling kernel arguments");
    const std::size_t n = static_cast<std::size_t>(N), nq = static_cast<std::size_t>(n_);
    const std::size_t nd = static_cast<std::size_t>(std::max(1, nd_)), ng = var ? geoCount_ : 0;
    // In chunks of chunk_ poses over kPipelineQueues in-order queues when the batch is larger: chunk
    // c's upload, kernel and download on queue c mod 3, so that one chunk's upload, another's kernel
    // and a third's download overlap (a GPU's copy engines and its compute units work at once); the
    // host copies a chunk's poses out of pinned memory while the later chunks are on the device.
    const std::size_t chunk = chunk_ > 0 && n > chunk_ ? chunk_ : n;
    const std::size_t chunks = (n + chunk - 1) / chunk;
    const bool overlap = chunks > 1;
    const int lanes = overlap ? kPipelineQueues : 1;
    while (static_cast<int>(lanes_.size()) < lanes - 1) {
      cl_int err = CL_SUCCESS;
      lanes_.emplace_back(rt_->context(), rt_->device(), 0, &err);
      check(err, "a command queue");
    }
    const auto lane = [&](std::size_t c) -> cl::CommandQueue& {
      const std::size_t l = c % static_cast<std::size_t>(lanes);
      return l == 0 ? rt_->queue() : lanes_[l - 1];
    };
    timing_.chunks = static_cast<int>(chunks);
    const std::size_t nc = outCols_.size();  // chosen columns (0: q, qd and qdd)
    if (chosen) {
      ensureOutputBuffers(n, chunks);
      int oa = 1;  // argument 0, the end of the chunk's poses, is set for each chunk
      cl_int oe = CL_SUCCESS;
      for (const cl::Buffer* b : {&bQ_, &bQd_, &bQdd_, &bDrv_, &bStatus_, &bOut_})
        if (oe == CL_SUCCESS) oe = outKernel_.setArg(oa++, *b);
      if (outOpt_.envelope) {  // arguments 0, 1 and 5, the chunk's poses and its slot, for each chunk
        if (oe == CL_SUCCESS) oe = envKernel_.setArg(2, bOut_);
        if (oe == CL_SUCCESS) oe = envKernel_.setArg(3, bStatus_);
        if (oe == CL_SUCCESS) oe = envKernel_.setArg(4, bPartial_);
      }
      if (histCounts_ > 0) {  // the counts from zero, before any chunk's kernels on any queue
        if (oe == CL_SUCCESS) oe = histKernel_.setArg(1, bOut_);
        if (oe == CL_SUCCESS) oe = histKernel_.setArg(2, bStatus_);
        if (oe == CL_SUCCESS) oe = histKernel_.setArg(8, bHCounts_);
        const std::vector<cl_uint> zeros(histCounts_, 0u);
        if (oe == CL_SUCCESS)
          oe = rt_->queue().enqueueWriteBuffer(bHCounts_, CL_TRUE, 0, sizeof(cl_uint) * histCounts_, zeros.data());
      }
      check(oe, "outputs kernel arguments");
    }
    const double* guessSrc = perPose ? in.guesses.data() : in.guess.data();
    if (pinned_ && perPose) {  // through pinned memory, copied on every core
      if (!stGuess_) stGuess_ = std::make_unique<detail::PinnedStaging>(*rt_);
      double* staged = stGuess_->ensure(sizeof(double) * guessCount);
      detail::parallelCopy(staged, guessSrc, sizeof(double) * guessCount, copyThreads());
      guessSrc = staged;
    }
    if (!perPose)  // the one guess, before any chunk's kernel on any queue
      check(rt_->queue().enqueueWriteBuffer(bGuess_, CL_TRUE, 0, sizeof(double) * nq, guessSrc), "guesses");

    cl::Kernel& kernel = var ? kernelGeo_ : kernel_;
    int a = 1;  // argument 0, the end of the chunk's poses, is set for each chunk
    cl_int e = CL_SUCCESS;
    const auto arg = [&](const auto& v) {
      if (e == CL_SUCCESS) e = kernel.setArg(a++, v);
    };
    arg(bDrv_);
    arg(bGuess_);
    arg(static_cast<cl_int>(perPose ? n_ : 0));
    arg(bGeo_);
    arg(static_cast<cl_int>(var ? geoCount_ : 0));
    arg(opt_.solver.residualTolerance);
    arg(opt_.solver.stepTolerance);
    arg(static_cast<cl_int>(opt_.solver.maxIterations));
    arg(kPivotRatioLimit);
    arg(kSolveTolerance);
    arg(bQ_);
    arg(bQd_);
    arg(bQdd_);
    arg(bStatus_);
    arg(bIter_);
    arg(bRes_);
    check(e, "kernel arguments");

    status_.resize(n);
    static_assert(sizeof(cl_int) == sizeof(int), "mbkin::opencl: cl_int and int differ");
    double* staged = nullptr;  // q, qd and qdd in pinned memory, one block after the other
    if (pinned_) {
      if (!stOut_) stOut_ = std::make_unique<detail::PinnedStaging>(*rt_);
      staged = stOut_->ensure(chosen ? sizeof(double) * std::max<std::size_t>(1, outOpt_.perPose ? n * nc : 1)
                                     : 3 * sizeof(double) * n * nq);
    }
    double* const to[3] = {out.q.data(), out.qd.data(), out.qdd.data()};  // n_ x N, column by column
    const cl::Buffer* const from[3] = {&bQ_, &bQd_, &bQdd_};
    std::vector<std::array<cl::Event, 3>> arrived(chunks);  // each chunk's q, qd and qdd read
    const std::size_t local = static_cast<std::size_t>(local_);
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t b = c * chunk, len = std::min(chunk, n - b);
      cl::CommandQueue& q = lane(c);
      const auto write = [&](const cl::Buffer& buf, std::size_t first, std::size_t count, const double* src,
                             const char* what) {
        check(q.enqueueWriteBuffer(buf, CL_FALSE, sizeof(double) * first, sizeof(double) * count, src + first), what);
      };
      if (ng > 0) write(bGeo_, b * ng, len * ng, geo_.data(), "geometry");
      if (spec) {  // the chunk's driver values from its samples, on the device, before its Newton kernel
        check(sampleKernel_.setArg(0, static_cast<cl_int>(b + len)), "sampling kernel arguments");
        e = q.enqueueNDRangeKernel(sampleKernel_, cl::NDRange(b), cl::NDRange((len + local - 1) / local * local),
                                   cl::NDRange(local));
        if (e != CL_SUCCESS)
          throw Error(ErrorKind::LaunchFailed, "cannot launch mbkin_batch_samples for " + std::to_string(len) + " poses", e);
      } else {
        write(bDrv_, b * nd, len * nd, drvOut_, "driver values");
      }
      if (perPose) write(bGuess_, b * nq, len * nq, guessSrc, "guesses");
      if (!overlap) {
        rt_->finish();
        lap(timing_.upload);
      }
      check(kernel.setArg(0, static_cast<cl_int>(b + len)), "kernel arguments");
      e = q.enqueueNDRangeKernel(kernel, cl::NDRange(b), cl::NDRange((len + local - 1) / local * local),
                                 cl::NDRange(local));
      if (e != CL_SUCCESS)
        throw Error(ErrorKind::LaunchFailed, "cannot launch mbkin_batch_solve for " + std::to_string(len) + " poses", e);
      if (chosen) {  // the chunk's outputs from its poses in device memory, then their extremes
        check(outKernel_.setArg(0, static_cast<cl_int>(b + len)), "outputs kernel arguments");
        e = q.enqueueNDRangeKernel(outKernel_, cl::NDRange(b), cl::NDRange((len + local - 1) / local * local),
                                   cl::NDRange(local));
        if (e != CL_SUCCESS)
          throw Error(ErrorKind::LaunchFailed, "cannot launch mbkin_batch_outputs for " + std::to_string(len) + " poses", e);
        if (outOpt_.envelope) {
          const std::size_t groups = envelopeGroups(len), L = static_cast<std::size_t>(kEnvelopeLocal);
          e = envKernel_.setArg(0, static_cast<cl_int>(b));
          if (e == CL_SUCCESS) e = envKernel_.setArg(1, static_cast<cl_int>(b + len));
          if (e == CL_SUCCESS) e = envKernel_.setArg(5, static_cast<cl_int>(c * kEnvelopeGroups));
          check(e, "envelope kernel arguments");
          e = q.enqueueNDRangeKernel(envKernel_, cl::NullRange, cl::NDRange(groups * L), cl::NDRange(L));
          if (e != CL_SUCCESS)
            throw Error(ErrorKind::LaunchFailed, "cannot launch mbkin_batch_envelope for " + std::to_string(len) + " poses", e);
        }
        if (histCounts_ > 0) {
          check(histKernel_.setArg(0, static_cast<cl_int>(b + len)), "histogram kernel arguments");
          e = q.enqueueNDRangeKernel(histKernel_, cl::NDRange(b), cl::NDRange((len + local - 1) / local * local),
                                     cl::NDRange(local));
          if (e != CL_SUCCESS)
            throw Error(ErrorKind::LaunchFailed, "cannot launch mbkin_batch_histogram for " + std::to_string(len) + " poses", e);
        }
      }
      if (!overlap) {
        rt_->finish();
        lap(timing_.kernel);
      }
      if (chosen) {  // only the chosen outputs and the groups' extremes come back
        if (outOpt_.perPose)
          check(q.enqueueReadBuffer(bOut_, CL_FALSE, sizeof(double) * b * nc, sizeof(double) * len * nc,
                                    (staged ? staged : out.outputs.data()) + b * nc, nullptr, &arrived[c][0]),
                "outputs");
        if (outOpt_.envelope) {
          const std::size_t at = c * static_cast<std::size_t>(kEnvelopeGroups) * nc * 4;
          check(q.enqueueReadBuffer(bPartial_, CL_FALSE, sizeof(double) * at, sizeof(double) * envelopeGroups(len) * nc * 4,
                                    envPartial_.data() + at),
                "the envelope");
        }
      } else {
        const std::size_t bytes = sizeof(double) * len * nq, at = sizeof(double) * b * nq;
        for (std::size_t i = 0; i < 3; ++i)
          check(q.enqueueReadBuffer(*from[i], CL_FALSE, at, bytes,
                                    staged ? staged + i * n * nq + b * nq : to[i] + b * nq, nullptr, &arrived[c][i]),
                "poses");
      }
      check(q.enqueueReadBuffer(bStatus_, CL_FALSE, sizeof(cl_int) * b, sizeof(cl_int) * len, status_.data() + b),
            "statuses");
      check(q.enqueueReadBuffer(bIter_, CL_FALSE, sizeof(cl_int) * b, sizeof(cl_int) * len, out.iterations.data() + b),
            "iterations");
      check(q.enqueueReadBuffer(bRes_, CL_FALSE, sizeof(double) * b, sizeof(double) * len, out.residual.data() + b),
            "residuals");
      check(q.flush(), "a flush");
    }
    // in order, each block copied out of pinned memory on every core while the next ones travel
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t b = c * chunk, len = std::min(chunk, n - b);
      if (chosen) {
        if (outOpt_.perPose) {
          check(arrived[c][0].wait(), "outputs");
          if (staged)
            detail::parallelCopy(out.outputs.data() + b * nc, staged + b * nc, sizeof(double) * len * nc, copyThreads());
        }
        continue;
      }
      for (std::size_t i = 0; i < 3; ++i) {
        check(arrived[c][i].wait(), "poses");
        if (staged)
          detail::parallelCopy(to[i] + b * nq, staged + i * n * nq + b * nq, sizeof(double) * len * nq, copyThreads());
      }
    }
    for (int l = 0; l < lanes; ++l) check(lane(static_cast<std::size_t>(l)).finish(), "a finish");
    lap(overlap ? timing_.kernel : timing_.download);

    std::vector<Eigen::Index> again;
    for (std::size_t k = 0; k < n; ++k)
      if (status_[k] != 0 || hostOnly_[k]) again.push_back(static_cast<Eigen::Index>(k));
    if (chosen) {
      if (outOpt_.envelope)  // every group's extremes, merged by the kernel's rule
        for (std::size_t c = 0; c < chunks; ++c) {
          const std::size_t b = c * chunk, len = std::min(chunk, n - b);
          for (std::size_t g = 0; g < envelopeGroups(len); ++g)
            for (std::size_t j = 0; j < nc; ++j) {
              const double* x = envPartial_.data() + ((c * kEnvelopeGroups + g) * nc + j) * 4;
              const Eigen::Index col = static_cast<Eigen::Index>(j);
              if (x[1] >= 0.0) detail::envelopeMerge(out.envelope, col, x[0], static_cast<Eigen::Index>(x[1]));
              if (x[3] >= 0.0) detail::envelopeMerge(out.envelope, col, x[2], static_cast<Eigen::Index>(x[3]));
            }
        }
      if (histCounts_ > 0) {  // every lane has finished: the counts of all chunks
        std::vector<cl_uint> counts(histCounts_);
        check(rt_->queue().enqueueReadBuffer(bHCounts_, CL_TRUE, 0, sizeof(cl_uint) * histCounts_, counts.data()),
              "the histograms");
        std::size_t at = 0;
        for (OutputHistogram& h : out.envelope.histograms) {
          for (int slot = 0; slot <= static_cast<int>(h.edges.size()); ++slot)
            detail::histogramAdd(h, slot, static_cast<Eigen::Index>(counts[at + static_cast<std::size_t>(slot)]));
          at += h.edges.size() + 1;
        }
      }
      hostOutputs(in, again, out, variants, spec);
    } else if (!again.empty()) {
      if (spec)
        hostSamples(*spec, in, again, out);
      else
        host_.solveSubset(in, again, out, variants);
    }
    timing_.hostPoses = static_cast<Eigen::Index>(again.size());
    lap(timing_.host);
  }

  // The poses \p which of the batch of \p samples solved on the host, from their samples made there
  // (bitwise those of the device for uniform slots), into the same columns of \p out.
  void hostSamples(const InputSamples& samples, const BatchInputs& in, const std::vector<Eigen::Index>& which,
                   BatchResult& out) {
    const Eigen::Index M = static_cast<Eigen::Index>(which.size());
    BatchInputs sub;
    sub.inputs.resize(samples.slotCount(), M);
    if (in.guesses.size() > 0)
      sub.guesses.resize(n_, M);
    else
      sub.guess = in.guess;
    for (Eigen::Index i = 0; i < M; ++i) {
      const Eigen::Index k = which[static_cast<std::size_t>(i)];
      fillSamples(samples, k, 1, sub.inputs.col(i).data());
      if (in.guesses.size() > 0) sub.guesses.col(i) = in.guesses.col(k);
    }
    const BatchResult r = host_.solve(sub);
    for (Eigen::Index i = 0; i < M && r.error.empty(); ++i) {
      const Eigen::Index k = which[static_cast<std::size_t>(i)];
      const std::size_t kk = static_cast<std::size_t>(k), ii = static_cast<std::size_t>(i);
      out.times[k] = 0.0;
      out.q.col(k) = r.q.col(i);
      out.qd.col(k) = r.qd.col(i);
      out.qdd.col(k) = r.qdd.col(i);
      out.status[kk] = r.status[ii];
      out.iterations[kk] = r.iterations[ii];
      out.residual[k] = r.residual[i];
      out.messages[kk] = r.messages[ii];
    }
  }

  // For a batch of input samples: which input slot each driver reads (or -1: its fixed value at
  // t = 0), the values it admits, uploaded with the distributions, and the sampling kernel's fixed
  // arguments. "" when the system can take them, else why not.
  std::string sampleDrivers(const InputSamples& samples) {
    const int drivers = nd_ / 3;
    std::vector<cl_int> slot(static_cast<std::size_t>(std::max(1, drivers)), -1);
    std::vector<double> fixed(static_cast<std::size_t>(3 * std::max(1, drivers)), 0.0);
    std::vector<double> bounds(static_cast<std::size_t>(2 * std::max(1, drivers)), 0.0);
    std::string why;
    if constexpr (!detail::kIsRuntimeSystem<Sys>) {
      const mbkin::detail::InputFrame none{nullptr, nullptr, nullptr, 0};  // an Input read through it throws
      int d = 0;
      const auto one = [&](const auto& c) {
        using C = std::decay_t<decltype(c)>;
        if constexpr (C::kIsDriver) {
          const std::size_t dd = static_cast<std::size_t>(d);
          int j = -1;
          double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
          if (detail::inputDriver(c.shape(), j, lo, hi)) {
            if (j >= samples.slotCount() && why.empty())
              why = "driver " + std::to_string(d) + " reads input slot " + std::to_string(j) + ", the samples describe " +
                    std::to_string(samples.slotCount()) + " slots";
            slot[dd] = j;
            bounds[2 * dd] = lo;
            bounds[2 * dd + 1] = hi;
          } else if (!detail::driverValue(c, 0.0, &none, fixed.data() + 3 * dd) && why.empty()) {
            why = "driver " + std::to_string(d) + " (" + C::Shape::kKind +
                  ") has no value at t = 0 without inputs (a time function that reads input slots other than "
                  "Input cannot take device-generated samples)";
          }
          ++d;
        }
      };
      detail::forEachConstraint(sys_, one, std::make_index_sequence<Sys::kConstraintCount>{});
    }
    if (!why.empty()) return why;
    const std::vector<double> params = detail::sampleParams(samples);
    const auto upload = [&](cl::Buffer& buf, const void* src, std::size_t bytes) {
      buf = rt_->allocate(bytes, CL_MEM_READ_ONLY);
      check(rt_->queue().enqueueWriteBuffer(buf, CL_TRUE, 0, bytes, src), "the samples' description");
    };
    upload(bSParams_, params.data(), sizeof(double) * params.size());
    upload(bSSlot_, slot.data(), sizeof(cl_int) * slot.size());
    upload(bSFixed_, fixed.data(), sizeof(double) * fixed.size());
    upload(bSBounds_, bounds.data(), sizeof(double) * bounds.size());
    if (!sampleKernel_.get()) sampleKernel_ = detail::samplesKernel(*rt_, "mbkin_batch_samples");
    cl_int e = CL_SUCCESS;
    int a = 1;  // argument 0, the end of the chunk's poses, is set for each chunk
    const auto arg = [&](const auto& v) {
      if (e == CL_SUCCESS) e = sampleKernel_.setArg(a++, v);
    };
    arg(static_cast<cl_uint>(samples.seed & 0xffffffffu));
    arg(static_cast<cl_uint>(samples.seed >> 32));
    arg(bSParams_);
    arg(static_cast<cl_int>(drivers));
    arg(static_cast<cl_int>(std::max(1, nd_)));
    arg(bSSlot_);
    arg(bSFixed_);
    arg(bSBounds_);
    // argument 9, the driver values' buffer, is set in solveImpl once it has its size
    check(e, "sampling kernel arguments");
    return "";
  }

 public:

  /// \brief The whole program text of the kernel (after prepare() or the first solve()).
  const std::string& source() const { return source_; }
  /// \brief The program text of the kernel for geometry variants (empty before the first batch with them).
  const std::string& variantSource() const { return sourceGeo_; }
  /// \brief How many model numbers the variant kernel reads per pose (those that varied so far).
  int variantNumbers() const { return static_cast<int>(geoCount_); }
  /// \brief The elimination the kernel replays.
  const EliminationPlan& plan() const { return plan_; }
  /// \brief Where the time of the last solve went.
  const BatchTiming& timing() const { return timing_; }
  /// \brief The device's runtime.
  Runtime& runtime() { return *rt_; }
  /// \brief What the device said of each pose of the last solve: 0 solved, 1 no convergence, 3 non-finite
  ///        values, 4 the fixed pivots not trustworthy there (every pose but 0 was solved again on the host).
  const std::vector<cl_int>& deviceStatus() const { return status_; }
  /// \brief Sets the work-items per work-group (a tuning parameter; 64 by default).
  void setLocalSize(int n) {
    if (n < 1) throw Error(ErrorKind::InvalidArgument, "mbkin::opencl::DeviceBatchSolver: the local size must be positive");
    local_ = n;
  }
  /// \brief Whether the kernel is built.
  bool prepared() const { return prepared_; }
  /// \brief Whether the inputs and poses cross the bus through pinned host buffers (CL_MEM_ALLOC_HOST_PTR,
  ///        mapped; on by default), copied from and into the BatchInputs and BatchResult on every
  ///        core; off: straight from and into them, through the driver's pageable path.
  void setPinnedTransfers(bool on) { pinned_ = on; }
  /// \brief See setPinnedTransfers().
  bool pinnedTransfers() const { return pinned_; }
  /// \brief Batches of more than \p poses are solved in chunks of that many poses, pipelined over three
  ///        command queues so that transfers and kernels overlap (BatchTiming::chunks); 0 solves every
  ///        batch in one piece: upload, kernel, download. kChunk by default.
  void setChunk(std::size_t poses) { chunk_ = poses; }
  /// \brief See setChunk().
  std::size_t chunk() const { return chunk_; }
  /// \brief The default chunk: 65,536 poses (for the backhoe, 10 MB of driver values and guesses up and
  ///        100 MB of poses down a chunk).
  static constexpr std::size_t kChunk = 65536;

  /// \brief From now on every batch returns the chosen columns of \p outputs instead of q, qd and qdd
  ///        (BatchResult::outputs, one column per pose, with options.perPose) and/or their extremes
  ///        over the solved poses (BatchResult::envelope, with options.envelope), computed on the
  ///        device from each pose where it was solved; only those, the statuses, iterations and
  ///        residuals cross the bus (docs/batch.md, "Ask only for what you need"). q, qd and qdd of
  ///        the result have 0 rows. A pose the host solves again gets its outputs from the host's
  ///        solution by Outputs::evaluate; a failed pose's are NaN and it is left out of the envelope.
  ///        The device computes points, distances, angles and slides with their rates as
  ///        Outputs::evaluate does (angles in (-pi, pi], without its unwrapping against a previous pose).
  /// \throws Error(ErrorKind::InvalidArgument) naming the output or column: a kind of output without a
  ///         device form (deviceOutputRefusal()), a body the system does not have, a column name that
  ///         outputs.columnNames() does not have, a histogram of a column not chosen or with bad edges,
  ///         no outputs, or neither perPose nor envelope
  void setOutputs(const Outputs& outputs, DeviceOutputOptions options = {}) {
    const auto refuse = [](const std::string& why) {
      throw Error(ErrorKind::InvalidArgument, "mbkin::opencl::DeviceBatchSolver::setOutputs: " + why);
    };
    if (outputs.empty()) refuse("no outputs (clearOutputs() returns q, qd and qdd again)");
    if (!options.perPose && !options.envelope)
      refuse("neither perPose nor envelope: nothing would come back");
    const int nb = mbkin::detail::SystemFacts<Sys>::bodies(sys_);
    for (const OutputQuantity& q : outputs.quantities()) {
      const std::string why = deviceOutputRefusal(q);
      if (!why.empty()) refuse(why);
      if (q.bodyI >= nb || q.bodyJ >= nb)
        refuse("output '" + q.name + "' names body " + std::to_string(std::max(q.bodyI, q.bodyJ)) +
               ", and the system has " + std::to_string(nb));
    }
    const std::vector<std::string> names = outputs.columnNames();
    std::vector<int> cols;
    std::vector<std::string> chosen;
    if (options.columns.empty()) {
      for (int c = 0; c < static_cast<int>(names.size()); ++c) cols.push_back(c);
      chosen = names;
    } else {
      for (const std::string& n : options.columns) {
        const auto it = std::find(names.begin(), names.end(), n);
        if (it == names.end())
          refuse("the outputs have no column '" + n + "' (their columns are " + names.front() + ", ..., " +
                 names.back() + ": Outputs::columnNames())");
        cols.push_back(static_cast<int>(it - names.begin()));
        chosen.push_back(n);
      }
    }
    std::vector<cl_int> hCol, hEdgeAt{0}, hCountAt{0};
    std::vector<double> hEdges;
    for (const DeviceOutputOptions::Histogram& h : options.histograms) {
      if (!options.envelope) refuse("a histogram comes with the envelope: set envelope");
      const auto it = std::find(chosen.begin(), chosen.end(), h.column);
      if (it == chosen.end()) refuse("the histogram's column '" + h.column + "' is not among the chosen columns");
      bool ok = h.edges.size() >= 2;
      for (std::size_t i = 0; ok && i < h.edges.size(); ++i)
        ok = std::isfinite(h.edges[i]) && (i == 0 || h.edges[i] > h.edges[i - 1]);
      if (!ok) refuse("the histogram of '" + h.column + "' needs 2 or more finite, increasing edges");
      hCol.push_back(static_cast<cl_int>(it - chosen.begin()));
      hEdges.insert(hEdges.end(), h.edges.begin(), h.edges.end());
      hEdgeAt.push_back(static_cast<cl_int>(hEdges.size()));
      hCountAt.push_back(hCountAt.back() + static_cast<cl_int>(h.edges.size()) + 1);
    }
    const char* common = kernels::find("batch_common");
    const char* reduce = kernels::find("batch_outputs");
    if (!common || !reduce) throw Error(ErrorKind::Runtime, "kernels/batch_common.cl or batch_outputs.cl is not embedded");
    std::string src = std::string(common) + "\n" + batchOutputsSource(sys_, outputs, cols) + "\n" + reduce;
    cl::Program prog = rt_->program("mbkin_batch_outputs", src, "-cl-std=CL1.2");
    cl_int err = CL_SUCCESS;
    cl::Kernel outK(prog, "mbkin_batch_outputs", &err);
    if (err == CL_SUCCESS) envKernel_ = cl::Kernel(prog, "mbkin_batch_envelope", &err);
    if (err == CL_SUCCESS) histKernel_ = cl::Kernel(prog, "mbkin_batch_histogram", &err);
    if (err != CL_SUCCESS) throw Error(ErrorKind::BuildFailed, "the outputs program has no kernel", err);
    histCounts_ = static_cast<std::size_t>(hCountAt.back());
    if (!options.histograms.empty()) {  // the bins, uploaded once; arguments 3 to 7 fixed
      const auto upload = [&](cl::Buffer& buf, const void* src, std::size_t bytes) {
        buf = rt_->allocate(bytes, CL_MEM_READ_ONLY);
        check(rt_->queue().enqueueWriteBuffer(buf, CL_TRUE, 0, bytes, src), "the histograms' bins");
      };
      upload(bHCol_, hCol.data(), sizeof(cl_int) * hCol.size());
      upload(bHEdgeAt_, hEdgeAt.data(), sizeof(cl_int) * hEdgeAt.size());
      upload(bHEdges_, hEdges.data(), sizeof(double) * hEdges.size());
      upload(bHCountAt_, hCountAt.data(), sizeof(cl_int) * hCountAt.size());
      cl_int e = histKernel_.setArg(3, static_cast<cl_int>(hCol.size()));
      if (e == CL_SUCCESS) e = histKernel_.setArg(4, bHCol_);
      if (e == CL_SUCCESS) e = histKernel_.setArg(5, bHEdgeAt_);
      if (e == CL_SUCCESS) e = histKernel_.setArg(6, bHEdges_);
      if (e == CL_SUCCESS) e = histKernel_.setArg(7, bHCountAt_);
      check(e, "histogram kernel arguments");
    }
    outKernel_ = outK;
    outputs_ = outputs;
    outOpt_ = std::move(options);
    outCols_ = std::move(cols);
    outNames_ = std::move(chosen);
    outSource_ = std::move(src);
  }
  /// \brief Batches return q, qd and qdd again (the default).
  void clearOutputs() {
    outCols_.clear();
    outNames_.clear();
    outputs_ = Outputs{};
  }
  /// \brief Whether batches return chosen outputs (setOutputs()).
  bool hasOutputs() const { return !outCols_.empty(); }
  /// \brief The names of the chosen columns, in the order of BatchResult::outputs' rows.
  const std::vector<std::string>& outputColumns() const { return outNames_; }
  /// \brief The program text of the outputs kernel and the envelope's reduction (after setOutputs()).
  const std::string& outputsSource() const { return outSource_; }
  /// \brief Work-groups of the envelope's reduction per chunk (each brings back 4 numbers a column).
  static constexpr int kEnvelopeGroups = 128;
  /// \brief Work-items per work-group of the envelope's reduction (MBKIN_RL of kernels/batch_outputs.cl).
  static constexpr int kEnvelopeLocal = 64;

 private:
  // The fixed pivots are trusted further than SparseLUPolicy trusts its own (it re-analyses above a
  // growth of 1e3): the device checks the position by Phi itself and the velocity and acceleration by
  // the residuals of their equations, so growth only has to be bounded, not small. Below the pivot
  // ratio limit, or when a residual exceeds kSolveTolerance times its scale, the host decides.
  static constexpr double kGrowthLimit = 1e6;
  static constexpr double kPivotRatioLimit = 1e-10;
  static constexpr double kSolveTolerance = 1e-13;

  int copyThreads() const { return static_cast<int>(std::max(1u, std::min(16u, std::thread::hardware_concurrency()))); }

  static BatchOptions hostOptions(BatchOptions o) {
    o.guess = BatchGuess::Given;
    return o;
  }

  // A variant of a RuntimeSystem must have its structure (RuntimeSystem::sameStructure); a System's
  // type is its structure.
  bool sameStructure(const Sys& v) const {
    if constexpr (mbkin::detail::HasStructure<Sys>::value)
      return v.sameStructure(sys_);
    else
      return (void)v, true;
  }
  // The model numbers of \p sys that the kernel reads (batchGeometry), a RuntimeSystem's through the
  // device forms found at construction (\p sys has the structure of sys_).
  void geometryOf(const Sys& sys, std::vector<double>& out) const {
    if constexpr (detail::kIsRuntimeSystem<Sys>) {
      out.clear();
      detail::runtimeGeometry(sys, forms_, out);
    } else {
      batchGeometry(sys, out);
    }
  }
  // Every driver's value, rate and second rate at t into \p out (3 a driver); false when one is
  // not to be had (the host solves the pose then).
  bool driverValuesOf(const Sys& sys, double t, const mbkin::detail::InputFrame* inputs, double* out) const {
    if constexpr (detail::kIsRuntimeSystem<Sys>)
      return detail::runtimeDriverValues(sys, forms_, t, inputs, out);
    else
      return detail::driverValues(sys, t, inputs, out, std::make_index_sequence<Sys::kConstraintCount>{});
  }

  void check(cl_int e, const char* what) {
    if (e != CL_SUCCESS)
      throw Error(ErrorKind::Runtime, std::string("mbkin::opencl::DeviceBatchSolver: transfer of ") + what + " failed", e);
  }

  // One pass over the poses on every core: each pose's driver values (from its own variant's drivers:
  // strokes, time functions) and, with variants, its model numbers that the variant kernel reads
  // into geo_. A variant that differs from the solver's system in a number the kernel does not read
  // makes a new kernel that reads those too, and the pass runs again: in a steady state (the same
  // kind of variants batch after batch) each variant is read once. A variant that cannot be made
  // goes to the host, which words the failure.
  void hostPass(const BatchInputs& in, Eigen::Index N, const BatchVariants<Sys>* var) {
    if (var && nominalGeo_.empty()) geometryOf(sys_, nominalGeo_);
    const std::size_t P = nominalGeo_.size();
    if (var && geoSlots_.empty()) geoSlots_.assign(P, -1);
    const int threads = std::max(1, host_.threadsFor(N / 64));
    // harmless driver values for a pose the host solves; with chosen outputs NaN, so that the device
    // reports the pose as non-finite and the envelope's reduction leaves it out
    const double hostValue = hasOutputs() ? std::numeric_limits<double>::quiet_NaN() : 1.0;
    for (int pass = 0;; ++pass) {
      if (var) geo_.resize(std::max<std::size_t>(1, static_cast<std::size_t>(N) * geoCount_));
      std::vector<std::vector<char>> clash(static_cast<std::size_t>(threads));
      const auto range = [&](int w) {
        const Eigen::Index b = N * w / threads, e = N * (w + 1) / threads;
        const int m = static_cast<int>(in.inputs.rows());
        std::unique_ptr<Sys> scratch = var ? std::make_unique<Sys>(sys_) : nullptr;
        std::vector<double> g;
        std::vector<char>& mine = clash[static_cast<std::size_t>(w)];
        for (Eigen::Index k = b; k < e; ++k) {
          const std::size_t kk = static_cast<std::size_t>(k);
          const double t = in.times.size() > 0 ? in.times[k] : 0.0;
          double* out = drvOut_ + kk * static_cast<std::size_t>(std::max(1, nd_));
          bool ok = true;
          const Sys* sys = &sys_;
          if (var) {
            try {
              sys = &var->get(k, *scratch);
              ok = sameStructure(*sys);  // else the host words it, as the CPU batch does
              if (ok) geometryOf(*sys, g);
            } catch (const std::exception&) {
              ok = false;
            }
            if (ok && g.size() != P) ok = false;
            if (ok) {
              double* geo = geo_.data() + kk * geoCount_;
              for (std::size_t i = 0; i < P; ++i) {
                const int slot = geoSlots_[i];
                if (slot >= 0) {
                  geo[slot] = g[i];
                } else if (!(g[i] == nominalGeo_[i])) {  // NaN differs too
                  if (pass > 0) {
                    ok = false;  // make(k) gave another system than in the first pass: the host decides
                    break;
                  }
                  if (mine.empty()) mine.assign(P, 0);
                  mine[i] = 1;
                }
              }
            }
          }
          if (!ok) {
          } else if (in.inputs.size() > 0) {
            const mbkin::detail::InputFrame frame{
                in.inputs.col(k).data(), in.inputRates.size() > 0 ? in.inputRates.col(k).data() : nullptr,
                in.inputAccelerations.size() > 0 ? in.inputAccelerations.col(k).data() : nullptr, m};
            ok = driverValuesOf(*sys, t, &frame, out);
          } else {
            ok = driverValuesOf(*sys, t, nullptr, out);
          }
          hostOnly_[kk] = ok ? 0 : 1;
          if (!ok)
            for (int i = 0; i < nd_; ++i) out[i] = hostValue;  // the host solves this pose
        }
      };
      std::vector<std::thread> pool;
      for (int w = 1; w < threads; ++w) pool.emplace_back(range, w);
      range(0);
      for (std::thread& t : pool) t.join();
      if (!var) return;
      bool grow = !kernelGeo_.get();
      int count = static_cast<int>(geoCount_);
      for (std::size_t i = 0; i < P; ++i) {
        bool varies = false;
        for (const auto& c : clash) varies = varies || (!c.empty() && c[i]);
        if (varies && geoSlots_[i] < 0) {
          geoSlots_[i] = count++;
          grow = true;
        }
      }
      if (grow) {
        sourceGeo_ = program(&geoSlots_);
        kernelGeo_ = rt_->kernel("mbkin_batch_solve", sourceGeo_, "-cl-std=CL1.2");
      }
      const bool again = static_cast<std::size_t>(count) != geoCount_;
      geoCount_ = static_cast<std::size_t>(count);
      if (!again) return;
    }
  }

  // The device's outputs of a batch of n poses in chunks and the groups' extremes of each chunk.
  void ensureOutputBuffers(std::size_t n, std::size_t chunks) {
    const std::size_t nc = outCols_.size();
    if (n * nc > outCapacity_) {
      const std::size_t c = std::max(n * nc, outCapacity_ + outCapacity_ / 2);
      bOut_ = rt_->allocate(sizeof(double) * c, CL_MEM_READ_WRITE);
      outCapacity_ = c;
    }
    const std::size_t partials = outOpt_.envelope ? chunks * static_cast<std::size_t>(kEnvelopeGroups) * nc * 4 : 0;
    if (partials > partialCapacity_) {
      bPartial_ = rt_->allocate(sizeof(double) * partials, CL_MEM_READ_WRITE);
      partialCapacity_ = partials;
    }
    envPartial_.assign(std::max<std::size_t>(1, partials), 0.0);
    if (histCounts_ > histCapacity_) {
      bHCounts_ = rt_->allocate(sizeof(cl_uint) * histCounts_, CL_MEM_READ_WRITE);
      histCapacity_ = histCounts_;
    }
  }
  // The index among the chosen columns of histogram h's column.
  Eigen::Index histColumn(std::size_t h) const {
    const auto it = std::find(outNames_.begin(), outNames_.end(), outOpt_.histograms[h].column);
    return static_cast<Eigen::Index>(it - outNames_.begin());
  }
  static std::size_t envelopeGroups(std::size_t poses) {
    const std::size_t L = static_cast<std::size_t>(kEnvelopeLocal);
    return std::max<std::size_t>(1, std::min<std::size_t>(static_cast<std::size_t>(kEnvelopeGroups), (poses + L - 1) / L));
  }

  // Sizes the chosen outputs of a batch of N poses: NaN until a pose gets its own; the envelope empty.
  void beginOutputs(BatchResult& out, Eigen::Index N) const {
    const Eigen::Index nc = static_cast<Eigen::Index>(outCols_.size());
    const double nan = std::numeric_limits<double>::quiet_NaN();
    if (outOpt_.perPose) out.outputs.resize(nc, N);
    if (outOpt_.envelope) {
      out.envelope.columns = outNames_;
      out.envelope.min = Eigen::VectorXd::Constant(nc, nan);
      out.envelope.max = Eigen::VectorXd::Constant(nc, nan);
      out.envelope.argmin.assign(static_cast<std::size_t>(nc), -1);
      out.envelope.argmax.assign(static_cast<std::size_t>(nc), -1);
      for (const DeviceOutputOptions::Histogram& h : outOpt_.histograms)
        out.envelope.histograms.push_back(
            OutputHistogram{h.column, h.edges, std::vector<Eigen::Index>(h.edges.size() - 1, 0), 0, 0});
    }
  }

  // The poses \p which of the batch solved again on the host (all of them when nothing could be
  // prepared), with chosen outputs: their statuses, messages and outputs from the host's solution
  // (Outputs::evaluate), NaN where it fails; their values join the envelope, whose pose count is
  // set. The host solves them as a batch of their own, or, with geometry variants, in their own
  // columns of a result of the batch's size, so that a variant that cannot be made is named by its pose.
  void hostOutputs(const BatchInputs& in, const std::vector<Eigen::Index>& which, BatchResult& out,
                   const BatchVariants<Sys>& variants, const InputSamples* spec) {
    const Eigen::Index M = static_cast<Eigen::Index>(which.size());
    if (M > 0) {
      BatchResult r;
      if (variants.given()) {
        r.resize(n_, out.size());
        host_.solveSubset(in, which, r, variants);
      } else {
        r = host_.solve(subsetOf(in, which, spec));
      }
      const Eigen::Index nc = static_cast<Eigen::Index>(outCols_.size());
      std::vector<double> row(static_cast<std::size_t>(std::max(1, outputs_.columns())));
      Eigen::VectorXd mine(nc);
      for (Eigen::Index i = 0; i < M && r.error.empty(); ++i) {
        const Eigen::Index k = which[static_cast<std::size_t>(i)], j = variants.given() ? k : i;
        const std::size_t kk = static_cast<std::size_t>(k), jj = static_cast<std::size_t>(j);
        out.times[k] = r.times[j];
        out.status[kk] = r.status[jj];
        out.iterations[kk] = r.iterations[jj];
        out.residual[k] = r.residual[j];
        out.messages[kk] = r.messages[jj];
        mine.setConstant(std::numeric_limits<double>::quiet_NaN());
        if (r.status[jj] == Status::Success) {
          outputs_.evaluate(sys_, Eigen::VectorXd(r.q.col(j)), Eigen::VectorXd(r.qd.col(j)),
                            Eigen::VectorXd(r.qdd.col(j)), row.data());
          for (Eigen::Index c = 0; c < nc; ++c) mine[c] = row[static_cast<std::size_t>(outCols_[static_cast<std::size_t>(c)])];
          if (outOpt_.envelope)
            for (Eigen::Index c = 0; c < nc; ++c) detail::envelopeMerge(out.envelope, c, mine[c], k);
          for (std::size_t h = 0; h < outOpt_.histograms.size(); ++h)
            detail::histogramAdd(out.envelope.histograms[h],
                                 detail::histogramSlot(outOpt_.histograms[h].edges, mine[histColumn(h)]), 1);
        }
        if (outOpt_.perPose) out.outputs.col(k) = mine;
      }
    }
    if (outOpt_.envelope) out.envelope.poses = out.succeeded();
  }

  // The poses \p which of \p in (their samples from \p spec, when given) as a batch of their own.
  static BatchInputs subsetOf(const BatchInputs& in, const std::vector<Eigen::Index>& which, const InputSamples* spec) {
    const Eigen::Index M = static_cast<Eigen::Index>(which.size());
    const auto col = [&](Eigen::Index i) { return which[static_cast<std::size_t>(i)]; };
    const auto columns = [&](const Eigen::MatrixXd& from, Eigen::MatrixXd& to) {
      if (from.size() == 0) return;
      to.resize(from.rows(), M);
      for (Eigen::Index i = 0; i < M; ++i) to.col(i) = from.col(col(i));
    };
    BatchInputs sub;
    if (spec) {
      sub.inputs.resize(spec->slotCount(), M);
      for (Eigen::Index i = 0; i < M; ++i) fillSamples(*spec, col(i), 1, sub.inputs.col(i).data());
    } else {
      if (in.times.size() > 0) {
        sub.times.resize(M);
        for (Eigen::Index i = 0; i < M; ++i) sub.times[i] = in.times[col(i)];
      }
      columns(in.inputs, sub.inputs);
      columns(in.inputRates, sub.inputRates);
      columns(in.inputAccelerations, sub.inputAccelerations);
    }
    columns(in.guesses, sub.guesses);
    if (in.guesses.size() == 0) sub.guess = in.guess;
    return sub;
  }

  void ensureBuffers(std::size_t n, std::size_t guessCount, std::size_t geoCount) {
    if (geoCount > geoCapacity_) {
      const std::size_t c = std::max(geoCount, geoCapacity_ + geoCapacity_ / 2);
      bGeo_ = rt_->allocate(sizeof(double) * c, CL_MEM_READ_ONLY);
      geoCapacity_ = c;
    }
    if (n > capacity_) {
      const std::size_t c = std::max(n, capacity_ + capacity_ / 2);
      bDrv_ = rt_->allocate(sizeof(double) * c * static_cast<std::size_t>(std::max(1, nd_)), CL_MEM_READ_ONLY);
      // read and write: the outputs kernel reads the poses and statuses where they were solved
      bQ_ = rt_->allocate(sizeof(double) * c * static_cast<std::size_t>(n_), CL_MEM_READ_WRITE);
      bQd_ = rt_->allocate(sizeof(double) * c * static_cast<std::size_t>(n_), CL_MEM_READ_WRITE);
      bQdd_ = rt_->allocate(sizeof(double) * c * static_cast<std::size_t>(n_), CL_MEM_READ_WRITE);
      bStatus_ = rt_->allocate(sizeof(cl_int) * c, CL_MEM_READ_WRITE);
      bIter_ = rt_->allocate(sizeof(cl_int) * c, CL_MEM_WRITE_ONLY);
      bRes_ = rt_->allocate(sizeof(double) * c, CL_MEM_WRITE_ONLY);
      capacity_ = c;
    }
    if (guessCount > guessCapacity_) {
      const std::size_t c = std::max(guessCount, guessCapacity_ + guessCapacity_ / 2);
      bGuess_ = rt_->allocate(sizeof(double) * c, CL_MEM_READ_ONLY);
      guessCapacity_ = c;
    }
  }

  const Sys& sys_;
  std::shared_ptr<Runtime> rt_;
  BatchOptions opt_;
  BatchSolver<Sys, SparseLUPolicy> host_;
  int n_, nd_;  // coordinates and driver values of a pose
  std::vector<const detail::RuntimeDeviceForm*> forms_;  // a RuntimeSystem's: each constraint's device form
  EliminationPlan plan_;
  std::string source_, sourceGeo_;
  cl::Kernel kernel_, kernelGeo_;
  std::vector<double> nominalGeo_, geo_;  // the solver's system's model numbers; the varying ones per pose
  std::vector<int> geoSlots_;             // per model number: its index in a pose's geometry, or -1
  std::size_t geoCount_ = 0, geoCapacity_ = 0;
  bool prepared_ = false;
  int local_ = kLocalSize;
  BatchTiming timing_;
  std::vector<double> drv_;
  double* drvOut_ = nullptr;  // where this batch's driver values go: drv_ or pinned staging
  bool pinned_ = true;
  std::size_t chunk_ = kChunk;
  static constexpr int kPipelineQueues = 3;
  std::vector<cl::CommandQueue> lanes_;  // the pipeline's queues beside the runtime's own
  std::unique_ptr<detail::PinnedStaging> stDrv_, stGuess_, stOut_;
  std::vector<char> hostOnly_;
  std::vector<cl_int> status_;
  cl::Buffer bGeo_, bDrv_, bGuess_, bQ_, bQd_, bQdd_, bStatus_, bIter_, bRes_;
  cl::Kernel sampleKernel_;                             // mbkin_batch_samples, for batches of input samples
  cl::Buffer bSParams_, bSSlot_, bSFixed_, bSBounds_;  // its description: distributions, drivers' slots
  std::size_t capacity_ = 0, guessCapacity_ = 0;
  // chosen outputs (setOutputs): what to compute, the kernels, their buffers
  Outputs outputs_;
  DeviceOutputOptions outOpt_;
  std::vector<int> outCols_;  // the chosen columns' indices in outputs_.columnNames(); empty: q, qd, qdd
  std::vector<std::string> outNames_;
  std::string outSource_;
  cl::Kernel outKernel_, envKernel_;  // mbkin_batch_outputs, mbkin_batch_envelope
  cl::Buffer bOut_, bPartial_;
  std::vector<double> envPartial_;  // the groups' extremes, kEnvelopeGroups a chunk, 4 numbers a column
  std::size_t outCapacity_ = 0, partialCapacity_ = 0;
  cl::Kernel histKernel_;                                    // mbkin_batch_histogram
  cl::Buffer bHCol_, bHEdgeAt_, bHEdges_, bHCountAt_, bHCounts_;  // the histograms' bins and counts
  std::size_t histCounts_ = 0, histCapacity_ = 0;          // counts of all histograms (bins and the two outside)
};

}  // namespace mbkin::opencl
