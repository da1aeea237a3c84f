// mbkin sweep: the batch solver over a grid or a table of driver values, times or geometry numbers
// of a model file, one CSV row per pose with its status and the model's named outputs.
//
// A swept driver's law is replaced by an input slot (mbkin::input), so one run-time system serves
// every pose and each pose's value crosses into the solver as data; a swept geometry number (a JSON
// pointer into the file, "/joints/3/si/0") makes a geometry variant per pose, the file with that
// number changed, loaded as the file is. The poses are solved in chunks, so that memory stays
// bounded whatever the count and progress can be shown between them.

#include "sweep.hpp"

#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/batch/batch_solver.hpp>
#include <mbkin/batch/samples.hpp>
#include <mbkin/io/output_set.hpp>
#include <mbkin/linalg/classical_policy.hpp>
#include <mbkin/linalg/eigen_policy.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/model/sweep.hpp>

#include "common.hpp"

namespace mbkin_cli {

namespace {

using Json = nlohmann::json;

const char* const kSweepUsage =
    "usage: mbkin sweep MODEL.json (--grid NAME=MIN:MAX:COUNT ... | --samples FILE.csv |\n"
    "                  --random NAME=uniform:LO:HI|normal:MEAN:SD ... --count N [--seed S]) --out FILE.csv\n"
    "                  [--t T] [--coordinates] [--threads N] [--policy NAME] [--device cpu|opencl]\n"
    "\n"
    "Solves MODEL.json at many independent poses with the batch solver (position, velocity and\n"
    "acceleration of each), one CSV row per pose with its status.\n"
    "\n"
    "What varies from pose to pose, NAME:\n"
    "  a driver's name   its value (m or rad) replaces the driver's law; its rates are zero\n"
    "  t                 the time (s) at which the other drivers are evaluated\n"
    "  /a/json/pointer   a number of the file (\"/joints/3/si/0\": the x of joint 3's point si),\n"
    "                    a geometry variant per pose\n"
    "\n"
    "options:\n"
    "  --grid NAME=MIN:MAX:COUNT\n"
    "                    COUNT evenly spaced values from MIN to MAX (COUNT >= 1); several --grid\n"
    "                    give every combination, walked so that neighbours are close\n"
    "  --samples FILE    a CSV table with a header row of NAMEs, one pose per row\n"
    "  --random NAME=uniform:LO:HI, --random NAME=normal:MEAN:SD\n"
    "                    Monte-Carlo values: --count N poses, value k of each NAME drawn by the\n"
    "                    counter-based generator Philox4x32-10 from --seed S (default 0), the same\n"
    "                    values on any machine (as mbkin::fillInputs and Python's mbkin.samples)\n"
    "  --out FILE        the result table (written under a temporary name beside it, then\n"
    "                    renamed over it: a reader finds the old table or the whole new one)\n"
    "  --t SECONDS       the time of every pose unless t varies (default: the file's t0)\n"
    "  --coordinates     add every coordinate of each pose to its row\n"
    "  --threads N       worker threads (default: one per core)\n"
    "  --policy NAME     linear algebra of the CPU batch and the walks: sparse (default), eigen,\n"
    "                    classical (as mbkin simulate)\n"
    "  --device NAME     cpu (default), or opencl: the OpenCL device batch (a GPU if there is one,\n"
    "                    else any OpenCL device), when this mbkin was built with OpenCL\n"
    "  --max-output BYTES\n"
    "                    the most the table may take (default 1G; K, M, G, T: binary units; 0: no\n"
    "                    limit), estimated before the sweep at about 20 bytes a column\n"
    "  --max-memory BYTES\n"
    "                    the most memory the sweep may keep (default 2G): the poses are solved in\n"
    "                    chunks of 65,536 (2,048 geometry variants), a samples table is held whole.\n"
    "                    A sweep beyond either is refused (exit status 2)\n"
    "\n"
    "Every pose starts from the pose assembled at the nominal driver values (the file's laws at T)\n"
    "from the file's guess. The table's columns: pose, the NAMEs, status, iterations, residual,\n"
    "message (empty on success), the named outputs' columns (as mbkin simulate's outputs.csv),\n"
    "and with --coordinates the coordinates. At most 10,000,000 poses; a samples table of at most\n"
    "256 MiB, lines of at most 1 MiB.\n"
    "\n"
    "exit codes: 0 every pose solved, 1 some pose failed (the table holds them all with their\n"
    "status) or the table could not be written, 2 bad input (file, arguments)\n";

constexpr double kMaxPoses = 1e7;

using Column = mbkin::SweepColumn;

struct Axis {
  double lo = 0.0, hi = 0.0;
  long count = 1;
  double at(long k) const { return count == 1 ? lo : lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(count - 1); }
};

// Bad input, with the message for stderr.
struct BadInput {
  std::string message;
};

// "NAME=MIN:MAX:COUNT"
std::pair<std::string, Axis> parseGrid(const std::string& text) {
  const std::size_t eq = text.rfind('=');
  if (eq == std::string::npos || eq == 0) throw BadInput{"--grid '" + text + "': expected NAME=MIN:MAX:COUNT"};
  const std::string name = text.substr(0, eq), range = text.substr(eq + 1);
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(range);
  while (std::getline(in, part, ':')) parts.push_back(part);
  Axis a;
  double count = 0.0;
  if (parts.size() != 3 || !parseNumber(parts[0], a.lo) || !parseNumber(parts[1], a.hi) || !parseNumber(parts[2], count))
    throw BadInput{"--grid '" + text + "': expected NAME=MIN:MAX:COUNT with three finite numbers"};
  if (!(count >= 1.0) || count != std::floor(count) || count > kMaxPoses)
    throw BadInput{"--grid '" + text + "': COUNT must be a whole number from 1 to 10,000,000"};
  a.count = static_cast<long>(count);
  if (a.count > 1 && !(a.hi != a.lo)) throw BadInput{"--grid '" + text + "': MIN and MAX are equal: give COUNT 1"};
  return {name, a};
}

// --random NAME=uniform:LO:HI or NAME=normal:MEAN:SD: a name and its distribution.
std::pair<std::string, mbkin::SampleDistribution> parseRandom(const std::string& text) {
  const std::size_t eq = text.rfind('=');
  const std::string expected = "--random '" + text + "': expected NAME=uniform:LO:HI or NAME=normal:MEAN:SD";
  if (eq == std::string::npos || eq == 0) throw BadInput{expected};
  const std::string name = text.substr(0, eq), spec = text.substr(eq + 1);
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(spec);
  while (std::getline(in, part, ':')) parts.push_back(part);
  double a = 0.0, b = 0.0;
  if (parts.size() != 3 || !parseNumber(parts[1], a) || !parseNumber(parts[2], b))
    throw BadInput{expected + " with two finite numbers"};
  if (parts[0] == "uniform") {
    if (!(a <= b)) throw BadInput{"--random '" + text + "': a uniform distribution needs LO <= HI"};
    return {name, mbkin::SampleDistribution::uniform(a, b)};
  }
  if (parts[0] == "normal") {
    if (!(b >= 0.0)) throw BadInput{"--random '" + text + "': a normal distribution needs SD >= 0"};
    return {name, mbkin::SampleDistribution::normal(a, b)};
  }
  throw BadInput{"--random '" + text + "': unknown distribution '" + parts[0] + "': uniform or normal"};
}

// The rows of a samples table: a header of names, then numbers (limits against runaway files).
void readSamples(const std::string& file, std::vector<std::string>& header, std::vector<std::vector<double>>& rows) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw BadInput{"cannot read the samples table " + file + ": " + std::strerror(errno)};
  constexpr std::size_t kMaxLine = 1 << 20;
  constexpr std::size_t kMaxFile = std::size_t{256} << 20;  // 10,000,000 rows of some 25 bytes
  // a regular file says its size: one beyond the limit is refused before it is read (a pipe is
  // counted as it is read, below)
  std::error_code sizeError;
  const std::uintmax_t size = std::filesystem::file_size(file, sizeError);
  if (!sizeError && size > kMaxFile)
    throw BadInput{file + ": the samples table has " + mbkin::formatBytes(static_cast<double>(size)) +
                   ", more than the limit of 256 MiB"};
  std::string line;
  std::size_t lineNo = 0, bytes = 0;
  const auto cells = [](const std::string& l) {
    std::vector<std::string> c;
    std::string cell;
    std::istringstream s(l);
    while (std::getline(s, cell, ',')) {
      const std::size_t a = cell.find_first_not_of(" \t\r");
      const std::size_t b = cell.find_last_not_of(" \t\r");
      c.push_back(a == std::string::npos ? std::string() : cell.substr(a, b - a + 1));
    }
    if (!l.empty() && l.back() == ',') c.emplace_back();
    return c;
  };
  while (true) {
    line.clear();
    char ch;
    bool any = false;
    while (in.get(ch) && ++bytes && ch != '\n') {
      any = true;
      if (bytes > kMaxFile)
        throw BadInput{file + ":" + std::to_string(lineNo + 1) + ": the samples table is larger than the limit of 256 MiB"};
      if (line.size() >= kMaxLine)
        throw BadInput{file + ":" + std::to_string(lineNo + 1) + ": a line longer than 1 MiB: not a samples table"};
      line += ch;
    }
    if (!any && !in) break;
    ++lineNo;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> c = cells(line);
    if (header.empty()) {
      header = c;
      for (std::string& h : header)
        if (h.size() >= 2 && h.front() == '"' && h.back() == '"') h = h.substr(1, h.size() - 2);
      continue;
    }
    if (c.size() != header.size())
      throw BadInput{file + ":" + std::to_string(lineNo) + ": " + std::to_string(c.size()) + " cells, the header has " +
                     std::to_string(header.size())};
    std::vector<double> v(c.size());
    for (std::size_t k = 0; k < c.size(); ++k)
      if (!parseNumber(c[k], v[k]))
        throw BadInput{file + ":" + std::to_string(lineNo) + ": '" + c[k] + "' in column '" + header[k] + "' is not a finite number"};
    rows.push_back(std::move(v));
    if (static_cast<double>(rows.size()) > kMaxPoses) throw BadInput{file + ": more than 10,000,000 rows"};
  }
  if (header.empty()) throw BadInput{file + ": the samples table is empty (it needs a header row of names)"};
  if (rows.empty()) throw BadInput{file + ": the samples table has a header but no rows"};
}

// The values of pose \p k of a grid, walked serpentine (mbkin::serpentineDigits).
void gridPose(const std::vector<Axis>& axes, long k, double* values) {
  std::vector<long> counts(axes.size()), index;
  for (std::size_t a = 0; a < axes.size(); ++a) counts[a] = axes[a].count;
  mbkin::serpentineDigits(counts, k, index);
  for (std::size_t a = 0; a < axes.size(); ++a) values[a] = axes[a].at(index[a]);
}

struct Plan {
  Json root;                  // the file as written
  mbkin::SweepLayout layout;  // the file, its JSON with swept drivers' laws as input slots, the columns, t
  std::vector<Axis> axes;                 // a grid, or
  std::vector<std::vector<double>> rows;  // samples
  long poses = 0;
  void values(long k, double* v) const {
    if (rows.empty())
      gridPose(axes, k, v);
    else
      std::copy(rows[static_cast<std::size_t>(k)].begin(), rows[static_cast<std::size_t>(k)].end(), v);
  }
};

// The limits of a sweep's table and memory (docs/robustness.md, "Resource guards").
struct Limits {
  double maxOutput = kDefaultMaxOutput;
  double maxMemory = kDefaultMaxMemory;
};

template <class Policy>
int run(Plan& p, const std::string& outFile, bool coordinates, int threads, const std::string& device,
        const Limits& limits) {
  const auto start = std::chrono::steady_clock::now();
  mbkin::Model nominal, swept;
  try {
    nominal = mbkin::readSweepModel(p.layout.file, p.root);
    swept = mbkin::readSweepModel(p.layout.file, p.layout.patched);
  } catch (const mbkin::Error& e) {
    std::cerr << "mbkin sweep: " << e.what() << '\n';
    return kBadInput;
  }
  // the pose every other starts from: the nominal assembly at t
  Eigen::VectorXd q0 = nominal.guess;
  {
    const mbkin::SolveReport r = mbkin::sweepStart<Policy>(nominal, p.layout.t, q0);
    if (!r) {
      std::cerr << "mbkin sweep: " << p.layout.file << ": no assembly at the nominal driver values at t = "
                << p.layout.t << " s, where every pose starts: " << r.message << '\n';
      return kAnalysisFailed;
    }
  }
  const int n = swept.system.coordinates();
  const mbkin::Outputs& outputs = swept.outputs;
  const std::size_t nc = p.layout.columns.size();

  std::vector<std::string> header{"pose"};
  for (const Column& c : p.layout.columns) header.push_back(c.name);
  for (const char* h : {"status", "iterations", "residual", "message"}) header.push_back(h);
  for (const std::string& c : outputs.columnNames()) header.push_back(c);
  if (coordinates)
    for (int c = 0; c < n; ++c) header.push_back(swept.system.describeCoordinate(c));
  // What the sweep writes and keeps, estimated before it starts. The table: a row per pose of the
  // header's columns at about kCsvNumberBytes each (the status a word, the message empty on success).
  // Memory: the poses are solved in chunks of `chunk`, each pose's positions, velocities and
  // accelerations (3 x n doubles) with its time, inputs, iterations, residual and message kept for
  // its chunk; a samples table is held whole (each row a vector of its numbers).
  const long chunk = p.layout.geometry ? 2048 : 65536;
  {
    const double poses = static_cast<double>(p.poses), perChunk = static_cast<double>(std::min(chunk, p.poses));
    const double output = (poses + 1.0) * static_cast<double>(header.size()) * kCsvNumberBytes;
    const double memory = perChunk * (8.0 * (3.0 * n + 3.0 + p.layout.slots) + sizeof(std::string) + sizeof(int)) +
                          static_cast<double>(p.rows.size()) * (sizeof(std::vector<double>) + 16.0 + 8.0 * nc);
    const bool tooLarge = limits.maxOutput > 0.0 && output > limits.maxOutput;
    const bool tooMuch = limits.maxMemory > 0.0 && memory > limits.maxMemory;
    if (tooLarge || tooMuch) {
      std::cerr << "mbkin sweep: " << p.poses << " poses of " << n << " coordinates would write about "
                << mbkin::formatBytes(output) << " to " << outFile << " (" << header.size()
                << " columns a row; " << limitText(limits.maxOutput) << ", --max-output) and keep about "
                << mbkin::formatBytes(memory) << " in memory (solved in chunks of " << std::min(chunk, p.poses)
                << (p.rows.empty() ? " poses" : " poses, the samples table whole") << "; "
                << limitText(limits.maxMemory) << ", --max-memory): take fewer poses"
                << (coordinates ? " or leave out --coordinates" : "") << ", or raise the limit ("
                << (tooLarge ? "--max-output " + wholeGiB(output) : "") << (tooLarge && tooMuch ? ", " : "")
                << (tooMuch ? "--max-memory " + wholeGiB(memory) : "") << "; 0: no limit)\n";
      return kBadInput;
    }
  }
  // the table is written under a temporary name beside --out and renamed over it when whole
  std::unique_ptr<mbkin::io::AtomicFile> file;
  try {
    file = std::make_unique<mbkin::io::AtomicFile>(outFile);
  } catch (const mbkin::io::OutputError& e) {
    std::cerr << "mbkin sweep: " << e.what() << '\n';
    return kAnalysisFailed;
  }
  CsvWriter out(file->temporary(), header);
  if (!out.good()) {
    std::cerr << "mbkin sweep: " << out.error() << '\n';
    return kAnalysisFailed;
  }

  mbkin::BatchOptions options;
  options.threads = threads;
  mbkin::SweepChunks<Policy> chunks(p.layout, swept, q0, options);
  std::unique_ptr<DeviceSweep> gpu;
  if (device == "opencl") {
    std::string error;
    options.guess = p.rows.empty() ? mbkin::BatchGuess::Chain : mbkin::BatchGuess::Given;
    gpu = makeDeviceSweep(swept.system, options, error);
    if (!gpu) {
      std::cerr << "mbkin sweep: --device opencl: " << error << '\n';
      return kBadInput;
    }
    std::cerr << "  device: " << gpu->name() << '\n';
  }
  typename mbkin::SweepChunks<Policy>::Device onDevice;
  if (gpu)
    onDevice = [&gpu](const mbkin::BatchInputs& in, const std::vector<mbkin::RuntimeSystem>* variants) {
      return gpu->solve(in, variants);
    };
  const auto values = [&p](long k, double* v) { p.values(k, v); };

  long failed = 0, solved = 0;
  std::map<std::string, long> byStatus;
  Progress progress(static_cast<int>(std::min<long>(p.poses, 2147483647L)), "sweeping", "pose");
  std::vector<double> v(nc), row(static_cast<std::size_t>(outputs.columns()));
  std::ofstream& s = out.stream();
  for (long first = 0; first < p.poses; first += chunk) {
    const long N = std::min(chunk, p.poses - first);
    mbkin::BatchResult r;
    try {
      chunks.solve(first, N, values, r, onDevice);
    } catch (const mbkin::Error& e) {
      std::cerr << "mbkin sweep: " << e.what() << '\n';
      return kAnalysisFailed;
    }
    for (long k = 0; k < N; ++k) {
      p.values(first + k, v.data());
      const std::string& message = r.messages[static_cast<std::size_t>(k)];
      const mbkin::Status status = r.status[static_cast<std::size_t>(k)];
      const bool ok = status == mbkin::Status::Success;
      (ok ? solved : failed) += 1;
      ++byStatus[mbkin::toString(status)];
      s << first + k;
      for (double x : v) s << ',' << x;
      s << ',' << mbkin::toString(status) << ',' << r.iterations[static_cast<std::size_t>(k)] << ','
        << r.residual[k] << ',' << csvCell(message);
      if (!outputs.empty()) {
        if (ok) {
          chunks.outputs(k).evaluate(chunks.system(k), r.q.col(k), r.qd.col(k), r.qdd.col(k), row.data());
          for (double x : row) s << ',' << x;
        } else {
          for (std::size_t c = 0; c < row.size(); ++c) s << ',';
        }
      }
      if (coordinates)
        for (int c = 0; c < n; ++c) s << ',' << r.q(c, k);
      out.endRow();
    }
    progress.step(static_cast<int>(first + N - 1), p.layout.t);
    if (!out.good()) break;
  }
  progress.done();
  if (!out.close()) {
    std::cerr << "mbkin sweep: " << out.error() << "; " << outFile << " was left as it was\n";
    return kAnalysisFailed;
  }
  try {
    file->commit();
  } catch (const mbkin::io::OutputError& e) {
    std::cerr << "mbkin sweep: " << e.what() << "; " << outFile << " was left as it was\n";
    return kAnalysisFailed;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "swept " << nominal.name << ": " << p.poses << " poses, " << solved << " solved, " << failed
            << " failed";
  if (failed > 0) {
    std::cout << " (";
    bool first = true;
    for (const auto& [name, count] : byStatus)
      if (name != "success") {
        std::cout << (first ? "" : ", ") << count << " " << name;
        first = false;
      }
    std::cout << ")";
  }
  std::cout << ", in " << seconds << " s; written to " << outFile << '\n';  if (chunks.repairs.walkedToFailed > 0)
    std::cout << "  " << chunks.repairs.walkedToFailed << " pose(s) did not converge from the nominal pose and were solved walking "
              << "from the pose before each\n";
  if (chunks.repairs.otherMode > 0)
    std::cout << "  " << chunks.repairs.otherMode << " pose(s) had converged onto another assembly mode (far from their neighbours) "
              << "and were solved again, walking from the pose before each\n";
  if (chunks.repairs.repaired > 0)
    std::cout << "  " << chunks.repairs.repaired << " pose(s) had converged onto a rotation driver's other root (angle + pi) and "
              << "were solved again, walking from the pose before each\n";
  if (chunks.repairs.spurious > 0)
    std::cout << "  " << chunks.repairs.spurious << " pose(s) converged onto a rotation driver's other root (angle + pi) and are "
              << "reported as failed: see their message\n";
  return failed > 0 ? kAnalysisFailed : kOk;
}

}  // namespace

#ifndef MBKIN_CLI_OPENCL
std::unique_ptr<DeviceSweep> makeDeviceSweep(const mbkin::RuntimeSystem&, const mbkin::BatchOptions&, std::string& error) {
  error = "this mbkin was built without OpenCL (the OpenCL headers and ICD loader were not found when it was configured)";
  return nullptr;
}
#endif

int sweep(const std::vector<std::string>& args) {
  if (args.size() >= 2 && isHelp(args[1])) {
    std::cout << kSweepUsage;
    return kOk;
  }
  std::string file, outFile, samples, device = "cpu", policy = "sparse";
  std::vector<std::string> grids, randoms;
  double randomCount = -1.0, seed = 0.0;
  double t = 0.0;
  bool haveT = false, coordinates = false;
  int threads = 0;
  Limits limits;
  for (std::size_t k = 1; k < args.size(); ++k) {
    const std::string& a = args[k];
    const auto value = [&](const char* name) -> const std::string* {
      if (k + 1 >= args.size()) {
        std::cerr << "mbkin sweep: " << name << " needs a value\n";
        return nullptr;
      }
      return &args[++k];
    };
    const std::string* v = nullptr;
    if (a == "--grid") {
      if (!(v = value("--grid"))) return kBadInput;
      grids.push_back(*v);
    } else if (a == "--samples") {
      if (!(v = value("--samples"))) return kBadInput;
      samples = *v;
    } else if (a == "--random") {
      if (!(v = value("--random"))) return kBadInput;
      randoms.push_back(*v);
    } else if (a == "--count") {
      if (!(v = value("--count"))) return kBadInput;
      if (!parseNumber(*v, randomCount) || randomCount < 1.0 || randomCount > kMaxPoses ||
          randomCount != std::floor(randomCount)) {
        std::cerr << "mbkin sweep: --count '" << *v << "' is not a whole number from 1 to 10,000,000\n";
        return kBadInput;
      }
    } else if (a == "--seed") {
      if (!(v = value("--seed"))) return kBadInput;
      if (!parseNumber(*v, seed) || seed < 0.0 || seed > 9007199254740992.0 || seed != std::floor(seed)) {
        std::cerr << "mbkin sweep: --seed '" << *v << "' is not a whole number from 0 to 2^53\n";
        return kBadInput;
      }
    } else if (a == "--out") {
      if (!(v = value("--out"))) return kBadInput;
      outFile = *v;
    } else if (a == "--t") {
      if (!(v = value("--t"))) return kBadInput;
      if (!parseNumber(*v, t)) {
        std::cerr << "mbkin sweep: --t '" << *v << "' is not a finite number of seconds\n";
        return kBadInput;
      }
      haveT = true;
    } else if (a == "--threads") {
      if (!(v = value("--threads"))) return kBadInput;
      double x = 0.0;
      if (!parseNumber(*v, x) || x < 1.0 || x > 4096.0 || x != std::floor(x)) {
        std::cerr << "mbkin sweep: --threads '" << *v << "' is not a whole number from 1 to 4096\n";
        return kBadInput;
      }
      threads = static_cast<int>(x);
    } else if (a == "--device") {
      if (!(v = value("--device"))) return kBadInput;
      device = *v;
      if (device != "cpu" && device != "opencl") {
        std::cerr << "mbkin sweep: unknown device '" << device << "': cpu or opencl\n";
        return kBadInput;
      }
    } else if (a == "--policy") {
      if (!(v = value("--policy"))) return kBadInput;
      policy = *v;
      if (policy != "sparse" && policy != "eigen" && policy != "classical") {
        std::cerr << "mbkin sweep: unknown policy '" << policy << "': sparse, eigen or classical\n";
        return kBadInput;
      }
    } else if (a == "--max-output" || a == "--max-memory") {
      if (!(v = value(a.c_str()))) return kBadInput;
      if (!mbkin::parseByteCount(*v, a == "--max-output" ? limits.maxOutput : limits.maxMemory)) {
        std::cerr << "mbkin sweep: " << a << " needs a byte count such as 4G, 512M or 0 (no limit), not '" << *v << "'\n";
        return kBadInput;
      }
    } else if (a == "--coordinates") {
      coordinates = true;
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "mbkin sweep: unknown option '" << a << "'\n" << kSweepUsage;
      return kBadInput;
    } else if (file.empty()) {
      file = a;
    } else {
      std::cerr << "mbkin sweep: one model file only ('" << file << "', then '" << a << "')\n";
      return kBadInput;
    }
  }
  if (file.empty() || outFile.empty() || (grids.empty() && samples.empty() && randoms.empty())) {
    std::cerr << "mbkin sweep: needs a model file, --grid, --samples or --random, and --out\n" << kSweepUsage;
    return kBadInput;
  }
  if (int(!grids.empty()) + int(!samples.empty()) + int(!randoms.empty()) > 1) {
    std::cerr << "mbkin sweep: give one of --grid, --samples and --random, not several\n";
    return kBadInput;
  }
  if (!randoms.empty() && randomCount < 0.0) {
    std::cerr << "mbkin sweep: --random needs --count N, the number of poses\n";
    return kBadInput;
  }
  if (randoms.empty() && randomCount >= 0.0) {
    std::cerr << "mbkin sweep: --count is the number of --random poses; give --random too\n";
    return kBadInput;
  }
  Plan p;
  p.layout.file = file;
  try {
    p.root = mbkin::parseModelJson(mbkin::readModelText(file), file);
    // the file's own input laws hold their fallback values, as in mbkin check and simulate: the
    // sweep's input slots are its own
    p.layout.patched = mbkin::withInputFallbacks(p.root);
    // the file must load as it is (its own errors first, with their pointers)
    (void)mbkin::readSweepModel(file, p.root);
  } catch (const mbkin::Error& e) {
    std::cerr << "mbkin sweep: " << e.what() << '\n';
    return kBadInput;
  }
  try {
    std::vector<std::string> names;
    if (!samples.empty()) {
      readSamples(samples, names, p.rows);
    } else if (!randoms.empty()) {
      mbkin::InputSamples spec;
      spec.seed = static_cast<std::uint64_t>(seed);
      spec.count = static_cast<Eigen::Index>(randomCount);
      for (const std::string& r : randoms) {
        auto [name, d] = parseRandom(r);
        names.push_back(name);
        spec.slots.push_back(d);
      }
      // a table of the samples, as --samples reads one (held whole: --max-memory counts it)
      p.rows.assign(static_cast<std::size_t>(spec.count), std::vector<double>(names.size()));
      for (Eigen::Index k = 0; k < spec.count; ++k)
        for (int j = 0; j < spec.slotCount(); ++j)
          p.rows[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] = mbkin::sampleValue(spec, k, j);
    } else {
      double count = 1.0;
      for (const std::string& g : grids) {
        auto [name, axis] = parseGrid(g);
        names.push_back(name);
        p.axes.push_back(axis);
        count *= static_cast<double>(axis.count);
      }
      if (count > kMaxPoses)
        throw BadInput{"the grid has " + std::to_string(static_cast<long long>(count)) +
                       " poses, more than 10,000,000: take fewer values per axis"};
    }
    for (const std::string& name : names) {
      p.layout.columns.push_back(mbkin::resolveSweepColumn(name, p.root, p.layout.patched, p.layout.slots, p.layout.columns));
      p.layout.geometry = p.layout.geometry || p.layout.columns.back().kind == Column::Kind::Geometry;
    }
    long poses = 1;
    for (const Axis& a : p.axes) poses *= a.count;
    p.poses = p.rows.empty() ? poses : static_cast<long>(p.rows.size());
  } catch (const BadInput& b) {
    std::cerr << "mbkin sweep: " << b.message << '\n';
    return kBadInput;
  } catch (const mbkin::SweepArgumentError& b) {
    std::cerr << "mbkin sweep: " << b.what() << '\n';
    return kBadInput;
  }
  p.layout.grid = p.rows.empty();
  p.layout.t = haveT ? t : p.root.value("t0", 0.0);
  if (policy == "eigen") return run<mbkin::EigenPolicy>(p, outFile, coordinates, threads, device, limits);
  if (policy == "classical") return run<mbkin::ClassicalPolicy>(p, outFile, coordinates, threads, device, limits);
  return run<mbkin::SparseLUPolicy>(p, outFile, coordinates, threads, device, limits);
}

}  // namespace mbkin_cli
