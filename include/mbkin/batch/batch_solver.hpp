#pragma once
/// \file
/// \brief Batched kinematics: N independent poses of one system (N times, or N sets of driver
///        values) solved in one call, on every core, each with its own status.
///
/// The batch is the data-parallel counterpart of a simulation: where KinematicSolver::simulate
/// follows one motion step by step, a batch solves poses that do not depend on each other (a
/// workspace grid, a Monte-Carlo set of driver values, the instants of a schedule). Inputs are
/// struct-of-arrays Eigen matrices, and so are the results (one column per pose), with a status,
/// iteration count, residual and message per pose: one pose that fails never spoils the others.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <stdexcept>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "../core/error.hpp"
#include "../linalg/sparse_policy.hpp"
#include "../solvers/kinematic_solver.hpp"
#include "../time/input.hpp"

namespace mbkin {

/// \brief Where the Newton iteration of each pose starts.
enum class BatchGuess {
  /// From the pose's own column of BatchInputs::guesses, or else from BatchInputs::guess.
  Given,
  /// From the solution of the pose before it; the first pose of each thread's share, and a pose after
  /// one that failed, from its given guess: for sweeps ordered so that neighbours are close (a serpentine
  /// grid, a fine schedule of times), where it saves most Newton iterations. When the poses are given
  /// by times alone (no input slots), the solution is carried forward as a simulation does,
  /// \f$q + h\dot q + \tfrac{h^2}{2}\ddot q\f$ with h the time from that pose.
  Chain
};

/// \brief The poses of a batch, struct-of-arrays: column k of every matrix belongs to pose k.
///
/// The number of poses N is the length of \p times, or else the number of columns of \p inputs. A
/// pose has a time (0 when \p times is empty) and, for systems whose drivers use Input time
/// functions, the values of the input slots (with their rates and second rates, zero when the
/// matrices are empty).
struct BatchInputs {
  Eigen::VectorXd times;               ///< time of each pose, s (N), or empty: t = 0
  Eigen::MatrixXd inputs;              ///< m x N values of the Input slots, or empty
  Eigen::MatrixXd inputRates;          ///< m x N rates of the slots, or empty (zero)
  Eigen::MatrixXd inputAccelerations;  ///< m x N second rates of the slots, or empty (zero)
  Eigen::VectorXd guess;               ///< the common initial guess (n coordinates)
  Eigen::MatrixXd guesses;             ///< n x N guesses, one per pose; overrides \p guess when not empty

  /// \brief The number of poses N.
  Eigen::Index size() const { return times.size() > 0 ? times.size() : inputs.cols(); }
};

/// \brief Options of a batch solve.
struct BatchOptions {
  SolverOptions solver;               ///< tolerances and Newton step of every pose
  BatchGuess guess = BatchGuess::Given;  ///< where each pose's Newton iteration starts
  int threads = 0;                    ///< worker threads; 0: one per hardware thread
  int minPosesPerThread = 16;         ///< fewer poses than this per thread use fewer threads
  /// With BatchGuess::Given, solve the poses in an order that keeps neighbours close (a serpentine
  /// walk over their input slots, else their times), each into its own column: the sparse LU keeps
  /// its pivot sequence from pose to pose as long as it suits, and a batch of scattered poses
  /// (Monte-Carlo inputs) otherwise makes it re-analyse every few hundred poses. The results do not
  /// depend on it beyond round-off.
  bool localityOrder = true;
};

/// \brief What is wrong with \p o, naming the field ("" when it is usable): the solver's options as
///        checkOptions(SolverOptions) has them, threads in [0, 4096], minPosesPerThread 1 or more.
///        BatchSolver::solve() refuses a batch with such options (BatchResult::error) before solving.
inline std::string checkOptions(const BatchOptions& o) {
  const std::string solver = checkOptions(o.solver);
  if (!solver.empty()) return "BatchOptions::solver: " + solver;
  if (o.threads < 0 || o.threads > 4096)
    return "BatchOptions::threads is " + std::to_string(o.threads) +
           ": it must be 0 (one per hardware thread) or a count up to 4096";
  if (o.minPosesPerThread < 1)
    return "BatchOptions::minPosesPerThread is " + std::to_string(o.minPosesPerThread) + ": it must be 1 or more";
  return "";
}

/// \brief A histogram of one chosen output column over the poses of a batch that succeeded (NaN
///        values are not counted): integer counts, the same whatever the order or grouping of the poses.
struct OutputHistogram {
  std::string column;                ///< the column it counts
  std::vector<double> edges;         ///< the bins' edges, increasing: bin i is [edges[i], edges[i + 1]), the last closed
  std::vector<Eigen::Index> counts;  ///< the solved poses in each bin (edges.size() - 1 of them)
  Eigen::Index below = 0;            ///< the solved poses below edges.front()
  Eigen::Index above = 0;            ///< the solved poses above edges.back()
};

/// \brief The extremes of each chosen output column over the poses of a batch that succeeded: the
///        envelope's extreme points (opencl::DeviceBatchSolver::setOutputs, reduced on the device).
///
/// A column's minimum is the smallest value of that column over the solved poses and argmin the pose
/// where it is reached, the smallest pose index among equal values (so the result does not depend on
/// the order or the grouping in which the poses were reduced); likewise the maximum. NaN values (the
/// rate of a zero distance) are left out; a column without a value has NaN extremes and index -1.
struct OutputEnvelope {
  std::vector<std::string> columns;          ///< the columns' names (Outputs::columnNames(), those chosen)
  Eigen::VectorXd min;                       ///< per column, the smallest value
  Eigen::VectorXd max;                       ///< per column, the largest value
  std::vector<Eigen::Index> argmin;          ///< per column, the pose of the smallest value (-1: none)
  std::vector<Eigen::Index> argmax;          ///< per column, the pose of the largest value (-1: none)
  Eigen::Index poses = 0;                    ///< the poses that succeeded, which the envelope is over
  std::vector<OutputHistogram> histograms;   ///< the histograms asked for (DeviceOutputOptions::histograms)
  /// \brief True when no envelope was asked for.
  bool empty() const { return columns.empty(); }
};

/// \brief The results of a batch: positions, velocities and accelerations (n x N, one column per
///        pose) and a status, iteration count, residual and message per pose.
///
/// A device batch told to return chosen outputs instead (opencl::DeviceBatchSolver::setOutputs) has
/// q, qd and qdd of 0 rows, \p outputs (the chosen columns x N) and, when asked, \p envelope.
///
/// A failed pose keeps its last iterate in \p q (and zero velocities and accelerations); its message
/// says why, in the words of KinematicSolver. \p error is set, and N is 0, only when the batch as a
/// whole is malformed (inconsistent sizes).
struct BatchResult {
  Eigen::VectorXd times;            ///< time of each pose
  Eigen::MatrixXd q;                ///< n x N positions
  Eigen::MatrixXd qd;               ///< n x N velocities
  Eigen::MatrixXd qdd;              ///< n x N accelerations
  std::vector<Status> status;       ///< per pose
  std::vector<int> iterations;      ///< Newton corrections per pose
  Eigen::VectorXd residual;         ///< max-norm of \f$\Phi\f$ at each pose's final iterate
  std::vector<std::string> messages;  ///< per pose: empty on success, else the cause in words
  std::string error;                ///< a malformed batch: what is wrong (then no pose was solved)
  /// Chosen outputs, one column per pose (opencl::DeviceBatchSolver::setOutputs): a failed pose's are
  /// NaN. Empty when the batch returns q, qd and qdd, or only the envelope.
  Eigen::MatrixXd outputs;
  OutputEnvelope envelope;          ///< the chosen outputs' extremes, when asked for (else empty)

  /// \brief Number of poses.
  Eigen::Index size() const { return static_cast<Eigen::Index>(status.size()); }
  /// \brief Number of poses solved.
  Eigen::Index succeeded() const {
    return static_cast<Eigen::Index>(std::count(status.begin(), status.end(), Status::Success));
  }
  /// \brief Number of poses that failed.
  Eigen::Index failed() const { return size() - succeeded(); }
  /// \brief True when the batch was well formed and every pose was solved.
  explicit operator bool() const { return error.empty() && failed() == 0; }
  /// \brief Pose \p k as a State (with per-body views).
  State state(Eigen::Index k) const {
    State s;
    s.t = times[k];
    s.q = q.col(k);
    s.qd = qd.col(k);
    s.qdd = qdd.col(k);
    s.iterations = iterations[static_cast<std::size_t>(k)];
    s.residual = residual[k];
    return s;
  }
  /// \brief Sizes every array for \p n coordinates and \p poses poses (entries unset).
  void resize(int n, Eigen::Index poses) {
    times.resize(poses);
    q.resize(n, poses);
    qd.resize(n, poses);
    qdd.resize(n, poses);
    status.assign(static_cast<std::size_t>(poses), Status::Success);
    iterations.assign(static_cast<std::size_t>(poses), 0);
    residual.resize(poses);
    messages.assign(static_cast<std::size_t>(poses), std::string());
    error.clear();
    outputs.resize(0, 0);
    envelope = OutputEnvelope{};
  }
};

/// \brief Geometry variants of one system type as a batch input: pose k is solved on its own system,
///        variant k (other pin positions, link lengths, axes), with its own status.
///
/// Either a list of systems built by the caller's factory (kept by reference: it must outlive the
/// solve), or a callable `make(k)` returning pose k's system by value, called on the worker threads,
/// concurrently (it must be thread-safe) and at least once per pose: the device path calls it again
/// for a pose it hands to the host, and once more for every pose when a new model number varies, so
/// it must give the same system for the same k (seed a random layout by k, say). Every variant has the type of the batch
/// solver's system; its drivers are evaluated as usual, from the pose's time and input slots. For a
/// Monte-Carlo tolerance analysis of pin positions, say, build N systems with perturbed pins.
///
/// \tparam Sys a System<...>; copy-assignable (each worker thread copies the variant it solves into
///         the system its solver is bound to)
template <class Sys>
class BatchVariants {
 public:
  /// \brief No variants: every pose is solved on the batch solver's own system.
  BatchVariants() = default;
  /// \brief Pose k on \p systems[k] (kept by reference).
  BatchVariants(const std::vector<Sys>& systems)  // NOLINT: implicit, so that solve(in, systems) reads naturally
      : list_(&systems), count_(static_cast<Eigen::Index>(systems.size())), given_(true) {}
  /// \brief Pose k on `make(k)`, for k in [0, count).
  template <class Make, class = std::enable_if_t<std::is_convertible_v<std::invoke_result_t<Make&, Eigen::Index>, Sys>>>
  BatchVariants(Eigen::Index count, Make make) : make_(std::move(make)), count_(count), given_(true) {}

  /// \brief Whether variants are given (else every pose uses the solver's system).
  bool given() const { return given_; }
  /// \brief The number of variants.
  Eigen::Index size() const { return count_; }
  /// \brief Variant \p k: a reference into the list, or made by the callable into \p scratch.
  /// \throws ModelError when the variant must be made but Sys is not assignable
  const Sys& get(Eigen::Index k, Sys& scratch) const {
    if (list_) return (*list_)[static_cast<std::size_t>(k)];
    if constexpr (std::is_move_assignable_v<Sys>) {
      scratch = make_(k);
      return scratch;
    } else {
      throw ModelError(kNotAssignable);
    }
  }
  /// \brief Copies variant \p k into \p slot.
  /// \throws ModelError when Sys is not copy-assignable
  void assignTo(Eigen::Index k, Sys& slot) const {
    if constexpr (std::is_copy_assignable_v<Sys>) {
      if (list_)
        slot = (*list_)[static_cast<std::size_t>(k)];
      else
        slot = make_(k);
    } else {
      throw ModelError(kNotAssignable);
    }
  }

  /// \brief Why a system type cannot take variants.
  static constexpr const char* kNotAssignable =
      "mbkin::BatchVariants: geometry variants need a copy-assignable system type (a driver whose time "
      "function is a lambda is not; use a function object or input(k))";

 private:
  const std::vector<Sys>* list_ = nullptr;
  std::function<Sys(Eigen::Index)> make_;
  Eigen::Index count_ = 0;
  bool given_ = false;
};

namespace detail {

/// \brief True for a system type whose variants must be checked for the same structure
///        (RuntimeSystem::sameStructure); a System's type is its structure.
template <class Sys, class = void>
struct HasStructure : std::false_type {};
template <class Sys>
struct HasStructure<Sys, std::void_t<decltype(std::declval<const Sys&>().sameStructure(std::declval<const Sys&>()))>>
    : std::true_type {};

/// \brief The number of poses: the length of the times, else the columns of the inputs, else the
///        number of geometry variants (\p variants, -1 when none are given).
inline Eigen::Index batchSize(const BatchInputs& in, Eigen::Index variants) {
  return in.size() > 0 || variants < 0 ? in.size() : variants;
}

/// \brief A solving order of the \p N poses of \p in that keeps neighbours close, into \p order:
///        a serpentine walk over a grid of the first input slots (8 cells a slot, the last slot
///        continuous), else the poses sorted by time. False (no order) when the poses have neither.
inline bool localityOrder(const BatchInputs& in, Eigen::Index N, std::vector<Eigen::Index>& order) {
  const int d = in.inputs.size() > 0 ? static_cast<int>(std::min<Eigen::Index>(3, in.inputs.rows()))
                                     : (in.times.size() > 0 ? 1 : 0);
  if (d == 0 || N < 3) return false;
  const auto value = [&](int j, Eigen::Index k) { return in.inputs.size() > 0 ? in.inputs(j, k) : in.times[k]; };
  constexpr long kCells = 8;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int j = 0; j < d; ++j) {
    lo[j] = std::numeric_limits<double>::infinity();
    hi[j] = -lo[j];
    for (Eigen::Index k = 0; k < N; ++k) {
      const double x = value(j, k);
      if (std::isfinite(x)) {
        lo[j] = std::min(lo[j], x);
        hi[j] = std::max(hi[j], x);
      }
    }
  }
  struct Key {
    long cell;
    double last;
    Eigen::Index k;
  };
  std::vector<Key> keys(static_cast<std::size_t>(N));
  for (Eigen::Index k = 0; k < N; ++k) {
    long cell = 0;
    bool finite = true;
    for (int j = 0; j + 1 < d; ++j) {
      const double x = value(j, k);
      finite = finite && std::isfinite(x);
      long c = hi[j] > lo[j] && std::isfinite(x) ? static_cast<long>((x - lo[j]) / (hi[j] - lo[j]) * kCells) : 0;
      c = std::min(kCells - 1, std::max(0L, c));
      if (cell % 2 == 1) c = kCells - 1 - c;  // serpentine: every other row walks back
      cell = cell * kCells + c;
    }
    double x = value(d - 1, k);
    finite = finite && std::isfinite(x);
    if (cell % 2 == 1) x = -x;
    keys[static_cast<std::size_t>(k)] = Key{finite ? cell : std::numeric_limits<long>::max(), finite ? x : 0.0, k};
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    return a.cell != b.cell ? a.cell < b.cell : (a.last != b.last ? a.last < b.last : a.k < b.k);
  });
  order.resize(static_cast<std::size_t>(N));
  for (std::size_t i = 0; i < keys.size(); ++i) order[i] = keys[i].k;
  return true;
}

/// \brief What is wrong with the shape of a batch for a system of \p n coordinates ("" when nothing).
/// \p variants is the number of geometry variants, or -1 when none are given.
inline std::string checkBatchShape(const BatchInputs& in, int n, Eigen::Index variants = -1) {
  const Eigen::Index N = batchSize(in, variants);
  auto count = [](Eigen::Index v) { return std::to_string(static_cast<long long>(v)); };
  if (variants >= 0 && in.size() > 0 && variants != in.size())
    return "the batch has " + count(in.size()) + (in.times.size() > 0 ? " times" : " columns of inputs") + " but " +
           count(variants) + " geometry variants (give one per pose)";
  if (in.times.size() > 0 && in.inputs.size() > 0 && in.inputs.cols() != N)
    return "the batch has " + count(N) + " times but " + count(in.inputs.cols()) + " columns of inputs";
  for (const Eigen::MatrixXd* m : {&in.inputRates, &in.inputAccelerations})
    if (m->size() > 0 && (m->rows() != in.inputs.rows() || m->cols() != in.inputs.cols()))
      return "the input rates and second rates must be empty or have the shape of the inputs (" +
             count(in.inputs.rows()) + " x " + count(in.inputs.cols()) + ")";
  if (in.guesses.size() > 0) {
    if (in.guesses.rows() != n || in.guesses.cols() != N)
      return "the per-pose guesses must be " + std::to_string(n) + " x " + count(N) + " (coordinates x poses), not " +
             count(in.guesses.rows()) + " x " + count(in.guesses.cols());
  } else if (N > 0 && in.guess.size() != n) {
    return "the common guess has " + count(in.guess.size()) + " entries, the system has " + std::to_string(n) +
           " coordinates (or give per-pose guesses)";
  }
  return {};
}

}  // namespace detail

/// \brief Solves batches of independent poses of a System on every core: one KinematicSolver per
///        worker thread, each solving a contiguous share of the poses.
///
/// The solvers (and their sparse analyses) are kept between calls, so repeated batches of the same
/// system cost no set-up. A BatchSolver is not meant to be shared between threads itself.
///
/// \tparam Sys a System<...>
/// \tparam Policy the linear-algebra policy of every pose (the sparse LU by default)
template <class Sys, class Policy = SparseLUPolicy>
class BatchSolver {
 public:
  /// \brief Number of coordinates of a pose (-1 for a RuntimeSystem: see size()).
  static constexpr int kSize = detail::SystemAccess<Sys>::kSize;

  /// \brief A batch solver for \p system (kept by reference: it must outlive the solver).
  explicit BatchSolver(const Sys& system, BatchOptions options = {})
      : sys_(system), opt_(options), n_(detail::SystemFacts<Sys>::coordinates(system)) {}

  /// \brief Number of coordinates of a pose.
  int size() const { return n_; }

  /// \brief Solves every pose of \p in.
  BatchResult solve(const BatchInputs& in) {
    BatchResult out;
    solve(in, out);
    return out;
  }
  /// \brief Solves every pose of \p in, pose k on its own geometry variant (see BatchVariants): a
  ///        `std::vector<Sys>` of N systems, or `BatchVariants<Sys>(N, make)`. N is the length of the
  ///        times, else the columns of the inputs, else the number of variants; a count that differs is
  ///        a malformed batch.
  /// \throws ModelError when Sys is not copy-assignable (every other failure is a status)
  BatchResult solve(const BatchInputs& in, const BatchVariants<Sys>& variants) {
    BatchResult out;
    solve(in, out, variants);
    return out;
  }

  /// \brief Solves every pose of \p in into \p out (its buffers are reused when the sizes match),
  ///        on the geometry \p variants when they are given.
  void solve(const BatchInputs& in, BatchResult& out, const BatchVariants<Sys>& variants = {}) {
    const Eigen::Index nv = variants.given() ? variants.size() : -1;
    const std::string badOptions = checkOptions(opt_);
    if (!badOptions.empty()) {
      out.resize(n_, 0);
      out.error = "mbkin::BatchSolver: " + badOptions;
      return;
    }
    const std::string bad = detail::checkBatchShape(in, n_, nv);
    if (!bad.empty()) {
      out.resize(n_, 0);
      out.error = "mbkin::BatchSolver: " + bad;
      return;
    }
    const Eigen::Index N = detail::batchSize(in, nv);
    out.resize(n_, N);
    if (N == 0) return;
    const int threads = threadsFor(N);
    ensureWorkers(threads, variants.given());
    const BatchVariants<Sys>* var = variants.given() ? &variants : nullptr;
    const Eigen::Index* order = nullptr;
    if (opt_.localityOrder && opt_.guess == BatchGuess::Given && detail::localityOrder(in, N, order_))
      order = order_.data();
    if (threads == 1) {
      solveRange(0, in, out, 0, N, var, true, order);
      return;
    }
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(threads - 1));
    for (int w = 1; w < threads; ++w)
      pool.emplace_back(
          [&, w] { solveRange(w, in, out, begin(w, threads, N), begin(w + 1, threads, N), var, true, order); });
    solveRange(0, in, out, 0, begin(1, threads, N), var, true, order);
    for (std::thread& t : pool) t.join();
  }

  /// \brief Solves the poses listed in \p which (indices into \p in) into the same columns of \p out,
  ///        which must already have the batch's size: for re-solving a subset (each from its given guess),
  ///        on the geometry \p variants when they are given.
  void solveSubset(const BatchInputs& in, const std::vector<Eigen::Index>& which, BatchResult& out,
                   const BatchVariants<Sys>& variants = {}) {
    const Eigen::Index M = static_cast<Eigen::Index>(which.size());
    if (M == 0) return;
    const int threads = threadsFor(M);
    ensureWorkers(threads, variants.given());
    const BatchVariants<Sys>* var = variants.given() ? &variants : nullptr;
    const auto part = [&](int w) {
      solveRange(w, in, out, begin(w, threads, M), begin(w + 1, threads, M), var, false, which.data());
    };
    std::vector<std::thread> pool;
    for (int w = 1; w < threads; ++w) pool.emplace_back(part, w);
    part(0);
    for (std::thread& t : pool) t.join();
  }

  /// \brief The number of threads a batch of \p N poses uses.
  int threadsFor(Eigen::Index N) const {
    int t = opt_.threads > 0 ? opt_.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const Eigen::Index byWork = std::max<Eigen::Index>(1, N / std::max(1, opt_.minPosesPerThread));
    return static_cast<int>(std::max<Eigen::Index>(1, std::min<Eigen::Index>(t, byWork)));
  }

  /// \brief The options.
  const BatchOptions& options() const { return opt_; }
  /// \brief Changes the options (the solvers are made anew).
  void setOptions(const BatchOptions& o) {
    opt_ = o;
    workers_.clear();
  }
  /// \brief The system.
  const Sys& system() const { return sys_; }

 private:
  // One worker thread's solvers: one bound to the batch's system, and (made when variants first come)
  // one bound to the worker's own copy of the system, into which each variant is copied in turn.
  struct Worker {
    std::unique_ptr<KinematicSolver<Sys, Policy>> solver;
    std::unique_ptr<Sys> slot;
    std::unique_ptr<KinematicSolver<Sys, Policy>> variantSolver;
  };

  void ensureWorkers(int threads, bool variants) {
    if constexpr (!std::is_copy_assignable_v<Sys>) {
      if (variants) throw ModelError(BatchVariants<Sys>::kNotAssignable);
    }
    while (static_cast<int>(workers_.size()) < threads) {
      Worker w;
      w.solver = std::make_unique<KinematicSolver<Sys, Policy>>(sys_, opt_.solver);
      workers_.push_back(std::move(w));
    }
    if (variants)
      for (int i = 0; i < threads; ++i) {
        Worker& w = workers_[static_cast<std::size_t>(i)];
        if (!w.variantSolver) {
          w.slot = std::make_unique<Sys>(sys_);
          w.variantSolver = std::make_unique<KinematicSolver<Sys, Policy>>(*w.slot, opt_.solver);
        }
      }
  }

  static Eigen::Index begin(int w, int threads, Eigen::Index N) { return N * w / threads; }

  // Solves the poses order[b..e) (or b..e without an order) on worker \p worker.
  void solveRange(int worker, const BatchInputs& in, BatchResult& out, Eigen::Index b, Eigen::Index e,
                  const BatchVariants<Sys>* var, bool allowChain, const Eigen::Index* order) {
    Worker& wk = workers_[static_cast<std::size_t>(worker)];
    KinematicSolver<Sys, Policy>& solver = var ? *wk.variantSolver : *wk.solver;
    State s;
    s.q.resize(n_);
    s.qd.setZero(n_);
    s.qdd.setZero(n_);
    Eigen::VectorXd last, lastQd, lastQdd;  // the solution of the pose before, for BatchGuess::Chain
    double lastT = 0.0;
    const bool chain = allowChain && opt_.guess == BatchGuess::Chain;
    const bool predict = chain && in.times.size() > 0 && in.inputs.size() == 0;  // a schedule of times
    const int m = static_cast<int>(in.inputs.rows());
    for (Eigen::Index i = b; i < e; ++i) {
      const Eigen::Index k = order ? order[i] : i;
      const double t = in.times.size() > 0 ? in.times[k] : 0.0;
      if (chain && last.size() == n_) {
        s.q = last;
        if (predict) {
          const double h = t - lastT;
          s.q += h * lastQd + (0.5 * h * h) * lastQdd;
        }
      } else if (in.guesses.size() > 0)
        s.q = in.guesses.col(k);
      else
        s.q = in.guess;
      SolveReport rep;
      bool made = true;
      if (var) {
        try {
          var->assignTo(k, *wk.slot);
          if constexpr (detail::HasStructure<Sys>::value)
            if (!wk.slot->sameStructure(sys_))
              throw ModelError("it has other bodies or constraints than the batch's system (a variant may change "
                               "numbers only)");
        } catch (const std::exception& ex) {
          made = false;
          rep.status = Status::InvalidInput;
          rep.message = std::string("geometry variant ") + std::to_string(static_cast<long long>(k)) +
                        " could not be made: " + ex.what();
        }
      }
      if (made) {
        // the pose's input values travel with this worker's solver (its workspace), not with the thread
        if (in.inputs.size() > 0)
          solver.setInputs(in.inputs.col(k).data(), m,
                           in.inputRates.size() > 0 ? in.inputRates.col(k).data() : nullptr,
                           in.inputAccelerations.size() > 0 ? in.inputAccelerations.col(k).data() : nullptr);
        else
          solver.clearInputs();
        rep = solver.solve(s, t);
      }
      const std::size_t kk = static_cast<std::size_t>(k);
      out.times[k] = t;
      out.q.col(k) = s.q;
      out.status[kk] = rep.status;
      out.iterations[kk] = made ? s.iterations : 0;
      out.residual[k] = made ? s.residual : std::numeric_limits<double>::quiet_NaN();
      if (rep) {
        out.qd.col(k) = s.qd;
        out.qdd.col(k) = s.qdd;
        out.messages[kk].clear();
        if (chain) {
          last = s.q;
          lastQd = s.qd;
          lastQdd = s.qdd;
          lastT = t;
        }
      } else {
        out.qd.col(k).setZero();
        out.qdd.col(k).setZero();
        out.messages[kk] = rep.message;
        solver.reset();  // a failed pose leaves no factors behind for the next one
        last.resize(0);  // and breaks the chain: the next pose starts from its given guess
      }
    }
    solver.clearInputs();  // its frame pointed into \p in
  }

  const Sys& sys_;
  BatchOptions opt_;
  int n_;  // coordinates of a pose
  std::vector<Worker> workers_;
  std::vector<Eigen::Index> order_;
};

/// \brief Solves every pose of \p in on every core with the sparse LU policy (see BatchSolver).
template <class Sys>
BatchResult solveBatch(const Sys& system, const BatchInputs& in, const BatchOptions& options = {}) {
  return BatchSolver<Sys>(system, options).solve(in);
}

/// \brief Solves every pose of \p in on every core, pose k on geometry variant k of \p variants
///        (a `std::vector<Sys>`, or BatchVariants<Sys>(N, make)); see BatchSolver.
template <class Sys>
BatchResult solveBatch(const std::vector<Sys>& variants, const BatchInputs& in, const BatchOptions& options = {}) {
  if (variants.empty()) {
    BatchResult out;
    out.resize(std::max(detail::SystemAccess<Sys>::kSize, 0), 0);
    out.error = "mbkin::solveBatch: no geometry variants given (the list is empty)";
    return out;
  }
  return BatchSolver<Sys>(variants.front(), options).solve(in, BatchVariants<Sys>(variants));
}

}  // namespace mbkin
