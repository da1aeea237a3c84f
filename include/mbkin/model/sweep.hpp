#pragma once
/// \file
/// \brief The sweep of a model file (docs/models.md, "mbkin sweep"): the batch solver over poses given
///        by driver values, times and numbers of the file (geometry variants), with the repairs that
///        make a grid's poses one assembly mode. One implementation for `mbkin sweep`
///        (tools/mbkin/sweep.cpp, a CSV table) and the Python module's Model.sweep
///        (python/sweep_core.hpp, arrays), so that both solve the same poses the same way.
///
/// A swept driver's law becomes an input slot of the file (the file's own input laws hold their
/// fallback values), so one run-time system serves every pose and each pose's value crosses into the
/// solver as data; a swept number of the file (a JSON pointer, "/joints/3/si/0") makes a geometry
/// variant per pose, the file with that number changed, read as the file is. Every pose starts from
/// the nominal assembly at t (the file's laws and guess, sweepStart()); a grid is walked serpentine
/// (serpentineDigits()) and solved with BatchGuess::Chain, a table of poses with BatchGuess::Given.
/// A grid pose that did not converge, that landed far from the last pose solved (another assembly
/// mode), or (on a device batch, which does not check it) on a rotation driver's other root, is
/// solved again by walking to it from that pose (SweepChunks::solve).
///
/// \code
///   mbkin::SweepLayout layout;               // the file, its patched JSON, the columns
///   mbkin::SweepChunks<> chunks(layout, swept, q0, options);
///   mbkin::BatchResult r;
///   chunks.solve(first, count, [&](long k, double* v) { /* pose k's values */ }, r);
/// \endcode

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/core/error.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>
#include <mbkin/system/runtime_system.hpp>

namespace mbkin {

/// \brief A name that a sweep cannot vary (an unknown driver, a joint's name, a pointer to no
///        number): the message is the same for `mbkin sweep` and the Python module.
class SweepArgumentError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// \brief What one column of a sweep varies: the time, a driver's value (its input slot) or a
///        number of the file (a geometry variant per pose).
struct SweepColumn {
  /// \brief The kinds of column.
  enum class Kind { Time, Driver, Geometry };
  std::string name;                      ///< as given: a driver's name, "t" or a JSON pointer
  Kind kind = Kind::Time;                ///< what it varies
  int slot = -1;                         ///< a driver's input slot
  nlohmann::json::json_pointer pointer;  ///< a geometry number's place in the file
};

/// \brief A model file's JSON \p root with its own input laws replaced by constants of their
///        fallback values, as `mbkin check`, `simulate` and `sweep` read them (a sweep's input
///        slots are its own).
inline nlohmann::json withInputFallbacks(nlohmann::json root) {
  if (root.contains("drivers") && root["drivers"].is_array())
    for (nlohmann::json& d : root["drivers"])
      if (d.is_object() && d.contains("law") && d["law"].is_object() &&
          d["law"].value("type", std::string()) == "input")
        d["law"] = nlohmann::json{{"type", "constant"}, {"value", d["law"].value("fallback", 0.0)}};
  return root;
}

/// \brief Resolves the swept \p name of the file \p root (as written) to a column: "t", a JSON
///        pointer to a number of the file, or a driver's name, whose law in \p patched becomes input
///        slot \p slots (then counted). \p seen: the columns resolved before (a name swept twice is
///        refused).
/// \throws SweepArgumentError for a name that is no driver, a joint's name, a pointer to no number
inline SweepColumn resolveSweepColumn(const std::string& name, const nlohmann::json& root, nlohmann::json& patched,
                                      int& slots, const std::vector<SweepColumn>& seen) {
  using Json = nlohmann::json;
  for (const SweepColumn& c : seen)
    if (c.name == name) throw SweepArgumentError("'" + name + "' is swept twice");
  SweepColumn c;
  c.name = name;
  if (name == "t") {
    c.kind = SweepColumn::Kind::Time;
    return c;
  }
  if (!name.empty() && name[0] == '/') {
    c.kind = SweepColumn::Kind::Geometry;
    try {
      c.pointer = Json::json_pointer(name);
    } catch (const Json::exception& e) {
      throw SweepArgumentError("'" + name + "' is not a JSON pointer (\"/joints/3/si/0\"): " + e.what());
    }
    if (!root.contains(c.pointer)) throw SweepArgumentError("the model file has no value at " + name);
    if (!root.at(c.pointer).is_number())
      throw SweepArgumentError("the value at " + name + " is " + root.at(c.pointer).dump() +
                               ", not a number: a sweep varies numbers");
    return c;
  }
  c.kind = SweepColumn::Kind::Driver;
  if (patched.contains("drivers") && patched["drivers"].is_array())
    for (Json& d : patched["drivers"])
      if (d.is_object() && d.value("name", std::string()) == name) {
        d["law"] = Json{{"type", "input"}, {"slot", static_cast<unsigned>(slots)}, {"fallback", 0.0}};
        c.slot = slots++;
        return c;
      }
  if (root.contains("joints") && root.at("joints").is_array())
    for (const Json& j : root.at("joints"))
      if (j.is_object() && j.value("name", std::string()) == name)
        throw SweepArgumentError("'" + name +
                                 "' is a joint: a sweep varies drivers (by name), t, or numbers of the file (a JSON pointer)");
  std::string list;
  if (root.contains("drivers") && root.at("drivers").is_array())
    for (const Json& d : root.at("drivers"))
      if (d.is_object() && d.contains("name") && d.at("name").is_string())
        list += (list.empty() ? "'" : ", '") + d.at("name").get<std::string>() + "'";
  throw SweepArgumentError("no driver named '" + name + "'" +
                           (list.empty() ? std::string(": the file names none") : "; the drivers are " + list) +
                           " (or t, or a JSON pointer such as /joints/0/si/0)");
}

/// \brief The index along each axis of pose \p k of a grid of \p counts values per axis, walked
///        serpentine: each axis runs back when the axes after it have an odd sum of indices, so that
///        consecutive poses differ by one step of one axis (the first axis moves fastest).
inline void serpentineDigits(const std::vector<long>& counts, long k, std::vector<long>& index) {
  std::vector<long> digit(counts.size());
  for (std::size_t a = 0; a < counts.size(); ++a) {
    digit[a] = k % counts[a];
    k /= counts[a];
  }
  index.resize(counts.size());
  long higher = 0;
  for (std::size_t a = counts.size(); a-- > 0;) {
    index[a] = (higher % 2 == 0) ? digit[a] : counts[a] - 1 - digit[a];
    higher += digit[a];
  }
}

/// \brief What a sweep varies and where: the model file, its JSON with the swept drivers' laws as
///        input slots, and the columns (resolveSweepColumn()).
struct SweepLayout {
  std::string file;                  ///< the model file (its folder holds its tables)
  nlohmann::json patched;            ///< the file with the swept drivers' laws as input slots
  std::vector<SweepColumn> columns;  ///< what each column varies
  int slots = 0;                     ///< input slots (swept drivers)
  bool geometry = false;             ///< some column is a number of the file: a variant per pose
  bool grid = false;                 ///< the poses are a serpentine grid (neighbours close): chained guesses, walks
  double t = 0.0;                    ///< the time of every pose unless "t" is swept
};

/// \brief The model of JSON \p root read as the file \p file (its folder holds its tables).
/// \throws ModelError (a ModelFileError) for a file the loader refuses
inline Model readSweepModel(const std::string& file, const nlohmann::json& root) {
  return readModel(root, file, std::filesystem::path(file).parent_path());
}

/// \brief The pose every other of a sweep starts from: \p q (the file's guess on entry) assembled
///        by \p nominal (the file's laws) at time \p t with \p Policy.
template <class Policy = SparseLUPolicy>
SolveReport sweepStart(const Model& nominal, double t, Eigen::VectorXd& q) {
  KinematicSolver<RuntimeSystem, Policy> solver(nominal.system);
  return solver.solvePosition(q, t);
}

/// \brief Why a pose that a batch reports solved is not the one asked for (a rotation driver on its
///        equation's other root; "" when it is): the library's check of a converged solve
///        (RuntimeSystem::wrongRoot), for a device batch's poses, which it does not make (the CPU
///        batch's solves make it themselves). \p scratch: a workspace of \p sys; \p inputs: the
///        pose's \p slots input values.
inline std::string sweepWrongRoot(const RuntimeSystem& sys, const Eigen::VectorXd& q, double t, const double* inputs,
                                  int slots, RuntimeSystem::Data& scratch) {
  sys.setPositions(q, scratch);
  const detail::InputFrame frame{inputs, nullptr, nullptr, slots};
  scratch.inputs = slots > 0 ? &frame : nullptr;
  std::string why = sys.wrongRoot(scratch, t);
  scratch.inputs = nullptr;
  return why;
}

/// \brief Whether two poses' values \p va and \p vb have one geometry, so that a walk joins them.
inline bool sweepSameGeometry(const SweepLayout& layout, const std::vector<double>& va, const std::vector<double>& vb) {
  for (std::size_t c = 0; c < va.size(); ++c)
    if (layout.columns[c].kind == SweepColumn::Kind::Geometry && va[c] != vb[c]) return false;
  return true;
}

/// \brief Solves a pose again from the solution \p from of an earlier pose (values \p va), walking
///        the swept values to its own (\p vb) in steps of at most 0.01 (rad, m or s) and at least
///        four, each from the last, as a simulation follows a motion, on \p sys with \p Policy.
///        True, with \p state its pose, when the walk arrives (a rotation driver's other root
///        included: the solve checks it); else false with the reason in \p why.
template <class Policy = SparseLUPolicy>
bool sweepWalkTo(const SweepLayout& layout, const RuntimeSystem& sys, const Eigen::VectorXd& from,
                 const std::vector<double>& va, const std::vector<double>& vb, State& state, std::string& why) {
  if (!sweepSameGeometry(layout, va, vb)) {
    why = "the pose before it has another geometry";
    return false;
  }
  double span = 0.0;
  for (std::size_t c = 0; c < va.size(); ++c)
    if (layout.columns[c].kind != SweepColumn::Kind::Geometry) span = std::max(span, std::abs(vb[c] - va[c]));
  const int steps = std::max(4, std::min(1000, static_cast<int>(std::ceil(span / 0.01))));
  KinematicSolver<RuntimeSystem, Policy> solver(sys);
  std::vector<double> inputs(static_cast<std::size_t>(std::max(layout.slots, 1)), 0.0);
  state.q = from;
  for (int k = 1; k <= steps; ++k) {
    const double f = static_cast<double>(k) / steps;
    double t = layout.t;
    for (std::size_t c = 0; c < va.size(); ++c) {
      const double v = k == steps ? vb[c] : va[c] + f * (vb[c] - va[c]);
      if (layout.columns[c].kind == SweepColumn::Kind::Time) t = v;
      if (layout.columns[c].kind == SweepColumn::Kind::Driver)
        inputs[static_cast<std::size_t>(layout.columns[c].slot)] = v;
    }
    solver.setInputs(inputs.data(), layout.slots);
    const SolveReport r = k == steps ? solver.solve(state, t) : solver.solvePosition(state.q, t);
    if (!r) {
      why = r.message;
      return false;
    }
    state.t = t;
  }
  return true;
}

/// \brief How many poses of a sweep were solved again (SweepChunks::solve), for its summary.
struct SweepRepairs {
  long walkedToFailed = 0;  ///< did not converge from the nominal pose; solved walking from the pose before
  long otherMode = 0;       ///< had converged onto another assembly mode; solved again walking
  long repaired = 0;        ///< had converged onto a rotation driver's other root (device batch); solved again
  long spurious = 0;        ///< converged onto another mode or root and could not be walked to: reported failed
};

/// \brief A sweep solved chunk by chunk, in the order of its poses (a grid's walk): the batch solver
///        with \p Policy on the CPU, or a device batch, then the repairs of a grid (walks from the
///        last pose solved). Keeps the last pose solved from chunk to chunk.
template <class Policy = SparseLUPolicy>
class SweepChunks {
 public:
  /// \brief The values of pose \p k (global index), one per column, into \p v.
  using Values = std::function<void(long k, double* v)>;
  /// \brief A device batch: solves \p in, pose k on (*variants)[k] when \p variants is given.
  using Device = std::function<BatchResult(const BatchInputs& in, const std::vector<RuntimeSystem>* variants)>;

  /// \brief The sweep \p layout of the model \p swept (kept by reference, as \p layout), every pose
  ///        from \p q0 (sweepStart()); \p options: threads (the guess follows layout.grid).
  SweepChunks(const SweepLayout& layout, const Model& swept, Eigen::VectorXd q0, BatchOptions options)
      : layout_(layout), swept_(swept), q0_(std::move(q0)), options_(withGuess(options, layout.grid)),
        cpu_(swept.system, options_), scratch_(swept.system) {}

  /// \brief Solves poses \p first to first + \p count - 1 (their values from \p values) into \p r,
  ///        one column per pose of the chunk, on \p device when it is given, else on the CPU. A pose
  ///        whose geometry variant the loader refuses is InvalidInput with the loader's words; a
  ///        grid pose that did not converge, or converged far from the last one solved (or, on a
  ///        device, on a rotation driver's other root), is walked to from the last one solved.
  /// \throws ModelError when the batch refuses its inputs (BatchResult::error)
  void solve(long first, long count, const Values& values, BatchResult& r, const Device& device = {}) {
    const std::size_t nc = layout_.columns.size();
    in_ = BatchInputs();
    in_.times = Eigen::VectorXd::Constant(count, layout_.t);
    if (layout_.slots > 0) in_.inputs = Eigen::MatrixXd::Zero(layout_.slots, count);
    in_.guess = q0_;
    variants_.clear();
    systems_.clear();
    std::vector<std::string> variantError;
    if (layout_.geometry) {
      variants_.reserve(static_cast<std::size_t>(count));
      variantError.resize(static_cast<std::size_t>(count));
    }
    std::vector<double> v(nc);
    for (long k = 0; k < count; ++k) {
      values(first + k, v.data());
      for (std::size_t c = 0; c < nc; ++c) {
        if (layout_.columns[c].kind == SweepColumn::Kind::Time) in_.times[k] = v[c];
        if (layout_.columns[c].kind == SweepColumn::Kind::Driver) in_.inputs(layout_.columns[c].slot, k) = v[c];
      }
      if (!layout_.geometry) continue;
      nlohmann::json j = layout_.patched;
      for (std::size_t c = 0; c < nc; ++c)
        if (layout_.columns[c].kind == SweepColumn::Kind::Geometry) j[layout_.columns[c].pointer] = v[c];
      try {
        variants_.push_back(readSweepModel(layout_.file, j));
        if (!variants_.back().system.sameStructure(swept_.system)) throw ModelError("the variant's structure differs");
      } catch (const Error& e) {
        // solved on the nominal system, then reported as invalid input with the loader's words
        variantError[static_cast<std::size_t>(k)] = e.what();
        if (variants_.size() == static_cast<std::size_t>(k) + 1) variants_.pop_back();
        variants_.push_back(swept_);
      }
    }
    if (layout_.geometry) {
      systems_.reserve(variants_.size());
      for (const Model& m : variants_) systems_.push_back(m.system);
    }
    if (device)
      r = device(in_, layout_.geometry ? &systems_ : nullptr);
    else if (layout_.geometry)
      cpu_.solve(in_, r, BatchVariants<RuntimeSystem>(systems_));
    else
      cpu_.solve(in_, r);
    if (!r.error.empty()) throw ModelError(r.error);
    // twice the median step between consecutive solved poses of a grid (none for a table, whose
    // rows need not be neighbours): a pose that jumps further is walked to from the last one, which
    // changes nothing where it was on the neighbours' assembly mode, so a low limit costs only walks
    double jumpLimit = 0.0;
    if (layout_.grid) {
      std::vector<double> steps;
      for (long k = 1; k < count; ++k)
        if (r.status[static_cast<std::size_t>(k)] == Status::Success &&
            r.status[static_cast<std::size_t>(k - 1)] == Status::Success)
          steps.push_back((r.q.col(k) - r.q.col(k - 1)).template lpNorm<Eigen::Infinity>());
      if (!steps.empty()) {
        std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
        jumpLimit = 2.0 * steps[steps.size() / 2] + 1e-9;
      }
    }
    // pose k's results from a walk to it
    const auto adopt = [&r](long k, const State& walked) {
      r.q.col(k) = walked.q;
      r.qd.col(k) = walked.qd;
      r.qdd.col(k) = walked.qdd;
      r.iterations[static_cast<std::size_t>(k)] = walked.iterations;
      r.residual[k] = walked.residual;
    };
    for (long k = 0; k < count; ++k) {
      values(first + k, v.data());
      Status& status = r.status[static_cast<std::size_t>(k)];
      std::string& message = r.messages[static_cast<std::size_t>(k)];
      const RuntimeSystem& sys = system(k);
      if (layout_.geometry && !variantError[static_cast<std::size_t>(k)].empty()) {
        status = Status::InvalidInput;
        message = "the geometry variant is not a valid model: " + variantError[static_cast<std::size_t>(k)];
      }
      if ((status == Status::NoConvergence || status == Status::SingularJacobian) && haveLast_ && layout_.grid) {
        // a grid pose that did not converge from its guess: walk there from the last pose solved
        State walked;
        std::string why;
        if (sweepWalkTo<Policy>(layout_, sys, lastQ_, lastV_, v, walked, why)) {
          adopt(k, walked);
          status = Status::Success;
          message.clear();
          ++repairs.walkedToFailed;
        }
      } else if (status == Status::Success) {
        const std::string branch =
            device ? sweepWrongRoot(sys, r.q.col(k), in_.times[k], layout_.slots > 0 ? &in_.inputs(0, k) : nullptr,
                                    layout_.slots, scratch_)
                   : std::string();
        bool walk = !branch.empty();
        double jump = 0.0;
        if (!walk && haveLast_ && jumpLimit > 0.0) {
          // a grid's neighbours are close: a pose far from the last one solved, beyond what the
          // neighbours' steps suggest, may be another assembly mode (the bucket linkage flipped)
          jump = (r.q.col(k) - lastQ_).template lpNorm<Eigen::Infinity>();
          walk = jump > jumpLimit * static_cast<double>(first + k - lastIndex_) && sweepSameGeometry(layout_, lastV_, v);
        }
        if (walk) {
          // walk there from the last pose solved, as a simulation follows a motion
          State walked;
          std::string why;
          if (haveLast_ && sweepWalkTo<Policy>(layout_, sys, lastQ_, lastV_, v, walked, why)) {
            if (!branch.empty() || (walked.q - r.q.col(k)).template lpNorm<Eigen::Infinity>() > 1e-6) {
              adopt(k, walked);
              ++(branch.empty() ? repairs.otherMode : repairs.repaired);
            }
          } else if (!branch.empty()) {
            status = Status::NoConvergence;
            message = "position analysis failed: " + branch;
            ++repairs.spurious;
          } else {
            status = Status::NoConvergence;
            std::ostringstream m;
            m << "position analysis converged to a pose " << jump << " (in coordinates) from pose " << lastIndex_
              << ", more than the grid's steps suggest (another assembly mode?), and walking there from it failed: "
              << why;
            message = m.str();
            ++repairs.spurious;
          }
        }
      }
      if (status == Status::Success) {
        haveLast_ = true;
        lastIndex_ = first + k;
        lastQ_ = r.q.col(k);
        lastV_ = v;
      }
    }
  }

  /// \brief The system of pose \p k of the last chunk (its geometry variant's, or the swept one).
  const RuntimeSystem& system(long k) const {
    return layout_.geometry ? systems_[static_cast<std::size_t>(k)] : swept_.system;
  }
  /// \brief The named outputs of pose \p k of the last chunk (its geometry variant's, or the swept one's).
  const Outputs& outputs(long k) const {
    return layout_.geometry ? variants_[static_cast<std::size_t>(k)].outputs : swept_.outputs;
  }
  /// \brief The last chunk's inputs: each pose's time and input slot values.
  const BatchInputs& inputs() const { return in_; }

  SweepRepairs repairs;  ///< the poses solved again so far

 private:
  static BatchOptions withGuess(BatchOptions o, bool grid) {
    o.guess = grid ? BatchGuess::Chain : BatchGuess::Given;
    return o;
  }

  const SweepLayout& layout_;
  const Model& swept_;
  Eigen::VectorXd q0_;
  BatchOptions options_;
  BatchSolver<RuntimeSystem, Policy> cpu_;
  RuntimeSystem::Data scratch_;  // the device poses' root check
  BatchInputs in_;
  std::vector<Model> variants_;
  std::vector<RuntimeSystem> systems_;
  bool haveLast_ = false;  // a pose before, in the walk's order, was solved: the last one's index, solution and values
  long lastIndex_ = -1;
  Eigen::VectorXd lastQ_;
  std::vector<double> lastV_;
};

}  // namespace mbkin
