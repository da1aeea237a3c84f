// The OpenCL batch path (mbkin/opencl/batch.hpp) on a GPU: 100,000 backhoe poses over input slots
// and the digging cycle over times, every pose against the CPU batch (KinematicSolver with the sparse
// LU, one per core) to 1e-10 relative in q, qd and qdd, bad poses with the CPU's status and message;
// and 100,000 Monte-Carlo pin variants (geometry as a batch input) against the CPU and poses alone.
// Without a GPU device every test exits with code 77, which CTest reports as skipped.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <iostream>

#include <mbkin/opencl/batch.hpp>
#include <mbkin/opencl/opencl.hpp>

#include "../batch/batch_support.hpp"

using namespace mbkin_batch_test;

namespace {

std::shared_ptr<mbkin::opencl::Runtime> gpuOrSkip() {
  try {
    return mbkin::opencl::Runtime::shared(mbkin::opencl::DeviceSelector::gpu());
  } catch (const mbkin::opencl::Error& e) {
    if (e.kind() != mbkin::opencl::ErrorKind::NoDevice && e.kind() != mbkin::opencl::ErrorKind::NoPlatform) throw;
    std::cout << "SKIPPED: no OpenCL GPU device here (" << e.what() << ")" << std::endl;
    std::exit(77);
  }
}

}  // namespace

TEST_CASE("GPU batch: 100,000 backhoe poses over input slots equal the CPU's", "[gpu][batch]") {
  const auto rt = gpuOrSkip();
  const auto sys = makeInputBackhoe();
  const int N = 100000;
  BatchInputs in = randomInputs(N, 31u, true);
  in.inputs(0, 1234) = 2.5;                                       // out of stroke
  in.inputs(1, 50000) = std::numeric_limits<double>::quiet_NaN();  // NaN driver value
  in.inputs(2, 99999) = 1.03;                                      // below the linkage toggle
  in.guesses.col(99999) = backhoe::initialGuess(in.inputs(0, 99999), in.inputs(1, 99999), 1.10);
  opencl::DeviceBatchSolver<InputBackhoe> dev(sys, rt);
  const BatchResult d = dev.solve(in);
  const BatchResult c = BatchSolver<InputBackhoe>(sys).solve(in);
  CHECK(d.failed() == 3);
  CHECK(d.status[1234] == Status::InvalidInput);
  CHECK(d.status[50000] == Status::InvalidInput);
  CHECK(d.status[99999] != Status::Success);
  const double worst = worstDeviceVsCpu(d, c);
  std::cout << "device: " << rt->info().name << " / driver " << rt->info().driverVersion << "\n"
            << "input-slot poses: " << N << ", failed " << d.failed() << ", solved again on the host "
            << dev.timing().hostPoses << ", worst relative difference to the CPU (q, qd, qdd) " << worst << "\n"
            << "plan: " << dev.plan().values << " LU entries, " << dev.plan().updates() << " multiply-adds\n";
  CHECK(worst < 1e-10);
}

TEST_CASE("GPU batch: the digging cycle over 10,000 times equals the CPU's", "[gpu][batch]") {
  const auto rt = gpuOrSkip();
  const auto sys = backhoe::makeDiggingBackhoe();
  const int N = 10000;
  BatchInputs in = diggingCycleInputs(N);
  opencl::DeviceBatchSolver<backhoe::DiggingBackhoe> dev(sys, rt);
  const BatchResult d = dev.solve(in);
  const BatchResult c = BatchSolver<backhoe::DiggingBackhoe>(sys).solve(in);
  CHECK(d.succeeded() == N);
  const double worst = worstDeviceVsCpu(d, c);
  std::cout << "digging-cycle poses: " << N << ", solved again on the host " << dev.timing().hostPoses
            << ", worst relative difference to the CPU " << worst << "\n";
  CHECK(worst < 1e-10);
}

TEST_CASE("GPU batch: 100,000 Monte-Carlo pin variants equal the CPU's", "[gpu][batch]") {
  const auto rt = gpuOrSkip();
  const int N = 100000;
  std::vector<backhoe::PinLayout> layouts = pinLayouts(N, 71u, 1e-3);  // every pin and both links within +-1 mm
  layouts[777].sideLink = 2.0;                                         // this one cannot assemble
  const std::vector<InputBackhoe> variants = backhoeVariants(layouts);
  const BatchInputs in = randomInputs(N, 72u, true);
  const auto nominal = makeInputBackhoe();
  opencl::DeviceBatchSolver<InputBackhoe> dev(nominal, rt);
  const BatchResult d = dev.solve(in, variants);
  const BatchResult c = BatchSolver<InputBackhoe>(nominal).solve(in, variants);
  CHECK(d.failed() == 1);
  CHECK(d.status[777] != Status::Success);
  CHECK(c.status[777] == d.status[777]);
  double worst = 0.0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    REQUIRE(d.status[kk] == c.status[kk]);
    if (d.status[kk] != Status::Success) continue;
    worst = std::max({worst, relativeError(d.q.col(k), c.q.col(k)), relativeError(d.qd.col(k), c.qd.col(k)),
                      relativeError(d.qdd.col(k), c.qdd.col(k))});
  }
  // and a sample against each variant solved alone (the independent oracle)
  double alone = 0.0;
  for (Eigen::Index k = 0; k < N; k += 997) {
    if (d.status[static_cast<std::size_t>(k)] != Status::Success) continue;
    State s;
    REQUIRE(solveAlone<SparseLUPolicy>(variants[static_cast<std::size_t>(k)], in, k, s));
    alone = std::max({alone, relativeError(d.q.col(k), s.q), relativeError(d.qd.col(k), s.qd),
                      relativeError(d.qdd.col(k), s.qdd)});
  }
  std::cout << "pin-variant poses: " << N << " (" << dev.variantNumbers() << " model numbers per pose), failed "
            << d.failed() << ", solved again on the host " << dev.timing().hostPoses
            << ", worst relative difference to the CPU " << worst << ", to 101 poses solved alone " << alone << "\n";
  CHECK(worst < 1e-10);
  CHECK(alone < 1e-10);
}
