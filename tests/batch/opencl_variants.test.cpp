// Geometry variants on the OpenCL batch path (PoCL in CI): the generated kernel reads the model
// numbers that differ between the variants from a per-pose array; every variant pose against the pose
// solved alone on its variant (and the CPU batch) to 1e-10 relative; the literal kernel still serves
// batches without variants; a second set that varies more numbers rebuilds the variant kernel; a
// variant that cannot assemble or cannot be made fails alone with the CPU's status and message;
// malformed counts.
#include "batch_support.hpp"

#ifdef MBKIN_BATCH_HAVE_OPENCL

#include <mbkin/opencl/batch.hpp>
#include <mbkin/opencl/opencl.hpp>

#include <stdexcept>

using namespace mbkin_batch_test;

namespace {

std::shared_ptr<mbkin::opencl::Runtime> cpuDevice() {
  return mbkin::opencl::Runtime::shared(mbkin::opencl::DeviceSelector::cpu());
}

}  // namespace

TEST_CASE("OpenCL batch variants (PoCL): Monte-Carlo pins equal each variant solved alone", "[batch][opencl]") {
  const int N = 64;
  const auto nominal = makeInputBackhoe();
  // only the arm's pins vary first: the kernel reads those (2 planar coordinates each) per pose
  std::vector<backhoe::PinLayout> layouts = pinLayouts(N, 41u, 2e-3);
  const backhoe::PinLayout base;
  for (backhoe::PinLayout& p : layouts) {
    const backhoe::PinLayout moved = p;
    p = base;
    p.G = moved.G;
    p.I = moved.I;
    p.K = moved.K;
    p.M = moved.M;
  }
  const std::vector<InputBackhoe> variants = backhoeVariants(layouts);
  const BatchInputs in = randomInputs(N, 42u, true);
  opencl::DeviceBatchSolver<InputBackhoe> dev(nominal, cpuDevice());
  const BatchResult d = dev.solve(in, variants);
  REQUIRE(d.error.empty());
  REQUIRE(d.size() == N);
  CHECK(d.succeeded() == N);
  CHECK(dev.timing().hostPoses < 4);  // the device solved (nearly) all of them itself
  CHECK(dev.variantNumbers() == 8);   // G, I, K, M: x and z each
  CHECK_THAT(dev.variantSource(), Catch::Contains("geo[7]") && !Catch::Contains("geo[8]"));
  CHECK_THAT(dev.source(), Catch::Contains("#define MBKIN_NG 0\n"));  // the literal kernel is untouched
  CHECK_THAT(dev.variantSource(), Catch::Contains("#define MBKIN_NG 8\n"));
  CHECK(worstAgainstAloneVariants<SparseLUPolicy>(variants, in, d) < 1e-10);
  const BatchResult c = BatchSolver<InputBackhoe>(nominal).solve(in, variants);
  CHECK(worstDeviceVsCpu(d, c) < 1e-10);

  // no variants: the literal kernel, on the nominal system
  const BatchResult plain = dev.solve(in);
  CHECK(worstDeviceVsCpu(plain, BatchSolver<InputBackhoe>(nominal).solve(in)) < 1e-10);
  CHECK((plain.q - d.q).lpNorm<Eigen::Infinity>() > 1e-5);  // the variants did move the poses

  // every pin and both links vary: the variant kernel is built again, reading more numbers
  const std::vector<backhoe::PinLayout> all = pinLayouts(N, 43u, 2e-3);
  const std::vector<InputBackhoe> allVariants = backhoeVariants(all);
  const BatchResult d2 = dev.solve(in, allVariants);
  CHECK(d2.succeeded() == N);
  CHECK(dev.variantNumbers() == 8 + 12 + 3);  // + the other pins, and J on the H-link (twice) and side link
  CHECK(worstAgainstAloneVariants<SparseLUPolicy>(allVariants, in, d2) < 1e-10);
  // and the earlier set runs on the larger kernel too (its other numbers are the nominal ones)
  CHECK(worstAgainstAloneVariants<SparseLUPolicy>(variants, in, dev.solve(in, variants)) < 1e-10);
  CHECK(dev.variantNumbers() == 23);

  // in chunks of 10 poses over three queues, each chunk's model numbers with it: the same poses
  dev.setChunk(10);
  const BatchResult piped = dev.solve(in, allVariants);
  CHECK(dev.timing().chunks == 7);
  CHECK(piped.q == d2.q);
  CHECK(piped.qdd == d2.qdd);
  CHECK(piped.status == d2.status);
}

TEST_CASE("OpenCL batch variants (PoCL): failing variants fail alone, with the CPU's words", "[batch][opencl]") {
  const int N = 24;
  std::vector<backhoe::PinLayout> layouts = pinLayouts(N, 51u, 1e-3);
  layouts[5].sideLink = 2.0;  // the bucket linkage cannot close
  const BatchInputs in = randomInputs(N, 52u, true);
  const BatchVariants<InputBackhoe> make(N, [&](Eigen::Index k) {
    if (k == 11) throw std::runtime_error("no such drawing revision");
    backhoe::PinLayout p = layouts[static_cast<std::size_t>(k)];
    if (k == 17) p.K.x = std::numeric_limits<double>::quiet_NaN();  // the joint refuses a NaN pin
    return backhoe::makeBackhoe(p, input(0), input(1), input(2));
  });
  const auto nominal = makeInputBackhoe();
  opencl::DeviceBatchSolver<InputBackhoe> dev(nominal, cpuDevice());
  const BatchResult d = dev.solve(in, make);
  const BatchResult c = BatchSolver<InputBackhoe>(nominal).solve(in, make);
  REQUIRE(d.size() == N);
  CHECK(d.failed() == 3);
  CHECK(d.status[5] != Status::Success);
  CHECK(d.status[11] == Status::InvalidInput);
  CHECK_THAT(d.messages[11], Catch::Contains("no such drawing revision"));
  CHECK(d.status[17] == Status::InvalidInput);
  // statuses equal pose by pose, and messages too, except where both report no convergence: where a
  // diverging iteration ends depends on the pivot sequence the solver carries from earlier poses
  double worst = 0.0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    INFO("pose " << k << ": " << d.messages[kk] << " / " << c.messages[kk]);
    REQUIRE(d.status[kk] == c.status[kk]);
    if (d.status[kk] == Status::NoConvergence) {
      CHECK_THAT(d.messages[kk], Catch::Contains("no convergence"));
      CHECK_THAT(c.messages[kk], Catch::Contains("no convergence"));
    } else {
      CHECK(d.messages[kk] == c.messages[kk]);
    }
    if (d.status[kk] == Status::Success)
      worst = std::max({worst, relativeError(d.q.col(k), c.q.col(k)), relativeError(d.qdd.col(k), c.qdd.col(k))});
  }
  CHECK(worst < 1e-10);

  // chosen outputs on the variants (the host's re-solves in their own columns): the bucket tip of each
  // pose's own variant, Outputs::evaluate on the CPU batch's poses, NaN where a pose fails
  Outputs tip;
  tip.addPoint("tip", backhoe::bucket.kId, backhoe::inBody(backhoe::geometry::kTip));
  dev.setOutputs(tip, {{}, true, true});
  const BatchResult o = dev.solve(in, make);
  REQUIRE(o.outputs.rows() == 9);
  CHECK(o.status == c.status);
  CHECK_THAT(o.messages[11], Catch::Contains("no such drawing revision"));
  CHECK(o.envelope.poses == c.succeeded());
  std::vector<double> row(9);
  double worstTip = 0.0;
  for (Eigen::Index k = 0; k < N; ++k) {
    if (c.status[static_cast<std::size_t>(k)] != Status::Success) {
      CHECK(o.outputs.col(k).array().isNaN().all());
      continue;
    }
    tip.evaluate(nominal, Eigen::VectorXd(c.q.col(k)), Eigen::VectorXd(c.qd.col(k)), Eigen::VectorXd(c.qdd.col(k)),
                 row.data());
    for (Eigen::Index i = 0; i < 9; ++i)
      worstTip = std::max(worstTip, std::abs(o.outputs(i, k) - row[static_cast<std::size_t>(i)]) /
                                        std::max(1.0, std::abs(row[static_cast<std::size_t>(i)])));
  }
  CHECK(worstTip < 1e-10);
  WARN("chosen outputs on variants: " << dev.timing().hostPoses << " poses solved again on the host; worst " << worstTip);
  dev.clearOutputs();

  const BatchInputs more = randomInputs(N + 1, 53u, true);
  const BatchResult bad = dev.solve(more, make);
  CHECK(bad.size() == 0);
  CHECK_THAT(bad.error, Catch::Contains("25 columns of inputs") && Catch::Contains("24 geometry variants"));
}

#else

TEST_CASE("OpenCL batch variants: not built (mbkin::opencl is off)", "[batch][opencl]") {
  WARN("mbkin::opencl is off: the OpenCL batch path with geometry variants is not tested in this build");
}

#endif
