// The mbkin command against the compiled backhoe example, as a user runs them: whole processes,
// start to exit, timed by the wall clock (Google Benchmark, real time). The figures of issue 16:
//
//   command/check_backhoe      mbkin check models/backhoe.json: load, count, assemble, rank
//   command/simulate_backhoe   mbkin simulate models/backhoe.json --t1 10 --dt 0.001: the digging cycle,
//                              trajectory.csv, outputs.csv (the bucket tip, three cylinder lengths, three
//                              angles, with rates) and a picture per output
//   example/backhoe_cycle      examples/backhoe --no-studies: the same cycle compiled, trajectory.csv,
//                              bucket_tip.csv (the same quantities) and its two pictures
//
// Both simulations write their files to a folder under /tmp and draw with gnuplot when it is on
// PATH (it is, in the recorded runs). Run: build/benchmarks/commands --benchmark_out=FILE.json
// (MBKIN_CLI and MBKIN_BACKHOE_EXAMPLE are the programs' paths, compiled in).

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

const std::string kModels = std::string(MBKIN_SOURCE_DIR) + "/models";

std::string quoted(const std::string& s) { return "'" + s + "'"; }

void runCommand(benchmark::State& state, const std::string& command) {
  for (auto _ : state) {
    const int rc = std::system(command.c_str());
    if (rc != 0) {
      state.SkipWithError(("exit status " + std::to_string(rc) + ": " + command).c_str());
      break;
    }
  }
}

const std::string& scratch() {
  static const std::string dir = [] {
    const std::filesystem::path d = std::filesystem::temp_directory_path() / "mbkin-bench-commands";
    std::filesystem::create_directories(d);
    return d.string();
  }();
  return dir;
}

void checkBackhoe(benchmark::State& state) {
  runCommand(state, quoted(MBKIN_CLI) + " check " + quoted(kModels + "/backhoe.json") + " > /dev/null");
}

void simulateBackhoe(benchmark::State& state) {
  runCommand(state, quoted(MBKIN_CLI) + " simulate " + quoted(kModels + "/backhoe.json") +
                        " --t1 10 --dt 0.001 --out " + quoted(scratch() + "/simulate") + " > /dev/null 2>&1");
}

void exampleCycle(benchmark::State& state) {
  runCommand(state, quoted(MBKIN_BACKHOE_EXAMPLE) + " --no-studies --out " + quoted(scratch() + "/example") +
                        " > /dev/null 2>&1");
}

}  // namespace

BENCHMARK(checkBackhoe)->Name("command/check_backhoe")->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
BENCHMARK(simulateBackhoe)->Name("command/simulate_backhoe")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
BENCHMARK(exampleCycle)->Name("example/backhoe_cycle")->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

BENCHMARK_MAIN();
