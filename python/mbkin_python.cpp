// The Python module `mbkin` (docs/python.md): model files in, numpy arrays out. A thin layer over
// the library: the same calls as the `mbkin` command (tools/mbkin), the same numbers and messages.
//
// Ownership: every result (Pose, Run, Sweep) keeps its numbers in Eigen matrices of its own, one
// column per pose or step (n x N, column-major), which is the memory of a C-contiguous (N, n) numpy
// array; the arrays the accessors return are read-only views into them whose base is the result
// object, so no number is copied and the result lives as long as any view of it.
//
// The GIL is released while the library solves (no Python code runs there); a simulation takes it
// back every 256 steps, and a sweep between chunks of 65,536 poses, to let Python handle Ctrl-C: a
// pending KeyboardInterrupt stops the run and is raised.
//
// One translation unit of its own, compiled at -O3 (python/CMakeLists.txt), to keep the build short;
// with OpenCL, the command's compiled device-sweep unit (tools/mbkin/sweep_opencl.cpp) is linked in.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/batch/samples.hpp>
#include <mbkin/linalg/classical_policy.hpp>
#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/check.hpp>
#include <mbkin/model/model.hpp>
#include <nlohmann/json.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>
#include <mbkin/version.hpp>

#include "run_core.hpp"
#include "sweep_core.hpp"
#ifdef MBKIN_PYTHON_OPENCL
#include "../tools/mbkin/sweep.hpp"  // mbkin_cli::makeDeviceSweep (tools/mbkin/sweep_opencl.cpp)
#endif

namespace py = pybind11;

namespace {

// ---- exceptions: mbkin.Error (a RuntimeError, as mbkin::Error is a std::runtime_error),
// mbkin.ModelError (also a ValueError), mbkin.ModelFileError (with file, pointer, line, column),
// mbkin.DomainError. Created once at import; kept for the life of the interpreter.
PyObject* gError = nullptr;
PyObject* gModelError = nullptr;
PyObject* gModelFileError = nullptr;
PyObject* gDomainError = nullptr;

void raiseModelFileError(const mbkin::ModelFileError& e) {
  py::object error = py::reinterpret_borrow<py::object>(gModelFileError)(e.what());
  error.attr("file") = e.file();
  error.attr("pointer") = e.pointer();
  error.attr("cause") = e.cause();
  error.attr("line") = e.line();
  error.attr("column") = e.column();
  PyErr_SetObject(gModelFileError, error.ptr());
}

// ---- read-only numpy views into a result's storage (base: the result object) ----

template <class T>
py::array view(const T* data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides, py::handle owner) {
  py::array a(py::dtype::of<T>(), std::move(shape), std::move(strides), data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// The first \p count columns of \p m (rows x N, column-major) as an (count, rows) array.
py::array framesOf(const Eigen::MatrixXd& m, Eigen::Index count, py::handle owner) {
  const py::ssize_t rows = m.rows(), s = static_cast<py::ssize_t>(sizeof(double));
  return view(m.data(), {static_cast<py::ssize_t>(count), rows}, {rows * s, s}, owner);
}

// ---- models ----

// A loaded model: the library's Model, the file's JSON (a sweep rewrites its drivers) and the name
// the caller gave the file (messages say it).
struct PyModel {
  std::string path;
  nlohmann::json root;
  mbkin::Model model;
  // Python time functions (ModelBuilder): law k is input slot k of the drivers that name it, called
  // as law(t) -> (value, rate, second rate) with the GIL held (the slow path, docs/python.md)
  std::vector<py::object> laws;
};

PyModel loadFrom(const std::string& text, const std::string& path, bool requireDetermined) {
  PyModel m;
  m.path = path;
  m.root = mbkin::parseModelJson(text, path);
  m.model = mbkin::readModel(m.root, path, std::filesystem::path(path).parent_path(), requireDetermined);  // as loadModel()
  return m;
}

int bodyIndex(const PyModel& m, const std::string& name) {
  const mbkin::RuntimeSystem::BodyRef b = m.model.system.body(name);  // ModelError naming the bodies
  if (b.index < 0) throw py::key_error("'ground' does not move: its coordinates are not part of q");
  return b.index;
}

// The first column of output \p name among the outputs' columns, and whether it is a point.
std::pair<int, bool> outputColumn(const PyModel& m, const std::string& name) {
  int c = 0;
  std::string known;
  for (const mbkin::OutputQuantity& o : m.model.outputs.quantities()) {
    if (o.name == name) return {c, o.type == mbkin::OutputQuantity::Type::Point};
    c += mbkin::Outputs::columnsOf(o);
    known += (known.empty() ? "'" : ", '") + o.name + "'";
  }
  throw py::key_error("no output named '" + name + "' (the outputs are " + (known.empty() ? "none" : known) + ")");
}

// ---- results ----

// The numbers of solved poses or steps (run_core.hpp) and the model they belong to (for names).
struct Frames : mbkin_python::FrameData {
  std::shared_ptr<const PyModel> model;
};

// One solve at one time.
struct Pose {
  Frames f;
  mbkin::SolveReport report;
};

// A simulation over a time grid: the steps solved, up to the failing one.
struct Run {
  Frames f;
  mbkin::SolveReport report;
  std::string policy;
};

// A sweep: one column per pose, each with its status.
struct Sweep {
  std::shared_ptr<const PyModel> model;
  std::vector<std::string> names;
  Eigen::MatrixXd values;
  mbkin_python::SweepData d;
  std::shared_ptr<const mbkin::Model> swept;  // the system the poses were solved on (its outputs)
  std::string device = "cpu";                 // "cpu", or the OpenCL device's name
};

// What a KeyboardInterrupt needs: asked, with the GIL released around it, whether Python has a
// signal pending; the exception Python's handler raised (or a Python time function's) is kept until
// the GIL is back.
struct Interrupt {
  PyObject* type = nullptr;
  PyObject* value = nullptr;
  PyObject* trace = nullptr;
  bool poll() {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      PyErr_Fetch(&type, &value, &trace);
      return true;
    }
    return false;
  }
  // With the GIL held: keeps the Python error set now.
  void keep() {
    if (!type) PyErr_Fetch(&type, &value, &trace);
  }
  // With the GIL held: raises what poll() caught, if anything.
  void rethrow() {
    if (!type) return;
    PyErr_Restore(type, value, trace);
    type = value = trace = nullptr;
    throw py::error_already_set();
  }
};

// The Python time functions of \p pm at time \p t into \p in (sized here), with the GIL held; false,
// with the exception kept in \p stop, when one raises or returns other than three numbers.
bool evaluateLaws(const PyModel& pm, double t, mbkin_python::TimedInputs& in, Interrupt& stop) {
  const std::size_t n = pm.laws.size();
  in.values.resize(n);
  in.rates.resize(n);
  in.accelerations.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    try {
      const py::object r = pm.laws[k](t);
      if (!py::isinstance<py::sequence>(r) || py::len(r) != 3) throw py::cast_error();
      const py::sequence v = r.cast<py::sequence>();
      in.values[k] = v[0].cast<double>();
      in.rates[k] = v[1].cast<double>();
      in.accelerations[k] = v[2].cast<double>();
    } catch (py::error_already_set& e) {
      e.restore();
      stop.keep();
      return false;
    } catch (const py::cast_error&) {
      PyErr_SetString(PyExc_TypeError, ("a Python time function must return (value, rate, second rate) at t, three "
                                        "numbers; time function " + std::to_string(k) + " did not at t = " +
                                        std::to_string(t))
                                           .c_str());
      stop.keep();
      return false;
    }
  }
  return true;
}

template <class Policy>
mbkin::SolveReport simulateWith(const PyModel& pm, const mbkin::TimeGrid& grid, double maxBytes, Frames& f,
                                Interrupt& stop) {
  if (pm.laws.empty())
    return mbkin_python::simulateInto<Policy>(pm.model, grid, maxBytes, f, [&stop] { return stop.poll(); });
  // the slow path: the GIL is taken for every step's time functions, which also lets Ctrl-C through
  mbkin_python::TimedInputs timed;
  timed.values.resize(pm.laws.size());
  timed.rates.resize(pm.laws.size());
  timed.accelerations.resize(pm.laws.size());
  timed.at = [&](double t) {
    py::gil_scoped_acquire gil;
    return evaluateLaws(pm, t, timed, stop);
  };
  return mbkin_python::simulateInto<Policy>(pm.model, grid, maxBytes, f, [&stop] { return stop.poll(); }, &timed);
}

Run simulate(std::shared_ptr<const PyModel> pm, double t1, double dt, py::object t0Arg, const std::string& policy,
             double maxBytes) {
  if (policy != "sparse" && policy != "eigen" && policy != "classical")
    throw py::value_error("unknown policy '" + policy + "': sparse, eigen or classical");
  const double t0 = t0Arg.is_none() ? pm->model.t0 : t0Arg.cast<double>();
  Run run;
  run.policy = policy;
  run.f.model = pm;
  Interrupt stop;
  {
    py::gil_scoped_release release;
    const mbkin::TimeGrid grid{t0, t1, dt};
    if (policy == "eigen")
      run.report = simulateWith<mbkin::EigenPolicy>(*pm, grid, maxBytes, run.f, stop);
    else if (policy == "classical")
      run.report = simulateWith<mbkin::ClassicalPolicy>(*pm, grid, maxBytes, run.f, stop);
    else
      run.report = simulateWith<mbkin::SparseLUPolicy>(*pm, grid, maxBytes, run.f, stop);
  }
  stop.rethrow();
  return run;
}

template <class Policy>
void solveWith(const PyModel& pm, const Eigen::VectorXd& guess, double t, Pose& p,
               const mbkin_python::TimedInputs& in) {
  const mbkin::Model& m = pm.model;
  mbkin::KinematicSolver<mbkin::RuntimeSystem, Policy> solver(m.system);
  if (!pm.laws.empty())
    solver.setInputs(in.values.data(), static_cast<int>(in.values.size()), in.rates.data(), in.accelerations.data());
  mbkin::State s;
  s.q = guess;
  s.qd.setZero(guess.size());
  s.qdd.setZero(guess.size());
  p.report = solver.solve(s, t);
  p.f.allocate(m.system.coordinates(), 1, m.outputs.columns());
  p.f.t[0] = t;
  p.f.q.col(0) = s.q;
  p.f.qd.col(0) = p.report ? s.qd : Eigen::VectorXd::Zero(s.q.size());
  p.f.qdd.col(0) = p.report ? s.qdd : Eigen::VectorXd::Zero(s.q.size());
  p.f.residual[0] = p.report.residual;
  p.f.iterations[0] = p.report.iterations;
  p.f.count = 1;
  if (m.outputs.columns() > 0) {
    if (p.report)
      m.outputs.evaluate(m.system, s.q, s.qd, s.qdd, &p.f.outputs(0, 0));
    else
      p.f.outputs.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
}

Eigen::VectorXd vectorArg(const py::object& a, Eigen::Index n, const char* what) {
  py::array_t<double, py::array::c_style | py::array::forcecast> x(a);
  if (x.ndim() != 1 || x.shape(0) != n)
    throw py::value_error(std::string(what) + " must be a 1-D array of " + std::to_string(n) + " numbers (6 per body)");
  return Eigen::Map<const Eigen::VectorXd>(x.data(), n);
}

Pose solve(std::shared_ptr<const PyModel> pm, py::object tArg, py::object guessArg, const std::string& policy) {
  if (policy != "sparse" && policy != "eigen" && policy != "classical")
    throw py::value_error("unknown policy '" + policy + "': sparse, eigen or classical");
  const double t = tArg.is_none() ? pm->model.t0 : tArg.cast<double>();
  const Eigen::VectorXd guess =
      guessArg.is_none() ? pm->model.guess : vectorArg(guessArg, pm->model.system.coordinates(), "guess");
  Pose p;
  p.f.model = pm;
  mbkin_python::TimedInputs in;
  Interrupt error;
  if (!evaluateLaws(*pm, t, in, error)) error.rethrow();
  py::gil_scoped_release release;
  if (policy == "eigen")
    solveWith<mbkin::EigenPolicy>(*pm, guess, t, p, in);
  else if (policy == "classical")
    solveWith<mbkin::ClassicalPolicy>(*pm, guess, t, p, in);
  else
    solveWith<mbkin::SparseLUPolicy>(*pm, guess, t, p, in);
  return p;
}

// ---- check: `mbkin check`'s report, as values and as its text ----

using mbkin::CheckReport;

CheckReport check(const PyModel& pm) {
  mbkin_python::TimedInputs in;  // the Python time functions at t0
  {
    Interrupt error;
    if (!evaluateLaws(pm, pm.model.t0, in, error)) error.rethrow();
  }
  mbkin::CheckInputs inputs;
  if (!pm.laws.empty())
    inputs = {in.values.data(), in.rates.data(), in.accelerations.data(), static_cast<int>(in.values.size())};
  return mbkin::checkModel(pm.model, pm.path, inputs);
}

// ---- samples ----

// Monte-Carlo values by mbkin's counter-based generator (mbkin/batch/samples.hpp): value k of entry
// j depends on (seed, k, j) alone, the same bits as the C++ fillInputs() and the OpenCL device batch
// make from the same description.
py::dict samples(py::ssize_t count, const py::dict& distributions, std::uint64_t seed, double maxBytes) {
  if (count < 0) throw py::value_error("samples: count must be 0 or more, got " + std::to_string(count));
  if (distributions.size() == 0) throw py::value_error("samples needs at least one name and its distribution");
  mbkin::InputSamples s;
  s.seed = seed;
  s.count = static_cast<Eigen::Index>(count);
  std::vector<std::string> names;
  for (const auto& item : distributions) {
    if (!py::isinstance<py::str>(item.first))
      throw py::type_error("samples' distributions are keyed by names (str), not " +
                           std::string(py::str(py::type::of(item.first).attr("__name__"))));
    const std::string name = item.first.cast<std::string>();
    const std::string bad = "samples: '" + name + "': ";
    if (!py::isinstance<py::tuple>(item.second) && !py::isinstance<py::list>(item.second))
      throw py::type_error(bad + "give ('uniform', low, high) or ('normal', mean, sd)");
    const py::sequence d = item.second.cast<py::sequence>();
    if (d.size() != 3 || !py::isinstance<py::str>(d[0]))
      throw py::value_error(bad + "give ('uniform', low, high) or ('normal', mean, sd)");
    const std::string kind = d[0].cast<std::string>();
    double a = 0, b = 0;
    try {
      a = d[1].cast<double>();
      b = d[2].cast<double>();
    } catch (const py::cast_error&) {
      throw py::value_error(bad + "the distribution's parameters must be numbers");
    }
    if (!std::isfinite(a) || !std::isfinite(b)) throw py::value_error(bad + "the distribution's parameters must be finite");
    if (kind == "uniform") {
      if (!(a <= b)) throw py::value_error(bad + "a uniform distribution needs low <= high, got " + std::to_string(a) + " > " + std::to_string(b));
      s.slots.push_back(mbkin::SampleDistribution::uniform(a, b));
    } else if (kind == "normal") {
      if (!(b >= 0)) throw py::value_error(bad + "a normal distribution needs sd >= 0, got " + std::to_string(b));
      s.slots.push_back(mbkin::SampleDistribution::normal(a, b));
    } else {
      throw py::value_error(bad + "unknown distribution '" + kind + "': uniform or normal");
    }
    names.push_back(name);
  }
  const double bytes = 8.0 * static_cast<double>(count) * static_cast<double>(names.size());
  if (maxBytes > 0 && bytes > maxBytes)
    throw py::value_error("samples: " + std::to_string(count) + " values of " + std::to_string(names.size()) +
                          " names would take " + std::to_string(bytes / mbkin::kGiB).substr(0, 5) +
                          " GiB, above max_bytes: draw fewer, or raise max_bytes (0 is no limit)");
  std::vector<py::array_t<double>> arrays;
  std::vector<double*> out;
  for (std::size_t j = 0; j < names.size(); ++j) {
    arrays.emplace_back(count);
    out.push_back(arrays.back().mutable_data());
  }
  {
    py::gil_scoped_release free;  // integer arithmetic and a few flops per value
    for (std::size_t j = 0; j < names.size(); ++j)
      for (Eigen::Index k = 0; k < s.count; ++k) out[j][k] = mbkin::sampleValue(s, k, static_cast<int>(j));
  }
  py::dict result;
  for (std::size_t j = 0; j < names.size(); ++j) result[py::str(names[j])] = arrays[j];
  return result;
}

// ---- sweep ----

Sweep sweep(std::shared_ptr<const PyModel> pm, const py::dict& values, bool grid, py::object tArg, int threads,
            double maxBytes, const std::string& policy, const std::string& device) {
  if (policy != "sparse" && policy != "eigen" && policy != "classical")
    throw py::value_error("unknown policy '" + policy + "': sparse, eigen or classical");
  if (device != "cpu" && device != "opencl") throw py::value_error("unknown device '" + device + "': cpu or opencl");
  if (values.size() == 0) throw py::value_error("sweep needs at least one driver (or \"t\") and its values");
  if (!pm->laws.empty())
    throw py::value_error("sweep solves its poses on worker threads without Python, so it cannot call the model's "
                          "Python time functions: give those drivers laws of the model-file format (a model file's, such as {'type': 'cubicSpline', ...})");
  if (threads < 0 || threads > 4096) throw py::value_error("threads must be 0 (one per core) or a count up to 4096");
  Sweep s;
  s.model = pm;
  mbkin_python::SweepPlan plan;
  plan.grid = grid;
  plan.threads = threads;
  plan.t = tArg.is_none() ? pm->model.t0 : tArg.cast<double>();
  std::vector<std::vector<double>> columns;
  for (const auto& item : values) {
    if (!py::isinstance<py::str>(item.first))
      throw py::type_error("sweep's values are keyed by names (str): a driver's, 't' or a JSON pointer, not " +
                           py::repr(item.first).cast<std::string>());
    plan.names.push_back(py::cast<std::string>(item.first));
    py::array_t<double, py::array::c_style | py::array::forcecast> a(py::reinterpret_borrow<py::object>(item.second));
    if (a.ndim() != 1)
      throw py::value_error("the values of '" + plan.names.back() + "' must be a 1-D array, got " +
                            std::to_string(a.ndim()) + " dimensions");
    columns.emplace_back(a.data(), a.data() + a.shape(0));
    for (double v : columns.back())
      if (!std::isfinite(v)) throw py::value_error("the values of '" + plan.names.back() + "' must be finite numbers");
    if (columns.back().empty()) throw py::value_error("the values of '" + plan.names.back() + "' are empty");
  }
  {
    double N = 1.0;
    if (grid)
      for (const auto& c : columns) N *= static_cast<double>(c.size());
    else
      N = static_cast<double>(columns.front().size());
    if (N > 1e9) throw py::value_error("the sweep has " + std::to_string(N) + " poses, more than 1,000,000,000");
    {
      // what the results keep, estimated before anything is allocated: per pose its positions,
      // velocities, accelerations, outputs, values, time, residual, count, status and message
      const double n = pm->model.system.coordinates();
      const double bytes = N * (8.0 * (3.0 * n + pm->model.outputs.columns() + static_cast<double>(columns.size()) + 2.0) +
                                sizeof(int) + 1.0 + sizeof(std::string) + sizeof(mbkin::Status));
      if (maxBytes > 0.0 && bytes > maxBytes)
        throw py::value_error("the sweep's " + std::to_string(static_cast<long long>(N)) + " poses of " +
                              std::to_string(pm->model.system.coordinates()) + " coordinates would keep about " +
                              mbkin::formatBytes(bytes) + ", more than max_bytes = " + mbkin::formatBytes(maxBytes) +
                              ": take fewer poses, or raise max_bytes (0: no limit)");
    }
  }
  if (grid) {
    plan.values = mbkin_python::serpentineGrid(columns);
  } else {
    const std::size_t N = columns.front().size();
    for (std::size_t c = 0; c < columns.size(); ++c)
      if (columns[c].size() != N)
        throw py::value_error("the values of '" + plan.names[c] + "' have " + std::to_string(columns[c].size()) +
                              " entries and those of '" + plan.names.front() + "' " + std::to_string(N) +
                              ": a table of poses needs as many of each (grid=True: every combination)");
    plan.values.resize(static_cast<Eigen::Index>(columns.size()), static_cast<Eigen::Index>(N));
    for (std::size_t c = 0; c < columns.size(); ++c)
      for (std::size_t k = 0; k < N; ++k)
        plan.values(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(k)) = columns[c][k];
  }
  mbkin_python::SweepModels models;
  try {
    models = mbkin_python::prepareSweep(pm->path, pm->root, plan.names);
  } catch (const mbkin_python::SweepArgumentError& e) {
    throw py::value_error(e.what());
  }
  // device="opencl": the device batch of `mbkin sweep --device opencl` (tools/mbkin/sweep_opencl.cpp)
  mbkin::SweepChunks<>::Device onDevice;
#ifdef MBKIN_PYTHON_OPENCL
  std::unique_ptr<mbkin_cli::DeviceSweep> gpu;
  if (device == "opencl") {
    mbkin::BatchOptions options;
    options.threads = threads;
    options.guess = grid ? mbkin::BatchGuess::Chain : mbkin::BatchGuess::Given;
    std::string error;
    gpu = mbkin_cli::makeDeviceSweep(models.swept.system, options, error);
    if (!gpu) throw mbkin::Error("device='opencl': " + error);
    s.device = gpu->name();
    onDevice = [&gpu](const mbkin::BatchInputs& in, const std::vector<mbkin::RuntimeSystem>* variants) {
      return gpu->solve(in, variants);
    };
  }
#else
  if (device == "opencl")
    throw mbkin::Error("device='opencl': this mbkin module was built without OpenCL (the OpenCL headers and ICD loader "
                       "were not found when it was configured, or the mbkin command was not built): use device='cpu'");
#endif
  Interrupt stop;
  {
    py::gil_scoped_release release;
    const auto poll = [&stop] { return stop.poll(); };
    if (policy == "eigen")
      mbkin_python::runSweep<mbkin::EigenPolicy>(models, plan, s.d, poll, onDevice);
    else if (policy == "classical")
      mbkin_python::runSweep<mbkin::ClassicalPolicy>(models, plan, s.d, poll, onDevice);
    else
      mbkin_python::runSweep<mbkin::SparseLUPolicy>(models, plan, s.d, poll, onDevice);
  }
  stop.rethrow();
  s.names = plan.names;
  s.values = std::move(plan.values);
  s.swept = std::make_shared<const mbkin::Model>(std::move(models.swept));
  return s;
}

// ---- models from Python calls ----

// A model built with Python calls: the model file's JSON, written one call at a time (the same names
// and fields as docs/models.md), read by the same loader when built, so that every joint, driver,
// time function and output of the file format is there, with the same checks and messages (the
// JSON pointer names the call: /joints/2/hi). A Python callable as a driver's law becomes an input
// slot of the model, called at each solve's time.
struct PyBuilder {
  nlohmann::json root;
  std::vector<py::object> laws;

  // Python values (lists, numbers, numpy arrays and scalars, dicts) as JSON, through Python's json
  static nlohmann::json toJson(const py::handle& value) {
    const py::object dumps = py::module_::import("json").attr("dumps");
    const py::object tolist = py::cpp_function([](py::object o) -> py::object {
      if (py::hasattr(o, "tolist")) return o.attr("tolist")();
      throw py::type_error("cannot write " + py::repr(o).cast<std::string>() + " into a model");
    });
    std::string text;
    try {
      // allow_nan=False: JSON has no NaN or infinity (the loader would refuse them anyway)
      text = dumps(value, py::arg("default") = tolist, py::arg("allow_nan") = false).cast<std::string>();
    } catch (py::error_already_set& e) {
      if (!e.matches(PyExc_ValueError)) throw;
      throw py::value_error("cannot write " + py::repr(value).cast<std::string>() +
                            " into a model: " + std::string(py::str(e.value())) + " (numbers must be finite)");
    }
    return nlohmann::json::parse(text);
  }
  void add(const char* list, nlohmann::json item) {
    if (!root.contains(list)) root[list] = nlohmann::json::array();
    root[list].push_back(std::move(item));
  }
  nlohmann::json fields(const py::kwargs& kw) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& item : kw) {
      const std::string key = py::cast<std::string>(item.first);
      if (key == "law" && PyCallable_Check(item.second.ptr())) {
        // a Python time function: input slot k, read at each solve's time
        j[key] = {{"type", "input"}, {"slot", laws.size()}, {"fallback", 0.0}};
        laws.push_back(py::reinterpret_borrow<py::object>(item.second));
        continue;
      }
      j[key] = toJson(item.second);
    }
    return j;
  }
};

// ---- accessors shared by Pose, Run and Sweep ----

// q, qd or qdd by name
const Eigen::MatrixXd& which(const Frames& f, const std::string& what) {
  if (what == "q") return f.q;
  if (what == "qd") return f.qd;
  if (what == "qdd") return f.qdd;
  throw py::value_error("what must be 'q', 'qd' or 'qdd', not '" + what + "'");
}

const Eigen::MatrixXd& whichOf(const mbkin::BatchResult& r, const std::string& what) {
  if (what == "q") return r.q;
  if (what == "qd") return r.qd;
  if (what == "qdd") return r.qdd;
  throw py::value_error("what must be 'q', 'qd' or 'qdd', not '" + what + "'");
}

// Body \p b's 6 columns of \p m (n x N) as (N, 6), or (6,) for a single pose.
py::array bodyView(const Eigen::MatrixXd& m, Eigen::Index count, int b, bool single, py::handle owner) {
  const py::ssize_t s = sizeof(double), n = m.rows();
  const double* at = m.data() + 6 * b;
  if (single) return view(at, {6}, {s}, owner);
  return view(at, {static_cast<py::ssize_t>(count), 6}, {n * s, s}, owner);
}

// Output columns [c + 3 d, c + 3 d + 3) of a point, or column c + d of a scalar, as (N, 3) or (N,).
py::array outputView(const Eigen::MatrixXd& out, Eigen::Index count, std::pair<int, bool> col, int derivative,
                     bool single, py::handle owner) {
  if (derivative < 0 || derivative > 2)
    throw py::value_error("derivative must be 0 (value), 1 (rate) or 2 (second rate)");
  const py::ssize_t s = sizeof(double), C = out.rows();
  const int first = col.first + (col.second ? 3 * derivative : derivative);
  const double* at = out.data() + first;
  if (col.second)
    return single ? view(at, {3}, {s}, owner) : view(at, {static_cast<py::ssize_t>(count), 3}, {C * s, s}, owner);
  return single ? view(at, {}, {}, owner) : view(at, {static_cast<py::ssize_t>(count)}, {C * s}, owner);
}

py::list names(const std::vector<std::string>& v) {
  py::list l;
  for (const std::string& s : v) l.append(s);
  return l;
}

}  // namespace

PYBIND11_MODULE(mbkin, mod) {
  mod.doc() =
      "mbkin: kinematic analysis of multibody systems (Haug's absolute coordinates).\n\n"
      "    m = mbkin.load('models/backhoe.json')\n"
      "    run = m.simulate(t1=10.0, dt=1e-3)       # numpy arrays, named views\n"
      "    tip = run.output('bucket tip')             # (N, 3)\n"
      "    poses = m.sweep({'bucket cylinder': np.linspace(1.1, 1.5, 10_000)})\n\n"
      "See docs/python.md.";
  mod.attr("__version__") = mbkin::kVersionString;
#ifdef MBKIN_PYTHON_OPENCL
  mod.attr("has_opencl") = true;  // Model.sweep(device="opencl") is built in
#else
  mod.attr("has_opencl") = false;
#endif

  gError = PyErr_NewExceptionWithDoc("mbkin.Error", "The base of every error mbkin raises (mbkin::Error).",
                                     PyExc_RuntimeError, nullptr);
  {
    py::tuple bases = py::make_tuple(py::handle(gError), py::handle(PyExc_ValueError));
    gModelError = PyErr_NewExceptionWithDoc(
        "mbkin.ModelError", "A model cannot be built from the data it was given (mbkin::ModelError); a ValueError.",
        bases.ptr(), nullptr);
  }
  gModelFileError = PyErr_NewExceptionWithDoc(
      "mbkin.ModelFileError",
      "A model file cannot be loaded (mbkin::ModelFileError): its message names the file, the line and column or "
      "the JSON pointer, and the fix; attributes file, pointer, cause, line, column.",
      gModelError, nullptr);
  gDomainError = PyErr_NewExceptionWithDoc(
      "mbkin.DomainError", "A constraint cannot be evaluated where it was asked to be (mbkin::DomainError).", gError,
      nullptr);
  mod.attr("Error") = py::handle(gError);
  mod.attr("ModelError") = py::handle(gModelError);
  mod.attr("ModelFileError") = py::handle(gModelFileError);
  mod.attr("DomainError") = py::handle(gDomainError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const mbkin::ModelFileError& e) {
      raiseModelFileError(e);
    } catch (const mbkin::ModelError& e) {
      PyErr_SetString(gModelError, e.what());
    } catch (const mbkin::DomainError& e) {
      PyErr_SetString(gDomainError, e.what());
    } catch (const mbkin::Error& e) {
      PyErr_SetString(gError, e.what());
    }
  });

  py::enum_<mbkin::Status> status(mod, "Status", py::arithmetic(),
                                  "Outcome of a solve (mbkin::Status); a sweep's status array holds these numbers.");
  status
      .value("Success", mbkin::Status::Success)
      .value("NoConvergence", mbkin::Status::NoConvergence)
      .value("SingularJacobian", mbkin::Status::SingularJacobian)
      .value("InvalidInput", mbkin::Status::InvalidInput)
      .value("LockUp", mbkin::Status::LockUp)
      .value("IllConditioned", mbkin::Status::IllConditioned);
  // str(): the library's name ("no convergence"), as the command's tables write it; set, not def'd,
  // because def() would add an overload behind the enum's own __str__
  status.attr("__str__") = py::cpp_function([](mbkin::Status s) { return std::string(mbkin::toString(s)); },
                                            py::name("__str__"), py::is_method(status));

  py::class_<CheckReport>(mod, "CheckReport", "What `mbkin check` reports, as values; str() is its text.")
      .def_readonly("name", &CheckReport::name)
      .def_readonly("bodies", &CheckReport::bodies)
      .def_readonly("coordinates", &CheckReport::coordinates)
      .def_readonly("equations", &CheckReport::equations)
      .def_readonly("joint_equations", &CheckReport::jointEquations)
      .def_readonly("driver_equations", &CheckReport::driverEquations)
      .def_readonly("degrees_of_freedom", &CheckReport::degreesOfFreedom)
      .def_readonly("determined", &CheckReport::determined)
      .def_readonly("assembled", &CheckReport::assembled)
      .def_readonly("iterations", &CheckReport::iterations)
      .def_readonly("residual", &CheckReport::residual)
      .def_readonly("rank", &CheckReport::rank)
      .def_readonly("smallest_pivot", &CheckReport::smallestPivot)
      .def_readonly("dependent", &CheckReport::dependent)
      .def_readonly("problems", &CheckReport::problems)
      .def_readonly("text", &CheckReport::text)
      .def_readonly("ok", &CheckReport::ok)
      .def_property_readonly("q", [](py::object self) {
        const CheckReport& c = self.cast<const CheckReport&>();
        return view(c.q.data(), {static_cast<py::ssize_t>(c.q.size())}, {sizeof(double)}, self);
      })
      .def("__bool__", [](const CheckReport& c) { return c.ok; })
      .def("__str__", [](const CheckReport& c) { return c.text; });

  py::class_<Pose>(mod, "Pose", "One solve at one time: q, qd, qdd (n,), status, message, named views.")
      .def_property_readonly("t", [](const Pose& p) { return p.f.t[0]; })
      .def_property_readonly("q", [](py::object self) {
        const Pose& p = self.cast<const Pose&>();
        return view(p.f.q.data(), {static_cast<py::ssize_t>(p.f.q.rows())}, {sizeof(double)}, self);
      })
      .def_property_readonly("qd", [](py::object self) {
        const Pose& p = self.cast<const Pose&>();
        return view(p.f.qd.data(), {static_cast<py::ssize_t>(p.f.q.rows())}, {sizeof(double)}, self);
      })
      .def_property_readonly("qdd", [](py::object self) {
        const Pose& p = self.cast<const Pose&>();
        return view(p.f.qdd.data(), {static_cast<py::ssize_t>(p.f.q.rows())}, {sizeof(double)}, self);
      })
      .def_property_readonly("status", [](const Pose& p) { return p.report.status; })
      .def_property_readonly("message", [](const Pose& p) { return p.report.message; })
      .def_property_readonly("iterations", [](const Pose& p) { return p.report.iterations; })
      .def_property_readonly("residual", [](const Pose& p) { return p.report.residual; })
      .def_property_readonly("ok", [](const Pose& p) { return static_cast<bool>(p.report); })
      .def("__bool__", [](const Pose& p) { return static_cast<bool>(p.report); })
      .def(
          "body",
          [](py::object self, const std::string& name, const std::string& what) {
            const Pose& p = self.cast<const Pose&>();
            return bodyView(which(p.f, what), 1, bodyIndex(*p.f.model, name), true, self);
          },
          py::arg("name"), py::arg("what") = "q",
          "Body NAME's 6 coordinates (what='q': x, y, z, three angles; 'qd', 'qdd': their rates).")
      .def(
          "output",
          [](py::object self, const std::string& name, int derivative) {
            const Pose& p = self.cast<const Pose&>();
            return outputView(p.f.outputs, 1, outputColumn(*p.f.model, name), derivative, true, self);
          },
          py::arg("name"), py::arg("derivative") = 0,
          "Output NAME: a point's (3,) position (derivative 1: velocity, 2: acceleration), else its value.");

  py::class_<Run>(mod, "Run",
                  "A simulation: the steps solved (all, or those before the failing one), as (N, ...) arrays.")
      .def_property_readonly("times",
                             [](py::object self) {
                               const Run& r = self.cast<const Run&>();
                               return view(r.f.t.data(), {static_cast<py::ssize_t>(r.f.count)}, {sizeof(double)}, self);
                             })
      .def_property_readonly("q", [](py::object self) { const Run& r = self.cast<const Run&>(); return framesOf(r.f.q, r.f.count, self); })
      .def_property_readonly("qd", [](py::object self) { const Run& r = self.cast<const Run&>(); return framesOf(r.f.qd, r.f.count, self); })
      .def_property_readonly("qdd", [](py::object self) { const Run& r = self.cast<const Run&>(); return framesOf(r.f.qdd, r.f.count, self); })
      .def_property_readonly("outputs", [](py::object self) { const Run& r = self.cast<const Run&>(); return framesOf(r.f.outputs, r.f.count, self); },
                             "Every output's columns per step (see output_columns), as `mbkin simulate`'s outputs.csv.")
      .def_property_readonly("output_columns", [](const Run& r) { return names(r.f.model->model.outputs.columnNames()); })
      .def_property_readonly("iterations",
                             [](py::object self) {
                               const Run& r = self.cast<const Run&>();
                               return view(r.f.iterations.data(), {static_cast<py::ssize_t>(r.f.count)}, {sizeof(int)}, self);
                             })
      .def_property_readonly("residual",
                             [](py::object self) {
                               const Run& r = self.cast<const Run&>();
                               return view(r.f.residual.data(), {static_cast<py::ssize_t>(r.f.count)}, {sizeof(double)}, self);
                             })
      .def_property_readonly("status", [](const Run& r) { return r.report.status; })
      .def_property_readonly("message", [](const Run& r) { return r.report.message; },
                             "Empty when every step was solved; else why the failing step failed (the C++ words).")
      .def_property_readonly("failed_at", [](const Run& r) { return r.report ? std::numeric_limits<double>::quiet_NaN() : r.report.t; })
      .def_property_readonly("policy", [](const Run& r) { return r.policy; })
      .def_property_readonly("ok", [](const Run& r) { return static_cast<bool>(r.report); })
      .def("__bool__", [](const Run& r) { return static_cast<bool>(r.report); })
      .def("__len__", [](const Run& r) { return r.f.count; })
      .def(
          "body",
          [](py::object self, const std::string& name, const std::string& what) {
            const Run& r = self.cast<const Run&>();
            return bodyView(which(r.f, what), r.f.count, bodyIndex(*r.f.model, name), false, self);
          },
          py::arg("name"), py::arg("what") = "q", "Body NAME's coordinates per step, (N, 6) (what: 'q', 'qd', 'qdd').")
      .def(
          "output",
          [](py::object self, const std::string& name, int derivative) {
            const Run& r = self.cast<const Run&>();
            return outputView(r.f.outputs, r.f.count, outputColumn(*r.f.model, name), derivative, false, self);
          },
          py::arg("name"), py::arg("derivative") = 0,
          "Output NAME per step: a point (N, 3) (derivative 1: velocity, 2: acceleration), else (N,).");

  py::class_<Sweep>(mod, "Sweep", "A batch of poses, one row each with its status (see docs/python.md).")
      .def_property_readonly("names", [](const Sweep& s) { return names(s.names); }, "What was swept, the columns of values.")
      .def_property_readonly("device", [](const Sweep& s) { return s.device; }, "'cpu', or the OpenCL device's name (device='opencl').")
      .def_property_readonly("values", [](py::object self) { const Sweep& s = self.cast<const Sweep&>(); return framesOf(s.values, s.values.cols(), self); },
                             "The swept values of each pose, (N, len(names)), in the order the poses were solved.")
      .def_property_readonly("times", [](py::object self) {
        const Sweep& s = self.cast<const Sweep&>();
        return view(s.d.r.times.data(), {static_cast<py::ssize_t>(s.d.r.times.size())}, {sizeof(double)}, self);
      })
      .def_property_readonly("q", [](py::object self) { const Sweep& s = self.cast<const Sweep&>(); return framesOf(s.d.r.q, s.d.r.q.cols(), self); })
      .def_property_readonly("qd", [](py::object self) { const Sweep& s = self.cast<const Sweep&>(); return framesOf(s.d.r.qd, s.d.r.qd.cols(), self); })
      .def_property_readonly("qdd", [](py::object self) { const Sweep& s = self.cast<const Sweep&>(); return framesOf(s.d.r.qdd, s.d.r.qdd.cols(), self); })
      .def_property_readonly("outputs", [](py::object self) { const Sweep& s = self.cast<const Sweep&>(); return framesOf(s.d.outputs, s.d.outputs.cols(), self); },
                             "Every output's columns per pose (NaN for a failed pose), see output_columns.")
      .def_property_readonly("output_columns", [](const Sweep& s) { return names(s.swept->outputs.columnNames()); })
      .def_property_readonly("status", [](py::object self) {
        const Sweep& s = self.cast<const Sweep&>();
        return view(s.d.codes.data(), {static_cast<py::ssize_t>(s.d.codes.size())}, {1}, self);
      }, "Each pose's status as its number (uint8): compare with int(mbkin.Status.Success).")
      .def_property_readonly("ok", [](const Sweep& s) {
        py::array_t<bool> a(static_cast<py::ssize_t>(s.d.codes.size()));
        bool* p = a.mutable_data();
        for (std::size_t k = 0; k < s.d.codes.size(); ++k) p[k] = s.d.codes[k] == 0;
        return a;
      }, "Per pose: solved (a new array).")
      .def_property_readonly("iterations", [](py::object self) {
        const Sweep& s = self.cast<const Sweep&>();
        return view(s.d.r.iterations.data(), {static_cast<py::ssize_t>(s.d.r.iterations.size())}, {sizeof(int)}, self);
      })
      .def_property_readonly("residual", [](py::object self) {
        const Sweep& s = self.cast<const Sweep&>();
        return view(s.d.r.residual.data(), {static_cast<py::ssize_t>(s.d.r.residual.size())}, {sizeof(double)}, self);
      })
      .def("__len__", [](const Sweep& s) { return s.d.codes.size(); })
      .def_property_readonly("solved", [](const Sweep& s) { return s.d.r.succeeded(); })
      .def_property_readonly("failed", [](const Sweep& s) { return s.d.r.failed(); })
      .def("message", [](const Sweep& s, Eigen::Index k) {
        if (k < 0 || k >= static_cast<Eigen::Index>(s.d.codes.size())) throw py::index_error("no pose " + std::to_string(k));
        return s.d.r.messages[static_cast<std::size_t>(k)];
      }, py::arg("k"), "Why pose K failed ('' when it was solved).")
      .def("counts", [](const Sweep& s) {
        py::dict d;
        for (mbkin::Status st : s.d.r.status) {
          py::str key(mbkin::toString(st));
          d[key] = (d.contains(key) ? d[key].cast<long>() : 0L) + 1;
        }
        return d;
      }, "The number of poses of each status, by its name ('success', 'no convergence', ...).")
      .def(
          "body",
          [](py::object self, const std::string& name, const std::string& what) {
            const Sweep& s = self.cast<const Sweep&>();
            const Eigen::MatrixXd& m = whichOf(s.d.r, what);
            return bodyView(m, m.cols(), bodyIndex(*s.model, name), false, self);
          },
          py::arg("name"), py::arg("what") = "q", "Body NAME's coordinates per pose, (N, 6).")
      .def(
          "output",
          [](py::object self, const std::string& name, int derivative) {
            const Sweep& s = self.cast<const Sweep&>();
            return outputView(s.d.outputs, s.d.outputs.cols(), outputColumn(*s.model, name), derivative, false, self);
          },
          py::arg("name"), py::arg("derivative") = 0, "Output NAME per pose: (N, 3) for a point, else (N,).");

  py::class_<PyModel, std::shared_ptr<PyModel>>(mod, "Model", "A mechanism loaded from a model file (docs/models.md).")
      .def_property_readonly("name", [](const PyModel& m) { return m.model.name; })
      .def_property_readonly("path", [](const PyModel& m) { return m.path; })
      .def_property_readonly("t0", [](const PyModel& m) { return m.model.t0; })
      .def_property_readonly("coordinates", [](const PyModel& m) { return m.model.system.coordinates(); })
      .def_property_readonly("equations", [](const PyModel& m) { return m.model.system.equations(); })
      .def_property_readonly("bodies", [](const PyModel& m) {
        py::list l;
        for (int b = 0; b < m.model.system.bodyCount(); ++b) l.append(m.model.system.bodyName(b));
        return l;
      })
      .def_property_readonly("constraints", [](const PyModel& m) {
        py::list l;
        for (int k = 0; k < m.model.system.constraintCount(); ++k) l.append(m.model.system.name(k));
        return l;
      }, "The joints' and drivers' names, in the file's order.")
      .def_property_readonly("drivers", [](const PyModel& m) {
        py::list l;
        for (int k = 0; k < m.model.system.constraintCount(); ++k)
          if (m.model.system.isDriver(k)) l.append(m.model.system.name(k));
        return l;
      })
      .def_property_readonly("outputs", [](const PyModel& m) {
        py::list l;
        for (const mbkin::OutputQuantity& o : m.model.outputs.quantities()) l.append(o.name);
        return l;
      })
      .def_property_readonly("coordinate_names", [](const PyModel& m) {
        py::list l;
        for (int c = 0; c < m.model.system.coordinates(); ++c) l.append(m.model.system.describeCoordinate(c));
        return l;
      })
      .def_property_readonly("guess", [](const PyModel& m) {
        // a copy: the caller may change it and pass it to solve()
        py::array_t<double> a(static_cast<py::ssize_t>(m.model.guess.size()));
        std::copy(m.model.guess.data(), m.model.guess.data() + m.model.guess.size(), a.mutable_data());
        return a;
      })
      .def("check", [](const PyModel& m) { return check(m); },
           "Counts, degrees of freedom, the assembly at t0 and the dependent equations, as `mbkin check`.")
      .def("solve", &solve, py::arg("t") = py::none(), py::arg("guess") = py::none(), py::arg("policy") = "sparse",
           "Position, velocity and acceleration at time T (default t0) from GUESS (default the file's).")
      .def("simulate", &simulate, py::arg("t1"), py::arg("dt"), py::arg("t0") = py::none(),
           py::arg("policy") = "sparse", py::arg("max_bytes") = 4.0 * mbkin::kGiB,
           "Kinematic simulation over t0, t0 + dt, ..., t1, as `mbkin simulate` (policy: sparse, eigen, classical).")
      .def("sweep", &sweep, py::arg("values"), py::arg("grid") = false, py::arg("t") = py::none(),
           py::arg("threads") = 0, py::arg("max_bytes") = 4.0 * mbkin::kGiB, py::arg("policy") = "sparse",
           py::arg("device") = "cpu",
           "The batch solver over poses: VALUES maps driver names, 't' or JSON pointers to numbers of the file\n"
           "(geometry variants: '/joints/1/si/0') to 1-D arrays, one pose per entry\n"
           "(grid=True: every combination, walked serpentine), as `mbkin sweep` (policy: sparse, eigen, classical;\n"
           "device: cpu, or opencl: the OpenCL device batch, where the module is built with OpenCL).");

  py::class_<PyBuilder>(mod, "ModelBuilder",
                        "A model built with Python calls, in the words of the model-file format (docs/models.md):\n\n"
                        "    b = mbkin.ModelBuilder('slider-crank')\n"
                        "    b.body('crank', euler='Cardan123', angles=[0, 0, 0.3])\n"
                        "    b.joint('Revolute', 'crank pin', i='ground', j='crank', si=[0, 0, 0], sj=[0, 0, 0],\n"
                        "            hi=[0, 0, 1], hj=[0, 0, 1])\n"
                        "    b.driver('RotationDriver', 'crank drive', i='ground', j='crank', hi=[0, 0, 1], hj=[0, 0, 1],\n"
                        "             law={'type': 'linear', 'f0': 0.3, 'rate': 1.0})   # or law=f: f(t) -> (v, dv, ddv)\n"
                        "    m = b.build()")
      .def(py::init([](const std::string& name, double t0) {
             PyBuilder b;
             b.root = {{"name", name}, {"units", "SI"}, {"t0", t0}, {"bodies", nlohmann::json::array()}};
             return b;
           }),
           py::arg("name") = "model", py::arg("t0") = 0.0)
      .def(
          "body",
          [](PyBuilder& b, const std::string& name, const py::kwargs& kw) {
            nlohmann::json j = b.fields(kw);
            j["name"] = name;
            b.add("bodies", std::move(j));
          },
          py::arg("name"), "A moving body: euler=, position=, angles= (the guess), as a model file's body.")
      .def(
          "joint",
          [](PyBuilder& b, const std::string& type, py::object name, const py::kwargs& kw) {
            nlohmann::json j = b.fields(kw);
            j["type"] = type;
            if (!name.is_none()) j["name"] = name.cast<std::string>();
            b.add("joints", std::move(j));
          },
          py::arg("type"), py::arg("name") = py::none(),
          "A joint of any type of the model-file format (Revolute, Spherical, ..., Gear), its fields as keywords.")
      .def(
          "driver",
          [](PyBuilder& b, const std::string& type, py::object name, const py::kwargs& kw) {
            nlohmann::json j = b.fields(kw);
            j["type"] = type;
            if (!name.is_none()) j["name"] = name.cast<std::string>();
            b.add("drivers", std::move(j));
          },
          py::arg("type"), py::arg("name") = py::none(),
          "A driver (DistanceDriver, RotationDriver, CoordinateDriver); law= a model file's law (a dict) or a\n"
          "Python callable f(t) -> (value, rate, second rate), called at every step (the slow path).")
      .def(
          "output",
          [](PyBuilder& b, const std::string& name, const std::string& type, const py::kwargs& kw) {
            nlohmann::json j = b.fields(kw);
            j["name"] = name;
            j["type"] = type;
            b.add("outputs", std::move(j));
          },
          py::arg("name"), py::arg("type"), "A named output: type 'point', 'distance', 'angle' or 'slide'.")
      .def("to_json", [](const PyBuilder& b) { return b.root.dump(2); },
           "The model as model-file text (Python time functions appear as input slots).")
      .def(
          "build",
          [](const PyBuilder& b, bool requireDetermined) {
            auto m = std::make_shared<PyModel>();
            m->path = "<ModelBuilder '" + b.root.value("name", std::string("model")) + "'>";
            m->root = b.root;
            m->model = mbkin::readModel(m->root, m->path, std::filesystem::current_path(), requireDetermined);
            m->laws = b.laws;
            return m;
          },
          py::arg("require_determined") = true,
          "The model, read by the model-file loader: ModelFileError (a ValueError) names the call at fault\n"
          "by its JSON pointer (/joints/2/hi) and the fix.");

  mod.def(
      "load",
      [](const std::string& path, bool requireDetermined) {
        return std::make_shared<PyModel>(loadFrom(mbkin::readModelText(path), path, requireDetermined));
      },
      py::arg("path"), py::arg("require_determined") = true,
      "Loads a model file (docs/models.md). Raises ModelFileError (a ValueError) with the file, line or JSON\n"
      "pointer and the fix. require_determined=False: a redundant or under-driven model loads too (for check()).");
  mod.def("samples", &samples, py::arg("count"), py::arg("distributions"), py::arg("seed") = 0,
          py::arg("max_bytes") = 4.0 * mbkin::kGiB,
          "Monte-Carlo values for a sweep: DISTRIBUTIONS maps names (drivers, 't', JSON pointers) to\n"
          "('uniform', low, high) or ('normal', mean, sd); returns a dict of COUNT values each, for\n"
          "Model.sweep(values). Philox4x32-10 from SEED (docs/batch.md): value k of entry j depends on\n"
          "(seed, k, j) alone, the very bits the C++ batch (mbkin::fillInputs) and the OpenCL device make.");
  mod.def(
      "parse",
      [](const std::string& text, const std::string& source, bool requireDetermined) {
        return std::make_shared<PyModel>(loadFrom(text, source, requireDetermined));
      },
      py::arg("text"), py::arg("source") = "<string>", py::arg("require_determined") = true,
      "A model from model-file text; SOURCE names it in messages (its folder holds the tables it names).");
}
