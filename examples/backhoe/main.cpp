/// \file
/// \brief The backhoe excavator example: a 10 s digging cycle of the 11-body, 66-coordinate model,
///        solved for positions, velocities and accelerations at every step, with CSV output, a
///        working-envelope sweep and gnuplot pictures. Run with --help for the options.

#include <unistd.h>  // isatty

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <mbkin/linalg/eigen_policy.hpp>
#include "animation.hpp"
#include "backhoe_model.hpp"
#include <mbkin/batch.hpp>
#include <mbkin/core/resources.hpp>
#include <mbkin/io/output_set.hpp>

namespace fs = std::filesystem;
using namespace mbkin;
using namespace mbkin::backhoe;

namespace {

// ------------------------------------------------------------------------------------------------
// Policies compiled in: the name given to --policy selects one at run time.
// ------------------------------------------------------------------------------------------------

using Policies = std::tuple<SparseLUPolicy, EigenPolicy, ClassicalPolicy>;

template <std::size_t... Is>
std::string policyNames(std::index_sequence<Is...>) {
  std::string s;
  ((s += (Is ? ", " : "") + std::string(std::tuple_element_t<Is, Policies>::kName)), ...);
  return s;
}
std::string policyNames() { return policyNames(std::make_index_sequence<std::tuple_size_v<Policies>>{}); }

// ------------------------------------------------------------------------------------------------
// Command line.
// ------------------------------------------------------------------------------------------------

struct Options {
  fs::path out = "backhoe-out";
  std::string policy = "sparse";  // the fastest here: docs/benchmarks.md
  NewtonStep step = NewtonStep::LUSolve;
  double dt = 1e-3;
  double duration = kCycleDuration;
  std::vector<Waypoint> waypoints = diggingWaypoints();
  std::string waypointSource = "the built-in digging cycle";
  bool studies = true;  // the working envelope and the pin-tolerance study after the cycle
  bool animation = true;  // animation.html (mbkin/io/animation.hpp), when three.js is installed
  double maxMemory = 2.0 * kGiB;  // the run's limits (0: none), checked before it starts
  double maxOutput = 1.0 * kGiB;
  std::vector<std::string> arguments;  // the command line, for the output set's manifest
};

/// Bad command-line input: reported with the usage hint, exit code 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void printHelp(std::ostream& os) {
  os << "Usage: backhoe [options]\n"
        "\n"
        "Kinematic analysis of a backhoe excavator (boom, arm, bucket, three hydraulic cylinders of\n"
        "barrel and rod, H-link and side link: 11 moving bodies, 66 coordinates) driven through a\n"
        "10 s digging cycle by its three cylinder lengths. Every time step is solved for positions,\n"
        "velocities and accelerations; then a sweep of the cylinder strokes maps the working envelope.\n"
        "\n"
        "Options:\n"
        "  --out DIR         write the results to DIR (default backhoe-out; created if missing, replaced\n"
        "                    whole by each run)\n"
        "  --policy NAME     linear algebra: " << policyNames() << " (default sparse)\n"
        "  --step lu|inverse Newton step: LU solve at every iteration (default), or the kept\n"
        "                    inverse Jacobian of the paper (modified Newton)\n"
        "  --dt SECONDS      time step, 0 < dt <= 0.1 (default 0.001)\n"
        "  --duration SECONDS\n"
        "                    simulated part of the cycle, from t = 0 (default: all of it; the\n"
        "                    built-in digging cycle lasts " << kCycleDuration << " s)\n"
        "  --waypoints FILE  drive the cylinders through the waypoints in FILE instead of the built-in\n"
        "                    digging cycle: one line per waypoint, 't, boom, arm, bucket' (s, m, m, m),\n"
        "                    the first at t = 0, times increasing; '#' starts a comment. Cubic splines\n"
        "                    with zero end slopes join them, as for the built-in cycle.\n"
        "  --no-studies      the digging cycle only: no working envelope, no pin-tolerance study\n"
        "  --no-animation    no animation.html (written by default when three.js is found:\n"
        "                    $MBKIN_THREE_JS_DIR, else " << builtThreeJsDirectory() << ", Debian's libjs-three)\n"
        "  --max-memory BYTES\n"
        "                    the most memory the run may keep (it keeps every step; default 2G)\n"
        "  --max-output BYTES\n"
        "                    the most it may write to DIR (default 1G). BYTES: a number with an optional\n"
        "                    K, M, G or T (binary: 4G = 4 GiB); 0 is no limit. Both are estimated before\n"
        "                    the run (about 1.7 KiB of memory and 4 KiB of trajectory.csv and\n"
        "                    bucket_tip.csv a step) and a run beyond either is refused (exit status 2)\n"
        "  -h, --help        show this help and exit\n"
        "\n"
        "Outputs in DIR: trajectory.csv (time, 66 coordinates, velocities, accelerations),\n"
        "bucket_tip.csv (tip position/velocity/acceleration, cylinder lengths and rates, joint angles),\n"
        "envelope.csv, side_view.dat, plots.gp and, when gnuplot is on PATH, side_view.png,\n"
        "cylinders.png and envelope.png (without the envelope's with --no-studies), animation.html (the\n"
        "cycle in 3D with the bucket tip, cylinder lengths and joint angles plotted; docs/viewer.md), and\n"
        "mbkin-run.json, the manifest (arguments, times, status, every file with its size).\n"
        "The run writes into a temporary folder beside DIR and swaps it in whole at the end: DIR holds\n"
        "one run's whole set, or what it held before. When the cycle fails, the steps solved are\n"
        "written as a partial set with the failure in FAILED.txt. An existing DIR is replaced only\n"
        "when it is empty or such a set.\n"
        "Exit status: 0 success, 1 the analysis or the output failed, 2 bad arguments,\n"
        "128 + N interrupted by signal N (DIR unchanged).\n";
}

double parseNumber(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw UsageError(option + " needs a finite number, not '" + text + "'");
  return v;
}

// The limits of a waypoints file: a line of 't, boom, arm, bucket' takes some 40 bytes, so these
// leave room for any hand-written or generated file and stop a wrong one (a binary file, a device
// such as /dev/zero that never ends, a line without end) before it is held in memory.
constexpr std::size_t kMaxWaypointLine = 64 * 1024;         // bytes in one line
constexpr std::size_t kMaxWaypointFile = 16 * 1024 * 1024;  // bytes in the file
constexpr std::size_t kMaxWaypoints = 100000;

// Reads 't, boom, arm, bucket' lines (commas or blanks between the numbers, '#' comments).
std::vector<Waypoint> readWaypoints(const std::string& file) {
  std::FILE* f = std::fopen(file.c_str(), "r");
  if (!f) throw UsageError("--waypoints: cannot open '" + file + "'");
  std::vector<Waypoint> w;
  std::string line;
  int number = 0;
  std::size_t bytes = 0;
  for (int c = 0; c != EOF;) {
    line.clear();
    ++number;
    while ((c = std::fgetc(f)) != EOF && c != '\n') {
      if (++bytes > kMaxWaypointFile || line.size() >= kMaxWaypointLine) {
        std::fclose(f);
        const std::string where = "--waypoints: " + file + " line " + std::to_string(number);
        if (bytes > kMaxWaypointFile)
          throw UsageError(where + ": the file is larger than the limit of " + formatBytes(kMaxWaypointFile) +
                           " for a waypoints file");
        throw UsageError(where + ": the line is longer than the limit of " + formatBytes(kMaxWaypointLine) +
                         " (one waypoint a line: 't, boom, arm, bucket'); is it a waypoints file?");
      }
      line += static_cast<char>(c);
    }
    ++bytes;  // the newline
    if (line.find('#') != std::string::npos) line.erase(line.find('#'));
    for (char& ch : line)
      if (ch == ',' || ch == ';' || ch == '\t' || ch == '\r') ch = ' ';
    std::istringstream in(line);
    std::vector<std::string> fields;
    for (std::string x; in >> x;) fields.push_back(x);
    if (fields.empty()) continue;
    const std::string where = "--waypoints: " + file + " line " + std::to_string(number);
    if (fields.size() != 4) {
      std::fclose(f);
      throw UsageError(where + ": expected 4 numbers (t, boom, arm, bucket), found " + std::to_string(fields.size()) +
                       " fields");
    }
    Waypoint p;
    try {
      p.t = parseNumber(where + ": t", fields[0]);
      p.boom = parseNumber(where + ": boom", fields[1]);
      p.arm = parseNumber(where + ": arm", fields[2]);
      p.bucket = parseNumber(where + ": bucket", fields[3]);
    } catch (const UsageError&) {
      std::fclose(f);
      throw;
    }
    p.phase = "waypoint " + std::to_string(w.size());
    if ((w.empty() && p.t != 0.0) || (!w.empty() && !(p.t > w.back().t))) {
      std::fclose(f);
      throw UsageError(where + ": the first waypoint must be at t = 0 and the times must increase");
    }
    if (w.size() >= kMaxWaypoints) {
      std::fclose(f);
      throw UsageError(where + ": more waypoints than the limit of " + std::to_string(kMaxWaypoints));
    }
    w.push_back(p);
  }
  std::fclose(f);
  if (w.size() < 2) throw UsageError("--waypoints: '" + file + "' has fewer than 2 waypoints");
  return w;
}

// What a run keeps and writes, estimated before it starts. Memory: every step's State with its three
// vectors of 66 coordinates (each with its heap block's bookkeeping) and its step time. Output: the
// rows of trajectory.csv (199 numbers) and bucket_tip.csv (19) at the mean bytes a row of the
// digging cycle takes (%.17g: 3755 and 384 over the whole cycle at dt = 0.001 s, 3760 and 385 over
// its first 0.5 s), and the other files, which do not grow with the steps (kOtherBytes: some
// 350 KiB with the envelope and the pictures).
constexpr double kTrajectoryRowBytes = 3760.0;
constexpr double kTipRowBytes = 385.0;
constexpr double kOtherBytes = 512.0 * 1024.0;

struct Estimate {
  double steps = 0.0;
  double memory = 0.0;  // bytes
  double output = 0.0;  // bytes
};

Estimate estimate(const Options& o) {
  Estimate e;
  e.steps = std::floor(o.duration / o.dt + 1e-9) + 1.0;  // as TimeGrid::size() counts them
  const double perVector = 8.0 * kCoordinates + 16.0;
  e.memory = e.steps * (static_cast<double>(sizeof(State)) + 3.0 * perVector + sizeof(double));
  e.output = (e.steps + 1.0) * (kTrajectoryRowBytes + kTipRowBytes) + kOtherBytes;
  return e;
}

// Refuses a run beyond --max-memory or --max-output (bad arguments: exit status 2), stating both
// estimates and how to go past them.
void checkResources(const Options& o) {
  const Estimate e = estimate(o);
  const bool memory = o.maxMemory > 0.0 && e.memory > o.maxMemory;
  const bool output = o.maxOutput > 0.0 && e.output > o.maxOutput;
  if (!memory && !output) return;
  const auto limit = [](double x) { return x > 0.0 ? "limit " + formatBytes(x) : std::string("no limit"); };
  const auto gibs = [](double x) { return std::to_string(static_cast<long long>(std::ceil(x / kGiB))) + "G"; };
  std::ostringstream m;
  m.precision(12);
  m << "the run of " << e.steps << " steps (t = 0 .. " << o.duration << " s at dt = " << o.dt << " s) would keep about "
    << formatBytes(e.memory) << " in memory (" << limit(o.maxMemory) << ", --max-memory) and write about "
    << formatBytes(e.output) << " to " << o.out.string() << " (" << limit(o.maxOutput)
    << ", --max-output): take a larger --dt or a shorter --duration, or raise the limit"
    << (memory && output ? "s" : "") << " (" << (memory ? "--max-memory " + gibs(e.memory) : "")
    << (memory && output ? ", " : "") << (output ? "--max-output " + gibs(e.output) : "")
    << "; 0 is no limit)";
  throw UsageError(m.str());
}

Options parseArguments(int argc, char** argv, bool& help) {
  Options o;
  std::string durationText;
  help = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      help = true;
      return o;
    }
    if (a == "--no-animation") {
      o.animation = false;
      continue;
    }
    if (a == "--no-studies") {
      o.studies = false;
      continue;
    }
    std::string name = a, value;
    bool inlineValue = false;
    if (a.rfind("--", 0) == 0 && a.find('=') != std::string::npos) {
      name = a.substr(0, a.find('='));
      value = a.substr(a.find('=') + 1);
      inlineValue = true;
    }
    const bool known = name == "--out" || name == "--policy" || name == "--step" || name == "--dt" ||
                       name == "--duration" || name == "--waypoints" || name == "--max-memory" ||
                       name == "--max-output";
    if (!known) throw UsageError("unknown option '" + a + "'");
    if (!inlineValue) {
      if (i + 1 >= argc) throw UsageError(name + " needs a value");
      value = argv[++i];
    }
    if (name == "--out") {
      if (value.empty()) throw UsageError("--out needs a directory name");
      o.out = value;
    } else if (name == "--policy") {
      o.policy = value;
    } else if (name == "--step") {
      if (value == "lu")
        o.step = NewtonStep::LUSolve;
      else if (value == "inverse")
        o.step = NewtonStep::InverseJacobian;
      else
        throw UsageError("--step must be 'lu' or 'inverse', not '" + value + "'");
    } else if (name == "--dt") {
      o.dt = parseNumber(name, value);
      if (!(o.dt > 0.0 && o.dt <= 0.1)) throw UsageError("--dt must satisfy 0 < dt <= 0.1 s, not " + value);
    } else if (name == "--duration") {
      durationText = value;
      o.duration = parseNumber(name, value);
    } else if (name == "--max-memory" || name == "--max-output") {
      double& limit = name == "--max-memory" ? o.maxMemory : o.maxOutput;
      if (!parseByteCount(value, limit))
        throw UsageError(name + " needs a byte count such as 4G, 512M or 0 (no limit), not '" + value + "'");
    } else if (name == "--waypoints") {
      o.waypoints = readWaypoints(value);
      o.waypointSource = "the waypoints of " + value;
    }
  }
  const double cycleEnd = o.waypoints.back().t;
  if (durationText.empty()) {
    o.duration = cycleEnd;
  } else if (!(o.duration > 0.0 && o.duration <= cycleEnd)) {
    std::ostringstream s;
    s << "--duration must satisfy 0 < duration <= " << cycleEnd << " s (the length of the cycle), not "
      << durationText;
    throw UsageError(s.str());
  }
  if (o.dt > o.duration) throw UsageError("--dt must not exceed --duration");
  checkResources(o);
  return o;
}

// ------------------------------------------------------------------------------------------------
// The cycle run.
// ------------------------------------------------------------------------------------------------

struct RunResult {
  std::vector<State> steps;
  std::vector<double> stepSeconds;  // wall time of each step (predictor + position, velocity, acceleration)
  SolveReport report;
};

template <class Policy>
RunResult runCycle(const DiggingBackhoe& sys, const Options& opt) {
  SolverOptions so;
  so.step = opt.step;
  KinematicSolver<DiggingBackhoe, Policy> solver(sys, so);
  const TimeGrid grid{0.0, opt.duration, opt.dt};
  const int n = grid.size();
  const Waypoint& w0 = opt.waypoints.front();
  const Eigen::VectorXd guess = initialGuess(w0.boom, w0.arm, w0.bucket);  // throws UnreachableError

  RunResult r;
  r.steps.reserve(static_cast<std::size_t>(n));
  r.stepSeconds.reserve(static_cast<std::size_t>(n));
  const bool progress = n >= 2000;  // progress for long runs, every 5 %
  // redrawn in place on a terminal; a plain line each 10 % when stderr is a file or a pipe
  const bool terminal = isatty(fileno(stderr)) != 0;
  const int every = terminal ? 5 : 10;
  int nextPercent = every;
  using Clock = std::chrono::steady_clock;
  Clock::time_point last = Clock::now();
  r.report = solver.simulate(guess, grid, [&](const State& s) {
    const Clock::time_point now = Clock::now();
    r.stepSeconds.push_back(std::chrono::duration<double>(now - last).count());
    r.steps.push_back(s);
    const int k = static_cast<int>(r.steps.size());
    if (progress && 100 * static_cast<long>(k) >= static_cast<long>(nextPercent) * n) {
      std::fprintf(stderr, terminal ? "\rbackhoe: step %d of %d (%3d %%), t = %6.3f s" : "backhoe: step %d of %d (%3d %%), t = %6.3f s\n",
                   k, n, static_cast<int>((100 * static_cast<long>(k)) / n), s.t);
      std::fflush(stderr);
      while (100 * static_cast<long>(k) >= static_cast<long>(nextPercent) * n) nextPercent += every;
    }
    last = Clock::now();  // the observer's own work is not counted
    return io::OutputSet::interrupted() == 0;  // a signal stops the cycle (mbkin/io/output_set.hpp)
  });
  if (progress && terminal) std::fprintf(stderr, "\n");
  return r;
}

// ------------------------------------------------------------------------------------------------
// The working envelope: the bucket tip over a grid of cylinder strokes.
// ------------------------------------------------------------------------------------------------

struct EnvelopePoint {
  double l1, l2, l3;
  Vec3 tip;
};

struct Envelope {
  std::vector<EnvelopePoint> points;
  int tried = 0;
  int failed = 0;
  std::string firstFailure;
};

// The sweep is one batch (mbkin/batch/batch_solver.hpp): the drivers read each grid point's three
// cylinder lengths from the input slots 0, 1, 2, and the poses are solved on every core. The grid is
// walked in serpentine order, so that each point differs from the one before in one stroke by one
// grid step, and solved with BatchGuess::Chain: each pose starts from its neighbour's solution. The
// planar assembly of its lengths seeds only the first pose of each thread's share (and a pose whose
// lengths admit no assembly keeps the lowest corner's).
template <class Policy>
Envelope sweepEnvelope(const Options& opt) {
  constexpr int n1 = 12, n2 = 12, n3 = 6;
  const Stroke s1 = geometry::kBoomStroke, s2 = geometry::kArmStroke;
  const Stroke s3{geometry::kBucketWorkingMin, geometry::kBucketStroke.max};
  const auto sys = makeBackhoe(input(0), input(1), input(2));
  auto lin = [](const Stroke& s, int k, int n) { return s.min + (s.max - s.min) * k / (n - 1); };

  BatchInputs in;
  in.inputs.resize(3, n1 * n2 * n3);
  in.guesses.resize(kCoordinates, n1 * n2 * n3);
  const Eigen::VectorXd corner = initialGuess(s1.min, s2.min, s3.min);
  int p = 0;
  for (int i = 0; i < n1; ++i)
    for (int jj = 0; jj < n2; ++jj)
      for (int kk = 0; kk < n3; ++kk, ++p) {
        const int j = (i % 2 == 0) ? jj : n2 - 1 - jj;
        const int k = ((i * n2 + jj) % 2 == 0) ? kk : n3 - 1 - kk;
        in.inputs.col(p) = Eigen::Vector3d(lin(s1, i, n1), lin(s2, j, n2), lin(s3, k, n3));
        try {
          in.guesses.col(p) = initialGuess(in.inputs(0, p), in.inputs(1, p), in.inputs(2, p));
        } catch (const UnreachableError&) {
          in.guesses.col(p) = corner;
        }
      }
  BatchOptions bo;
  bo.solver.step = opt.step;
  bo.guess = BatchGuess::Chain;
  const BatchResult res = BatchSolver<std::decay_t<decltype(sys)>, Policy>(sys, bo).solve(in);

  Envelope env;
  env.tried = static_cast<int>(res.size());
  for (Eigen::Index k = 0; k < res.size(); ++k) {
    if (res.status[static_cast<std::size_t>(k)] != Status::Success) {
      ++env.failed;
      if (env.firstFailure.empty()) env.firstFailure = res.messages[static_cast<std::size_t>(k)];
      continue;
    }
    env.points.push_back({in.inputs(0, k), in.inputs(1, k), in.inputs(2, k), tipPosition(res.q.col(k))});
  }
  return env;
}

// The pin tolerance study: how far the bucket tip strays when every pin of the linkage is off its
// drawing position by up to +-0.5 mm (uniform, in both planar coordinates; the two link lengths
// likewise), at one pose in mid-stroke. Each of the 2,000 Monte-Carlo layouts is its own system (a
// geometry variant of one system type, mbkin::BatchVariants); the batch solves them on every core.
struct Tolerance {
  int tried = 0;
  int failed = 0;
  Vec3 nominal = Vec3::Zero();  // the tip with the drawing's pins
  double stdX = 0.0, stdZ = 0.0, worst = 0.0;  // spread of the tip, m
};

template <class Policy>
Tolerance toleranceStudy(const Options& opt) {
  constexpr int kLayouts = 2000;
  constexpr double kTol = 0.5e-3;
  const double l1 = 0.5 * (geometry::kBoomStroke.min + geometry::kBoomStroke.max);
  const double l2 = 0.5 * (geometry::kArmStroke.min + geometry::kArmStroke.max);
  const double l3 = 0.5 * (geometry::kBucketWorkingMin + geometry::kBucketStroke.max);
  std::mt19937 rng(2026u);
  std::uniform_real_distribution<double> u(-kTol, kTol);
  using Sys = BackhoeSystem<Input, Input, Input>;
  std::vector<Sys> variants;
  variants.reserve(kLayouts);
  for (int k = 0; k < kLayouts; ++k) {
    PinLayout p;
    for (PlanePoint* q : {&p.C, &p.D, &p.E, &p.F, &p.H, &p.G, &p.I, &p.K, &p.M, &p.L}) {
      q->x += u(rng);
      q->z += u(rng);
    }
    p.hLink += u(rng);
    p.sideLink += u(rng);
    variants.push_back(makeBackhoe(p, input(0, l1), input(1, l2), input(2, l3)));  // lengths fixed: input fallbacks
  }
  BatchInputs in;  // no times, no input slots: the variants are the poses
  in.guess = initialGuess(l1, l2, l3);
  BatchOptions bo;
  bo.solver.step = opt.step;
  const Sys nominal = makeBackhoe(input(0, l1), input(1, l2), input(2, l3));
  BatchSolver<Sys, Policy> solver(nominal, bo);
  const BatchResult res = solver.solve(in, variants);
  Tolerance t;
  t.tried = static_cast<int>(res.size());
  KinematicSolver<Sys, Policy> alone(nominal, bo.solver);  // the drawing's pins
  State s;
  s.q = in.guess;
  if (!alone.solve(s, 0.0)) return t;
  t.nominal = tipPosition(s.q);
  double sx = 0.0, sz = 0.0;
  int n = 0;
  for (Eigen::Index k = 0; k < res.size(); ++k) {
    if (res.status[static_cast<std::size_t>(k)] != Status::Success) {
      ++t.failed;
      continue;
    }
    const Vec3 d = tipPosition(res.q.col(k)) - t.nominal;
    sx += d.x() * d.x();
    sz += d.z() * d.z();
    t.worst = std::max(t.worst, d.norm());
    ++n;
  }
  if (n > 0) {
    t.stdX = std::sqrt(sx / n);
    t.stdZ = std::sqrt(sz / n);
  }
  return t;
}

// ------------------------------------------------------------------------------------------------
// Writing the results.
// ------------------------------------------------------------------------------------------------

constexpr double kRad = 180.0 / 3.14159265358979323846;

void writeTrajectory(const fs::path& path, const std::vector<State>& steps) {
  io::OutputFile f(path);
  static const char* const coord[] = {"x", "y", "z", "phi1", "phi2", "phi3"};
  std::fprintf(f.get(), "t");
  for (const char* suffix : {"", "d", "dd"})
    for (int b = 0; b < kBodies; ++b)
      for (const char* c : coord) std::fprintf(f.get(), ",%s_%s%s", kBodyNames[static_cast<std::size_t>(b)], c, suffix);
  std::fprintf(f.get(), "\n");
  for (const State& s : steps) {
    std::fprintf(f.get(), "%.17g", s.t);
    for (const Eigen::VectorXd* v : {&s.q, &s.qd, &s.qdd})
      for (int i = 0; i < v->size(); ++i) std::fprintf(f.get(), ",%.17g", (*v)[i]);
    std::fprintf(f.get(), "\n");
  }
  f.close();
}

void writeBucketTip(const fs::path& path, const std::vector<State>& steps) {
  io::OutputFile f(path);
  std::fprintf(f.get(),
               "t,tip_x,tip_y,tip_z,tip_vx,tip_vy,tip_vz,tip_ax,tip_ay,tip_az,"
               "boom_cylinder_length,arm_cylinder_length,bucket_cylinder_length,"
               "boom_cylinder_rate,arm_cylinder_rate,bucket_cylinder_rate,"
               "boom_angle_deg,arm_angle_deg,bucket_angle_deg\n");
  for (const State& s : steps) {
    const TipMotion tip = tipMotion(s);
    const auto cyl = cylinderMotions(s);
    const JointAngles ja = jointAngles(s.q);
    std::fprintf(f.get(), "%.17g", s.t);
    for (const Vec3* v : {&tip.position, &tip.velocity, &tip.acceleration})
      for (int i = 0; i < 3; ++i) std::fprintf(f.get(), ",%.17g", (*v)[i]);
    for (const CylinderMotion& c : cyl) std::fprintf(f.get(), ",%.17g", c.length);
    for (const CylinderMotion& c : cyl) std::fprintf(f.get(), ",%.17g", c.rate);
    std::fprintf(f.get(), ",%.17g,%.17g,%.17g\n", ja.boom * kRad, ja.arm * kRad, ja.bucket * kRad);
  }
  f.close();
}

void writeEnvelope(const fs::path& path, const Envelope& env) {
  io::OutputFile f(path);
  std::fprintf(f.get(), "boom_cylinder_length,arm_cylinder_length,bucket_cylinder_length,tip_x,tip_y,tip_z\n");
  for (const EnvelopePoint& p : env.points)
    std::fprintf(f.get(), "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", p.l1, p.l2, p.l3, p.tip.x(), p.tip.y(), p.tip.z());
  f.close();
}

// Points used only for drawing the bucket's outline (bucket frame): the back of the bowl.
constexpr PlanePoint kBucketBack{0.659, -0.420};

struct Snapshot {
  std::size_t step;
  std::string label;
};

// The instants drawn in the side view: the waypoints inside the simulated span, or evenly spaced
// instants for a short run.
std::vector<Snapshot> snapshots(const std::vector<State>& steps, const std::vector<Waypoint>& waypoints, double dt) {
  std::vector<Snapshot> out;
  const double tEnd = steps.back().t;
  for (std::size_t w = 0; w + 1 < waypoints.size() && out.size() < 6; ++w) {
    const Waypoint& p = waypoints[w];
    if (p.t <= tEnd + 1e-9) {
      const auto k = static_cast<std::size_t>(std::min<double>(std::lround(p.t / dt), steps.size() - 1));
      char buf[64];
      std::snprintf(buf, sizeof buf, "t = %.2f s, %s", steps[k].t, p.phase.c_str());
      out.push_back({k, buf});
    }
  }
  if (out.size() < 3) {
    out.clear();
    for (int i = 0; i < 4; ++i) {
      const std::size_t k = (steps.size() - 1) * static_cast<std::size_t>(i) / 3;
      char buf[64];
      std::snprintf(buf, sizeof buf, "t = %.3f s", steps[k].t);
      out.push_back({k, buf});
    }
  }
  return out;
}

// side_view*.dat (comma-separated, like the CSV files): one gnuplot index per instant; in each,
// one block per line drawn. Three files: the rigid bodies (outlines between their pins), the cylinder
// barrels, the cylinder rods.
void writeSideView(const fs::path& dir, const std::vector<State>& steps, const std::vector<Snapshot>& snaps) {
  io::OutputFile bodies(dir / "side_view.dat"), barrels(dir / "side_view_barrels.dat"), rods(dir / "side_view_rods.dat");
  auto polyline = [](FILE* f, std::initializer_list<Vec3> pts) {
    for (const Vec3& p : pts) std::fprintf(f, "%.6f,%.6f\n", p.x(), p.z());
    std::fprintf(f, "\n");
  };
  for (const Snapshot& sn : snaps) {
    const State& s = steps[sn.step];
    const BodyKinematics bm = s.body(boom), ar = s.body(arm), bk = s.body(bucket), hl = s.body(hLink),
                         sl = s.body(sideLink);
    using namespace geometry;
    for (FILE* f : {bodies.get(), barrels.get(), rods.get()}) std::fprintf(f, "# %s\n", sn.label.c_str());
    polyline(bodies.get(), {bm.point(Vec3::Zero()), bm.point(inBody(kE)), bm.point(inBody(kF)), bm.point(inBody(kH)),
                            bm.point(Vec3::Zero())});
    polyline(bodies.get(), {ar.point(inBody(kG)), ar.point(inBody(kI)), ar.point(inBody(kK)), ar.point(inBody(kM)),
                            ar.point(Vec3::Zero()), ar.point(inBody(kG))});
    polyline(bodies.get(), {bk.point(Vec3::Zero()), bk.point(inBody(kL)), bk.point(inBody(kBucketBack)),
                            bk.point(inBody(kTip)), bk.point(Vec3::Zero())});
    polyline(bodies.get(), {hl.point(Vec3::Zero()), hl.point(inBody({kHLinkLength, 0.0}))});
    polyline(bodies.get(), {sl.point(Vec3::Zero()), sl.point(inBody({kSideLinkLength, 0.0}))});
    // cylinders: the barrel from its pin and the rod from its eye, each 60 % of the retracted
    // length, so that they overlap as a real cylinder's tube and rod do
    const std::array<std::pair<BodyKinematics, BodyKinematics>, 3> cyl = {
        {{s.body(boomBarrel), s.body(boomRod)}, {s.body(armBarrel), s.body(armRod)},
         {s.body(bucketBarrel), s.body(bucketRod)}}};
    const std::array<double, 3> retracted = {kBoomStroke.min, kArmStroke.min, kBucketStroke.min};
    for (std::size_t c = 0; c < 3; ++c) {
      const double part = 0.6 * retracted[c];
      polyline(barrels.get(), {cyl[c].first.point(Vec3::Zero()), cyl[c].first.point(Vec3(part, 0.0, 0.0))});
      polyline(rods.get(), {cyl[c].second.point(Vec3::Zero()), cyl[c].second.point(Vec3(-part, 0.0, 0.0))});
    }
    for (FILE* f : {bodies.get(), barrels.get(), rods.get()}) std::fprintf(f, "\n");  // next index
  }
  bodies.close();
  barrels.close();
  rods.close();
}

// The pictures plots.gp draws: the envelope's only after the studies.
std::vector<const char*> pictures(bool studies) {
  std::vector<const char*> p{"side_view.png", "cylinders.png"};
  if (studies) p.push_back("envelope.png");
  return p;
}

void writeGnuplotScript(const fs::path& path, const std::vector<State>& steps, const std::vector<Snapshot>& snaps,
                        const std::vector<Waypoint>& waypoints, const Envelope* env, double duration) {
  io::OutputFile f(path);
  FILE* g = f.get();
  using namespace geometry;
  std::fprintf(g,
               "# Pictures of the backhoe example. Run in this directory: gnuplot plots.gp\n"
               "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
               "  set terminal pngcairo size 1500,900 enhanced font 'Sans,11' linewidth 1.2\n"
               "} else {\n"
               "  set terminal png size 1500,900 enhanced\n"
               "}\n"
               "set datafile separator ','\n"
               "set grid lc rgb '#e4e4e4'\n"
               "ground = %.3f\n"
               "Cx = %.3f; Cz = %.3f; Dx = %.3f; Dz = %.3f\n"
               "set style line 1 lw 2.2 lc rgb '#303030'\n"
               "set style line 2 lw 7 lc rgb '#2c6fbb'\n"
               "set style line 3 lw 2.5 lc rgb '#a0a0a0'\n"
               "set style line 4 lw 1.2 dt 2 lc rgb '#d95f02'\n"
               "set style line 5 pt 7 ps 1.6 lc rgb 'black'\n"
               "set style line 6 pt 7 ps 1.4 lc rgb '#d95f02'\n"
               "ground_and_chassis = 'set object 1 rect from -2, ground - 5 to 9, ground fc rgb \"#efe6d6\" fs solid 1.0 noborder behind; "
               "set object 2 polygon from 0,0 to Cx,Cz to Dx,Dz to 0,0 fc rgb \"#bbbbbb\" fs solid 1.0 border lc rgb \"#555555\"'\n",
               kGroundLevel, kC.x, kC.z, kD.x, kD.z);

  // (a) side view, one panel per instant
  std::fprintf(g,
               "\n# (a) side view at several instants, each with the whole bucket-tip path\n"
               "set output 'side_view.png'\n"
               "set multiplot layout %d,%d title \"{/:Bold Backhoe excavator, side view (x-z)}\\n"
               "grey: boom, arm, bucket, H-link, side link (outlines between their pins); blue: cylinder barrels; "
               "light grey: rods; dashed: bucket-tip path; dots: chassis pins C, D and the bucket tip\"\n"
               "set size ratio -1\nunset key\n"
               "set xrange [-0.6:7.6]\nset yrange [-2.4:4.2]\nset xtics 1\nset ytics 1\n"
               "eval ground_and_chassis\n",
               snaps.size() > 3 ? 2 : 1, snaps.size() > 3 ? static_cast<int>((snaps.size() + 1) / 2)
                                                            : static_cast<int>(snaps.size()));
  for (std::size_t i = 0; i < snaps.size(); ++i) {
    const Vec3 tip = tipMotion(steps[snaps[i].step]).position;
    std::fprintf(g,
                 "set title '%s'\n"
                 "plot 'bucket_tip.csv' using 2:4 every ::1 with lines ls 4, \\\n"
                 "     'side_view_barrels.dat' index %zu with lines ls 2, \\\n"
                 "     'side_view_rods.dat' index %zu with lines ls 3, \\\n"
                 "     'side_view.dat' index %zu with lines ls 1, \\\n"
                 "     '+' using (Cx):(Cz) every ::0::0 with points ls 5, \\\n"
                 "     '+' using (Dx):(Dz) every ::0::0 with points ls 5, \\\n"
                 "     '+' using (%.6f):(%.6f) every ::0::0 with points ls 6\n",
                 snaps[i].label.c_str(), i, i, i, tip.x(), tip.z());
  }
  std::fprintf(g, "unset multiplot\nunset object 1\nunset object 2\nset size noratio\nset size 1,1\nset xtics autofreq\nset ytics autofreq\n");

  // (b) cylinder lengths and tip speed
  std::fprintf(g,
               "\n# (b) cylinder lengths and bucket-tip speed over time\n"
               "set output 'cylinders.png'\n"
               "set multiplot title '{/:Bold Digging cycle: cylinder lengths and bucket-tip speed}'\n"
               "set lmargin at screen 0.07\nset rmargin at screen 0.79\n"
               "set xrange [0:%g]\nset key outside right top box opaque\n",
               duration);
  for (std::size_t w = 1; w + 1 < waypoints.size(); ++w) {
    const Waypoint& p = waypoints[w];
    if (p.t > duration) continue;
    std::fprintf(g, "set arrow %zu from %g, graph 0 to %g, graph 1 nohead dt 3 lc rgb '#888888'\n", w, p.t, p.t);
    std::fprintf(g, "set label %zu '%s' at %g, graph 1.04 center font ',10'\n", w, p.phase.c_str(), p.t);
  }
  std::fprintf(g,
               "set tmargin at screen 0.89\nset bmargin at screen 0.42\n"
               "set title ''\nset xlabel ''\nset format x ''\nset ylabel 'pin-to-pin length (m)'\n"
               "set yrange [0.98:2.12]\n"
               "plot 'bucket_tip.csv' using 1:11 every ::1 with lines lw 2.5 lc rgb '#1b9e77' title 'boom cylinder', \\\n"
               "     'bucket_tip.csv' using 1:12 every ::1 with lines lw 2.5 lc rgb '#7570b3' title 'arm cylinder', \\\n"
               "     'bucket_tip.csv' using 1:13 every ::1 with lines lw 2.5 lc rgb '#d95f02' title 'bucket cylinder', \\\n"
               "     %.3f with lines dt 2 lc rgb '#1b9e77' title 'boom stroke', %.3f with lines dt 2 lc rgb '#1b9e77' notitle, \\\n"
               "     %.3f with lines dt 2 lc rgb '#7570b3' title 'arm stroke', %.3f with lines dt 2 lc rgb '#7570b3' notitle, \\\n"
               "     %.3f with lines dt 2 lc rgb '#d95f02' title 'bucket stroke', \\\n"
               "     %.3f with lines dt 2 lc rgb '#d95f02' notitle, \\\n"
               "     %.4f with lines lw 1.5 dt 4 lc rgb 'red' title 'bucket toggle'\n"
               "unset label\n"
               "set tmargin at screen 0.38\nset bmargin at screen 0.08\n"
               "set xlabel 'time (s)'\nset format x '%%g'\nset ylabel 'bucket-tip speed (m/s)'\nset yrange [0:*]\n"
               "plot 'bucket_tip.csv' using 1:(sqrt($5**2 + $6**2 + $7**2)) every ::1 with lines lw 2.5 lc rgb '#303030' "
               "title '|v_{tip}|'\n"
               "unset multiplot\nunset arrow\nunset label\n"
               "unset lmargin\nunset rmargin\nunset tmargin\nunset bmargin\nset format x '%%g'\n",
               kBoomStroke.min, kBoomStroke.max, kArmStroke.min, kArmStroke.max, kBucketStroke.min,
               kBucketStroke.max, bucketToggleLength());

  // (c) envelope
  if (env)
    std::fprintf(g,
               "\n# (c) working envelope: the bucket tip over a grid of cylinder strokes\n"
               "set output 'envelope.png'\n"
               "set title \"{/:Bold Working envelope}: bucket tip over a 12 x 12 x 6 grid of cylinder strokes "
               "(%d solved, %d failed)\\nboom %.3f-%.3f m, arm %.3f-%.3f m, bucket %.3f-%.3f m; the excavator at t = 0\"\n"
               "set xlabel 'x (m), forward'\nset ylabel 'z (m), up'\n"
               "set size ratio -1\nset key outside right top box opaque\n"
               "set xrange [-0.6:7.6]\nset yrange [-3.2:5.6]\n"
               "eval ground_and_chassis\n"
               "plot 'envelope.csv' using 4:6 every ::1 with points pt 7 ps 0.7 lc rgb '#6baed6' title 'reachable tip positions', \\\n"
               "     'side_view_barrels.dat' index 0 with lines ls 2 notitle, \\\n"
               "     'side_view_rods.dat' index 0 with lines ls 3 notitle, \\\n"
               "     'side_view.dat' index 0 with lines ls 1 title 'excavator at t = 0', \\\n"
               "     'bucket_tip.csv' using 2:4 every ::1 with lines lw 2 lc rgb '#d95f02' title 'digging-cycle tip path', \\\n"
               "     '+' using (Cx):(Cz) every ::0::0 with points ls 5 title 'chassis pins C, D', \\\n"
               "     '+' using (Dx):(Dz) every ::0::0 with points ls 5 notitle\n"
               "unset output\n",
               static_cast<int>(env->points.size()), env->failed, kBoomStroke.min, kBoomStroke.max, kArmStroke.min,
               kArmStroke.max, kBucketWorkingMin, kBucketStroke.max);
  f.close();
}

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool gnuplotOnPath() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

// Runs gnuplot on plots.gp in \p dir (the output set's temporary folder, unseen until the swap) and
// keeps the pictures it finished, removing any it left empty, or all when it failed; \p shown is the
// folder as the user named it. Returns a message for the summary.
std::string renderPictures(const fs::path& dir, const fs::path& shown, const std::vector<const char*>& names,
                           std::vector<fs::path>& made) {
  const std::string manual = "cd " + shellQuote(shown.string()) + " && gnuplot plots.gp";
  if (!gnuplotOnPath()) return "gnuplot is not on PATH; to render the pictures: " + manual;
  const std::string cmd = "cd " + shellQuote(dir.string()) + " && gnuplot plots.gp";
  const int rc = std::system(cmd.c_str());
  std::string missing;
  for (const char* name : names) {
    std::error_code ec;
    if (rc == 0 && fs::is_regular_file(dir / name, ec) && fs::file_size(dir / name, ec) > 0) {
      made.push_back(shown / name);
    } else {
      fs::remove(dir / name, ec);
      missing += std::string(missing.empty() ? "" : ", ") + name;
    }
  }
  if (!missing.empty())
    return "gnuplot failed (status " + std::to_string(rc) + "; missing " + missing + "); try: " + manual;
  return "";
}

// ------------------------------------------------------------------------------------------------
// Summary.
// ------------------------------------------------------------------------------------------------

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

template <class Policy>
int runWith(const Options& opt) {
  const DiggingCycle cycle = cycleThrough(opt.waypoints);
  const DiggingBackhoe sys = makeBackhoe(cycle);
  using Sys = DiggingBackhoe;
  std::printf("backhoe: %d moving bodies, %d coordinates, %d joint + %d driver equations; %s;\n"
              "         policy %s, Newton step %s, dt = %g s, t = 0 .. %g s\n",
              Sys::kBodies, Sys::kCoordinates, Sys::kEquations - Sys::kDriverEquations, Sys::kDriverEquations,
              opt.waypointSource.c_str(), Policy::kName, opt.step == NewtonStep::LUSolve ? "lu" : "inverse", opt.dt,
              opt.duration);
  std::fflush(stdout);

  // The results go into an output set (mbkin/io/output_set.hpp): written in a temporary folder beside
  // --out and swapped in whole at the end; a --out that holds other files is refused before the run.
  io::OutputSetOptions setOptions;
  setOptions.producer = "backhoe";
  setOptions.arguments = opt.arguments;
  io::OutputSet set(opt.out, setOptions);

  const RunResult run = runCycle<Policy>(sys, opt);
  set.throwIfInterrupted();
  if (!run.report) {
    char line[512];
    std::snprintf(line, sizeof line, "the cycle failed after %zu solved steps (%s):\n  ", run.steps.size(),
                  toString(run.report.status));
    // the solver's diagnosis says why: a toggle bracketed in time, with the cylinder and its last
    // reachable length, or a plain convergence failure
    const std::string failure = line + run.report.message + "\n";
    std::fprintf(stderr, "backhoe: %s", failure.c_str());
    // what was solved, as a partial set: the steps' files and FAILED.txt with the message above
    bool animated = false;
    if (!run.steps.empty()) {
      writeTrajectory(set.file("trajectory.csv"), run.steps);
      writeBucketTip(set.file("bucket_tip.csv"), run.steps);
      if (opt.animation) {
        const std::string note = writeAnimation(set.file("animation.html"), sys, run.steps, run.report);
        if (!note.empty()) std::fprintf(stderr, "backhoe: no animation.html: %s\n", note.c_str());
        animated = note.empty();
      }
    }
    set.commitPartial(failure);
    std::fprintf(stderr, "backhoe: the %zu solved steps are in %s (trajectory.csv, bucket_tip.csv%s), a partial set: %s"
                 " holds the failure\n", run.steps.size(), opt.out.string().c_str(), animated ? ", animation.html" : "",
                 io::kFailureName);
    return 1;
  }
  const Envelope env = opt.studies ? sweepEnvelope<Policy>(opt) : Envelope{};
  const Tolerance tol = opt.studies ? toleranceStudy<Policy>(opt) : Tolerance{};

  // Facts of the run.
  const std::size_t n = run.steps.size();
  long totalIterations = 0;
  int maxIterations = 0;
  double maxResidual = 0.0, maxSpeed = 0.0, path = 0.0;
  Vec3 lowest = tipMotion(run.steps.front()).position, prev = lowest;
  for (std::size_t k = 0; k < n; ++k) {
    const State& s = run.steps[k];
    if (k > 0) {  // the first step is the assembly from the initial guess, not a time step
      totalIterations += s.iterations;
      maxIterations = std::max(maxIterations, s.iterations);
    }
    maxResidual = std::max(maxResidual, s.residual);
    const TipMotion tip = tipMotion(s);
    maxSpeed = std::max(maxSpeed, tip.velocity.norm());
    path += (tip.position - prev).norm();
    prev = tip.position;
    if (tip.position.z() < lowest.z()) lowest = tip.position;
  }
  std::vector<double> perStep(run.stepSeconds.begin() + (n > 1 ? 1 : 0), run.stepSeconds.end());
  double meanStep = 0.0;
  for (double v : perStep) meanStep += v;
  meanStep /= static_cast<double>(std::max<std::size_t>(1, perStep.size()));
  double envMinX = std::numeric_limits<double>::infinity(), envMaxX = -envMinX, envMinZ = envMinX, envMaxZ = -envMinX;
  for (const EnvelopePoint& p : env.points) {
    envMinX = std::min(envMinX, p.tip.x());
    envMaxX = std::max(envMaxX, p.tip.x());
    envMinZ = std::min(envMinZ, p.tip.z());
    envMaxZ = std::max(envMaxZ, p.tip.z());
  }

  // Outputs, written into the set's temporary folder; the paths shown are those they get at the swap.
  set.throwIfInterrupted();
  std::vector<fs::path> files;
  writeTrajectory(set.file("trajectory.csv"), run.steps);
  files.push_back(opt.out / "trajectory.csv");
  writeBucketTip(set.file("bucket_tip.csv"), run.steps);
  files.push_back(opt.out / "bucket_tip.csv");
  if (opt.studies) {
    writeEnvelope(set.file("envelope.csv"), env);
    files.push_back(opt.out / "envelope.csv");
  }
  const std::vector<Snapshot> snaps = snapshots(run.steps, opt.waypoints, opt.dt);
  writeSideView(set.directory(), run.steps, snaps);
  for (const char* name : {"side_view.dat", "side_view_barrels.dat", "side_view_rods.dat"})
    files.push_back(opt.out / name);
  writeGnuplotScript(set.file("plots.gp"), run.steps, snaps, opt.waypoints, opt.studies ? &env : nullptr,
                     run.steps.back().t);
  files.push_back(opt.out / "plots.gp");
  const std::string pictureNote = renderPictures(set.directory(), opt.out, pictures(opt.studies), files);
  std::string animationNote;
  if (opt.animation) {
    animationNote = writeAnimation(set.file("animation.html"), sys, run.steps, run.report);
    if (animationNote.empty()) files.push_back(opt.out / "animation.html");
  }
  set.commit();
  files.push_back(opt.out / io::kManifestName);

  const long timeSteps = static_cast<long>(n) - 1;
  std::printf("\nSummary\n");
  std::printf("  steps solved               %zu (t = 0 .. %g s; step 0 assembles the initial guess)\n", n,
              run.steps.back().t);
  std::printf("  Newton iterations per step mean %.3f, max %d (%ld in all, over %ld time steps)\n",
              timeSteps > 0 ? static_cast<double>(totalIterations) / static_cast<double>(timeSteps) : 0.0, maxIterations,
              totalIterations, timeSteps);
  std::printf("  largest constraint residual %.3g (max-norm of Phi at the solutions)\n", maxResidual);
  std::printf("  time per step              median %.1f us, mean %.1f us (steady_clock; predictor, position,\n"
              "                             velocity and acceleration analysis)\n",
              1e6 * median(perStep), 1e6 * meanStep);
  std::printf("  bucket tip                 path %.3f m, top speed %.3f m/s, lowest z = %.3f m at x = %.3f m"
              " (ground %.3f m)\n",
              path, maxSpeed, lowest.z(), lowest.x(), geometry::kGroundLevel);
  if (opt.studies) {
    std::printf("  working envelope           %d stroke combinations, %zu solved, %d failed; tip x %.2f .. %.2f m,"
                " z %.2f .. %.2f m\n",
                env.tried, env.points.size(), env.failed, envMinX, envMaxX, envMinZ, envMaxZ);
    if (env.failed > 0) std::printf("                             first failure: %s\n", env.firstFailure.c_str());
    std::printf("  pin tolerance +-0.5 mm      %d Monte-Carlo pin layouts at mid-stroke, %d failed; bucket tip\n"
                "                             off its nominal position by x %.2f mm, z %.2f mm (rms), %.2f mm at worst\n",
                tol.tried, tol.failed, 1e3 * tol.stdX, 1e3 * tol.stdZ, 1e3 * tol.worst);
  } else {
    std::printf("  studies                    none (--no-studies)\n");
  }
  std::printf("  outputs\n");
  for (const fs::path& p : files) std::printf("    %s\n", p.string().c_str());
  if (!pictureNote.empty()) std::printf("  pictures: %s\n", pictureNote.c_str());
  if (!animationNote.empty()) std::printf("  no animation.html: %s\n", animationNote.c_str());
  return 0;
}

template <std::size_t I = 0>
int dispatch(const Options& opt) {
  if constexpr (I == std::tuple_size_v<Policies>) {
    throw UsageError("unknown policy '" + opt.policy + "' (choose one of: " + policyNames() + ")");
  } else {
    using P = std::tuple_element_t<I, Policies>;
    if (opt.policy == P::kName) return runWith<P>(opt);
    return dispatch<I + 1>(opt);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  try {
    bool help = false;
    opt = parseArguments(argc, argv, help);
    if (help) {
      printHelp(std::cout);
      return 0;
    }
    opt.arguments.assign(argv, argv + argc);
    io::OutputSet::catchInterrupts();
    return dispatch(opt);
  } catch (const io::Interrupted& e) {
    std::fprintf(stderr, "backhoe: %s\n", e.what());
    return 128 + e.signal();
  } catch (const io::OutputError& e) {
    std::fprintf(stderr, "backhoe: writing the results to %s failed: %s\n", opt.out.string().c_str(), e.what());
    return 1;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "backhoe: %s\nTry 'backhoe --help' for the options.\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "backhoe: %s\n", e.what());
    return 1;
  }
}
