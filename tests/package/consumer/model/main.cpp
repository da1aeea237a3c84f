// mbkin package consumer of mbkin::model: loads a model file, simulates it and reads its named
// outputs. Exits 0 only if the four-bar's crank angle output follows its driver (0.5 rad + 10 rad/s t)
// and the coupler's length stays 0.15 m, to 1e-10.
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: model_consumer MODEL.json\n");
    return 2;
  }
  try {
    const mbkin::Model m = mbkin::loadModel(argv[1]);
    mbkin::KinematicSolver<mbkin::RuntimeSystem> solver(m.system);
    const mbkin::SimulationResult run = solver.simulate(m.guess, mbkin::TimeGrid{0.0, 1.0, 0.01});
    if (!run) {
      std::fprintf(stderr, "model_consumer: %s\n", run.report.message.c_str());
      return 1;
    }
    double err = 0.0;
    std::vector<double> row(static_cast<std::size_t>(m.outputs.columns())), previous(row.size());
    for (std::size_t k = 0; k < run.steps.size(); ++k) {
      const mbkin::State& s = run.steps[k];
      m.outputs.evaluate(m.system, s.q, s.qd, s.qdd, row.data(), k ? previous.data() : nullptr);
      err = std::max({err, std::abs(row[0] - (0.5 + 10.0 * s.t)), std::abs(row[15] - 0.15)});
      std::swap(row, previous);
    }
    std::printf("model_consumer: %s, %zu steps, largest error %.3g\n", m.name.c_str(), run.steps.size(), err);
    return err < 1e-10 ? 0 : 1;
  } catch (const mbkin::Error& e) {
    std::fprintf(stderr, "model_consumer: %s\n", e.what());
    return 1;
  }
}
