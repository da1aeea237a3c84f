// The OpenCL batch path (mbkin/opencl/batch.hpp) on the CPU device (PoCL): the generated kernel's
// poses against the CPU batch and the poses solved alone, to 1e-10 relative in q, qd and qdd; bad
// poses answered by the host with the CPU's status and message; times through spline drivers; the
// rotation driver (slider-crank); N = 0 and N = 1; pinned and pageable transfers alike; one batch
// split over two contexts and the CPU (mbkin/opencl/multi_batch.hpp).

// rotation driver (slider-crank); N = 0 and N = 1; pinned and pageable transfers alike. Input
// samples made on the device (mbkin/opencl/samples.hpp): bit for bit the CPU's, uniform and normal; a
// batch solved from them equal to the CPU batch from fillInputs().
#include <mbkin/linalg/eigen_policy.hpp>
#include "batch_support.hpp"

#ifdef MBKIN_BATCH_HAVE_OPENCL

#include <mbkin/opencl/batch.hpp>
#include <mbkin/opencl/multi_batch.hpp>
#include <mbkin/opencl/opencl.hpp>
#include <mbkin/opencl/samples.hpp>

#include <cmath>
#include <cstring>

#include "../support/mechanisms.hpp"

using namespace mbkin_batch_test;

namespace {

std::shared_ptr<mbkin::opencl::Runtime> cpuDevice() {
  return mbkin::opencl::Runtime::shared(mbkin::opencl::DeviceSelector::cpu());
}

}  // namespace

TEST_CASE("OpenCL batch (PoCL): the backhoe over input slots equals the CPU, pose by pose", "[batch][opencl]") {
  const auto sys = makeInputBackhoe();
  BatchInputs in = randomInputs(100, 21u, true);
  in.inputs(0, 17) = 2.5;                                       // out of stroke: the host answers
  in.inputs(1, 42) = std::numeric_limits<double>::quiet_NaN();  // NaN driver value
  in.inputs(2, 77) = 1.03;                                      // below the linkage toggle: no assembly
  in.guesses.col(77) = backhoe::initialGuess(in.inputs(0, 77), in.inputs(1, 77), 1.10);
  opencl::DeviceBatchSolver<InputBackhoe> dev(sys, cpuDevice());
  const BatchResult d = dev.solve(in);
  const BatchResult c = BatchSolver<InputBackhoe>(sys).solve(in);
  CHECK(d.failed() == 3);
  CHECK(dev.timing().hostPoses >= 3);
  CHECK(dev.timing().hostPoses < 10);  // the device solved the others itself
  const double worst = worstDeviceVsCpu(d, c);
  CHECK(worst < 1e-10);
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, in, d) < 1e-10);
  CHECK(dev.plan().values >= InputBackhoe::kJacobianNonZeros);
  CHECK_THAT(dev.source(), Catch::Contains("kernel void mbkin_batch_solve"));
  WARN("worst relative difference device vs CPU: " << worst << "; " << dev.timing().hostPoses
                                                    << " poses solved again on the host");

  // a second batch reuses the kernel; a common guess
  BatchInputs common = randomInputs(50, 22u, false);
  common.guess = backhoe::initialGuess(1.65, 1.75, 1.30);
  const BatchResult d2 = dev.solve(common);
  const BatchResult c2 = BatchSolver<InputBackhoe>(sys).solve(common);
  CHECK(worstDeviceVsCpu(d2, c2) < 1e-10);
}

TEST_CASE("OpenCL batch (PoCL): the digging cycle over times, spline drivers evaluated on the host", "[batch][opencl]") {
  const auto sys = backhoe::makeDiggingBackhoe();
  const int N = 40;
  BatchInputs in = diggingCycleInputs(N);
  in.times[N - 1] = 12.0;  // outside the splines' knots: the host answers
  opencl::DeviceBatchSolver<backhoe::DiggingBackhoe> dev(sys, cpuDevice());
  const BatchResult d = dev.solve(in);
  const BatchResult c = BatchSolver<backhoe::DiggingBackhoe>(sys).solve(in);
  CHECK(d.failed() == 1);
  CHECK(d.status[N - 1] == Status::InvalidInput);
  CHECK(worstDeviceVsCpu(d, c) < 1e-10);
  CHECK(worstAgainstAlone<EigenPolicy>(sys, in, d) < 1e-10);
}

TEST_CASE("OpenCL batch (PoCL): the slider-crank's rotation driver, N = 0 and N = 1", "[batch][opencl]") {
  const mbkin_test::SliderCrankGeometry g{0.05, 0.2, 0.01};
  const auto sys = mbkin_test::makeSliderCrank(g, linear(0.3, 2.0));
  using Sys = std::decay_t<decltype(sys)>;
  const int N = 32;
  BatchInputs in;
  in.times.resize(N);
  for (int k = 0; k < N; ++k) in.times[k] = 0.1 * k;  // crank angles 0.3 .. 6.5 rad
  // a common rough guess would find other branches far from it: chain the CPU to get per-pose guesses
  Eigen::VectorXd guess = Eigen::VectorXd::Zero(18);
  setCoordinates(mbkin_test::slider_crank::crank, guess, {0, 0, 0}, {0, 0, 0.3});
  setCoordinates(mbkin_test::slider_crank::rod, guess, {0.048, 0.015, 0}, {0, 0, -0.3});
  setCoordinates(mbkin_test::slider_crank::slider, guess, {0.24, -0.01, 0}, {0, 0, 0});
  BatchInputs chained = in;
  chained.guess = guess;
  BatchOptions opt;
  opt.guess = BatchGuess::Chain;
  opt.threads = 1;
  const BatchResult cpuChain = BatchSolver<Sys>(sys, opt).solve(chained);
  REQUIRE(cpuChain.succeeded() == N);
  in.guesses = cpuChain.q;
  in.guesses.array() += 1e-3;
  opencl::DeviceBatchSolver<Sys> dev(sys, cpuDevice());
  const BatchResult d = dev.solve(in);
  const BatchResult c = BatchSolver<Sys>(sys).solve(in);
  CHECK(d.succeeded() == N);
  CHECK(dev.timing().hostPoses == 0);
  CHECK(worstDeviceVsCpu(d, c) < 1e-10);

  BatchInputs none;
  none.times.resize(0);
  CHECK(dev.solve(none).size() == 0);
  BatchInputs one;
  one.times = Eigen::VectorXd::Constant(1, 0.5);
  one.guess = in.guesses.col(2);
  const BatchResult d1 = dev.solve(one);
  REQUIRE(d1.size() == 1);
  CHECK(worstDeviceVsCpu(d1, BatchSolver<Sys>(sys).solve(one)) < 1e-10);
}

TEST_CASE("OpenCL batch (PoCL): unusable BatchOptions refuse the batch, naming the field", "[batch][opencl]") {
  const mbkin_test::SliderCrankGeometry g;
  const auto sys = mbkin_test::makeSliderCrank(g, linear(0.5, 0.0));
  using Sys = std::decay_t<decltype(sys)>;
  BatchInputs in;
  in.times = Eigen::VectorXd::Zero(4);
  in.guess = mbkin_test::sliderCrankGuess(g, 0.5);
  BatchOptions o;
  o.solver.maxIterations = -5;
  opencl::DeviceBatchSolver<Sys> dev(sys, cpuDevice(), o);
  const BatchResult r = dev.solve(in);
  INFO(r.error);
  CHECK(r.size() == 0);
  CHECK(r.error == "mbkin::opencl::DeviceBatchSolver: " + checkOptions(o));
  CHECK_THAT(r.error, Catch::Matchers::Contains("SolverOptions::maxIterations is -5"));
}

TEST_CASE("OpenCL batch (PoCL): pinned and pageable transfers give the same poses", "[batch][opencl]") {
  const auto sys = makeInputBackhoe();
  const BatchInputs in = randomInputs(300, 61u, true);
  opencl::DeviceBatchSolver<InputBackhoe> dev(sys, cpuDevice());
  CHECK(dev.pinnedTransfers());  // the default
  const BatchResult pinned = dev.solve(in);
  dev.setPinnedTransfers(false);
  const BatchResult pageable = dev.solve(in);
  REQUIRE(pinned.succeeded() == 300);
  REQUIRE(pageable.succeeded() == 300);
  CHECK(pinned.q == pageable.q);
  CHECK(pinned.qd == pageable.qd);
  CHECK(pinned.qdd == pageable.qdd);
  CHECK(pinned.iterations == pageable.iterations);
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, in, pinned) < 1e-10);
  // a larger batch after a smaller one grows the pinned buffers
  dev.setPinnedTransfers(true);
  const BatchInputs more = randomInputs(700, 62u, true);
  CHECK(worstDeviceVsCpu(dev.solve(more), BatchSolver<InputBackhoe>(sys).solve(more)) < 1e-10);
}

TEST_CASE("OpenCL batch (PoCL): a batch pipelined in chunks over three queues gives the poses of one piece",
          "[batch][opencl]") {
  const auto sys = makeInputBackhoe();
  BatchInputs in = randomInputs(450, 63u, true);
  in.inputs(0, 130) = 2.5;  // out of stroke, in the third chunk: the host answers
  opencl::DeviceBatchSolver<InputBackhoe> dev(sys, cpuDevice());
  CHECK(dev.chunk() == opencl::DeviceBatchSolver<InputBackhoe>::kChunk);  // the default
  dev.setChunk(0);
  const BatchResult whole = dev.solve(in);
  CHECK(dev.timing().chunks == 1);
  for (const bool pinned : {true, false}) {
    INFO((pinned ? "pinned" : "pageable") << " transfers");
    dev.setPinnedTransfers(pinned);
    dev.setChunk(64);  // 8 chunks, the last of 2 poses
    const BatchResult piped = dev.solve(in);
    CHECK(dev.timing().chunks == 8);
    CHECK(dev.timing().upload == 0.0);
    CHECK(dev.timing().download == 0.0);
    CHECK(piped.q == whole.q);
    CHECK(piped.qd == whole.qd);
    CHECK(piped.qdd == whole.qdd);
    CHECK(piped.iterations == whole.iterations);
    CHECK(piped.residual == whole.residual);
    CHECK(piped.status == whole.status);
    CHECK(piped.failed() == 1);
    CHECK(piped.status[130] == Status::InvalidInput);
  }
  // a common guess (written once, before the chunks' kernels) and times
  BatchInputs common = randomInputs(200, 64u, false);
  common.guess = backhoe::initialGuess(1.65, 1.75, 1.30);
  dev.setChunk(0);
  const BatchResult one = dev.solve(common);
  dev.setChunk(50);
  const BatchResult four = dev.solve(common);
  CHECK(dev.timing().chunks == 4);
  CHECK(four.q == one.q);
  CHECK(four.qdd == one.qdd);
  CHECK(worstDeviceVsCpu(four, BatchSolver<InputBackhoe>(sys).solve(common)) < 1e-10);
}

TEST_CASE("OpenCL batch (PoCL): one batch split over two contexts and the CPU equals the CPU batch, pose by pose",
          "[batch][opencl]") {
  // two Runtimes on the one PoCL device are two contexts (two devices to the splitter) and the CPU
  // BatchSolver a third participant
  const auto sys = makeInputBackhoe();
  const opencl::DeviceSelection pocl = opencl::selectDevice(opencl::DeviceSelector::cpu());
  opencl::MultiDeviceBatchSolver<InputBackhoe> multi(
      sys, {std::make_shared<opencl::Runtime>(pocl), std::make_shared<opencl::Runtime>(pocl)}, {}, true, 1);
  REQUIRE(multi.participants() == 3);
  CHECK(multi.names()[2] == "CPU (1 thread)");
  REQUIRE(multi.prepare(backhoe::initialGuess(1.65, 1.75, 1.30), 0.0, Eigen::Vector3d(1.65, 1.75, 1.30)));

  BatchInputs in = randomInputs(600, 65u, true);
  in.inputs(0, 17) = 2.5;   // out of stroke, in the first device's part: the host answers
  in.inputs(0, 450) = 2.5;  // ... and in the CPU's
  const BatchResult c = BatchSolver<InputBackhoe>(sys).solve(in);

  // the first call splits evenly and measures each participant's rate
  CHECK(multi.split(600) == std::vector<Eigen::Index>{200, 200, 200});
  const BatchResult even = multi.solve(in);
  REQUIRE(multi.parts().size() == 3);
  for (int k = 0; k < 3; ++k) {
    CHECK(multi.parts()[static_cast<std::size_t>(k)].first == 200 * k);
    CHECK(multi.parts()[static_cast<std::size_t>(k)].count == 200);
    CHECK(multi.rates()[static_cast<std::size_t>(k)] > 0.0);
  }
  CHECK(even.failed() == 2);
  CHECK(even.status[17] == Status::InvalidInput);
  CHECK(even.status[450] == Status::InvalidInput);
  CHECK(even.messages[450] == c.messages[450]);
  CHECK(even.status == c.status);
  CHECK(worstDeviceVsCpu(even, c) < 1e-10);
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, in, even) < 1e-10);

  // later calls split by rate; a participant not measured gets the mean of the measured ones
  multi.setRates({3.0, 1.0, 0.0});
  CHECK(multi.split(600) == std::vector<Eigen::Index>{300, 100, 200});
  CHECK(multi.split(7) == std::vector<Eigen::Index>{4, 1, 2});  // the remainder to the fastest
  const BatchResult byRate = multi.solve(in);
  CHECK(multi.parts()[0].count == 300);
  CHECK(multi.parts()[1].first == 300);
  CHECK(multi.parts()[2].first == 400);
  CHECK(byRate.status == c.status);
  CHECK(worstDeviceVsCpu(byRate, c) < 1e-10);
  const BatchResult none = multi.solve(randomInputs(0, 66u, true));
  CHECK(none.size() == 0);
  CHECK(none.error.empty());

  CHECK_THROWS_AS(multi.setRates({1.0}), opencl::Error);
  CHECK_THROWS_AS(multi.setRates({1.0, -1.0, 0.0}), opencl::Error);
  BatchOptions chained;
  chained.guess = BatchGuess::Chain;
  opencl::MultiDeviceBatchSolver<InputBackhoe> chain(sys, {std::make_shared<opencl::Runtime>(pocl)}, chained);
  CHECK_THAT(chain.solve(in).error, Catch::Contains("BatchGuess::Chain"));
  CHECK_THROWS_AS(opencl::MultiDeviceBatchSolver<InputBackhoe>(sys, {}), opencl::Error);
  // every GPU of the host (none in CI) and the CPU beside them
  const auto gpus = opencl::MultiDeviceBatchSolver<InputBackhoe>::everyGpu(sys, {}, true);
  CHECK(gpus.names().back().rfind("CPU (", 0) == 0);
  WARN("split over " << multi.names()[0] << " twice and the CPU: rates " << multi.rates()[0] << ", "
                     << multi.rates()[1] << ", " << multi.rates()[2] << " poses/s");
}

TEST_CASE("OpenCL batch (PoCL): input samples made on the device are the CPU's, bit for bit",
          "[batch][opencl][samples]") {
  const auto rt = cpuDevice();
  const int N = 5000;
  const InputSamples s{987654321987ull, N,
                       {SampleDistribution::uniform(1.2, 1.9), SampleDistribution::normal(0.3, 0.05),
                        SampleDistribution::uniform(-3.0, 7.0), SampleDistribution::normal(-2.0, 4.0)}};
  const Eigen::MatrixXd dev = opencl::generateSamples(*rt, s);
  BatchInputs cpu;
  fillInputs(s, cpu);
  REQUIRE(dev.rows() == 4);
  REQUIRE(dev.cols() == N);
  int different = 0;  // uniform and normal alike: the same bits
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < 4; ++j) {
      const double d = dev(j, k), c = cpu.inputs(j, k);
      different += std::memcmp(&d, &c, sizeof d) == 0 ? 0 : 1;
    }
  CHECK(different == 0);
  // and they are samples: the normal slot's mean within 5 standard errors
  CHECK(std::abs(dev.row(3).mean() + 2.0) < 5.0 * 4.0 / std::sqrt(double(N)));
}

TEST_CASE("OpenCL batch (PoCL): a batch of input samples made on the device equals the CPU batch of the same samples",
          "[batch][opencl][samples]") {
  using namespace backhoe::geometry;
  const auto sys = makeInputBackhoe();
  const int N = 300;
  // the boom's range reaches 3 cm past its stroke: those poses fail alone, answered by the host
  const InputSamples s{42, N,
                       {SampleDistribution::uniform(kBoomStroke.min + 0.02, kBoomStroke.max + 0.03),
                        SampleDistribution::uniform(kArmStroke.min + 0.02, kArmStroke.max - 0.02),
                        SampleDistribution::uniform(kBucketWorkingMin + 0.02, kBucketStroke.max - 0.02)}};
  BatchInputs in;  // the CPU's samples: for the CPU batch, the poses solved alone and the guesses
  fillInputs(s, in);
  std::mt19937 rng(5u);
  std::uniform_real_distribution<double> e(-3e-3, 3e-3);
  in.guesses.resize(backhoe::kCoordinates, N);
  int outOfStroke = 0;
  for (int k = 0; k < N; ++k) {
    outOfStroke += in.inputs(0, k) > kBoomStroke.max ? 1 : 0;
    Eigen::VectorXd g = backhoe::initialGuess(std::min(in.inputs(0, k), kBoomStroke.max), in.inputs(1, k), in.inputs(2, k));
    for (int i = 0; i < g.size(); ++i) g[i] += e(rng);
    in.guesses.col(k) = g;
  }
  REQUIRE(outOfStroke > 0);
  BatchInputs guesses;  // what the device batch gets: the guesses alone
  guesses.guesses = in.guesses;
  opencl::DeviceBatchSolver<InputBackhoe> dev(sys, cpuDevice());
  const BatchResult d = dev.solve(s, guesses);
  const BatchResult c = BatchSolver<InputBackhoe>(sys).solve(in);
  INFO(d.error);
  REQUIRE(d.error.empty());
  CHECK(d.failed() == outOfStroke);
  for (int k = 0; k < N; ++k)
    if (in.inputs(0, k) > kBoomStroke.max) CHECK(d.status[static_cast<std::size_t>(k)] == Status::InvalidInput);
  CHECK(dev.timing().hostPoses < outOfStroke + 10);  // the device solved the others itself
  CHECK(worstDeviceVsCpu(d, c) < 1e-10);
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, in, d) < 1e-10);  // each pose alone, from the CPU's samples

  // in chunks of 64 over three queues: the poses of one piece, bit for bit
  dev.setChunk(64);
  const BatchResult piped = dev.solve(s, guesses);
  CHECK(dev.timing().chunks == 5);
  CHECK(piped.q == d.q);
  CHECK(piped.qdd == d.qdd);
  CHECK(piped.status == d.status);
  CHECK(piped.messages == d.messages);
  dev.setChunk(0);

  // a common guess; the same spec after a batch of uploaded inputs
  BatchInputs common;
  common.guess = backhoe::initialGuess(1.65, 1.75, 1.30);
  const BatchResult uploaded = dev.solve(in);
  CHECK(worstDeviceVsCpu(uploaded, c) < 1e-10);
  BatchInputs commonIn = in;
  commonIn.guesses.resize(0, 0);
  commonIn.guess = common.guess;
  CHECK(worstDeviceVsCpu(dev.solve(s, common), BatchSolver<InputBackhoe>(sys).solve(commonIn)) < 1e-10);

  // N = 0; malformed batches named
  CHECK(dev.solve(InputSamples{1, 0, s.slots}, common).size() == 0);
  const BatchResult two = dev.solve(InputSamples{1, 10, {s.slots[0], s.slots[1]}}, common);
  CHECK_THAT(two.error, Catch::Matchers::Contains("reads input slot 2, the samples describe 2 slots"));
  BatchInputs timed = common;
  timed.times = Eigen::VectorXd::Zero(10);
  CHECK_THAT(dev.solve(InputSamples{1, 10, s.slots}, timed).error, Catch::Matchers::Contains("no times"));
  CHECK_THAT(dev.solve(InputSamples{1, 10, {s.slots[0], s.slots[1], SampleDistribution::uniform(2.0, 1.0)}}, common).error,
             Catch::Matchers::Contains("a > b"));
}

namespace {

// The oracle of chosen outputs: Outputs::evaluate on the CPU batch's pose k (all columns).
std::vector<double> cpuOutputs(const InputBackhoe& sys, const Outputs& o, const BatchResult& c, Eigen::Index k) {
  std::vector<double> row(static_cast<std::size_t>(o.columns()));
  o.evaluate(sys, Eigen::VectorXd(c.q.col(k)), Eigen::VectorXd(c.qd.col(k)), Eigen::VectorXd(c.qdd.col(k)), row.data());
  return row;
}

// The worst relative difference of the device's outputs (every column) from the oracle's, block of
// three by block of three (a position, a velocity, ..., or a distance with its rates), over the poses
// the CPU solved, an angle's difference taken modulo 2 pi (atan2's cut at pi); a failed pose's outputs
// must be NaN, its status and message the CPU's.
double worstOutputs(const InputBackhoe& sys, const Outputs& o, const BatchResult& d, const BatchResult& c) {
  REQUIRE(d.size() == c.size());
  REQUIRE(d.outputs.rows() == o.columns());
  REQUIRE(d.outputs.cols() == c.size());
  CHECK(d.q.rows() == 0);
  std::vector<char> angle(static_cast<std::size_t>(o.columns()), 0);
  int at = 0;
  for (const OutputQuantity& q : o.quantities()) {
    if (q.type == OutputQuantity::Type::Angle) angle[static_cast<std::size_t>(at)] = 1;
    at += Outputs::columnsOf(q);
  }
  double worst = 0.0;
  for (Eigen::Index k = 0; k < c.size(); ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    INFO("pose " << k << ": " << d.messages[kk] << " / " << c.messages[kk]);
    REQUIRE(d.status[kk] == c.status[kk]);
    CHECK(d.messages[kk] == c.messages[kk]);
    if (c.status[kk] != Status::Success) {
      CHECK(d.outputs.col(k).array().isNaN().all());
      continue;
    }
    const std::vector<double> row = cpuOutputs(sys, o, c, k);
    for (int b = 0; b < o.columns(); b += 3) {
      double diff = 0.0, scale = 1e-300;
      for (int i = b; i < b + 3; ++i) {
        const double x = d.outputs(i, k) - row[static_cast<std::size_t>(i)];
        diff = std::max(diff, std::abs(angle[static_cast<std::size_t>(i)] ? std::remainder(x, 6.283185307179586) : x));
        scale = std::max(scale, std::abs(row[static_cast<std::size_t>(i)]));
      }
      worst = std::max(worst, diff / scale);
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("OpenCL batch (PoCL): chosen outputs and their envelope computed on the device equal the CPU's",
          "[batch][opencl][outputs]") {
  using namespace backhoe;
  const auto sys = makeInputBackhoe();
  Outputs o;  // the bucket tip, a point of the arm, the tip's reach from the boom's foot, a cylinder's slide
  o.addPoint("tip", bucket.kId, inBody(geometry::kTip));
  o.addPoint("arm", arm.kId, {0.5, 0.2, 0.1});
  o.addDistance("reach", -1, inBody(geometry::kC), bucket.kId, inBody(geometry::kTip));
  o.addSlide("boom rod", boomBarrel.kId, {0, 0, 0}, {1, 0, 0}, boomRod.kId, {0, 0, 0});
  o.addAngle("bucket angle", arm.kId, {0, 0, 1}, {1, 0, 0}, bucket.kId, {1, 0, 0});  // about the pin's axis
  BatchInputs in = randomInputs(300, 71u, true);
  in.inputs(0, 17) = 2.5;                                        // out of stroke: the host answers
  in.inputs(1, 142) = std::numeric_limits<double>::quiet_NaN();  // NaN driver value
  in.inputs(2, 277) = 1.03;                                      // below the linkage toggle: no assembly
  in.guesses.col(277) = initialGuess(in.inputs(0, 277), in.inputs(1, 277), 1.10);
  const BatchResult c = BatchSolver<InputBackhoe>(sys).solve(in);
  REQUIRE(c.failed() == 3);

  opencl::DeviceBatchSolver<InputBackhoe> dev(sys, cpuDevice());
  dev.setOutputs(o);
  CHECK(dev.outputColumns() == o.columnNames());
  const BatchResult d = dev.solve(in);
  CHECK(dev.timing().hostPoses >= 3);
  CHECK(dev.timing().hostPoses < 10);
  const double worst = worstOutputs(sys, o, d, c);
  CHECK(worst < 1e-10);
  CHECK(d.envelope.empty());
  WARN("chosen outputs: worst relative difference device vs CPU " << worst);

  // every pose on the host (the first eight out of stroke: no pose to fix the elimination at)
  BatchInputs allHost = in;
  for (int k = 0; k < 8; ++k) allHost.inputs(0, k) = 2.5;
  const BatchResult cAll = BatchSolver<InputBackhoe>(sys).solve(allHost);
  opencl::DeviceBatchSolver<InputBackhoe> fresh(sys, cpuDevice());
  fresh.setOutputs(o);
  const BatchResult dAll = fresh.solve(allHost);
  CHECK(fresh.timing().hostPoses == 300);
  CHECK(worstOutputs(sys, o, dAll, cAll) < 1e-10);

  // chosen columns and their envelope, in one piece, in chunks of 64, and the envelope alone
  const std::vector<std::string> cols{"tip.x", "tip.z", "tip.vx", "tip.az", "reach", "reach.rate", "boom rod.acceleration"};
  const std::vector<std::string> names = o.columnNames();
  // with histograms of two of them, bins inside their ranges: counted here on the CPU's outputs
  std::vector<opencl::DeviceOutputOptions::Histogram> hist;
  std::vector<std::vector<Eigen::Index>> expect;  // below, each bin, above
  for (const char* name : {"tip.z", "reach.rate"}) {
    const std::size_t col = static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
    std::vector<double> v;
    for (Eigen::Index k = 0; k < c.size(); ++k)
      if (c.status[static_cast<std::size_t>(k)] == Status::Success) v.push_back(cpuOutputs(sys, o, c, k)[col]);
    const double lo = *std::min_element(v.begin(), v.end()), w = *std::max_element(v.begin(), v.end()) - lo;
    const std::vector<double> edges{lo + 0.1 * w, lo + 0.35 * w, lo + 0.5 * w, lo + 0.8 * w};
    std::vector<Eigen::Index> n(edges.size() + 1, 0);
    for (const double x : v) {
      const long i = std::upper_bound(edges.begin(), edges.end(), x) - edges.begin();  // edges[i - 1] <= x
      n[static_cast<std::size_t>(x > edges.back() ? 4 : std::max(0L, std::min(i, 3L)))]++;
    }
    hist.push_back({name, edges});
    expect.push_back(n);
  }
  const auto sameHistograms = [&](const OutputEnvelope& e) {
    REQUIRE(e.histograms.size() == 2);
    for (std::size_t h = 0; h < 2; ++h) {
      const OutputHistogram& g = e.histograms[h];
      CHECK(g.column == hist[h].column);
      CHECK(g.below == expect[h][0]);
      CHECK(g.counts == std::vector<Eigen::Index>(expect[h].begin() + 1, expect[h].end() - 1));
      CHECK(g.above == expect[h][4]);
    }
  };
  dev.setOutputs(o, {cols, true, true, hist});
  dev.setChunk(0);
  const BatchResult whole = dev.solve(in);
  REQUIRE(whole.outputs.rows() == 7);
  const OutputEnvelope& env = whole.envelope;
  REQUIRE(env.columns == cols);
  CHECK(env.poses == c.succeeded());
  sameHistograms(env);
  for (std::size_t j = 0; j < cols.size(); ++j) {
    INFO("column " << cols[j]);
    const std::size_t col = static_cast<std::size_t>(std::find(names.begin(), names.end(), cols[j]) - names.begin());
    // the oracle: min and max over the CPU's poses, evaluated on the host
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    Eigen::Index at[2] = {-1, -1};
    for (Eigen::Index k = 0; k < c.size(); ++k) {
      if (c.status[static_cast<std::size_t>(k)] != Status::Success) continue;
      const double v = cpuOutputs(sys, o, c, k)[col];
      CHECK(whole.outputs(static_cast<Eigen::Index>(j), k) == d.outputs(static_cast<Eigen::Index>(col), k));
      if (v < lo) lo = v, at[0] = k;
      if (v > hi) hi = v, at[1] = k;
    }
    const Eigen::Index jj = static_cast<Eigen::Index>(j);
    CHECK(env.argmin[j] == at[0]);
    CHECK(env.argmax[j] == at[1]);
    CHECK(std::abs(env.min[jj] - lo) <= 1e-10 * std::max(1.0, std::abs(lo)));
    CHECK(std::abs(env.max[jj] - hi) <= 1e-10 * std::max(1.0, std::abs(hi)));
    // and exactly the extremes of the device's own per-pose outputs
    CHECK(env.min[jj] == whole.outputs(jj, env.argmin[j]));
    CHECK(env.max[jj] == whole.outputs(jj, env.argmax[j]));
  }
  dev.setChunk(64);
  const BatchResult piped = dev.solve(in);
  CHECK(dev.timing().chunks == 5);
  CHECK(piped.outputs.cwiseEqual(whole.outputs).count() + piped.outputs.array().isNaN().count() ==
        whole.outputs.size());
  CHECK(piped.envelope.min == env.min);
  CHECK(piped.envelope.max == env.max);
  CHECK(piped.envelope.argmin == env.argmin);
  CHECK(piped.envelope.argmax == env.argmax);
  sameHistograms(piped.envelope);
  dev.setPinnedTransfers(false);  // the outputs read straight into the result, chunk by chunk
  const BatchResult pageable = dev.solve(in);
  CHECK(pageable.outputs.cwiseEqual(whole.outputs).count() + pageable.outputs.array().isNaN().count() ==
        whole.outputs.size());
  CHECK(pageable.envelope.min == env.min);
  CHECK(pageable.envelope.argmin == env.argmin);
  dev.setPinnedTransfers(true);
  dev.setOutputs(o, {cols, false, true, hist});  // only the envelope comes back
  const BatchResult alone = dev.solve(in);
  CHECK(alone.outputs.size() == 0);
  CHECK(alone.status == c.status);
  CHECK(alone.envelope.min == env.min);
  CHECK(alone.envelope.argmax == env.argmax);
  sameHistograms(alone.envelope);

  // refused: a body the system does not have, a column it does not have, nothing to bring back; then
  // q, qd and qdd again
  Outputs nowhere = o;
  nowhere.addPoint("nowhere", 11, {0, 0, 0});
  CHECK_THROWS_WITH(dev.setOutputs(nowhere), Catch::Contains("output 'nowhere' names body 11, and the system has 11"));
  CHECK_THROWS_WITH(dev.setOutputs(o, {{"tip.x", "tip.w"}, true, false}), Catch::Contains("no column 'tip.w'"));
  CHECK_THROWS_WITH(dev.setOutputs(o, {{}, false, false}), Catch::Contains("nothing would come back"));
  CHECK_THROWS_WITH(dev.setOutputs(o, {cols, true, true, {{"tip.y", {0.0, 1.0}}}}),
                    Catch::Contains("column 'tip.y' is not among the chosen columns"));
  dev.clearOutputs();
  dev.setChunk(0);
  const BatchResult full = dev.solve(in);
  CHECK(full.outputs.size() == 0);
  CHECK(worstDeviceVsCpu(full, c) < 1e-10);
}

#else

TEST_CASE("OpenCL batch: not built (mbkin::opencl is off)", "[batch][opencl]") {
  WARN("mbkin::opencl is off: the OpenCL batch path is not tested in this build");
}

#endif
