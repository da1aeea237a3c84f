// The core's whole-mechanism solver checks over the OpenCL CPU policy (PoCL in CI), both Newton
// steps: the mechanisms of tests/support/mechanisms.hpp simulated by KinematicSolver<Sys, OpenCLCpu>,
// against their closed forms and against EigenPolicy's answers step by step to 1e-12 relative
// (the checks are in solver_checks.hpp; tests/gpu runs the same over OpenCLGpu).
#include <catch2/catch.hpp>

#include "solver_checks.hpp"

using namespace mbkin_test;

TEMPLATE_TEST_CASE("slider-crank over a crank turn: closed form, and Eigen's answers", "[opencl][solvers]", mbkin::OpenCLCpu) {
  checkSliderCrankOver<TestType>();
}

TEMPLATE_TEST_CASE("four-bar crank-rocker with crank acceleration: Freudenstein, and Eigen's answers", "[opencl][solvers]",
                   mbkin::OpenCLCpu) {
  checkFourBarOver<TestType>();
}

TEMPLATE_TEST_CASE("the four-bar as a run-time system: Freudenstein, and Eigen's answers", "[opencl][solvers][runtime]",
                   mbkin::OpenCLCpu) {
  checkFourBarOver<TestType, /*Runtime=*/true>();
}

TEMPLATE_TEST_CASE("Hooke-joint shafts: the Cardan relation, and Eigen's answers", "[opencl][solvers]", mbkin::OpenCLCpu) {
  checkHookeOver<TestType>();
}

TEMPLATE_TEST_CASE("boom lifted by a cylinder: Eigen's answers", "[opencl][solvers]", mbkin::OpenCLCpu) {
  checkBoomOver<TestType>();
}

TEMPLATE_TEST_CASE("the OpenCL policy drops into the solver unchanged, as a template argument or an object",
                   "[opencl][solvers]", mbkin::OpenCLCpu) {
  checkDropIn<TestType>();
}
