// Geometry variants as a batch input on the CPU (BatchVariants, mbkin/batch/batch_solver.hpp): a
// Monte-Carlo set of backhoe pin layouts, every pose against the pose solved alone on its own variant
// (sparse LU and Eigen's dense LU) to 1e-10 relative; the variant's pins found in the solution (the
// boom's origin is the perturbed boom foot pin C); a list and a per-pose callable giving the same
// poses; a variant that cannot assemble, one whose factory throws and one with a NaN pin (refused by
// its joint) failing alone; the pose count taken from the variants; malformed counts.
#include <mbkin/linalg/eigen_policy.hpp>
#include "batch_support.hpp"

#include <stdexcept>

using namespace mbkin_batch_test;

namespace {

Eigen::Vector3d chassisPoint(const backhoe::PlanePoint& p) { return backhoe::inChassis(p); }

}  // namespace

TEST_CASE("batch variants: Monte-Carlo pin layouts, every pose equals its variant solved alone", "[batch]") {
  const int N = 40;
  const std::vector<backhoe::PinLayout> layouts = pinLayouts(N, 5u, 2e-3);  // pins within +-2 mm
  const std::vector<InputBackhoe> variants = backhoeVariants(layouts);
  const BatchInputs in = randomInputs(N, 8u, true);
  const auto nominal = makeInputBackhoe();
  BatchOptions opt;
  opt.threads = 2;
  opt.minPosesPerThread = 1;
  BatchSolver<InputBackhoe> solver(nominal, opt);
  const BatchResult res = solver.solve(in, variants);
  REQUIRE(res.error.empty());
  REQUIRE(res.size() == N);
  REQUIRE(res.succeeded() == N);
  CHECK(worstAgainstAloneVariants<SparseLUPolicy>(variants, in, res) < 1e-10);
  CHECK(worstAgainstAloneVariants<EigenPolicy>(variants, in, res) < 1e-10);

  // independent of any solver: the boom's origin sits on its variant's foot pin C, and the variants
  // really moved the poses away from the nominal ones (by about the pin tolerance)
  const BatchResult plain = solver.solve(in);
  REQUIRE(plain.succeeded() == N);
  double worstPin = 0.0, least = 1.0;
  for (Eigen::Index k = 0; k < N; ++k) {
    const Eigen::Vector3d C = chassisPoint(layouts[static_cast<std::size_t>(k)].C);
    worstPin = std::max(worstPin, (res.q.col(k).head<3>() - C).lpNorm<Eigen::Infinity>());
    least = std::min(least, (res.q.col(k) - plain.q.col(k)).lpNorm<Eigen::Infinity>());
  }
  CHECK(worstPin < 1e-12);
  CHECK(least > 1e-5);

  // the same variants from a per-pose callable (thread-safe: a pure function of k)
  const BatchResult made = solver.solve(in, BatchVariants<InputBackhoe>(N, [&](Eigen::Index k) {
    return backhoe::makeBackhoe(layouts[static_cast<std::size_t>(k)], input(0), input(1), input(2));
  }));
  REQUIRE(made.succeeded() == N);
  CHECK((made.q - res.q).lpNorm<Eigen::Infinity>() < 1e-12);
  CHECK((made.qdd - res.qdd).lpNorm<Eigen::Infinity>() < 1e-10 * std::max(1.0, res.qdd.lpNorm<Eigen::Infinity>()));

  // and the free function over the list
  CHECK(worstAgainstAloneVariants<SparseLUPolicy>(variants, in, solveBatch(variants, in)) < 1e-10);
}

TEST_CASE("batch variants: a variant that cannot assemble fails alone", "[batch]") {
  const int N = 16;
  std::vector<backhoe::PinLayout> layouts = pinLayouts(N, 9u, 1e-3);
  layouts[4].sideLink = 2.0;                                         // the bucket linkage cannot close
  const std::vector<InputBackhoe> variants = backhoeVariants(layouts);
  const BatchInputs in = randomInputs(N, 10u, true);
  BatchOptions opt;
  opt.threads = 2;
  opt.minPosesPerThread = 1;
  BatchSolver<InputBackhoe> solver(variants.front(), opt);
  const BatchResult res = solver.solve(in, variants);
  REQUIRE(res.error.empty());
  CHECK(res.failed() == 1);
  CHECK(res.status[4] != Status::Success);
  CHECK_FALSE(res.messages[4].empty());
  CHECK(res.qd.col(4).isZero());
  CHECK(res.qdd.col(4).isZero());
  CHECK(worstAgainstAloneVariants<SparseLUPolicy>(variants, in, res) < 1e-10);

  // a factory that throws for one pose, and one whose pin is NaN (the joint refuses it): those poses
  // are InvalidInput with the factory's or the joint's words
  const BatchResult thrown = solver.solve(in, BatchVariants<InputBackhoe>(N, [&](Eigen::Index k) {
    if (k == 7) throw std::runtime_error("no such drawing revision");
    backhoe::PinLayout p = layouts[static_cast<std::size_t>(k)];
    if (k == 9) p.K.x = std::numeric_limits<double>::quiet_NaN();
    return backhoe::makeBackhoe(p, input(0), input(1), input(2));
  }));
  CHECK(thrown.failed() == 3);
  CHECK(thrown.status[4] == res.status[4]);
  CHECK(thrown.messages[4] == res.messages[4]);
  CHECK(thrown.status[7] == Status::InvalidInput);
  CHECK_THAT(thrown.messages[7], Catch::Contains("geometry variant 7") && Catch::Contains("no such drawing revision"));
  CHECK(thrown.status[9] == Status::InvalidInput);
  CHECK_THAT(thrown.messages[9], Catch::Contains("geometry variant 9") && Catch::Contains("non-finite"));
  for (Eigen::Index k = 0; k < N; ++k)
    if (k != 4 && k != 7 && k != 9) CHECK((thrown.q.col(k) - res.q.col(k)).lpNorm<Eigen::Infinity>() < 1e-12);
}

TEST_CASE("batch variants: the pose count from the variants alone; malformed counts", "[batch]") {
  const int N = 6;
  const std::vector<backhoe::PinLayout> layouts = pinLayouts(N, 12u, 1e-3);
  // constant cylinder lengths (the fallback of input(k) outside any input slots): geometry is the only input
  std::vector<InputBackhoe> variants;
  for (const backhoe::PinLayout& p : layouts)
    variants.push_back(backhoe::makeBackhoe(p, input(0, 1.62), input(1, 1.71), input(2, 1.30)));
  BatchInputs in;
  in.guess = backhoe::initialGuess(1.62, 1.71, 1.30);
  BatchSolver<InputBackhoe> solver(variants.front());
  const BatchResult res = solver.solve(in, variants);
  REQUIRE(res.error.empty());
  REQUIRE(res.size() == N);
  CHECK(res.succeeded() == N);
  CHECK(worstAgainstAloneVariants<EigenPolicy>(variants, in, res) < 1e-10);

  // one variant short of the inputs' columns
  const BatchInputs ten = randomInputs(N + 1, 13u, true);
  const BatchResult bad = solver.solve(ten, variants);
  CHECK(bad.size() == 0);
  CHECK_THAT(bad.error, Catch::Contains("7 columns of inputs") && Catch::Contains("6 geometry variants"));
  BatchInputs times;
  times.times = Eigen::VectorXd::Zero(N - 1);
  times.guess = in.guess;
  CHECK_THAT(solver.solve(times, variants).error, Catch::Contains("5 times") && Catch::Contains("6 geometry variants"));
  // guesses sized for the inputs, not the variants
  BatchInputs wrongGuesses = in;
  wrongGuesses.guesses.resize(backhoe::kCoordinates, N + 2);
  CHECK_THAT(solver.solve(wrongGuesses, variants).error, Catch::Contains("66 x 6"));
  CHECK_THAT(solveBatch(std::vector<InputBackhoe>{}, in).error, Catch::Contains("no geometry variants"));
  // an empty list is zero variants: a batch with inputs and no variants is a wrong count, not a plain batch
  CHECK_THAT(solver.solve(ten, std::vector<InputBackhoe>{}).error, Catch::Contains("0 geometry variants"));
}
