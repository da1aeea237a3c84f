// The mbkin command: model files (docs/models.md) from the shell.
//
//   mbkin check model.json    loads the model, reports its counts and degrees of freedom, assembles
//                             it at t0 from the file's guess and names dependent equations
//   mbkin simulate model.json --t1 T --dt H --out DIR
//                             kinematic simulation: trajectory.csv, the named outputs and their
//                             pictures in DIR
//   mbkin sweep model.json --grid NAME=MIN:MAX:COUNT --out FILE.csv
//                             the batch solver over a grid or table of poses (sweep.cpp)
//
// Exit codes: 0 the model is fine, 1 the analysis failed (no assembly, a singular Jacobian),
// 2 bad input (unreadable or invalid file, bad arguments); messages go to stderr.

#include <unistd.h>  // isatty

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <locale>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/io/animation.hpp>
#include <mbkin/io/output_set.hpp>
#include <mbkin/linalg/classical_policy.hpp>
#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/check.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>
#include <mbkin/version.hpp>

#include "common.hpp"
#include "sweep.hpp"

namespace {

using namespace mbkin_cli;

const char* const kUsage =
    "usage: mbkin <command> [arguments]\n"
    "\n"
    "Kinematic analysis of multibody systems described in model files (JSON, SI units;\n"
    "see docs/models.md).\n"
    "\n"
    "commands:\n"
    "  check MODEL.json   load the model, report its counts and degrees of freedom, and\n"
    "                     assemble it at t0 from the file's guess\n"
    "  simulate MODEL.json --t1 T --dt H --out DIR\n"
    "                     kinematic simulation from t0 to T: trajectory.csv, the named\n"
    "                     outputs (outputs.csv) and their pictures in DIR\n"
    "  sweep MODEL.json --grid NAME=MIN:MAX:COUNT ... --out FILE.csv\n"
    "                     the batch solver over a grid (or --samples table) of driver\n"
    "                     values, times or geometry numbers: one row per pose and status\n"
    "\n"
    "options:\n"
    "  -h, --help         this text (mbkin <command> --help: the command's)\n"
    "  --version          the version\n"
    "\n"
    "exit codes: 0 ok, 1 analysis failed (no assembly, singular Jacobian), 2 bad input\n";

const char* const kCheckUsage =
    "usage: mbkin check MODEL.json\n"
    "\n"
    "Loads MODEL.json and reports:\n"
    "  - the model's name, bodies, coordinates and equations (of joints, of drivers),\n"
    "  - its degrees of freedom (coordinates - joint equations),\n"
    "  - whether it is kinematically determined (as many equations as coordinates),\n"
    "  - the assembly at t0 from the file's \"position\"/\"angles\" guess (Newton-Raphson,\n"
    "    sparse LU): residual and iterations, or why it failed,\n"
    "  - the dependent (redundant or singular) equations when the Jacobian at the\n"
    "    assembled (or last) pose is rank deficient.\n"
    "\n"
    "exit codes: 0 the model is fine, 1 no assembly or a singular Jacobian, 2 bad input\n"
    "(unreadable or invalid file, bad arguments)\n";

const char* const kSimulateUsage =
    "usage: mbkin simulate MODEL.json --t1 T --dt H --out DIR [--t0 T0] [--policy NAME] [--no-plots]\n"
    "                      [--html] [--max-output BYTES]\n"
    "\n"
    "Kinematic simulation of MODEL.json over the time grid T0, T0 + H, ..., T (T0: the file's\n"
    "\"t0\", else 0; s): every step solved for positions, velocities and accelerations, each\n"
    "seeded from the last (the first from the file's guess).\n"
    "\n"
    "options:\n"
    "  --t0 SECONDS      start time (default: the file's t0)\n"
    "  --t1 SECONDS      end time, after t0\n"
    "  --dt SECONDS      time step, positive; at most 10,000,000 steps\n"
    "  --out DIR         the output folder (created if missing; replaced whole by each run)\n"
    "  --policy NAME     linear algebra: sparse (default), eigen, classical\n"
    "  --no-plots        no outputs.gp and no pictures\n"
    "  --html            animation.html too: the run in 3D with the outputs plotted, one file that\n"
    "                    opens from disk (three.js from $MBKIN_THREE_JS_DIR, else the build's\n"
    "                    " MBKIN_THREE_JS_DIR "; Debian package libjs-three)\n"
    "  --max-output BYTES\n"
    "                    the most the run may write (default 1G; K, M, G, T: binary units; 0: no\n"
    "                    limit): estimated before the run (about 20 bytes a number, a row of\n"
    "                    1 + 3 x coordinates numbers per step), a run beyond it is refused (status 2).\n"
    "                    The steps are streamed to the files: memory does not grow with them\n"
    "\n"
    "Output in DIR:\n"
    "  trajectory.csv    one row per step: t, then every coordinate (\"boom x\", ..., \"boom phi3\"),\n"
    "                    then their velocities (\"d/dt ...\") and accelerations (\"d2/dt2 ...\")\n"
    "  outputs.csv       when the file names outputs: t, then each output's columns (a point:\n"
    "                    NAME.x, .y, .z, .vx, .vy, .vz, .ax, .ay, .az; a distance, angle or slide:\n"
    "                    NAME, NAME.rate, NAME.acceleration), SI units (m, rad, s); angles are\n"
    "                    continuous from step to step\n"
    "  outputs.gp, NAME.png\n"
    "                    a gnuplot script and, when gnuplot is on PATH, one picture per output:\n"
    "                    its value, rate and second rate against time\n"
    "  animation.html    with --html: at most 60 frames per simulated second (docs/viewer.md)\n"
    "  mbkin-run.json    the manifest, written last: the command, its arguments, the times, the\n"
    "                    status (complete or partial) and every file with its size\n"
    "The run writes into a temporary folder beside DIR and swaps it in whole at the end, so DIR\n"
    "holds one run's whole set or what it held before (an interrupted run, a failed write);\n"
    "concurrent runs into one DIR leave the last one's set. An existing DIR is replaced only when it\n"
    "is empty or such a set. When a step fails, the steps solved before it are written as a\n"
    "partial set, FAILED.txt holding the failure. Progress goes to stderr (redrawn on a terminal,\n"
    "a line per 10 % otherwise).\n"
    "\n"
    "exit codes: 0 every step solved, 1 a step failed or the output could not be written,\n"
    "2 bad input (file, arguments)\n";

std::vector<std::string> trajectoryHeader(const mbkin::RuntimeSystem& sys) {
  std::vector<std::string> h{"t"};
  for (const char* prefix : {"", "d/dt ", "d2/dt2 "})
    for (int c = 0; c < sys.coordinates(); ++c) h.push_back(prefix + sys.describeCoordinate(c));
  return h;
}

std::vector<std::string> outputsHeader(const mbkin::Outputs& outputs) {
  std::vector<std::string> h{"t"};
  for (const std::string& c : outputs.columnNames()) h.push_back(c);
  return h;
}

// ---- plots of the named outputs (gnuplot) ----

// A file name made of an output's name: letters, digits, '-' and '_' kept, the rest '_'.
std::string fileStem(const std::string& name) {
  std::string s;
  for (unsigned char c : name) s += (std::isalnum(c) || c == '-' || c == '_') ? static_cast<char>(c) : '_';
  return s.empty() ? "output" : s;
}

// A gnuplot single-quoted string ('' for a quote inside).
std::string gnuplotText(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

// The pictures' names, one per output, unique.
std::vector<std::string> plotNames(const mbkin::Outputs& outputs) {
  std::vector<std::string> names;
  for (const mbkin::OutputQuantity& o : outputs.quantities()) {
    std::string n = fileStem(o.name);
    for (int k = 2; std::find(names.begin(), names.end(), n + ".png") != names.end(); ++k)
      n = fileStem(o.name) + "-" + std::to_string(k);
    names.push_back(n + ".png");
  }
  return names;
}

// outputs.gp: one picture per output, its value, rate and second rate against time in three panels
// (a point: x, y and z in each), at most about 2,500 rows of outputs.csv plotted (each picture is
// 1000 pixels wide).
void writePlotScript(const std::filesystem::path& path, const std::string& model, const mbkin::Outputs& outputs,
                     long rows) {
  std::ofstream g(path, std::ios::binary | std::ios::trunc);
  g.imbue(std::locale::classic());
  const long every = std::max(1L, rows / 2500);
  g << "# The named outputs of " << model << " against time, one picture each. Run in this folder:\n"
    << "#   gnuplot outputs.gp\n"
    << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
    << "  set terminal pngcairo size 1000,900 enhanced font 'Sans,10' linewidth 1.2\n"
    << "} else {\n  set terminal png size 1000,900\n}\n"
    << "set grid lc rgb '#e4e4e4'\nset key outside right top\nset xlabel 't (s)'\n";
  const std::vector<std::string> files = plotNames(outputs), units = outputs.columnUnits();
  int column = 2;  // 1 is t
  std::size_t unit = 0;
  for (std::size_t k = 0; k < outputs.quantities().size(); ++k) {
    const mbkin::OutputQuantity& o = outputs.quantities()[k];
    const bool point = o.type == mbkin::OutputQuantity::Type::Point;
    const char* what = point ? "point" : o.type == mbkin::OutputQuantity::Type::Distance ? "distance"
                                       : o.type == mbkin::OutputQuantity::Type::Angle  ? "angle" : "slide";
    // the output's columns of every few rows of outputs.csv, read once into a datablock that its
    // three panels plot (gnuplot's table takes at most 14 columns)
    const int n = point ? 3 : 1;
    std::string using_ = "1";
    for (int c = 0; c < 3 * n; ++c) using_ += ":" + std::to_string(column + c);
    g << "\nset datafile separator ','\nset table $d\nplot 'outputs.csv' every " << every << "::1 using " << using_
      << " with table\nunset table\nset datafile separator whitespace\n";
    int local = 2;  // the output's first column in $d
    g << "\nset output '" << files[k] << "'\n"
      << "set multiplot layout 3,1 title " << gnuplotText(o.name + " (" + what + ")" + (o.source.empty() ? "" : ", " + o.source)) << " noenhanced\n";
    const char* panels[3] = {point ? "position" : "value", "rate", "second rate"};
    for (int p = 0; p < 3; ++p) {
      g << "set ylabel " << gnuplotText(std::string(panels[p]) + " (" + units[unit] + ")") << "\n";
      g << "plot ";
      for (int x = 0; x < n; ++x) {
        static const char* const axes[3] = {"x", "y", "z"};
        g << (x ? ", " : "") << "$d using 1:" << local << " with lines lw 2 "
          << (point ? "title " + gnuplotText(axes[x]) : std::string("notitle"));
        ++column;
        ++local;
        ++unit;
      }
      g << "\n";
    }
    g << "unset multiplot\n";
  }
}

// Runs gnuplot on outputs.gp in \p dir (the output set's temporary folder, which no reader sees
// until the set is swapped in) and keeps the pictures it finished: a picture it left empty, or any
// when it failed, is removed. The pictures kept go to \p made. Returns what to tell the user when
// some could not be made ("" when all were); \p shown is the folder as the user named it.
std::string renderPlots(const std::filesystem::path& dir, const std::filesystem::path& shown,
                        const mbkin::Outputs& outputs, std::vector<std::filesystem::path>& made) {
  const std::string manual = "cd " + shellQuote(shown.string()) + " && gnuplot outputs.gp";
  if (!gnuplotOnPath()) return "gnuplot is not on PATH, so no pictures were drawn; to draw them: " + manual;
  const std::string cmd = "cd " + shellQuote(dir.string()) + " && gnuplot outputs.gp";
  const int rc = std::system(cmd.c_str());
  std::string missing;
  for (const std::string& name : plotNames(outputs)) {
    std::error_code ec;
    if (rc == 0 && std::filesystem::is_regular_file(dir / name, ec) && std::filesystem::file_size(dir / name, ec) > 0) {
      made.push_back(shown / name);
      continue;
    }
    std::filesystem::remove(dir / name, ec);
    missing += (missing.empty() ? "" : ", ") + name;
  }
  if (!missing.empty()) return "gnuplot failed (status " + std::to_string(rc) + "; missing " + missing + "); try: " + manual;
  return "";
}

// The simulation, written into \p set: whole (commit) when every step was solved, the steps solved
// before a failure as a partial set (FAILED.txt holds the failure), nothing when a file cannot be
// written or the run is interrupted (the previous set stays). \p shown is --out as given.
template <class Policy>
int runSimulation(const std::string& path, const mbkin::Model& model, const mbkin::TimeGrid& grid,
                  mbkin::io::OutputSet& set, const std::filesystem::path& shown, int steps, bool plots,
                  const std::string& threeJs) {
  const mbkin::RuntimeSystem& sys = model.system;
  const mbkin::Outputs& outputs = model.outputs;
  mbkin::KinematicSolver<mbkin::RuntimeSystem, Policy> solver(sys);
  CsvWriter trajectory(set.file("trajectory.csv"), trajectoryHeader(sys));
  std::unique_ptr<CsvWriter> named;
  if (!outputs.empty()) named = std::make_unique<CsvWriter>(set.file("outputs.csv"), outputsHeader(outputs));
  std::vector<CsvWriter*> files{&trajectory};
  if (named) files.push_back(named.get());
  const auto writeFailure = [&]() -> std::string {
    for (CsvWriter* f : files)
      if (!f->good()) return f->error();
    return "";
  };
  if (const std::string e = writeFailure(); !e.empty()) {
    std::cerr << "mbkin simulate: " << e << '\n';
    return kAnalysisFailed;
  }
  const std::size_t columns = static_cast<std::size_t>(outputs.columns());
  std::vector<double> row(columns), previous(columns), plotValues;
  bool first = true;
  // --html: the run's frames, decimated to the display rate (mbkin/io/animation.hpp)
  std::unique_ptr<mbkin::io::AnimationWriter> animation;
  if (!threeJs.empty()) {
    animation = std::make_unique<mbkin::io::AnimationWriter>(mbkin::io::animationScene(sys, model.name));
    animation->scene().addOutputs(outputs);
  }
  Progress progress(steps, "simulating", "step");
  int k = 0;
  std::string outputError;
  const mbkin::SolveReport rep = solver.simulate(model.guess, grid, [&](const mbkin::State& s) {
    trajectory.row(s.t, {{s.q.data(), static_cast<std::size_t>(s.q.size())},
                         {s.qd.data(), static_cast<std::size_t>(s.qd.size())},
                         {s.qdd.data(), static_cast<std::size_t>(s.qdd.size())}});
    if (named) {
      try {
        outputs.evaluate(sys, s.q, s.qd, s.qdd, row.data(), first ? nullptr : previous.data());
      } catch (const mbkin::Error& e) {
        outputError = e.what();
        return false;
      }
      named->row(s.t, {{row.data(), columns}});
      if (animation) mbkin::io::outputPlotValues(outputs, row.data(), plotValues);
      std::swap(row, previous);
      first = false;
    }
    if (animation) animation->addStep(sys, s.t, s.q, plotValues.empty() ? nullptr : plotValues.data());
    progress.step(k++, s.t);
    return trajectory.good() && (!named || named->good()) && mbkin::io::OutputSet::interrupted() == 0;
  });
  progress.done();
  std::vector<std::filesystem::path> written;
  for (CsvWriter* f : files) {
    if (!f->close()) {
      std::cerr << "mbkin simulate: " << f->error() << "; " << shown.string() << " was left as it was\n";
      return kAnalysisFailed;
    }
    written.push_back(shown / f->path().filename());
  }
  std::string failure;
  if (!outputError.empty())
    failure = path + ": an output cannot be evaluated: " + outputError;
  else if (!rep)
    failure = path + ": " + rep.message;
  std::string plotNote;
  if (named && plots && trajectory.rows() > 0 && mbkin::io::OutputSet::interrupted() == 0) {
    writePlotScript(set.file("outputs.gp"), model.name, outputs, named->rows());
    written.push_back(shown / "outputs.gp");
    plotNote = renderPlots(set.directory(), shown, outputs, written);
  }
  if (animation && trajectory.rows() > 0 && mbkin::io::OutputSet::interrupted() == 0) {
    if (!failure.empty()) animation->setFailure(rep.t, failure);
    try {
      animation->write(set.file("animation.html"), threeJs);
      written.push_back(shown / "animation.html");
    } catch (const mbkin::io::AnimationError& e) {
      std::cerr << "mbkin simulate: " << e.what() << "; " << shown.string() << " was left as it was\n";
      return kAnalysisFailed;
    }
  }
  if (!failure.empty()) {
    set.commitPartial(failure + "\nThe files hold the " + std::to_string(trajectory.rows()) +
                      " step(s) solved before it.");
    std::cerr << "mbkin simulate: " << failure << '\n'
              << "mbkin simulate: the files in " << shown.string() << " hold the " << trajectory.rows()
              << " step(s) solved before it (a partial set: " << mbkin::io::kFailureName << " says why)\n";
    return kAnalysisFailed;
  }
  set.commit();
  std::cout << "simulated " << model.name << ": " << trajectory.rows() << " steps from t = " << grid.t0 << " to "
            << grid.t1 << " s; written:\n";
  for (const std::filesystem::path& f : written) std::cout << "  " << f.string() << '\n';
  if (!plotNote.empty()) std::cout << "  (" << plotNote << ")\n";
  return kOk;
}

int simulate(const std::vector<std::string>& args) {
  std::string file, outDir, policy = "sparse";
  double t0 = 0.0, t1 = 0.0, dt = 0.0, maxOutput = kDefaultMaxOutput;
  bool haveT0 = false, haveT1 = false, haveDt = false, plots = true, html = false;
  for (std::size_t k = 1; k < args.size(); ++k) {
    const std::string& a = args[k];
    const auto value = [&](const char* name) -> const std::string* {
      if (k + 1 >= args.size()) {
        std::cerr << "mbkin simulate: " << name << " needs a value\n";
        return nullptr;
      }
      return &args[++k];
    };
    const auto seconds = [&](const char* name, double& x, bool& have) {
      const std::string* v = value(name);
      if (!v) return false;
      if (!parseNumber(*v, x)) {
        std::cerr << "mbkin simulate: " << name << " '" << *v << "' is not a finite number of seconds\n";
        return false;
      }
      have = true;
      return true;
    };
    if (a == "--t0") {
      if (!seconds("--t0", t0, haveT0)) return kBadInput;
    } else if (a == "--t1") {
      if (!seconds("--t1", t1, haveT1)) return kBadInput;
    } else if (a == "--dt") {
      if (!seconds("--dt", dt, haveDt)) return kBadInput;
    } else if (a == "--out") {
      const std::string* v = value("--out");
      if (!v) return kBadInput;
      outDir = *v;
    } else if (a == "--policy") {
      const std::string* v = value("--policy");
      if (!v) return kBadInput;
      policy = *v;
    } else if (a == "--max-output") {
      const std::string* v = value("--max-output");
      if (!v) return kBadInput;
      if (!mbkin::parseByteCount(*v, maxOutput)) {
        std::cerr << "mbkin simulate: --max-output needs a byte count such as 4G, 512M or 0 (no limit), not '" << *v
                  << "'\n";
        return kBadInput;
      }
    } else if (a == "--no-plots") {
      plots = false;
    } else if (a == "--html") {
      html = true;
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "mbkin simulate: unknown option '" << a << "'\n" << kSimulateUsage;
      return kBadInput;
    } else if (file.empty()) {
      file = a;
    } else {
      std::cerr << "mbkin simulate: one model file only ('" << file << "', then '" << a << "')\n";
      return kBadInput;
    }
  }
  if (file.empty() || !haveT1 || !haveDt || outDir.empty()) {
    std::cerr << "mbkin simulate: needs a model file, --t1, --dt and --out\n" << kSimulateUsage;
    return kBadInput;
  }
  if (policy != "sparse" && policy != "eigen" && policy != "classical") {
    std::cerr << "mbkin simulate: unknown policy '" << policy << "': sparse, eigen or classical\n";
    return kBadInput;
  }
  mbkin::Model model;
  try {
    model = mbkin::loadModel(file);
  } catch (const mbkin::Error& e) {
    std::cerr << "mbkin simulate: " << e.what() << '\n';
    return kBadInput;
  }
  // --html needs three.js: checked before the run, not after it
  std::string threeJs;
  if (html) {
    threeJs = mbkin::io::threeJsDirectory();
    try {
      mbkin::io::readThreeJs(threeJs);
    } catch (const mbkin::io::AnimationError& e) {
      std::cerr << "mbkin simulate: --html: " << e.what() << '\n';
      return kBadInput;
    }
  }
  if (!haveT0) t0 = model.t0;
  if (!(dt > 0.0) || !(t1 > t0)) {
    std::cerr << "mbkin simulate: the grid needs dt > 0 and t1 > t0 (t0 = " << t0 << " s, t1 = " << t1
              << " s, dt = " << dt << " s)\n";
    return kBadInput;
  }
  const double count = std::floor((t1 - t0) / dt * (1.0 + 1e-12)) + 1.0;
  constexpr double kMaxSteps = 1e7;
  if (!(count <= kMaxSteps)) {
    const double bytes = count * (1.0 + 3.0 * model.system.coordinates()) * 20.0;  // ~20 characters a number
    std::cerr << "mbkin simulate: " << count << " steps (t0 = " << t0 << " s to t1 = " << t1 << " s at dt = " << dt
              << " s) is more than " << kMaxSteps << ", about " << bytes / 1e9
              << " GB of trajectory.csv: take a larger --dt or a shorter span\n";
    return kBadInput;
  }
  // The output, estimated before the run: a row of trajectory.csv per step (t and three numbers per
  // coordinate) and of outputs.csv (t and the outputs' columns). The steps are streamed to the files
  // (the solver's observer overload), so memory does not grow with them.
  {
    const double n = model.system.coordinates(), outputColumns = model.outputs.columns();
    const double bytes = (count + 1.0) * (1.0 + 3.0 * n) * kCsvNumberBytes +
                         (outputColumns > 0 ? (count + 1.0) * (1.0 + outputColumns) * kCsvNumberBytes : 0.0);
    if (maxOutput > 0.0 && bytes > maxOutput) {
      std::cerr << "mbkin simulate: " << static_cast<long long>(count) << " steps (t0 = " << t0 << " s to t1 = " << t1
                << " s at dt = " << dt << " s) of " << n << " coordinates would write about " << mbkin::formatBytes(bytes)
                << " (trajectory.csv" << (outputColumns > 0 ? " and outputs.csv" : "")
                << "), more than the limit of " << mbkin::formatBytes(maxOutput)
                << ": take a larger --dt or a shorter span, or raise the limit with --max-output " << wholeGiB(bytes)
                << " (0: no limit)\n";
      return kBadInput;
    }
  }
  // the run's own temporary folder beside --out, swapped in whole at the end (mbkin/io/output_set.hpp)
  mbkin::io::OutputSet::catchInterrupts();
  std::unique_ptr<mbkin::io::OutputSet> set;
  try {
    mbkin::io::OutputSetOptions o;
    o.producer = "mbkin simulate";
    o.arguments.assign(args.begin(), args.end());
    o.arguments.insert(o.arguments.begin(), "mbkin");
    set = std::make_unique<mbkin::io::OutputSet>(outDir, o);
  } catch (const mbkin::io::OutputError& e) {
    std::cerr << "mbkin simulate: " << e.what() << '\n';
    return kAnalysisFailed;
  }
  mbkin::TimeGrid grid{t0, t1, dt};
  const int steps = static_cast<int>(count);
  try {
    if (policy == "eigen") return runSimulation<mbkin::EigenPolicy>(file, model, grid, *set, outDir, steps, plots, threeJs);
    if (policy == "classical")
      return runSimulation<mbkin::ClassicalPolicy>(file, model, grid, *set, outDir, steps, plots, threeJs);
    return runSimulation<mbkin::SparseLUPolicy>(file, model, grid, *set, outDir, steps, plots, threeJs);
  } catch (const mbkin::io::Interrupted& e) {
    std::cerr << "mbkin simulate: " << e.what() << '\n';
    return 128 + e.signal();
  } catch (const mbkin::io::OutputError& e) {
    std::cerr << "mbkin simulate: " << e.what() << "; " << outDir << " was left as it was\n";
    return kAnalysisFailed;
  } catch (const mbkin::Error& e) {
    std::cerr << "mbkin simulate: " << file << ": " << e.what() << '\n';
    return kBadInput;
  }
}

// `mbkin check`: the report of mbkin::checkModel, its lines on stdout and its problems on stderr in
// the order they were found. Exit status 2 for a model that is not kinematically determined (bad
// input), 1 for one that does not assemble or is singular there.
int check(const std::string& path) {
  mbkin::Model model;
  try {
    model = mbkin::loadModel(path, /*requireDetermined=*/false);  // the counts are reported below
  } catch (const mbkin::Error& e) {
    std::cerr << "mbkin check: " << e.what() << '\n';
    return kBadInput;
  }
  const mbkin::CheckReport c = mbkin::checkModel(model, path);
  std::size_t at = 0;
  for (std::size_t k = 0; k < c.problems.size(); ++k) {
    std::cout << c.text.substr(at, c.problemAt[k] - at) << std::flush;
    at = c.problemAt[k];
    std::cerr << "mbkin check: " << c.problems[k] << '\n';
  }
  std::cout << c.text.substr(at);
  return !c.determined ? kBadInput : c.ok ? kOk : kAnalysisFailed;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::cerr << kUsage;
    return kBadInput;
  }
  if (isHelp(args[0])) {
    std::cout << kUsage;
    return kOk;
  }
  if (args[0] == "--version") {
    std::cout << "mbkin " << mbkin::kVersionString << '\n';
    return kOk;
  }
  if (args[0] == "check") {
    if (args.size() >= 2 && isHelp(args[1])) {
      std::cout << kCheckUsage;
      return kOk;
    }
    if (args.size() != 2 || (!args[1].empty() && args[1][0] == '-')) {
      std::cerr << "mbkin check: expected one model file\n" << kCheckUsage;
      return kBadInput;
    }
    return check(args[1]);
  }
  if (args[0] == "simulate") {
    if (args.size() >= 2 && isHelp(args[1])) {
      std::cout << kSimulateUsage;
      return kOk;
    }
    return simulate(args);
  }
  if (args[0] == "sweep") return mbkin_cli::sweep(args);
  std::cerr << "mbkin: unknown command '" << args[0] << "'\n" << kUsage;
  return kBadInput;
}
