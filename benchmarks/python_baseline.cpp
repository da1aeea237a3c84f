// The C++ side of benchmarks/python_bench.py: the very calls the Python module makes for
// Model.simulate and Model.sweep (python/run_core.hpp, python/sweep_core.hpp), compiled with the
// module's flags, timed here without Python so that the script can quote the module's overhead as a
// ratio measured in one run.
//
//   python_baseline simulate MODEL T1 DT REPEATS
//   python_baseline sweep MODEL REPEATS NAME LO HI COUNT [NAME LO HI COUNT ...]
//
// Prints one JSON object: the wall-clock seconds of each repeat (the model loaded once, before the
// clock), and the steps or poses solved.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>

#include "run_core.hpp"
#include "sweep_core.hpp"

namespace {

double seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

void print(const char* what, const std::vector<double>& s, long count, long solved) {
  std::printf("{\"call\": \"%s\", \"seconds\": [", what);
  for (std::size_t k = 0; k < s.size(); ++k) std::printf("%s%.6f", k ? ", " : "", s[k]);
  std::printf("], \"count\": %ld, \"solved\": %ld}\n", count, solved);
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  try {
    if (a.size() == 5 && a[0] == "simulate") {
      const mbkin::Model m = mbkin::loadModel(a[1]);
      const mbkin::TimeGrid grid{m.t0, std::stod(a[2]), std::stod(a[3])};
      std::vector<double> s;
      long steps = 0;
      for (int r = 0; r < std::stoi(a[4]); ++r) {
        mbkin_python::FrameData f;
        const auto start = std::chrono::steady_clock::now();
        const mbkin::SolveReport rep =
            mbkin_python::simulateInto<mbkin::SparseLUPolicy>(m, grid, 4.0 * mbkin::kGiB, f, [] { return false; });
        s.push_back(seconds(start));
        if (!rep) {
          std::fprintf(stderr, "python_baseline: %s\n", rep.message.c_str());
          return 1;
        }
        steps = static_cast<long>(f.count);
      }
      print("simulate", s, steps, steps);
      return 0;
    }
    if (a.size() >= 7 && (a.size() - 3) % 4 == 0 && a[0] == "sweep") {
      const std::string file = a[1];
      const mbkin_python::Json root = mbkin::parseModelJson(mbkin::readModelText(file), file);
      mbkin_python::SweepPlan plan;
      plan.grid = true;
      std::vector<std::vector<double>> axes;
      for (std::size_t k = 3; k < a.size(); k += 4) {
        plan.names.push_back(a[k]);
        const double lo = std::stod(a[k + 1]), hi = std::stod(a[k + 2]);
        const long n = std::stol(a[k + 3]);
        std::vector<double> v(static_cast<std::size_t>(n));
        // the values numpy makes of lo + (hi - lo) * arange(n) / (n - 1)
        for (long j = 0; j < n; ++j) v[static_cast<std::size_t>(j)] = lo + (hi - lo) * static_cast<double>(j) / static_cast<double>(n - 1);
        axes.push_back(v);
      }
      mbkin_python::SweepModels models = mbkin_python::prepareSweep(file, root, plan.names);
      plan.t = models.nominal.t0;
      std::vector<double> s;
      long poses = 0, solved = 0;
      for (int r = 0; r < std::stoi(a[2]); ++r) {
        mbkin_python::SweepData d;
        const auto start = std::chrono::steady_clock::now();
        // the grid is built inside the clock, as the module builds it from the arrays it is given
        plan.values = mbkin_python::serpentineGrid(axes);
        mbkin_python::runSweep(models, plan, d);
        s.push_back(seconds(start));
        poses = static_cast<long>(d.codes.size());
        solved = static_cast<long>(d.r.succeeded());
      }
      print("sweep", s, poses, solved);
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "python_baseline: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr,
               "usage: python_baseline simulate MODEL T1 DT REPEATS\n"
               "       python_baseline sweep MODEL REPEATS NAME LO HI COUNT [NAME LO HI COUNT ...]\n");
  return 2;
}
