// The core's whole-mechanism solver checks over the OpenCL GPU policy: the checks of
// tests/opencl/solver_checks.hpp (closed forms, and EigenPolicy's answers step by step to 1e-12
// relative, both Newton steps) with KinematicSolver<Sys, OpenCLGpu>. Without a GPU device every test
// exits with code 77, which CTest reports as skipped.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <iostream>

#include "../opencl/solver_checks.hpp"

using namespace mbkin_test;

namespace {

void gpuOrSkip() {
  try {
    mbkin::opencl::selectDevice(mbkin::opencl::DeviceSelector::gpu());
  } catch (const mbkin::opencl::Error& e) {
    if (e.kind() != mbkin::opencl::ErrorKind::NoDevice && e.kind() != mbkin::opencl::ErrorKind::NoPlatform) throw;
    std::cout << "SKIPPED: no OpenCL GPU device here (" << e.what() << ")" << std::endl;
    std::exit(77);
  }
}

}  // namespace

TEST_CASE("GPU: slider-crank over a crank turn: closed form, and Eigen's answers", "[gpu][solvers]") {
  gpuOrSkip();
  checkSliderCrankOver<mbkin::OpenCLGpu>();
}

TEST_CASE("GPU: four-bar crank-rocker with crank acceleration: Freudenstein, and Eigen's answers", "[gpu][solvers]") {
  gpuOrSkip();
  checkFourBarOver<mbkin::OpenCLGpu>();
}

TEST_CASE("GPU: the four-bar as a run-time system: Freudenstein, and Eigen's answers", "[gpu][solvers]") {
  gpuOrSkip();
  checkFourBarOver<mbkin::OpenCLGpu, /*Runtime=*/true>();
}

TEST_CASE("GPU: Hooke-joint shafts: the Cardan relation, and Eigen's answers", "[gpu][solvers]") {
  gpuOrSkip();
  checkHookeOver<mbkin::OpenCLGpu>();
}

TEST_CASE("GPU: boom lifted by a cylinder: Eigen's answers", "[gpu][solvers]") {
  gpuOrSkip();
  checkBoomOver<mbkin::OpenCLGpu>();
}

TEST_CASE("GPU: the OpenCL GPU policy drops into the solver unchanged", "[gpu][solvers]") {
  gpuOrSkip();
  checkDropIn<mbkin::OpenCLGpu>();
}
