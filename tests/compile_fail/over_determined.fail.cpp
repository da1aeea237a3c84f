// expect: not kinematically determined.*makeRedundantSystem
// A planar four-bar drawn with four revolutes in space: 4 x 5 + 1 = 21 equations for 18 coordinates,
// three of them redundant. makeSystem must refuse it, and the diagnostic must name the route for a
// consistent redundant set (makeRedundantSystem and the least-squares solves).
#include <mbkin/mbkin.hpp>

using namespace mbkin;

constexpr Ground ground;
constexpr Body<0, Cardan123> crank;
constexpr Body<1, Cardan123> coupler;
constexpr Body<2, Cardan123> rocker;

int main() {
  const double a = 0.05, b = 0.15, c = 0.09, d = 0.12;
  auto sys = makeSystem(Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                        Revolute(crank, coupler, {a, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                        Revolute(coupler, rocker, {b, 0, 0}, {c, 0, 0}, axisZ, axisZ),
                        Revolute(ground, rocker, {d, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                        RotationDriver(ground, crank, axisZ, linear(0.5, 10.0)));
  (void)sys;
}
