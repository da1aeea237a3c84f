// The OpenCL batch path on run-time systems (DeviceBatchSolver<RuntimeSystem>) on the CPU device
// (PoCL): the backhoe made a RuntimeSystem by toRuntimeSystem() gets the very kernel text of the
// compile-time backhoe and the same poses over the digging cycle (and the CPU's BatchSolver on the
// run-time system); a slider-crank built by hand from shapes, over geometry variants, against the
// CPU; a constraint without a device form (a shape of one's own, a law of one's own, a hand-written
// constraint object) refused by name when the solver is made; poses beyond the mechanism's reach
// answered by the host with the statuses and messages of the compile-time path.
#include "batch_support.hpp"

#ifdef MBKIN_BATCH_HAVE_OPENCL

#include <mbkin/opencl/batch.hpp>
#include <mbkin/opencl/opencl.hpp>
#include <mbkin/system/runtime_system.hpp>
#include <mbkin/time/any_function.hpp>

#include <stdexcept>
#include <string>

using namespace mbkin_batch_test;

namespace {

// The CPU device, or null (the test case says so and passes nothing) where there is none.
std::shared_ptr<mbkin::opencl::Runtime> cpuDevice() {
  try {
    return mbkin::opencl::Runtime::shared(mbkin::opencl::DeviceSelector::cpu());
  } catch (const mbkin::opencl::Error& e) {
    if (e.kind() != mbkin::opencl::ErrorKind::NoPlatform && e.kind() != mbkin::opencl::ErrorKind::NoDevice) throw;
    return nullptr;
  }
}
#define MBKIN_RUNTIME_DEVICE_OR_SKIP(rt)                                         \
  const std::shared_ptr<mbkin::opencl::Runtime> rt = cpuDevice();                \
  if (!rt) {                                                                     \
    WARN("no OpenCL CPU device here: the device batch on run-time systems is not tested"); \
    return;                                                                      \
  }

// The text of the three evaluation functions (mbkin_eval_pj up to the elimination).
std::string evaluationFunctions(const std::string& source) {
  const std::size_t b = source.find("void mbkin_eval_pj("), e = source.find("int mbkin_lu(");
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  return source.substr(b, e - b);
}

// The largest relative difference of q, qd and qdd of two results over the poses both solved.
double worstBetween(const BatchResult& a, const BatchResult& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0.0;
  for (Eigen::Index k = 0; k < a.size(); ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    if (a.status[kk] != Status::Success || b.status[kk] != Status::Success) continue;
    worst = std::max({worst, relativeError(a.q.col(k), b.q.col(k)), relativeError(a.qd.col(k), b.qd.col(k)),
                      relativeError(a.qdd.col(k), b.qdd.col(k))});
  }
  return worst;
}

// The slider-crank of tests/support/mechanisms.hpp built by hand at run time: crank revolute to
// ground, rod spherical to the crank, rod universal to the slider, slider translational to ground,
// and the crank's angle 0.3 + 2 t (AnyTimeFunction, as a model file's law); crank radius r, rod
// length l, slider line y = -e.
RuntimeSystem sliderCrank(double r, double l, double e) {
  RuntimeSystem sys;
  const EulerAxes cardan = EulerAxes::parse("Cardan123");
  const auto crank = sys.addBody("crank", cardan);
  const auto rod = sys.addBody("rod", cardan);
  const auto slider = sys.addBody("slider", cardan);
  const auto ground = RuntimeSystem::ground();
  const Vec3 o = Vec3::Zero();
  sys.add(shapes::Revolute(o, o, axisZ, axisZ), ground, crank, "crank pin");
  sys.add(shapes::Spherical(Vec3(r, 0, 0), o), crank, rod, "crank ball");
  sys.add(shapes::Universal(Vec3(l, 0, 0), o, axisY, axisZ), rod, slider, "rod cross");
  sys.add(shapes::Translational(Vec3(0, -e, 0), o, axisX, axisX, perpendicular(axisX), perpendicular(axisX)), ground,
          slider, "slider guide");
  sys.add(shapes::RotationDriver<AnyTimeFunction>(axisZ, perpendicular(axisZ), perpendicular(axisZ),
                                                  AnyTimeFunction(linear(0.3, 2.0))),
          ground, crank, "crank drive");
  return sys;
}

// A shape of one's own: a dot-1 condition under another name (not in opencl::DeviceShapes).
struct OwnDot1 {
  static constexpr int kEquations = 1;
  static constexpr const char* kKind = "OwnDot1";
  Vec3 ai, aj;
  OwnDot1(const Vec3& a, const Vec3& b) : ai(a), aj(b) {}
  static const char* equationName(int) { return "own dot-1"; }
  template <class X>
  static constexpr void describe(X& x) {
    x.dot1(x.vector(x.i, &OwnDot1::ai), x.vector(x.j, &OwnDot1::aj));
  }
};

// A constraint object with an evaluate() of its own (no description): locks its body j.
template <class BI, class BJ>
class HandLock : public ConstraintBase<HandLock<BI, BJ>, BI, BJ> {
 public:
  static constexpr int kEquations = 6;
  static constexpr bool kIsDriver = false;
  static constexpr const char* kKind = "HandLock";
  HandLock(BI, BJ) {}
  static constexpr unsigned columnMaskI(int) { return 0u; }
  static constexpr unsigned columnMaskJ(int k) { return 1u << k; }
  void evaluate(const BodyState&, const BodyState& j, double, unsigned flags, ConstraintRows<6>& out) const {
    if (flags & kEvalPhi) out.phi << j.r, j.phi;
    if (flags & kEvalJacobian) {
      out.Ji.setZero();
      out.Jj.setIdentity();
    }
    if (flags & kEvalNu) out.nu.setZero();
    if (flags & kEvalGamma) out.gamma.setZero();
  }
  static const char* equationName(int) { return "lock"; }
};

}  // namespace

TEST_CASE("OpenCL batch on a RuntimeSystem (PoCL): the backhoe's kernel and poses are the compile-time ones",
          "[batch][opencl][runtime]") {
  MBKIN_RUNTIME_DEVICE_OR_SKIP(rt);
  const auto sys = backhoe::makeDiggingBackhoe();
  const RuntimeSystem rsys = toRuntimeSystem(sys);
  const int N = 300;
  BatchInputs in = diggingCycleInputs(N);
  in.times[N - 1] = 12.0;  // outside the splines' knots: the host answers
  opencl::DeviceBatchSolver<backhoe::DiggingBackhoe> fixed(sys, rt);
  opencl::DeviceBatchSolver<RuntimeSystem> dev(rsys, rt);
  CHECK(dev.size() == backhoe::kCoordinates);
  CHECK(dev.driverValues() == 9);
  const BatchResult d = dev.solve(in);
  const BatchResult f = fixed.solve(in);
  const BatchResult c = BatchSolver<RuntimeSystem>(rsys).solve(in);
  REQUIRE(d.size() == N);
  CHECK(d.failed() == 1);
  CHECK(d.status[N - 1] == Status::InvalidInput);
  CHECK(dev.timing().hostPoses < 10);  // the device solved the others itself
  // one description per constraint: the run-time system's kernel is the compile-time one, text for text
  CHECK(evaluationFunctions(dev.source()) == evaluationFunctions(fixed.source()));
  CHECK(dev.source() == fixed.source());
  const double vsFixed = worstBetween(d, f);
  const double vsCpu = worstDeviceVsCpu(d, c);
  CHECK(vsFixed < 1e-12);
  CHECK(vsCpu < 1e-10);
  CHECK(worstDeviceVsCpu(d, f) < 1e-12);  // statuses and messages of the compile-time path too
  WARN("backhoe, " << N << " poses: run-time vs compile-time device " << vsFixed << ", vs the CPU " << vsCpu << "; "
                   << dev.timing().hostPoses << " poses solved again on the host");

  // chosen outputs (setOutputs): the compile-time path's program text, and Outputs::evaluate's numbers
  Outputs o;
  const Vec3 tip = backhoe::inBody(backhoe::geometry::kTip);
  o.addPoint("tip", backhoe::bucket.kId, tip);
  o.addDistance("reach", -1, backhoe::inBody(backhoe::geometry::kC), backhoe::bucket.kId, tip);
  dev.setOutputs(o, {{}, true, true});
  fixed.setOutputs(o, {{}, true, true});
  CHECK(dev.outputsSource() == fixed.outputsSource());
  const BatchResult dOut = dev.solve(in), fOut = fixed.solve(in);
  REQUIRE(dOut.outputs.rows() == 12);
  CHECK(dOut.status == f.status);
  CHECK(dOut.envelope.argmin == fOut.envelope.argmin);
  CHECK(dOut.envelope.argmax == fOut.envelope.argmax);
  std::vector<double> row(12);
  double worst = 0.0;
  for (Eigen::Index k = 0; k < N; ++k) {
    if (c.status[static_cast<std::size_t>(k)] != Status::Success) continue;
    o.evaluate(rsys, Eigen::VectorXd(c.q.col(k)), Eigen::VectorXd(c.qd.col(k)), Eigen::VectorXd(c.qdd.col(k)), row.data());
    for (Eigen::Index i = 0; i < 12; ++i)
      worst = std::max(worst, std::abs(dOut.outputs(i, k) - row[static_cast<std::size_t>(i)]) /
                                  std::max(1.0, std::abs(row[static_cast<std::size_t>(i)])));
  }
  CHECK(worst < 1e-10);
}

TEST_CASE("OpenCL batch on a RuntimeSystem (PoCL): poses beyond reach are answered by the host as on the "
          "compile-time path",
          "[batch][opencl][runtime]") {
  MBKIN_RUNTIME_DEVICE_OR_SKIP(rt);
  const auto sys = makeInputBackhoe();
  const RuntimeSystem rsys = toRuntimeSystem(sys);
  BatchInputs in = randomInputs(120, 71u, true);
  in.inputs(0, 17) = 2.5;                                       // beyond the boom cylinder's stroke
  in.inputs(1, 42) = std::numeric_limits<double>::quiet_NaN();  // no length at all
  in.inputs(2, 77) = 1.03;                                      // below the linkage toggle: no assembly
  in.guesses.col(77) = backhoe::initialGuess(in.inputs(0, 77), in.inputs(1, 77), 1.10);
  opencl::DeviceBatchSolver<RuntimeSystem> dev(rsys, rt);
  opencl::DeviceBatchSolver<InputBackhoe> fixed(sys, rt);
  const BatchResult d = dev.solve(in);
  const BatchResult f = fixed.solve(in);
  const BatchResult c = BatchSolver<RuntimeSystem>(rsys).solve(in);
  CHECK(d.failed() == 3);
  CHECK(dev.timing().hostPoses >= 3);
  CHECK(dev.timing().hostPoses == fixed.timing().hostPoses);
  CHECK(dev.deviceStatus() == fixed.deviceStatus());
  CHECK(d.status[17] == Status::InvalidInput);
  CHECK_THAT(d.messages[17], Catch::Contains("boom cylinder") && Catch::Contains("outside the admissible range"));
  CHECK(d.status[42] == Status::InvalidInput);
  CHECK(d.status[77] != Status::Success);
  for (const int k : {17, 42, 77}) {
    INFO("pose " << k << ": " << d.messages[static_cast<std::size_t>(k)]);
    CHECK(d.status[static_cast<std::size_t>(k)] == f.status[static_cast<std::size_t>(k)]);
    CHECK(d.messages[static_cast<std::size_t>(k)] == f.messages[static_cast<std::size_t>(k)]);
  }
  CHECK(worstDeviceVsCpu(d, c) < 1e-10);
  CHECK(worstDeviceVsCpu(d, f) < 1e-12);
}

TEST_CASE("OpenCL batch on a RuntimeSystem (PoCL): a slider-crank built by hand, over geometry variants",
          "[batch][opencl][runtime]") {
  MBKIN_RUNTIME_DEVICE_OR_SKIP(rt);
  const double r = 0.05, l = 0.2, e = 0.01;
  const RuntimeSystem sys = sliderCrank(r, l, e);
  const int N = 48;
  BatchInputs in;
  in.times.resize(N);
  for (int k = 0; k < N; ++k) in.times[k] = 0.1 * k;  // crank angles 0.3 .. 5.0 rad
  // per-pose guesses from a chained CPU run (a common rough guess finds other branches), a little off
  Eigen::VectorXd guess = Eigen::VectorXd::Zero(18);
  guess.segment<6>(0) << 0, 0, 0, 0, 0, 0.3;
  guess.segment<6>(6) << 0.048, 0.015, 0, 0, 0, -0.3;
  guess.segment<6>(12) << 0.24, -0.01, 0, 0, 0, 0;
  BatchInputs chained = in;
  chained.guess = guess;
  BatchOptions opt;
  opt.guess = BatchGuess::Chain;
  opt.threads = 1;
  const BatchResult chain = BatchSolver<RuntimeSystem>(sys, opt).solve(chained);
  REQUIRE(chain.succeeded() == N);
  in.guesses = chain.q;
  in.guesses.array() += 1e-3;

  opencl::DeviceBatchSolver<RuntimeSystem> dev(sys, rt);
  const BatchResult plain = dev.solve(in);
  CHECK(plain.succeeded() == N);
  CHECK(dev.timing().hostPoses == 0);
  CHECK(worstDeviceVsCpu(plain, BatchSolver<RuntimeSystem>(sys).solve(in)) < 1e-10);
  CHECK_THAT(dev.source(), Catch::Contains("// RotationDriver 'crank drive' (ground - crank)"));

  // crank radius, rod length and slider offset vary (one model number each); variant 9 cannot be
  // made, variant 13 has another structure (a Cardan321 slider), variant 21's rod cannot reach the line
  const auto geometry = [&](Eigen::Index k) {
    const double s = static_cast<double>(k % 7) - 3.0;
    return std::array<double, 3>{r * (1.0 + 0.01 * s), l * (1.0 - 0.005 * s), e + 0.001 * s};
  };
  const BatchVariants<RuntimeSystem> variants(N, [&](Eigen::Index k) {
    if (k == 9) throw std::runtime_error("no such drawing revision");
    const std::array<double, 3> g = geometry(k);
    if (k == 21) return sliderCrank(g[0], 0.02, g[2]);
    if (k == 13) {
      RuntimeSystem other;
      const EulerAxes cardan = EulerAxes::parse("Cardan123");
      other.addBody("crank", cardan);
      other.addBody("rod", cardan);
      other.addBody("slider", EulerAxes::parse("Cardan321"));
      return other;
    }
    return sliderCrank(g[0], g[1], g[2]);
  });
  const BatchResult d = dev.solve(in, variants);
  const BatchResult c = BatchSolver<RuntimeSystem>(sys).solve(in, variants);
  REQUIRE(d.error.empty());
  REQUIRE(d.size() == N);
  CHECK(d.failed() == 3);
  CHECK(dev.variantNumbers() == 3);
  CHECK_THAT(dev.variantSource(), Catch::Contains("geo[2]") && !Catch::Contains("geo[3]"));
  CHECK_THAT(dev.source(), Catch::Contains("#define MBKIN_NG 0\n"));
  CHECK(d.status[9] == Status::InvalidInput);
  CHECK_THAT(d.messages[9], Catch::Contains("no such drawing revision"));
  CHECK(d.status[13] == Status::InvalidInput);
  CHECK_THAT(d.messages[13], Catch::Contains("other bodies or constraints"));
  CHECK(d.status[21] != Status::Success);
  const double worst = worstDeviceVsCpu(d, c);
  CHECK(worst < 1e-10);
  CHECK((d.q - plain.q).lpNorm<Eigen::Infinity>() > 1e-4);  // the variants did move the poses
  CHECK(dev.timing().hostPoses <= 4);
  WARN("slider-crank over " << N << " variants: worst relative difference device vs CPU " << worst);
}

TEST_CASE("OpenCL batch on a RuntimeSystem: a constraint without a device form is refused by name",
          "[batch][opencl][runtime]") {
  MBKIN_RUNTIME_DEVICE_OR_SKIP(rt);
  const auto refusal = [&](const RuntimeSystem& s) {
    try {
      opencl::DeviceBatchSolver<RuntimeSystem> dev(s, rt);
    } catch (const ModelError& x) {
      return std::string(x.what());
    }
    return std::string("(accepted)");
  };
  // the message names the constraint, and says what to do: the CPU batch, or the shape into the list
  const auto checkWords = [](const std::string& message, const std::string& label) {
    INFO(message);
    for (const char* w : {"mbkin::opencl::DeviceBatchSolver", "has no device form", "CPU BatchSolver",
                          "opencl::DeviceShapes", "docs/extending.md"})
      CHECK_THAT(message, Catch::Contains(w));
    CHECK_THAT(message, Catch::Contains(label));
  };

  // a shape of one's own in place of the slider-crank's universal joint's dot-1 (the system stays 18 x 18)
  RuntimeSystem own;
  {
    const EulerAxes cardan = EulerAxes::parse("Cardan123");
    const auto crank = own.addBody("crank", cardan);
    const auto rod = own.addBody("rod", cardan);
    const auto slider = own.addBody("slider", cardan);
    const auto ground = RuntimeSystem::ground();
    const Vec3 o = Vec3::Zero();
    own.add(shapes::Revolute(o, o, axisZ, axisZ), ground, crank, "crank pin");
    own.add(shapes::Spherical(Vec3(0.05, 0, 0), o), crank, rod, "crank ball");
    own.add(shapes::Spherical(Vec3(0.2, 0, 0), o), rod, slider, "rod ball");
    own.add(OwnDot1(axisY, axisZ), rod, slider, "rod cross");
    own.add(shapes::Translational(Vec3(0, -0.01, 0), o, axisX, axisX, perpendicular(axisX), perpendicular(axisX)),
            ground, slider, "slider guide");
    own.add(shapes::RotationDriver<AnyTimeFunction>(axisZ, perpendicular(axisZ), perpendicular(axisZ),
                                                    AnyTimeFunction(linear(0.3, 2.0))),
            ground, crank, "crank drive");
  }
  checkWords(refusal(own), "constraint 3, OwnDot1 'rod cross' (rod - slider)");
  // the CPU batch solves it (what the message advises)
  BatchInputs one;
  one.times = Eigen::VectorXd::Constant(1, 0.0);
  one.guess = Eigen::VectorXd::Zero(18);
  one.guess.segment<6>(0) << 0, 0, 0, 0, 0, 0.3;
  one.guess.segment<6>(6) << 0.048, 0.015, 0, 0, 0, -0.3;
  one.guess.segment<6>(12) << 0.24, -0.01, 0, 0, 0, 0;
  CHECK(BatchSolver<RuntimeSystem>(own).solve(one).succeeded() == 1);

  // a driver whose law is a function of one's own (not wrapped in AnyTimeFunction)
  RuntimeSystem law = sliderCrank(0.05, 0.2, 0.01);
  RuntimeSystem lawed;
  {
    const EulerAxes cardan = EulerAxes::parse("Cardan123");
    const auto crank = lawed.addBody("crank", cardan);
    lawed.add(shapes::Revolute(Vec3::Zero(), Vec3::Zero(), axisZ, axisZ), RuntimeSystem::ground(), crank, "pin");
    lawed.add(shapes::RotationDriver<UserFunction<TimeValue (*)(double)>>(
                  axisZ, perpendicular(axisZ), perpendicular(axisZ),
                  timeFunction(+[](double t) { return TimeValue{t, 1.0, 0.0}; })),
              RuntimeSystem::ground(), crank, "own law");
  }
  const std::string lawWords = refusal(lawed);
  checkWords(lawWords, "constraint 1, RotationDriver 'own law' (ground - crank)");
  CHECK_THAT(lawWords, Catch::Contains("AnyTimeFunction"));
  CHECK(refusal(law) == "(accepted)");

  // a constraint object with an evaluate() of its own
  RuntimeSystem hand;
  const auto block = hand.addBody("block");
  hand.addConstraint(HandLock(Ground{}, Body<0>{}).named("vice"), RuntimeSystem::ground(), block);
  checkWords(refusal(hand), "constraint 0, HandLock 'vice' (ground - block)");
  WARN(refusal(own));
}

#else

TEST_CASE("OpenCL batch on a RuntimeSystem: not built (mbkin::opencl is off)", "[batch][opencl][runtime]") {
  WARN("mbkin::opencl is off: the OpenCL batch path on run-time systems is not tested in this build");
}

#endif
