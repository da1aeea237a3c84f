// The sweep of the Python module (mbkin.Model.sweep) and of its C++ benchmark baseline
// (benchmarks/python_baseline.cpp): the sweep of a model file that `mbkin sweep` runs
// (mbkin/model/sweep.hpp: the same columns, chunks, walks and messages), into arrays instead of a
// CSV table. Kept in one header so that the benchmark times the very code the module runs.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/model/sweep.hpp>

namespace mbkin_python {

using Json = nlohmann::json;

/// \brief A value that is not a sweep's input (an unknown driver, a joint's name): the words of
///        `mbkin sweep` for the same mistake.
using SweepArgumentError = mbkin::SweepArgumentError;

/// \brief What a sweep varies: the names (drivers, "t" or JSON pointers), and per pose their values, column k of
///        \p values (one row per name).
struct SweepPlan {
  std::vector<std::string> names;
  Eigen::MatrixXd values;  ///< names x N
  bool grid = false;       ///< the poses are a serpentine grid (neighbours close): chained guesses, walks
  double t = 0.0;          ///< the time of every pose unless "t" is swept
  int threads = 0;         ///< worker threads, 0: one per core
};

/// \brief The results of a sweep, one column per pose.
struct SweepData {
  mbkin::BatchResult r;           ///< q, qd, qdd (n x N), status, iterations, residual, messages
  Eigen::MatrixXd outputs;        ///< the named outputs' columns x N (NaN for a failed pose)
  std::vector<std::uint8_t> codes;  ///< the status of each pose as its number (mbkin::Status)
};

/// \brief The grid of every combination of \p axes' values, walked serpentine as `mbkin sweep` walks
///        its --grid (mbkin::serpentineDigits: consecutive poses differ by one step of one axis; the
///        first axis moves fastest).
inline Eigen::MatrixXd serpentineGrid(const std::vector<std::vector<double>>& axes) {
  Eigen::Index count = 1;
  std::vector<long> counts;
  for (const auto& a : axes) {
    count *= static_cast<Eigen::Index>(a.size());
    counts.push_back(static_cast<long>(a.size()));
  }
  Eigen::MatrixXd v(static_cast<Eigen::Index>(axes.size()), count);
  std::vector<long> index;
  for (Eigen::Index k = 0; k < count; ++k) {
    mbkin::serpentineDigits(counts, static_cast<long>(k), index);
    for (std::size_t a = 0; a < axes.size(); ++a)
      v(static_cast<Eigen::Index>(a), k) = axes[a][static_cast<std::size_t>(index[a])];
  }
  return v;
}

/// \brief A model file prepared for sweeps over some names: the nominal model (the file's laws), the
///        swept one (each named driver's law an input slot) and the layout of the sweep.
struct SweepModels {
  mbkin::Model nominal, swept;
  mbkin::SweepLayout layout;  ///< the file, its patched JSON, the columns (t and grid: per run)
};

/// \brief Prepares the sweep of \p names over the model file \p file (JSON \p root as written): each a
///        driver's name, "t", or a JSON pointer to a number of the file ("/joints/3/si/0": a geometry
///        variant per pose, the file with that number changed, read as the file is).
/// \throws SweepArgumentError for a name that is no driver (the words of `mbkin sweep`), ModelError
///         for a file the loader refuses
inline SweepModels prepareSweep(const std::string& file, const Json& root, const std::vector<std::string>& names) {
  SweepModels m;
  m.layout.file = file;
  m.layout.patched = mbkin::withInputFallbacks(root);
  for (const std::string& name : names) {
    m.layout.columns.push_back(mbkin::resolveSweepColumn(name, root, m.layout.patched, m.layout.slots, m.layout.columns));
    m.layout.geometry = m.layout.geometry || m.layout.columns.back().kind == mbkin::SweepColumn::Kind::Geometry;
  }
  m.nominal = mbkin::readSweepModel(file, mbkin::withInputFallbacks(root));
  m.swept = mbkin::readSweepModel(file, m.layout.patched);
  return m;
}

/// \brief Runs the sweep \p p of the prepared models \p m into \p out with \p Policy on the CPU, or on
///        \p device when given (a device batch: mbkin::SweepChunks::Device). \p interrupted is asked
///        between chunks (of 65,536 poses) whether to stop; true when it stopped the sweep.
template <class Policy = mbkin::SparseLUPolicy>
bool runSweep(SweepModels& m, const SweepPlan& p, SweepData& out, const std::function<bool()>& interrupted = {},
              const typename mbkin::SweepChunks<Policy>::Device& device = {}) {
  m.layout.grid = p.grid;
  m.layout.t = p.t;
  const int n = m.swept.system.coordinates();
  const Eigen::Index N = p.values.cols();
  out.r.resize(n, N);
  out.outputs.setConstant(m.swept.outputs.columns(), N, std::numeric_limits<double>::quiet_NaN());
  out.codes.assign(static_cast<std::size_t>(N), 0);
  // the pose every other starts from: the nominal assembly at t
  Eigen::VectorXd q0 = m.nominal.guess;
  {
    const mbkin::SolveReport r = mbkin::sweepStart<Policy>(m.nominal, p.t, q0);
    if (!r) {
      std::ostringstream s;
      s << "no assembly at the nominal driver values at t = " << p.t << " s, where every pose starts: " << r.message;
      for (Eigen::Index k = 0; k < N; ++k) {
        out.r.status[static_cast<std::size_t>(k)] = r.status;
        out.r.messages[static_cast<std::size_t>(k)] = s.str();
        out.codes[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(r.status);
      }
      out.r.q.setConstant(std::numeric_limits<double>::quiet_NaN());
      out.r.qd = out.r.qdd = out.r.q;
      out.r.residual.setConstant(r.residual);
      out.r.times.setConstant(p.t);
      return false;
    }
  }
  mbkin::BatchOptions options;
  options.threads = p.threads;
  mbkin::SweepChunks<Policy> chunks(m.layout, m.swept, q0, options);
  const auto values = [&p](long k, double* v) {
    for (Eigen::Index c = 0; c < p.values.rows(); ++c) v[c] = p.values(c, static_cast<Eigen::Index>(k));
  };
  // chunks of 65,536 poses, 2,048 geometry variants (a system each), as `mbkin sweep`
  const Eigen::Index chunk = m.layout.geometry ? 2048 : 65536;
  // one chunk is solved straight into the results; more, each into a chunk's buffers, then copied
  mbkin::BatchResult buffer;
  mbkin::BatchResult& r = N <= chunk ? out.r : buffer;
  const bool direct = &r == &out.r;
  for (Eigen::Index first = 0; first < N; first += chunk) {
    if (interrupted && interrupted()) return true;
    const Eigen::Index C = std::min(chunk, N - first);
    chunks.solve(static_cast<long>(first), static_cast<long>(C), values, r, device);
    for (Eigen::Index k = 0; k < C; ++k) {
      const mbkin::Status status = r.status[static_cast<std::size_t>(k)];
      if (status == mbkin::Status::Success)
        chunks.outputs(static_cast<long>(k))
            .evaluate(chunks.system(static_cast<long>(k)), r.q.col(k), r.qd.col(k), r.qdd.col(k), &out.outputs(0, first + k));
      out.codes[static_cast<std::size_t>(first + k)] = static_cast<std::uint8_t>(status);
      if (direct) continue;
      out.r.status[static_cast<std::size_t>(first + k)] = status;
      out.r.iterations[static_cast<std::size_t>(first + k)] = r.iterations[static_cast<std::size_t>(k)];
      out.r.messages[static_cast<std::size_t>(first + k)] = std::move(r.messages[static_cast<std::size_t>(k)]);
    }
    if (direct) break;
    out.r.q.middleCols(first, C) = r.q;
    out.r.qd.middleCols(first, C) = r.qd;
    out.r.qdd.middleCols(first, C) = r.qdd;
    out.r.residual.segment(first, C) = r.residual;
    out.r.times.segment(first, C) = chunks.inputs().times;
  }
  return false;
}

}  // namespace mbkin_python
