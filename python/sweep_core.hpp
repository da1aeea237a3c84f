// The sweep of the Python module (mbkin.Model.sweep) and of its C++ benchmark baseline
// (benchmarks/python_baseline.cpp): the batch solver over poses given by driver values, times and
// numbers of a model file (geometry variants), as `mbkin sweep` (tools/mbkin/sweep.cpp) solves them,
// into arrays instead of a CSV table. Kept in one header so that the benchmark times the very code the module runs.
//
// As in `mbkin sweep`: a swept driver's law becomes an input slot of the file (the file's own input
// laws hold their fallback values), every pose starts from the nominal assembly at t (the file's
// laws and guess), a grid is walked serpentine and solved with BatchGuess::Chain, a table of poses
// with BatchGuess::Given, in chunks of 65,536 poses (2,048 geometry variants); a grid pose that did not converge, or that
// landed far from the last pose solved (another assembly mode), is solved again by walking to it
// from that pose.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>

namespace mbkin_python {

using Json = nlohmann::json;

/// \brief A value that is not a sweep's input (an unknown driver, a joint's name): the words of
///        `mbkin sweep` for the same mistake.
struct SweepArgumentError {
  std::string message;
};

/// \brief The file's own input laws replaced by constants of their fallback values, as `mbkin check`,
///        `simulate` and `sweep` read them (the sweep's input slots are its own).
inline Json withFallbacks(Json root) {
  if (root.contains("drivers") && root["drivers"].is_array())
    for (Json& d : root["drivers"])
      if (d.is_object() && d.contains("law") && d["law"].is_object() && d["law"].value("type", std::string()) == "input")
        d["law"] = Json{{"type", "constant"}, {"value", d["law"].value("fallback", 0.0)}};
  return root;
}

/// \brief The model of JSON \p root read as the file \p file (its folder holds its tables).
inline mbkin::Model readModel(const std::string& file, const Json& root) {
  return mbkin::readModel(root, file, std::filesystem::path(file).parent_path());
}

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
///        its --grid (each axis runs back when the axes after it have an odd sum of indices, so that
///        consecutive poses differ by one step of one axis; the first axis moves fastest).
inline Eigen::MatrixXd serpentineGrid(const std::vector<std::vector<double>>& axes) {
  Eigen::Index count = 1;
  for (const auto& a : axes) count *= static_cast<Eigen::Index>(a.size());
  Eigen::MatrixXd v(static_cast<Eigen::Index>(axes.size()), count);
  std::vector<long> digit(axes.size());
  for (Eigen::Index k = 0; k < count; ++k) {
    long rest = static_cast<long>(k);
    for (std::size_t a = 0; a < axes.size(); ++a) {
      digit[a] = rest % static_cast<long>(axes[a].size());
      rest /= static_cast<long>(axes[a].size());
    }
    long higher = 0;
    for (std::size_t a = axes.size(); a-- > 0;) {
      const long n = static_cast<long>(axes[a].size());
      const long d = (higher % 2 == 0) ? digit[a] : n - 1 - digit[a];
      v(static_cast<Eigen::Index>(a), k) = axes[a][static_cast<std::size_t>(d)];
      higher += digit[a];
    }
  }
  return v;
}

/// \brief A model file prepared for sweeps over \p names: the nominal model (the file's laws) and the
///        swept one (each named driver's law an input slot); \p slotOf[k] is name k's slot, -1 for "t".
struct SweepModels {
  mbkin::Model nominal, swept;
  std::vector<int> slotOf;  ///< per name: its input slot, kTime, or kGeometry
  int slots = 0;
  std::string file;                      ///< the model file (its folder holds its tables)
  Json patched;                          ///< the file with the swept drivers' laws as input slots
  std::vector<Json::json_pointer> pointers;  ///< per name: the number a geometry name varies
  bool geometry = false;                 ///< some name is a number of the file: a variant per pose
  static constexpr int kTime = -1, kGeometry = -2;
};

/// \brief Prepares the sweep of \p names over the model file \p file (JSON \p root as written): each a
///        driver's name, "t", or a JSON pointer to a number of the file ("/joints/3/si/0": a geometry
///        variant per pose, the file with that number changed, read as the file is).
/// \throws SweepArgumentError for a name that is no driver (the words of `mbkin sweep`), ModelError
///         for a file the loader refuses
inline SweepModels prepareSweep(const std::string& file, const Json& root, const std::vector<std::string>& names) {
  SweepModels m;
  m.file = file;
  m.pointers.resize(names.size());
  Json patched = withFallbacks(root);
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& name = names[c];
    for (std::size_t b = 0; b < c; ++b)
      if (names[b] == name) throw SweepArgumentError{"'" + name + "' is swept twice"};
    if (name == "t") {
      m.slotOf.push_back(SweepModels::kTime);
      continue;
    }
    if (!name.empty() && name[0] == '/') {
      try {
        m.pointers[c] = Json::json_pointer(name);
      } catch (const Json::exception& e) {
        throw SweepArgumentError{"'" + name + "' is not a JSON pointer (\"/joints/3/si/0\"): " + e.what()};
      }
      if (!root.contains(m.pointers[c])) throw SweepArgumentError{"the model file has no value at " + name};
      if (!root.at(m.pointers[c]).is_number())
        throw SweepArgumentError{"the value at " + name + " is " + root.at(m.pointers[c]).dump() +
                                 ", not a number: a sweep varies numbers"};
      m.slotOf.push_back(SweepModels::kGeometry);
      m.geometry = true;
      continue;
    }
    bool found = false;
    if (patched.contains("drivers") && patched["drivers"].is_array())
      for (Json& d : patched["drivers"])
        if (d.is_object() && d.value("name", std::string()) == name) {
          d["law"] = Json{{"type", "input"}, {"slot", static_cast<unsigned>(m.slots)}, {"fallback", 0.0}};
          m.slotOf.push_back(m.slots++);
          found = true;
          break;
        }
    if (found) continue;
    if (root.contains("joints") && root.at("joints").is_array())
      for (const Json& j : root.at("joints"))
        if (j.is_object() && j.value("name", std::string()) == name)
          throw SweepArgumentError{"'" + name +
                                   "' is a joint: a sweep varies drivers (by name), t, or numbers of the file (a JSON pointer)"};
    std::string list;
    if (root.contains("drivers") && root.at("drivers").is_array())
      for (const Json& d : root.at("drivers"))
        if (d.is_object() && d.contains("name") && d.at("name").is_string())
          list += (list.empty() ? "'" : ", '") + d.at("name").get<std::string>() + "'";
    throw SweepArgumentError{"no driver named '" + name + "'" +
                             (list.empty() ? std::string(": the file names none") : "; the drivers are " + list) +
                             " (or t, or a JSON pointer such as /joints/0/si/0)"};
  }
  m.nominal = readModel(file, withFallbacks(root));
  m.swept = readModel(file, patched);
  m.patched = std::move(patched);
  return m;
}

namespace detail {

// Solves a grid pose again from the solution \p from of an earlier pose (values \p va), walking the
// swept values to its own (\p vb) in steps of at most 0.01 (rad, m or s) and at least four, each
// from the last, as `mbkin sweep` does (walkTo there). True, with \p state its pose, when it arrives.
inline bool walkTo(const SweepModels& m, const SweepPlan& p, const mbkin::RuntimeSystem& sys, const Eigen::VectorXd& from,
                   const Eigen::VectorXd& va, const Eigen::VectorXd& vb, mbkin::State& state, std::string& why) {
  double span = 0.0;
  for (Eigen::Index c = 0; c < va.size(); ++c) {
    if (m.slotOf[static_cast<std::size_t>(c)] == SweepModels::kGeometry) {
      if (va[c] != vb[c]) {
        why = "the pose before it has another geometry";
        return false;
      }
      continue;
    }
    span = std::max(span, std::abs(vb[c] - va[c]));
  }
  const int steps = std::max(4, std::min(1000, static_cast<int>(std::ceil(span / 0.01))));
  mbkin::KinematicSolver<mbkin::RuntimeSystem, mbkin::SparseLUPolicy> solver(sys);
  std::vector<double> inputs(static_cast<std::size_t>(std::max(m.slots, 1)), 0.0);
  state.q = from;
  for (int k = 1; k <= steps; ++k) {
    const double f = static_cast<double>(k) / steps;
    double t = p.t;
    for (Eigen::Index c = 0; c < va.size(); ++c) {
      const double v = k == steps ? vb[c] : va[c] + f * (vb[c] - va[c]);
      const int slot = m.slotOf[static_cast<std::size_t>(c)];
      if (slot == SweepModels::kTime)
        t = v;
      else if (slot >= 0)
        inputs[static_cast<std::size_t>(slot)] = v;
    }
    solver.setInputs(inputs.data(), m.slots);
    const mbkin::SolveReport r = k == steps ? solver.solve(state, t) : solver.solvePosition(state.q, t);
    if (!r) {
      why = r.message;
      return false;
    }
    state.t = t;
  }
  return true;
}

}  // namespace detail

/// \brief Runs the sweep \p p of the prepared models \p m into \p out. \p interrupted is asked between
///        chunks (of 65,536 poses) whether to stop; true when it stopped the sweep.
inline bool runSweep(const SweepModels& m, const SweepPlan& p, SweepData& out,
                     const std::function<bool()>& interrupted = {}) {
  const int n = m.swept.system.coordinates();
  const Eigen::Index N = p.values.cols();
  const mbkin::Outputs& outputs = m.swept.outputs;
  out.r.resize(n, N);
  out.outputs.setConstant(outputs.columns(), N, std::numeric_limits<double>::quiet_NaN());
  out.codes.assign(static_cast<std::size_t>(N), 0);
  // the pose every other starts from: the nominal assembly at t
  Eigen::VectorXd q0 = m.nominal.guess;
  {
    mbkin::KinematicSolver<mbkin::RuntimeSystem, mbkin::SparseLUPolicy> solver(m.nominal.system);
    const mbkin::SolveReport r = solver.solvePosition(q0, p.t);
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
  options.guess = p.grid ? mbkin::BatchGuess::Chain : mbkin::BatchGuess::Given;
  mbkin::BatchSolver<mbkin::RuntimeSystem, mbkin::SparseLUPolicy> cpu(m.swept.system, options);
  // chunks of 65,536 poses, 2,048 geometry variants (a system each), as `mbkin sweep`
  const Eigen::Index chunk = m.geometry ? 2048 : 65536;
  bool haveLast = false;
  Eigen::Index lastIndex = -1;
  Eigen::VectorXd lastQ, lastV;
  // one chunk is solved straight into the results; more, each into a chunk's buffers, then copied
  mbkin::BatchResult buffer;
  mbkin::BatchResult& r = N <= chunk ? out.r : buffer;
  const bool direct = &r == &out.r;
  for (Eigen::Index first = 0; first < N; first += chunk) {
    if (interrupted && interrupted()) return true;
    const Eigen::Index C = std::min(chunk, N - first);
    mbkin::BatchInputs in;
    in.times = Eigen::VectorXd::Constant(C, p.t);
    if (m.slots > 0) in.inputs = Eigen::MatrixXd::Zero(m.slots, C);
    in.guess = q0;
    for (Eigen::Index k = 0; k < C; ++k)
      for (std::size_t c = 0; c < m.slotOf.size(); ++c) {
        const double v = p.values(static_cast<Eigen::Index>(c), first + k);
        if (m.slotOf[c] == SweepModels::kTime)
          in.times[k] = v;
        else if (m.slotOf[c] >= 0)
          in.inputs(m.slotOf[c], k) = v;
      }
    // the geometry variants: the file with the swept numbers changed, read as the file is; one the
    // loader refuses (or of another structure) is solved on the nominal system, then reported as
    // invalid input in the loader's words
    std::vector<mbkin::Model> variants;
    std::vector<std::string> variantError;
    std::vector<mbkin::RuntimeSystem> systems;
    if (m.geometry) {
      variants.reserve(static_cast<std::size_t>(C));
      variantError.resize(static_cast<std::size_t>(C));
      for (Eigen::Index k = 0; k < C; ++k) {
        Json j = m.patched;
        for (std::size_t c = 0; c < m.slotOf.size(); ++c)
          if (m.slotOf[c] == SweepModels::kGeometry) j[m.pointers[c]] = p.values(static_cast<Eigen::Index>(c), first + k);
        try {
          variants.push_back(readModel(m.file, j));
          if (!variants.back().system.sameStructure(m.swept.system))
            throw mbkin::ModelError("the variant's structure differs");
        } catch (const mbkin::Error& e) {
          variantError[static_cast<std::size_t>(k)] = e.what();
          if (variants.size() == static_cast<std::size_t>(k) + 1) variants.pop_back();
          variants.push_back(m.swept);
        }
      }
      systems.reserve(variants.size());
      for (const mbkin::Model& v : variants) systems.push_back(v.system);
      cpu.solve(in, r, mbkin::BatchVariants<mbkin::RuntimeSystem>(systems));
    } else {
      cpu.solve(in, r);
    }
    if (!r.error.empty()) throw mbkin::ModelError(r.error);
    // twice the median step between consecutive solved poses of a grid: a pose that jumps further is
    // walked to from the last one (as `mbkin sweep`)
    double jumpLimit = 0.0;
    if (p.grid) {
      std::vector<double> steps;
      for (Eigen::Index k = 1; k < C; ++k)
        if (r.status[static_cast<std::size_t>(k)] == mbkin::Status::Success &&
            r.status[static_cast<std::size_t>(k - 1)] == mbkin::Status::Success)
          steps.push_back((r.q.col(k) - r.q.col(k - 1)).lpNorm<Eigen::Infinity>());
      if (!steps.empty()) {
        std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
        jumpLimit = 2.0 * steps[steps.size() / 2] + 1e-9;
      }
    }
    const auto adopt = [&r](Eigen::Index k, const mbkin::State& walked) {
      r.q.col(k) = walked.q;
      r.qd.col(k) = walked.qd;
      r.qdd.col(k) = walked.qdd;
      r.iterations[static_cast<std::size_t>(k)] = walked.iterations;
      r.residual[k] = walked.residual;
    };
    for (Eigen::Index k = 0; k < C; ++k) {
      const Eigen::VectorXd v = p.values.col(first + k);
      mbkin::Status& status = r.status[static_cast<std::size_t>(k)];
      std::string& message = r.messages[static_cast<std::size_t>(k)];
      const mbkin::RuntimeSystem& sys = m.geometry ? systems[static_cast<std::size_t>(k)] : m.swept.system;
      if (m.geometry && !variantError[static_cast<std::size_t>(k)].empty()) {
        status = mbkin::Status::InvalidInput;
        message = "the geometry variant is not a valid model: " + variantError[static_cast<std::size_t>(k)];
      }
      if ((status == mbkin::Status::NoConvergence || status == mbkin::Status::SingularJacobian) && haveLast && p.grid) {
        mbkin::State walked;
        std::string why;
        if (detail::walkTo(m, p, sys, lastQ, lastV, v, walked, why)) {
          adopt(k, walked);
          status = mbkin::Status::Success;
          message.clear();
        }
      } else if (status == mbkin::Status::Success && haveLast && jumpLimit > 0.0) {
        const double jump = (r.q.col(k) - lastQ).lpNorm<Eigen::Infinity>();
        bool sameGeometry = true;
        for (std::size_t c = 0; c < m.slotOf.size(); ++c)
          if (m.slotOf[c] == SweepModels::kGeometry && v[static_cast<Eigen::Index>(c)] != lastV[static_cast<Eigen::Index>(c)])
            sameGeometry = false;
        if (jump > jumpLimit * static_cast<double>(first + k - lastIndex) && sameGeometry) {
          mbkin::State walked;
          std::string why;
          if (detail::walkTo(m, p, sys, lastQ, lastV, v, walked, why)) {
            if ((walked.q - r.q.col(k)).lpNorm<Eigen::Infinity>() > 1e-6) adopt(k, walked);
          } else {
            status = mbkin::Status::NoConvergence;
            std::ostringstream s;
            s << "position analysis converged to a pose " << jump << " (in coordinates) from pose " << lastIndex
              << ", more than the grid's steps suggest (another assembly mode?), and walking there from it failed: "
              << why;
            message = s.str();
          }
        }
      }
      const bool ok = status == mbkin::Status::Success;
      if (ok) {
        haveLast = true;
        lastIndex = first + k;
        lastQ = r.q.col(k);
        lastV = v;
        const mbkin::Outputs& o = m.geometry ? variants[static_cast<std::size_t>(k)].outputs : outputs;
        o.evaluate(sys, r.q.col(k), r.qd.col(k), r.qdd.col(k), &out.outputs(0, first + k));
      }
      out.codes[static_cast<std::size_t>(first + k)] = static_cast<std::uint8_t>(status);
      if (direct) continue;
      out.r.status[static_cast<std::size_t>(first + k)] = status;
      out.r.iterations[static_cast<std::size_t>(first + k)] = r.iterations[static_cast<std::size_t>(k)];
      out.r.messages[static_cast<std::size_t>(first + k)] = std::move(message);
    }
    if (direct) break;
    out.r.q.middleCols(first, C) = r.q;
    out.r.qd.middleCols(first, C) = r.qd;
    out.r.qdd.middleCols(first, C) = r.qdd;
    out.r.residual.segment(first, C) = r.residual;
    out.r.times.segment(first, C) = in.times;
  }
  return false;
}

}  // namespace mbkin_python
