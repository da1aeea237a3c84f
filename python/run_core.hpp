// The simulation of the Python module (mbkin.Model.simulate) and of its C++ benchmark baseline
// (benchmarks/python_baseline.cpp): KinematicSolver::simulate's observer overload, each step
// stored into preallocated matrices with the model's named outputs, as `mbkin simulate` writes
// trajectory.csv and outputs.csv. Kept in one header so that the benchmark times the very code the
// module runs.
#pragma once

#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>

namespace mbkin_python {

/// \brief The numbers of solved poses or steps: one column each (n x N, column-major: the memory of
///        a C-contiguous (N, n) array), `count` of them filled.
struct FrameData {
  Eigen::VectorXd t, residual;
  Eigen::MatrixXd q, qd, qdd, outputs;
  std::vector<int> iterations;
  Eigen::Index count = 0;

  void allocate(Eigen::Index n, Eigen::Index N, Eigen::Index columns) {
    t.resize(N);
    residual.resize(N);
    q.resize(n, N);
    qd.resize(n, N);
    qdd.resize(n, N);
    outputs.resize(columns, N);
    iterations.assign(static_cast<std::size_t>(N), 0);
  }
};

/// \brief Input values that follow time (the module's Python time functions, which the model's
///        drivers read as input slots): at(t) fills values, rates and accelerations for time t, or
///        returns false to stop the run.
struct TimedInputs {
  std::function<bool(double)> at;
  std::vector<double> values, rates, accelerations;
};

/// \brief Simulates \p m over \p grid into \p f, from the model's guess; \p interrupted() is asked
///        every 256 steps whether to stop (then the steps so far are kept and the report is the
///        last step's). Storage beyond \p maxBytes (0: no limit) is refused before the run, as
///        Status::InvalidInput stating the estimate. With \p timed, its inputs are set for each
///        step's time before the step is solved (a failed step's diagnosis, which solves between two
///        grid times, reads the inputs of the later one).
template <class Policy, class Poll>
mbkin::SolveReport simulateInto(const mbkin::Model& m, const mbkin::TimeGrid& grid, double maxBytes, FrameData& f,
                                Poll&& interrupted, TimedInputs* timed = nullptr) {
  const mbkin::RuntimeSystem& sys = m.system;
  mbkin::KinematicSolver<mbkin::RuntimeSystem, Policy> solver(sys);
  const Eigen::Index n = sys.coordinates(), columns = m.outputs.columns();
  int points = 0;
  try {
    points = grid.size();
  } catch (const mbkin::ModelError&) {
    points = 0;  // the solver reports the grid
  }
  if (points > 0) {
    // the storage, estimated before it is allocated: a time, residual and count, positions,
    // velocities, accelerations and the outputs' columns per step
    const double bytes = static_cast<double>(points) * 8.0 * (3.0 + 3.0 * static_cast<double>(n) + columns);
    if (maxBytes > 0.0 && bytes > maxBytes) {
      mbkin::SolveReport rep;
      rep.status = mbkin::Status::InvalidInput;
      rep.t = grid.t0;
      std::ostringstream s;
      s << "simulate would keep about " << mbkin::formatBytes(bytes) << " (" << points << " steps of " << n
        << " coordinates, their positions, velocities and accelerations, and " << columns
        << " output columns), more than max_bytes = " << mbkin::formatBytes(maxBytes)
        << ": take a coarser grid or a shorter span, or raise max_bytes (0: no limit)";
      rep.message = s.str();
      return rep;
    }
  }
  f.allocate(n, points, columns);
  if (timed) {
    const int slots = static_cast<int>(timed->values.size());
    solver.setInputs(timed->values.data(), slots, timed->rates.data(), timed->accelerations.data());
    if (points > 0 && !timed->at(grid.t0)) {
      mbkin::SolveReport rep;
      rep.status = mbkin::Status::InvalidInput;
      rep.t = grid.t0;
      rep.message = "the time functions could not be evaluated at t0";
      return rep;
    }
  }
  std::string outputError;
  Eigen::Index k = 0;
  mbkin::SolveReport rep = solver.simulate(m.guess, grid, [&](const mbkin::State& s) {
    f.t[k] = s.t;
    f.q.col(k) = s.q;
    f.qd.col(k) = s.qd;
    f.qdd.col(k) = s.qdd;
    f.residual[k] = s.residual;
    f.iterations[static_cast<std::size_t>(k)] = s.iterations;
    if (columns > 0) {
      try {
        // angles continuous from step to step, as in `mbkin simulate`'s outputs.csv
        m.outputs.evaluate(sys, s.q, s.qd, s.qdd, &f.outputs(0, k), k > 0 ? &f.outputs(0, k - 1) : nullptr);
      } catch (const mbkin::Error& e) {
        outputError = e.what();
        return false;
      }
    }
    ++k;
    f.count = k;
    if (timed && k < points && !timed->at(grid.time(static_cast<int>(k)))) return false;
    return (k & 255) != 0 || !interrupted();
  });
  if (!outputError.empty()) {
    rep.status = mbkin::Status::InvalidInput;
    rep.message = "an output cannot be evaluated: " + outputError;
  }
  return rep;
}

}  // namespace mbkin_python
