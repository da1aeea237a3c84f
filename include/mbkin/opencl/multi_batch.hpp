#pragma once
/// \file
/// \brief MultiDeviceBatchSolver: one batch split over several OpenCL devices (every GPU of a host,
///        say) and, optionally, the CPU cores beside them, in proportion to their measured speed.
///
/// \code
///   auto solver = mbkin::opencl::MultiDeviceBatchSolver<Sys>::everyGpu(sys);   // one part per GPU
///   mbkin::BatchResult r = solver.solve(inputs);        // the first call splits evenly ...
///   r = solver.solve(more);                              // ... later ones by the rates measured
///   for (const auto& p : solver.parts()) std::printf("%s: %ld poses, %.3f s\n", p.name.c_str(), p.count, p.seconds);
/// \endcode
///
/// Each participant (an opencl::DeviceBatchSolver on its own Runtime, or the CPU BatchSolver) solves
/// a contiguous slice of the poses on a thread of its own; the slices are copied into one result in
/// the poses' order, so that the result is the one a single solver gives, pose for pose (each pose
/// is solved independently of the others). The split follows each participant's rate in poses per
/// second from the last call (its poses over the wall time of its part, the host's own re-solves
/// included); a participant not yet measured gets an even share of what the measured ones leave, or
/// of everything on the first call. setRates() gives rates known in advance. A device's first call
/// builds its kernel (some 50 s on NVIDIA's OpenCL): prepare() builds them all before a call is
/// timed, side by side.
///
/// Poses chained from one to the next (BatchGuess::Chain) are refused: a split breaks the chain.

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../batch/batch_solver.hpp"
#include "batch.hpp"
#include "device.hpp"
#include "error.hpp"
#include "runtime.hpp"

namespace mbkin::opencl {

/// \brief A batch split over several devices and, optionally, the CPU (see the file comment).
template <class Sys>
class MultiDeviceBatchSolver {
 public:
  /// \brief One participant's share of the last solve().
  struct Part {
    std::string name;         ///< the device's name, or "CPU (N threads)"
    Eigen::Index first = 0;   ///< its first pose
    Eigen::Index count = 0;   ///< how many poses it solved
    double seconds = 0.0;     ///< the wall time of its part
  };

  /// \brief A solver over the devices of \p runtimes (one Runtime each: two Runtimes on one device
  ///        are two contexts, which share it) and, with \p withCpu, the CPU BatchSolver on
  ///        \p cpuThreads threads (0: one per hardware thread, less one per device, whose host
  ///        side needs a thread).
  /// \throws mbkin::opencl::Error(InvalidArgument) with no participant at all, ModelError as
  ///         DeviceBatchSolver for a system without device forms
  MultiDeviceBatchSolver(const Sys& system, std::vector<std::shared_ptr<Runtime>> runtimes, BatchOptions options = {},
                         bool withCpu = false, int cpuThreads = 0)
      : opt_(options) {
    if (runtimes.empty() && !withCpu)
      throw Error(ErrorKind::InvalidArgument, "MultiDeviceBatchSolver: no device and no CPU to solve on");
    for (auto& rt : runtimes) {
      if (!rt) throw Error(ErrorKind::InvalidArgument, "MultiDeviceBatchSolver: a runtime is null");
      names_.push_back(rt->info().name);
      devices_.push_back(std::make_unique<DeviceBatchSolver<Sys>>(system, std::move(rt), options));
    }
    if (withCpu) {
      BatchOptions cpu = options;
      if (cpuThreads > 0) {
        cpu.threads = cpuThreads;
      } else {
        const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
        cpu.threads = std::max(1, hw - static_cast<int>(devices_.size()));
      }
      cpu_ = std::make_unique<BatchSolver<Sys>>(system, cpu);
      names_.push_back("CPU (" + std::to_string(cpu.threads) + " thread" + (cpu.threads == 1 ? "" : "s") + ")");
    }
    rates_.assign(names_.size(), 0.0);
  }

  /// \brief Every GPU of the host with double precision, each on a context of its own, and, with
  ///        \p withCpu, the CPU cores beside them.
  /// \throws mbkin::opencl::Error(NoDevice) when there is no such GPU and no CPU part
  static MultiDeviceBatchSolver everyGpu(const Sys& system, BatchOptions options = {}, bool withCpu = false) {
    std::vector<std::shared_ptr<Runtime>> rts;
    for (const DeviceSelection& d : listDevices())
      if (d.info.type == DeviceType::Gpu && d.info.fp64) rts.push_back(std::make_shared<Runtime>(d));
    if (rts.empty() && !withCpu)
      throw Error(ErrorKind::NoDevice, "MultiDeviceBatchSolver::everyGpu: no GPU with double precision (cl_khr_fp64)");
    return MultiDeviceBatchSolver(system, std::move(rts), options, withCpu);
  }

  MultiDeviceBatchSolver(MultiDeviceBatchSolver&&) noexcept = default;
  MultiDeviceBatchSolver& operator=(MultiDeviceBatchSolver&&) noexcept = default;

  /// \brief Number of participants (devices, and the CPU when it takes part).
  int participants() const { return static_cast<int>(names_.size()); }
  /// \brief The participants' names, devices first, in the order of their slices.
  const std::vector<std::string>& names() const { return names_; }
  /// \brief Each participant's rate in poses per second (0: not measured yet), as the next solve()
  ///        splits by.
  const std::vector<double>& rates() const { return rates_; }
  /// \brief Rates known in advance (poses per second, one per participant, each 0 or more; 0 is
  ///        unknown).
  /// \throws mbkin::opencl::Error(InvalidArgument) for a wrong count or a negative or non-finite rate
  void setRates(const std::vector<double>& rates) {
    if (rates.size() != names_.size())
      throw Error(ErrorKind::InvalidArgument, "MultiDeviceBatchSolver::setRates: " + std::to_string(rates.size()) +
                                                  " rates for " + std::to_string(names_.size()) + " participants");
    for (double r : rates)
      if (!(r >= 0.0 && std::isfinite(r)))
        throw Error(ErrorKind::InvalidArgument, "MultiDeviceBatchSolver::setRates: a rate must be finite and 0 or more");
    rates_ = rates;
  }
  /// \brief The shares of the last solve(), one per participant.
  const std::vector<Part>& parts() const { return parts_; }
  /// \brief Device \p k's solver (its timing(), its options).
  DeviceBatchSolver<Sys>& device(int k) { return *devices_.at(static_cast<std::size_t>(k)); }

  /// \brief Builds every device's kernel at the pose solved from \p guess (DeviceBatchSolver::prepare),
  ///        the devices side by side.
  /// \return false when that pose cannot be solved on the host
  /// \throws mbkin::opencl::Error as DeviceBatchSolver::prepare (the first, after every device ended)
  bool prepare(const Eigen::VectorXd& guess, double t = 0.0, const Eigen::VectorXd& inputs = Eigen::VectorXd()) {
    std::vector<char> ok(devices_.size(), 0);
    std::vector<std::exception_ptr> errors(devices_.size());
    runEach(devices_.size(), [&](std::size_t k) {
      try {
        ok[k] = devices_[k]->prepare(guess, t, inputs) ? 1 : 0;
      } catch (...) {
        errors[k] = std::current_exception();
      }
    });
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
    return std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  }

  /// \brief The shares the next solve() of \p N poses gives each participant, in their order.
  std::vector<Eigen::Index> split(Eigen::Index N) const {
    const std::size_t P = names_.size();
    std::vector<double> w(rates_);
    double known = 0.0;
    std::size_t measured = 0;
    for (double r : w)
      if (r > 0.0) {
        known += r;
        ++measured;
      }
    if (measured == 0) {
      std::fill(w.begin(), w.end(), 1.0);  // nothing measured: even shares
    } else if (measured < P) {
      // the unmeasured get the mean rate of the measured ones, so that they are measured too
      for (double& r : w)
        if (r <= 0.0) r = known / static_cast<double>(measured);
    }
    double total = 0.0;
    for (double r : w) total += r;
    std::vector<Eigen::Index> n(P, 0);
    Eigen::Index given = 0;
    for (std::size_t k = 0; k < P; ++k) {
      n[k] = static_cast<Eigen::Index>(std::floor(static_cast<double>(N) * w[k] / total));
      given += n[k];
    }
    // what rounding left, to the fastest first
    std::vector<std::size_t> order(P);
    for (std::size_t k = 0; k < P; ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return w[a] > w[b]; });
    for (std::size_t i = 0; given < N; i = (i + 1) % P, ++given) ++n[order[i]];
    return n;
  }

  /// \brief Solves every pose of \p in, split over the participants (see the file comment).
  /// \throws mbkin::opencl::Error when a device fails (the first such error, after every part ended)
  BatchResult solve(const BatchInputs& in) {
    BatchResult out;
    solve(in, out);
    return out;
  }

  /// \brief Solves every pose of \p in into \p out.
  void solve(const BatchInputs& in, BatchResult& out) {
    parts_.clear();
    const int n = devices_.empty() ? cpuSize() : devices_.front()->size();
    if (opt_.guess == BatchGuess::Chain) {
      out.resize(n, 0);
      out.error = "mbkin::opencl::MultiDeviceBatchSolver: BatchGuess::Chain carries each pose's solution to the next, "
                  "which a split over devices would break: give each pose its guess (BatchGuess::Given), or solve "
                  "on one DeviceBatchSolver";
      return;
    }
    const std::string bad = mbkin::detail::checkBatchShape(in, n, -1);
    if (!bad.empty()) {
      out.resize(n, 0);
      out.error = "mbkin::opencl::MultiDeviceBatchSolver: " + bad;
      return;
    }
    const Eigen::Index N = mbkin::detail::batchSize(in, -1);
    out.resize(n, N);
    if (N == 0) return;

    const std::vector<Eigen::Index> share = split(N);
    const std::size_t P = names_.size();
    parts_.resize(P);
    std::vector<BatchResult> results(P);
    std::vector<std::exception_ptr> errors(P);
    Eigen::Index first = 0;
    for (std::size_t k = 0; k < P; ++k) {
      parts_[k].name = names_[k];
      parts_[k].first = first;
      parts_[k].count = share[k];
      first += share[k];
    }
    runEach(P, [&](std::size_t k) {
      if (parts_[k].count == 0) return;
      const auto start = std::chrono::steady_clock::now();
      try {
        const BatchInputs slice = sliceOf(in, parts_[k].first, parts_[k].count);
        if (k < devices_.size())
          devices_[k]->solve(slice, results[k]);
        else
          cpu_->solve(slice, results[k]);
      } catch (...) {
        errors[k] = std::current_exception();
      }
      parts_[k].seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    });
    for (std::size_t k = 0; k < P; ++k)
      if (errors[k]) std::rethrow_exception(errors[k]);
    for (std::size_t k = 0; k < P; ++k) {
      const BatchResult& r = results[k];
      if (parts_[k].count == 0) continue;
      if (!r.error.empty()) {  // a slice refused as malformed: the whole batch is
        out.resize(n, 0);
        out.error = r.error;
        return;
      }
      const Eigen::Index f = parts_[k].first, c = parts_[k].count;
      out.times.segment(f, c) = r.times;
      out.q.middleCols(f, c) = r.q;
      out.qd.middleCols(f, c) = r.qd;
      out.qdd.middleCols(f, c) = r.qdd;
      out.residual.segment(f, c) = r.residual;
      for (Eigen::Index i = 0; i < c; ++i) {
        const std::size_t from = static_cast<std::size_t>(i), to = static_cast<std::size_t>(f + i);
        out.status[to] = r.status[from];
        out.iterations[to] = r.iterations[from];
        out.messages[to] = r.messages[from];
      }
      if (parts_[k].seconds > 0.0) rates_[k] = static_cast<double>(c) / parts_[k].seconds;
    }
  }

 private:
  int cpuSize() const { return cpu_ ? cpu_->size() : 0; }

  // Poses [first, first + count) of \p in (the common guess shared).
  static BatchInputs sliceOf(const BatchInputs& in, Eigen::Index first, Eigen::Index count) {
    BatchInputs s;
    if (in.times.size() > 0) s.times = in.times.segment(first, count);
    if (in.inputs.size() > 0) s.inputs = in.inputs.middleCols(first, count);
    if (in.inputRates.size() > 0) s.inputRates = in.inputRates.middleCols(first, count);
    if (in.inputAccelerations.size() > 0) s.inputAccelerations = in.inputAccelerations.middleCols(first, count);
    s.guess = in.guess;
    if (in.guesses.size() > 0) s.guesses = in.guesses.middleCols(first, count);
    return s;
  }

  // f(0) .. f(count - 1), each on a thread of its own (the last on this one).
  template <class F>
  static void runEach(std::size_t count, const F& f) {
    if (count == 0) return;
    std::vector<std::thread> threads;
    threads.reserve(count - 1);
    for (std::size_t k = 0; k + 1 < count; ++k) threads.emplace_back([&f, k] { f(k); });
    f(count - 1);
    for (std::thread& t : threads) t.join();
  }

  BatchOptions opt_;
  std::vector<std::unique_ptr<DeviceBatchSolver<Sys>>> devices_;
  std::unique_ptr<BatchSolver<Sys>> cpu_;
  std::vector<std::string> names_;
  std::vector<double> rates_;
  std::vector<Part> parts_;
};

}  // namespace mbkin::opencl
