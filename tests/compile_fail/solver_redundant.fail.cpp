// expect: KinematicSolver needs a square \(kinematically determined\) system
// docs/robustness.md, "Redundant constraints": a system built with makeRedundantSystem has the same
// System<...> type without the count check, and KinematicSolver refuses it at compile time (its Newton
// iteration needs a square Phi_q); the least-squares functions of mbkin/analysis/redundancy.hpp take it.
#include <mbkin/mbkin.hpp>

using namespace mbkin;

constexpr Ground ground;
constexpr Body<0, Cardan123> crank;
constexpr Body<1, Cardan123> coupler;
constexpr Body<2, Cardan123> rocker;

int main() {
  const double a = 0.05, b = 0.15, c = 0.09, d = 0.12;
  const auto sys = makeRedundantSystem(AllowRedundant{}, Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                                       Revolute(crank, coupler, {a, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                                       Revolute(coupler, rocker, {b, 0, 0}, {c, 0, 0}, axisZ, axisZ),
                                       Revolute(ground, rocker, {d, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                                       RotationDriver(ground, crank, axisZ, linear(0.5, 10.0)));
  static_assert(!std::decay_t<decltype(sys)>::kDetermined);  // 21 equations, 18 coordinates
  KinematicSolver<std::decay_t<decltype(sys)>> solver(sys);
  (void)solver;
}
