// The CPU batch solver (mbkin/batch/batch_solver.hpp) on the backhoe: every pose against the pose
// solved alone (the sparse policy and, independently, Eigen's dense LU), positions against the
// planar closed-form assembly, velocities against central differences of it; failing poses fail
// alone; N = 0 and N = 1; thread-count independence; the chained guess; malformed batches. Input
// samples (mbkin/batch/samples.hpp): Philox4x32-10 against Random123's known answers, the uniform
// and normal transforms against their moments, the normal's own log and cos against the library's,
// reproducibility from the seed.
#include <mbkin/batch/samples.hpp>
#include <mbkin/linalg/eigen_policy.hpp>
#include "batch_support.hpp"

#include <cstdint>
#include <limits>

using namespace mbkin_batch_test;

TEST_CASE("batch over input slots: every pose equals the pose solved alone, and the planar assembly", "[batch]") {
  const auto sys = makeInputBackhoe();
  const BatchInputs in = randomInputs(40, 7u, true);
  BatchOptions opt;
  opt.threads = 2;
  opt.minPosesPerThread = 1;
  const BatchResult res = BatchSolver<InputBackhoe>(sys, opt).solve(in);
  REQUIRE(res.error.empty());
  REQUIRE(res.size() == 40);
  REQUIRE(res.succeeded() == 40);
  REQUIRE(static_cast<bool>(res));
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, in, res) < 1e-10);
  CHECK(worstAgainstAlone<EigenPolicy>(sys, in, res) < 1e-10);
  double worstQ = 0.0, worstQd = 0.0;
  for (Eigen::Index k = 0; k < res.size(); ++k) {
    const Eigen::Vector3d l = in.inputs.col(k), ld = in.inputRates.col(k);
    // independent oracle: the planar loop closure by circle intersections
    worstQ = std::max(worstQ, relativeError(res.q.col(k), backhoe::initialGuess(l[0], l[1], l[2])));
    const double h = 1e-5;
    const Eigen::Vector3d lp = l + h * ld, lm = l - h * ld;
    const Eigen::VectorXd fd =
        (backhoe::initialGuess(lp[0], lp[1], lp[2]) - backhoe::initialGuess(lm[0], lm[1], lm[2])) / (2 * h);
    worstQd = std::max(worstQd, relativeError(res.qd.col(k), fd));
  }
  CHECK(worstQ < 1e-10);
  CHECK(worstQd < 1e-7);  // central differences: truncation about h^2
}

TEST_CASE("batch over times: the digging cycle, every pose equals the pose solved alone", "[batch]") {
  const auto sys = backhoe::makeDiggingBackhoe();
  const int N = 30;
  BatchInputs in = diggingCycleInputs(N);
  const BatchResult res = solveBatch(sys, in);
  REQUIRE(res.succeeded() == N);
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, in, res) < 1e-10);
  CHECK(worstAgainstAlone<EigenPolicy>(sys, in, res) < 1e-10);
  for (int k = 0; k < N; ++k) CHECK(res.times[k] == in.times[k]);
}

TEST_CASE("batch: bad poses fail alone, with their own status and message", "[batch]") {
  const auto sys = makeInputBackhoe();
  BatchInputs in = randomInputs(12, 11u, true);
  in.inputs(0, 3) = 2.5;                                             // boom cylinder beyond its stroke
  in.inputs(1, 6) = std::numeric_limits<double>::quiet_NaN();        // a NaN driver value
  in.inputs(2, 9) = 1.03;                                            // inside the stroke, below the toggle
  in.guesses.col(9) = backhoe::initialGuess(in.inputs(0, 9), in.inputs(1, 9), 1.10);
  BatchOptions opt;
  opt.threads = 2;
  opt.minPosesPerThread = 1;
  const BatchResult res = BatchSolver<InputBackhoe>(sys, opt).solve(in);
  REQUIRE(res.size() == 12);
  CHECK(res.failed() == 3);
  CHECK_FALSE(static_cast<bool>(res));
  CHECK(res.status[3] == Status::InvalidInput);
  CHECK_THAT(res.messages[3], Catch::Contains("boom cylinder") && Catch::Contains("outside the admissible range"));
  CHECK(res.status[6] == Status::InvalidInput);
  CHECK_THAT(res.messages[6], Catch::Contains("arm cylinder"));
  CHECK(res.status[9] != Status::Success);
  CHECK_FALSE(res.messages[9].empty());
  for (Eigen::Index k : {3, 6, 9}) {
    CHECK(res.qd.col(k).isZero());
    CHECK(res.qdd.col(k).isZero());
  }
  // the others are untouched by their neighbours' failures
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, in, res) < 1e-10);
}

TEST_CASE("batch: N = 0 and N = 1", "[batch]") {
  const auto sys = makeInputBackhoe();
  BatchSolver<InputBackhoe> solver(sys);
  BatchInputs none;
  none.inputs.resize(3, 0);
  const BatchResult empty = solver.solve(none);
  CHECK(empty.error.empty());
  CHECK(empty.size() == 0);
  CHECK(empty.q.cols() == 0);
  CHECK(static_cast<bool>(empty));

  const BatchInputs one = randomInputs(1, 3u, false);
  BatchInputs withGuess = one;
  withGuess.guess = backhoe::initialGuess(one.inputs(0, 0), one.inputs(1, 0), one.inputs(2, 0));
  const BatchResult res = solver.solve(withGuess);
  REQUIRE(res.size() == 1);
  REQUIRE(res.status[0] == Status::Success);
  CHECK(res.q.rows() == backhoe::kCoordinates);
  CHECK(worstAgainstAlone<SparseLUPolicy>(sys, withGuess, res) < 1e-10);
  const State s = res.state(0);
  CHECK(relativeError(s.q, res.q.col(0)) == 0.0);
}

TEST_CASE("batch: results do not depend on the number of threads", "[batch]") {
  const auto sys = makeInputBackhoe();
  const BatchInputs in = randomInputs(30, 5u, true);
  BatchResult ref;
  for (int threads : {1, 2, 3, 7}) {
    BatchOptions opt;
    opt.threads = threads;
    opt.minPosesPerThread = 1;
    const BatchResult res = BatchSolver<InputBackhoe>(sys, opt).solve(in);
    INFO("threads " << threads);
    REQUIRE(res.succeeded() == 30);
    if (threads == 1) {
      ref = res;
      continue;
    }
    for (Eigen::Index k = 0; k < res.size(); ++k) {
      CHECK(relativeError(res.q.col(k), ref.q.col(k)) < 1e-12);
      CHECK(relativeError(res.qd.col(k), ref.qd.col(k)) < 1e-12);
      CHECK(relativeError(res.qdd.col(k), ref.qdd.col(k)) < 1e-12);
      CHECK(res.iterations[static_cast<std::size_t>(k)] == ref.iterations[static_cast<std::size_t>(k)]);
    }
  }
}

TEST_CASE("batch: a chained sweep from one guess gives the same poses in fewer iterations", "[batch]") {
  const auto sys = makeInputBackhoe();
  using namespace backhoe::geometry;
  const int N = 24;
  BatchInputs in;
  in.inputs.resize(3, N);
  for (int k = 0; k < N; ++k) {  // a line through the workspace in 1 cm steps of every cylinder
    in.inputs(0, k) = kBoomStroke.min + 0.05 + 0.01 * k;
    in.inputs(1, k) = kArmStroke.min + 0.05 + 0.01 * k;
    in.inputs(2, k) = kBucketWorkingMin + 0.05 + 0.01 * k;
  }
  in.guess = backhoe::initialGuess(in.inputs(0, 0), in.inputs(1, 0), in.inputs(2, 0));
  BatchOptions chained;
  chained.guess = BatchGuess::Chain;
  chained.threads = 1;
  const BatchResult a = BatchSolver<InputBackhoe>(sys, chained).solve(in);
  BatchOptions given;
  given.threads = 1;
  const BatchResult b = BatchSolver<InputBackhoe>(sys, given).solve(in);
  REQUIRE(a.succeeded() == N);
  REQUIRE(b.succeeded() == N);
  long ia = 0, ib = 0;
  for (int k = 0; k < N; ++k) {
    CHECK(relativeError(a.q.col(k), backhoe::initialGuess(in.inputs(0, k), in.inputs(1, k), in.inputs(2, k))) < 1e-10);
    CHECK(relativeError(a.q.col(k), b.q.col(k)) < 1e-10);
    ia += a.iterations[static_cast<std::size_t>(k)];
    ib += b.iterations[static_cast<std::size_t>(k)];
  }
  CHECK(ia < ib);

  // a failing pose breaks the chain: the next one starts from its given guess, not from a failed iterate
  in.inputs(1, 10) = std::numeric_limits<double>::quiet_NaN();
  const BatchResult c = BatchSolver<InputBackhoe>(sys, chained).solve(in);
  CHECK(c.failed() == 1);
  CHECK(c.status[10] == Status::InvalidInput);
  for (int k = 11; k < N; ++k) CHECK(relativeError(c.q.col(k), b.q.col(k)) < 1e-10);
}

TEST_CASE("batch: a malformed batch says what is wrong and solves nothing", "[batch]") {
  const auto sys = makeInputBackhoe();
  BatchInputs in = randomInputs(4, 1u, true);
  in.guesses.conservativeResize(backhoe::kCoordinates, 3);
  const BatchResult res = solveBatch(sys, in);
  CHECK(res.size() == 0);
  CHECK_THAT(res.error, Catch::Contains("per-pose guesses must be 66 x 4"));
  CHECK_FALSE(static_cast<bool>(res));

  BatchInputs noGuess = randomInputs(2, 1u, false);
  CHECK_THAT(solveBatch(sys, noGuess).error, Catch::Contains("common guess has 0 entries"));
}

TEST_CASE("input(k): the fallback without inputs, and a missing slot named", "[batch]") {
  const Input in = input(2, 1.5);
  CHECK(in(0.0).f == 1.5);
  CHECK(in(0.0, nullptr).f == 1.5);
  const double v[2] = {1.0, 2.0};
  const double r[2] = {0.5, -0.5};
  const detail::InputFrame frame{v, r, nullptr, 2};
  CHECK_THROWS_WITH(in(0.0, &frame), Catch::Contains("input slot 2 is not given"));
  CHECK_THROWS_AS(in(0.0, &frame), InputError);
  CHECK_THROWS_AS(in(0.0, &frame), mbkin::Error);
  CHECK(input(1)(3.0, &frame).f == 2.0);
  CHECK(input(1)(3.0, &frame).df == -0.5);
  CHECK(input(1)(3.0, &frame).ddf == 0.0);
  CHECK(detail::valueAt(input(1), 3.0, &frame).f == 2.0);  // the drivers' call
  CHECK(detail::valueAt(constant(4.0), 3.0, &frame).f == 4.0);
  CHECK(input(1)(3.0).f == 0.0);  // a call as f(t) carries no inputs: the fallback
  CHECK(kIsTimeFunction<Input>);
  CHECK(in(0.0).f == 1.5);
  CHECK_THROWS_AS(input(-1), ModelError);
  CHECK_THROWS_WITH(input(-1), Catch::Contains("the slot must be 0 or more"));
}

TEST_CASE("batch: a chained schedule of times is a simulation, carried forward by q + h qd + h^2/2 qdd", "[batch]") {
  const auto sys = backhoe::makeDiggingBackhoe();
  const TimeGrid grid{0.0, 0.4, 2e-3};
  const int N = grid.size();
  KinematicSolver<backhoe::DiggingBackhoe, SparseLUPolicy> single(sys);
  const Eigen::VectorXd start = backhoe::initialGuess(1.676, 1.581, 1.459);
  const SimulationResult run = single.simulate(start, grid);
  REQUIRE(run);
  BatchInputs in;
  in.times.resize(N);
  for (int k = 0; k < N; ++k) in.times[k] = grid.time(k);
  in.guess = start;
  BatchOptions opt;
  opt.guess = BatchGuess::Chain;
  opt.threads = 2;
  opt.minPosesPerThread = 1;
  const BatchResult res = BatchSolver<backhoe::DiggingBackhoe>(sys, opt).solve(in);
  REQUIRE(res.succeeded() == N);
  long iterations = 0;
  for (int k = 0; k < N; ++k) {
    const State& s = run.steps[static_cast<std::size_t>(k)];
    CHECK(relativeError(res.q.col(k), s.q) < 1e-10);
    CHECK(relativeError(res.qd.col(k), s.qd) < 1e-10);
    CHECK(relativeError(res.qdd.col(k), s.qdd) < 1e-10);
    if (k > 0 && k != N / 2) iterations += res.iterations[static_cast<std::size_t>(k)];  // N/2 starts share 2
  }
  CHECK(iterations <= N);  // one Newton correction a step, as the simulation needs
}

TEST_CASE("input samples: Philox4x32-10 gives Random123's known answers", "[batch][samples]") {
  // Random123 1.14, tests/kat_vectors, the three "philox4x32 10" lines: counter (4 words), key (2), result (4)
  const std::uint32_t kat[3][10] = {
      {0, 0, 0, 0, 0, 0, 0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8},
      {0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0x408f276d, 0x41c83b0e, 0xa20bc7c6,
       0x6d5451fd},
      {0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344, 0xa4093822, 0x299f31d0, 0xd16cfe09, 0x94fdcceb, 0x5001e420,
       0x24126ea1}};
  for (const auto& v : kat) {
    std::uint32_t c[4] = {v[0], v[1], v[2], v[3]};
    const std::uint32_t key[2] = {v[4], v[5]};
    philox4x32_10(c, key);
    for (int i = 0; i < 4; ++i) CHECK(c[i] == v[6 + i]);
  }
  // sample k of slot j is the uniform transform of Philox at counter (k, 0, j, 0), key the seed's words
  InputSamples s{0x0123456789abcdefull, 5, {SampleDistribution::uniform(-2.0, 3.0)}};
  std::uint32_t c[4] = {4, 0, 0, 0};
  const std::uint32_t key[2] = {0x89abcdefu, 0x01234567u};
  philox4x32_10(c, key);
  const double x = static_cast<double>(((static_cast<std::uint64_t>(c[0]) << 32) | c[1]) >> 11) / 9007199254740992.0;
  CHECK(sampleValue(s, 4, 0) == std::fma(5.0, x, -2.0));
}

TEST_CASE("input samples: uniform within bounds, moments of uniform and normal, reproducible from the seed",
          "[batch][samples]") {
  const int N = 200000;
  InputSamples s{2026, N,
                 {SampleDistribution::uniform(1.2, 1.9), SampleDistribution::normal(0.5, 0.01),
                  SampleDistribution::uniform(-1.0, -1.0)}};
  BatchInputs in;
  fillInputs(s, in);
  REQUIRE(in.inputs.rows() == 3);
  REQUIRE(in.inputs.cols() == N);
  CHECK(in.inputRates.size() == 0);
  // 5 standard errors: a false alarm has probability below 1e-6 per check (and the seed is fixed)
  const auto moments = [&](int j, double mean, double var, double var4) {
    const Eigen::VectorXd v = in.inputs.row(j).transpose();
    const double m = v.mean();
    const double s2 = (v.array() - m).square().sum() / (N - 1);
    CHECK(std::abs(m - mean) < 5.0 * std::sqrt(var / N));
    CHECK(std::abs(s2 - var) < 5.0 * std::sqrt((var4 - var * var) / N));  // var4: the fourth central moment
  };
  const double w = 0.7;
  CHECK(in.inputs.row(0).minCoeff() >= 1.2);
  CHECK(in.inputs.row(0).maxCoeff() <= 1.9);
  moments(0, 1.55, w * w / 12.0, std::pow(w, 4) / 80.0);
  const double sd = 0.01;
  moments(1, 0.5, sd * sd, 3.0 * std::pow(sd, 4));
  // the normal's shape: P(|z| < 1) = 0.682689..., P(|z| < 2) = 0.954499...
  const auto within = [&](double t) {
    return (((in.inputs.row(1).array() - 0.5).abs() < t * sd).cast<double>().sum()) / N;
  };
  CHECK(std::abs(within(1.0) - 0.6826894921) < 5.0 * std::sqrt(0.6827 * 0.3173 / N));
  CHECK(std::abs(within(2.0) - 0.9544997361) < 5.0 * std::sqrt(0.9545 * 0.0455 / N));
  CHECK((in.inputs.row(2).array() == -1.0).all());  // a degenerate range is its end

  // sample k of slot j depends on (seed, k, j) alone: another count, another slot list, the same values
  InputSamples fewer{2026, 100, {SampleDistribution::uniform(1.2, 1.9)}};
  BatchInputs a;
  fillInputs(fewer, a);
  CHECK(a.inputs == in.inputs.topLeftCorner(1, 100));
  Eigen::VectorXd tail(3);
  fillSamples(s, N - 1, 1, tail.data());
  CHECK(tail == in.inputs.col(N - 1));
  // another seed, other samples (none equal among 100)
  fewer.seed = 2027;
  BatchInputs b;
  fillInputs(fewer, b);
  CHECK((b.inputs.array() != a.inputs.array()).all());
  // seeds differing in the high word alone differ too
  fewer.seed = 2026 + (std::uint64_t(1) << 32);
  BatchInputs c;
  fillInputs(fewer, c);
  CHECK((c.inputs.array() != a.inputs.array()).all());

  // malformed descriptions, named
  CHECK(checkSamples(InputSamples{1, 10, {SampleDistribution::uniform(2.0, 1.0)}}).find("a > b") != std::string::npos);
  CHECK(checkSamples(InputSamples{1, 10, {SampleDistribution::normal(0.0, -1.0)}}).find("negative") !=
        std::string::npos);
  CHECK(checkSamples(InputSamples{1, -1, {}}).find("count") != std::string::npos);
  CHECK_THROWS_AS(fillInputs(InputSamples{1, 10, {SampleDistribution::uniform(0.0, NAN)}}, b), ModelError);
}

TEST_CASE("input samples: the normal transform's log and cos against the library's", "[batch][samples]") {
  using namespace mbkin::detail::samples_code;
  std::mt19937_64 rng(99u);
  double worstLog = 0.0, worstCos = 0.0;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i < 200000; ++i) {
    const std::uint64_t n = rng() >> 11;          // 53 random bits, as the samples use them
    const double u = 1.0 - static_cast<double>(n) * 0x1p-53;  // u1 in (0, 1]
    if (u < 1.0) worstLog = std::max(worstLog, std::abs(mbkin_log(u) - std::log(u)) / std::abs(std::log(u)));
    // cos(2 pi n 2^-53) in long double, pi to 64 bits: the argument's rounding in double (up to 4e-16) kept out
    const long double x = 2.0L * 3.14159265358979323846264338327950288L * static_cast<long double>(n) * 0x1p-53L;
    worstCos = std::max(worstCos, std::abs(mbkin_cos2pi(n) - static_cast<double>(std::cos(x))));
  }
  CHECK(worstLog < 4.0 * std::numeric_limits<double>::epsilon());  // a few ulp
  CHECK(worstCos < 2e-16);
  CHECK(mbkin_log(1.0) == 0.0);
  CHECK(std::abs(mbkin_log(0x1p-53) + 53.0 * std::log(2.0)) < 1e-14);
  CHECK(mbkin_cos2pi(0) == 1.0);
  CHECK(mbkin_cos2pi(std::uint64_t(1) << 52) == -1.0);  // cos(pi)
  CHECK(std::abs(mbkin_cos2pi(std::uint64_t(1) << 51)) < 1e-300);  // cos(pi / 2)
  // a normal sample is mean + sd sqrt(-2 log u1) cos(2 pi u2) of the same uniforms (the library's, to 1e-14)
  InputSamples s{7, 1000, {SampleDistribution::normal(1.5, 0.2)}};
  double worst = 0.0;
  for (Eigen::Index k = 0; k < s.count; ++k) {
    std::uint32_t c[4] = {static_cast<std::uint32_t>(k), 0, 0, 0};
    const std::uint32_t key[2] = {7, 0};
    philox4x32_10(c, key);
    const double u1 = 1.0 - static_cast<double>(((std::uint64_t(c[0]) << 32) | c[1]) >> 11) * 0x1p-53;
    const double u2 = static_cast<double>(((std::uint64_t(c[2]) << 32) | c[3]) >> 11) * 0x1p-53;
    const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * pi * u2);
    worst = std::max(worst, std::abs(sampleValue(s, k, 0) - (1.5 + 0.2 * z)));
  }
  CHECK(worst < 1e-14);
}
