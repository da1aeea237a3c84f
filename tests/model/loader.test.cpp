// Model files (mbkin/model/model.hpp) against independent oracles: the shipped four-bar and
// slider-crank files solved over time against their closed forms (tests/support/mechanisms.hpp);
// the same files, and one with every joint and driver type, against the C++ models built with the
// class templates (the same Phi and Phi_q to the last bit); a comment-laden file and a spline read
// from a table file; and every class of bad input rejected with the file, the pointer and the cause.

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include <mbkin/model/model.hpp>
#include <mbkin/model/write.hpp>
#include <mbkin/system/runtime_system.hpp>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {

const std::string kTests = MBKIN_TESTS_DIR;
const std::string kModels = kTests + "/../models";
const std::string kData = kTests + "/model/data";

std::string readText(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The shipped four-bar as a JSON value, to edit into bad variants.
nlohmann::json fourBarJson() {
  return nlohmann::json::parse(readText(kModels + "/fourbar.json"), nullptr, true, /*ignore_comments=*/true);
}

// The ModelFileError that parsing \p text as \p source throws ("" when it does not throw).
ModelFileError errorOf(const std::string& text, const std::string& source = "fourbar.json") {
  try {
    (void)parseModel(text, source);
  } catch (const ModelFileError& e) {
    return e;
  }
  FAIL("no ModelFileError for " << text.substr(0, 200));
  return ModelFileError("", "", "");
}
ModelFileError errorOfJson(const nlohmann::json& j, const std::string& source = "fourbar.json") {
  return errorOf(j.dump(2), source);
}

// Phi and Phi_q of two run-time systems at the same pose, for exact comparison.
void requireSameRows(const RuntimeSystem& a, const RuntimeSystem& b, double t, unsigned seed) {
  REQUIRE(a.coordinates() == b.coordinates());
  REQUIRE(a.equations() == b.equations());
  REQUIRE(a.driverEquations() == b.driverEquations());
  Eigen::VectorXd q(a.coordinates());
  for (int k = 0; k < q.size(); ++k) q[k] = 0.4 * std::sin(1.3 * k + seed) + 0.1 * std::cos(0.7 * k * seed);
  RuntimeSystem::Data da(a), db(b);
  a.evaluate(q, t, kEvalPhi | kEvalJacobian | kEvalNu, da);
  b.evaluate(q, t, kEvalPhi | kEvalJacobian | kEvalNu, db);
  CAPTURE(seed, t);
  CHECK(da.phi == db.phi);
  CHECK(da.J == db.J);
  CHECK(da.nu == db.nu);
  for (int k = 0; k < a.constraintCount(); ++k) {
    CHECK(std::string(a.kind(k)) == b.kind(k));
    CHECK(a.name(k) == b.name(k));
    CHECK(a.bodiesOf(k) == b.bodiesOf(k));
  }
}

// The same at a tolerance: for a system written out and read back, whose axes were normalized
// twice and whose references were rebuilt from them (a few units in the last place).
void requireCloseRows(const RuntimeSystem& a, const RuntimeSystem& b, double t, unsigned seed) {
  REQUIRE(a.coordinates() == b.coordinates());
  REQUIRE(a.equations() == b.equations());
  Eigen::VectorXd q(a.coordinates()), qd(a.coordinates());
  for (int k = 0; k < q.size(); ++k) {
    q[k] = 0.4 * std::sin(1.3 * k + seed) + 0.1 * std::cos(0.7 * k * seed);
    qd[k] = 0.3 * std::cos(0.9 * k + seed);
  }
  RuntimeSystem::Data da(a), db(b);
  a.evaluate(q, qd, t, kEvalAll, da);
  b.evaluate(q, qd, t, kEvalAll, db);
  CAPTURE(seed, t);
  CHECK((da.phi - db.phi).lpNorm<Eigen::Infinity>() <= 1e-14);
  CHECK((da.J - db.J).lpNorm<Eigen::Infinity>() <= 1e-14);
  CHECK((da.nu - db.nu).lpNorm<Eigen::Infinity>() <= 1e-14);
  CHECK((da.gamma - db.gamma).lpNorm<Eigen::Infinity>() <= 1e-13);
  for (int k = 0; k < a.constraintCount(); ++k) {
    CHECK(std::string(a.kind(k)) == b.kind(k));
    CHECK(a.name(k) == b.name(k));
    CHECK(a.bodiesOf(k) == b.bodiesOf(k));
  }
}

}  // namespace

TEST_CASE("model files: the four-bar file follows Freudenstein's closed form", "[model]") {
  const Model m = loadModel(kModels + "/fourbar.json");
  CHECK(m.name == "four-bar");
  CHECK(m.t0 == 0.0);
  CHECK(m.system.counts() == "3 bodies (18 coordinates), 18 equations (17 of joints, 1 of drivers)");
  REQUIRE(m.guess.size() == 18);
  CHECK(m.guess[5] == 0.5);
  CHECK(m.guess[6] == 0.044);
  CHECK(m.system.sequence(1) == EulerAxes::parse("Cardan123"));

  const FourBarGeometry g;
  const Linear theta = linear(0.5, 10.0);
  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);
  const SimulationResult run = solver.simulate(m.guess, TimeGrid{m.t0, 0.6, 0.01});
  REQUIRE(run);
  REQUIRE(run.steps.size() == 61);
  double err = 0.0, errRate = 0.0;
  for (const State& s : run.steps) {
    const TimeValue th = theta(s.t);
    const FourBarExact x = fourBarExact(g, th);
    err = std::max({err, std::abs(wrapAngle(s.q[5] - th.f)), std::abs(wrapAngle(s.q[11] - x.th3)),
                    std::abs(wrapAngle(s.q[17] - x.th4)), std::abs(s.q[6] - g.a * std::cos(th.f)),
                    std::abs(s.q[7] - g.a * std::sin(th.f))});
    errRate = std::max({errRate, std::abs(s.qd[11] - x.w3), std::abs(s.qd[17] - x.w4)});
  }
  CAPTURE(err, errRate);
  CHECK(err < 1e-10);
  CHECK(errRate < 1e-9);
}

TEST_CASE("model files: the slider-crank file follows its closed form", "[model]") {
  const Model m = loadModel(kModels + "/slider_crank.json");
  const SliderCrankGeometry g;
  const Linear theta = linear(0.3, 1.0);
  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);
  const SimulationResult run = solver.simulate(m.guess, TimeGrid{m.t0, 2.0, 0.05});
  REQUIRE(run);
  double err = 0.0;
  for (const State& s : run.steps) {
    const SliderCrankExact x = sliderCrankExact(g, theta(s.t));
    err = std::max({err, std::abs(s.q[12] - x.x), std::abs(wrapAngle(s.q[11] - x.psi)), std::abs(s.q[13] + g.e)});
  }
  CAPTURE(err);
  CHECK(err < 1e-10);
}

TEST_CASE("model files: the shipped files give the C++ models' rows exactly", "[model]") {
  const Model fourBar = loadModel(kModels + "/fourbar.json");
  const RuntimeSystem fourBarCpp = toRuntimeSystem(makeFourBar(FourBarGeometry{}, linear(0.5, 10.0)));
  const Model sliderCrank = loadModel(kModels + "/slider_crank.json");
  const RuntimeSystem sliderCrankCpp = toRuntimeSystem(makeSliderCrank(SliderCrankGeometry{}, linear(0.3, 1.0)));
  for (unsigned seed : {1u, 2u, 7u}) {
    requireSameRows(fourBar.system, fourBarCpp, 0.37 * seed, seed);
    requireSameRows(sliderCrank.system, sliderCrankCpp, 0.37 * seed, seed);
  }
}

TEST_CASE("model files: every joint and driver type gives the rows of its C++ class template", "[model]") {
  // 9 bodies, 54 equations: every type once (defaults left out where C++ has them), some twice
  const std::string text = R"({
    "bodies": [ {"name": "a"}, {"name": "b", "euler": "Cardan123"}, {"name": "c", "euler": "321"},
                {"name": "d"}, {"name": "e", "euler": "Euler323"}, {"name": "f"}, {"name": "g"}, {"name": "h"},
                {"name": "k", "euler": "Cardan123"} ],
    "joints": [
      {"type": "Revolute", "name": "R", "i": "ground", "j": "a", "si": [0.1, 0.2, 0.3], "sj": [0, -0.1, 0.2],
       "hi": [0, 0.6, 0.8], "hj": [1, 2, 3]},
      {"type": "Universal", "name": "U", "i": "a", "j": "b", "si": [0.3, 0, 0], "sj": [0, 0.2, 0],
       "hi": [0, 1, 0], "hj": [0, 0, 2]},
      {"type": "Cylindrical", "name": "C", "i": "b", "j": "c", "si": [0.1, 0, 0.1], "sj": [0, 0, 0],
       "hi": [1, 1, 0], "hj": [0, 1, 1]},
      {"type": "Translational", "name": "T", "i": "ground", "j": "c", "si": [0, 0.5, 0], "sj": [0.1, 0, 0],
       "hi": [1, 0, 0], "hj": [0, 1, 0]},
      {"type": "Translational", "name": "T2", "i": "c", "j": "d", "si": [0, 0, 0], "sj": [0, 0, 0],
       "hi": [0, 0, 1], "hj": [0, 0, 1], "ri": [1, 0, 0], "rj": [0, 1, 0]},
      {"type": "Fixed", "name": "F", "i": "d", "j": "e", "si": [0.2, 0, 0], "sj": [0, 0.1, 0]},
      {"type": "Fixed", "name": "F2", "i": "ground", "j": "h", "si": [0, 0, 0], "sj": [0, 0, 0],
       "Ci": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "Cj": [[1, 0, 0], [0, 0, -1], [0, 1, 0]]},
      {"type": "Planar", "name": "P", "i": "e", "j": "g", "si": [0, 0, 0.1], "sj": [0.1, 0, 0],
       "hi": [0, 0, 1], "hj": [0, 1, 0]},
      {"type": "Gear", "name": "G", "i": "a", "j": "b", "ratio": -2.5},
      {"type": "Gear", "name": "G2", "i": "b", "j": "c", "ratio": 1.5, "phase": 0.25},
      {"type": "RackPinion", "name": "RP", "i": "a", "j": "c", "ratio": 0.05, "u": [1, 0, 0]},
      {"type": "RackPinion", "name": "RP2", "i": "a", "j": "d", "ratio": 0.03, "u": [0, 1, 1], "phase": -0.1},
      {"type": "Spherical", "name": "S", "i": "f", "j": "k", "si": [0.1, 0.1, 0], "sj": [0, 0, 0.3]},
      {"type": "Distance", "name": "D", "i": "ground", "j": "g", "si": [1, 0, 0], "sj": [0, 0, 0], "length": 0.75},
      {"type": "Dot1", "name": "d1", "i": "a", "j": "g", "ai": [1, 0, 0], "aj": [0, 1, 0]},
      {"type": "Dot2", "name": "d2", "i": "b", "j": "g", "ai": [0, 0, 1], "si": [0, 0.1, 0], "sj": [0.2, 0, 0]}
    ],
    "drivers": [
      {"type": "RotationDriver", "name": "rot", "i": "ground", "j": "a", "hi": [0, 0.6, 0.8], "hj": [1, 2, 3],
       "law": {"type": "harmonic", "amplitude": 0.2, "omega": 3, "phase": 0.1}},
      {"type": "RotationDriver", "name": "rot2", "i": "a", "j": "b", "hi": [0, 0, 1],
       "law": {"type": "smoothStep", "t0": 0, "f0": 0.1, "t1": 2, "f1": 1.1}},
      {"type": "RotationDriver", "name": "rot3", "i": "b", "j": "e", "hi": [0, 0, 1], "fi": [1, 1, 0], "fj": [0, 1, 0],
       "law": {"type": "polynomial", "coefficients": [0.1, 0.2, -0.3]}},
      {"type": "DistanceDriver", "name": "dd", "i": "ground", "j": "d", "si": [0, 0, 0], "sj": [0.1, 0, 0],
       "law": {"type": "cubicSpline", "times": [0, 1, 2], "values": [1, 1.2, 1.1], "end": "natural"}},
      {"type": "CoordinateDriver", "name": "cd", "body": "f", "coordinate": "phi2",
       "law": {"type": "constant", "value": 0.3}},
      {"type": "CoordinateDriver", "name": "cd2", "body": "g", "coordinate": "y",
       "law": {"type": "cubicSpline", "times": [0, 2], "values": [0, 1], "slopes": [0.5, 0]}}
    ]
  })";
  const Model m = parseModel(text, "all_types.json");
  CHECK(m.name == "all_types");
  REQUIRE(m.system.determined());

  const Ground ground;
  const Body<0, Euler313> a;
  const Body<1, Cardan123> b;
  const Body<2, Cardan321> c;
  const Body<3, Euler313> d;
  const Body<4, EulerSequence<2, 1, 2>> e;  // Euler 3-2-3
  const Body<5, Euler313> f;
  const Body<6, Euler313> g;
  const Body<7, Euler313> h;
  const Body<8, Cardan123> k;
  Mat3 ci, cj;
  ci << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  cj << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const auto sys = makeSystem(
      Revolute(ground, a, {0.1, 0.2, 0.3}, {0, -0.1, 0.2}, {0, 0.6, 0.8}, {1, 2, 3}).named("R"),
      Universal(a, b, {0.3, 0, 0}, {0, 0.2, 0}, {0, 1, 0}, {0, 0, 2}).named("U"),
      Cylindrical(b, c, {0.1, 0, 0.1}, {0, 0, 0}, {1, 1, 0}, {0, 1, 1}).named("C"),
      Translational(ground, c, {0, 0.5, 0}, {0.1, 0, 0}, {1, 0, 0}, {0, 1, 0}).named("T"),
      Translational(c, d, {0, 0, 0}, {0, 0, 0}, {0, 0, 1}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}).named("T2"),
      Fixed(d, e, {0.2, 0, 0}, {0, 0.1, 0}).named("F"),
      Fixed(ground, h, {0, 0, 0}, {0, 0, 0}, ci, cj).named("F2"),
      Planar(e, g, {0, 0, 0.1}, {0.1, 0, 0}, {0, 0, 1}, {0, 1, 0}).named("P"),
      Gear(a, b, -2.5).named("G"), Gear(b, c, 1.5, 0.25).named("G2"),
      RackPinion(a, c, 0.05, {1, 0, 0}).named("RP"), RackPinion(a, d, 0.03, {0, 1, 1}, -0.1).named("RP2"),
      Spherical(f, k, {0.1, 0.1, 0}, {0, 0, 0.3}).named("S"),
      Distance(ground, g, {1, 0, 0}, {0, 0, 0}, 0.75).named("D"),
      Dot1(a, g, {1, 0, 0}, {0, 1, 0}).named("d1"), Dot2(b, g, {0, 0, 1}, {0, 0.1, 0}, {0.2, 0, 0}).named("d2"),
      RotationDriver(ground, a, {0, 0.6, 0.8}, {1, 2, 3}, harmonic(0.2, 3, 0.1)).named("rot"),
      RotationDriver(a, b, {0, 0, 1}, smoothStep(0, 0.1, 2, 1.1)).named("rot2"),
      RotationDriver(b, e, {0, 0, 1}, {1, 1, 0}, {0, 1, 0}, polynomial({0.1, 0.2, -0.3})).named("rot3"),
      DistanceDriver(ground, d, {0, 0, 0}, {0.1, 0, 0}, cubicSpline({0, 1, 2}, {1, 1.2, 1.1}, SplineEnd::natural())).named("dd"),
      CoordinateDriver(f, Coordinate::phi2, constant(0.3)).named("cd"),
      CoordinateDriver(g, Coordinate::y, cubicSpline({0, 2}, {0, 1}, SplineEnd::clamped(0.5, 0))).named("cd2"));
  const RuntimeSystem cpp = toRuntimeSystem(sys);
  for (unsigned seed : {1u, 3u, 5u}) requireSameRows(m.system, cpp, 0.3 * seed, seed);
  for (int n = 0; n < 9; ++n) CHECK(m.system.sequence(n) == cpp.sequence(n));

  // and the C++ system written out by modelJson() reads back as the same mechanism
  ModelWriteOptions o;
  o.bodyNames = {"a", "b", "c", "d", "e", "f", "g", "h", "k"};
  const nlohmann::ordered_json written = modelJson(sys, Eigen::VectorXd(), o);
  const Model back = parseModel(written.dump(2), "written.json");
  REQUIRE(back.system.determined());
  for (unsigned seed : {1u, 3u, 5u}) requireCloseRows(back.system, cpp, 0.3 * seed, seed);
  for (int n = 0; n < 9; ++n) CHECK(back.system.sequence(n) == cpp.sequence(n));
  // an input(k) law is written as the "input" law and reads back as one
  const auto driven = makeSystem(Revolute(ground, a, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                                 RotationDriver(ground, a, axisZ, input(2, 0.4)).named("motor"));
  const nlohmann::ordered_json dj = modelJson(driven, Eigen::VectorXd());
  CHECK(dj["drivers"][0]["law"] == nlohmann::ordered_json({{"type", "input"}, {"slot", 2}, {"fallback", 0.4}}));
  const Model dm = parseModel(dj.dump(), "driven.json");
  requireCloseRows(dm.system, toRuntimeSystem(driven), 0.5, 7u);
  // a law without a model-file form is refused by name
  const auto user = makeSystem(Revolute(ground, a, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ),
                               RotationDriver(ground, a, axisZ, timeFunction([](double t) { return TimeValue{t, 1, 0}; })));
  CHECK_THROWS_WITH(modelJson(user, Eigen::VectorXd()), Contains("no model-file form"));
}

TEST_CASE("model files: comments and the free keys are allowed everywhere", "[model]") {
  const Model commented = loadModel(kData + "/commented.json");
  const Model plain = loadModel(kModels + "/fourbar.json");
  CHECK(commented.name == "four-bar (commented)");
  CHECK(commented.guess == plain.guess);
  CHECK(commented.t0 == 0.0);
  requireSameRows(commented.system, plain.system, 0.2, 4u);
}

TEST_CASE("model files: a spline read from a table file drives the four-bar", "[model]") {
  const Model m = loadModel(kData + "/spline_table.json");
  // the oracle: the same knots given to cubicSpline in C++, and the closed form at its angle
  const CubicSpline theta = cubicSpline({0.0, 0.2, 0.5, 0.8, 1.0}, {0.5, 0.9, 1.6, 2.0, 2.8}, SplineEnd::clamped(0.5, -1.0));
  const FourBarGeometry g;
  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);
  const SimulationResult run = solver.simulate(m.guess, TimeGrid{0.0, 1.0, 0.01});
  REQUIRE(run);
  double err = 0.0;
  for (const State& s : run.steps) {
    const TimeValue th = theta(s.t);
    const FourBarExact x = fourBarExact(g, th);
    err = std::max({err, std::abs(wrapAngle(s.q[5] - th.f)), std::abs(wrapAngle(s.q[17] - x.th4)),
                    std::abs(s.qd[5] - th.df)});
  }
  CAPTURE(err);
  CHECK(err < 1e-10);
}

TEST_CASE("model files: syntax errors name the line and column", "[model]") {
  const std::string text = "{\n  \"name\": \"x\",\n  \"bodies\": [\n    { \"name\": \"crank\" },\n    { \"name\" \"rod\" }\n  ]\n}\n";
  const ModelFileError e = errorOf(text, "bad.json");
  CHECK(e.line() == 5);
  CHECK(e.column() == 18);  // the last character nlohmann read: the end of the unexpected "rod"
  CHECK(e.pointer().empty());
  CHECK_THAT(e.what(), Contains("bad.json:5:18: syntax error: ") && Contains("while parsing object"));
  // an unterminated file: the position is its end
  const ModelFileError end = errorOf("{\n  \"bodies\": [\n", "cut.json");
  CHECK(end.line() == 3);
  CHECK_THAT(end.what(), Contains("cut.json:3:") && Contains("syntax error"));
  // a number no double holds
  CHECK_THAT(errorOf("{\"t0\": 1e400}").what(), Contains("fourbar.json: invalid JSON") && Contains("1e400"));
  // a key given twice would silently keep the last
  CHECK_THAT(errorOf("{\"bodies\": [{\"name\": \"a\", \"euler\": \"313\", \"euler\": \"123\"}]}").what(),
             Contains("fourbar.json: /bodies/0/euler: the field \"euler\" is given twice"));
}

TEST_CASE("model files: a vector that is not 3 finite numbers", "[model]") {
  nlohmann::json j = fourBarJson();
  j["joints"][2]["hi"] = "z";
  CHECK(std::string(errorOfJson(j).what()) ==
        "fourbar.json: /joints/2/hi: a Universal's axis \"hi\" must be 3 finite numbers (a direction, any length), "
        "got \"z\"");
  j = fourBarJson();
  j["joints"][1]["si"] = {0.05, 0};
  const ModelFileError e = errorOfJson(j);
  CHECK(e.file() == "fourbar.json");
  CHECK(e.pointer() == "/joints/1/si");
  CHECK_THAT(e.cause(), Contains("a Spherical's point \"si\" must be 3 finite numbers (m), got [0.05,0]"));
  j = fourBarJson();
  j["bodies"][0]["angles"] = {0, "a", 0};
  CHECK_THAT(errorOfJson(j).what(), Contains("/bodies/0/angles: body \"crank\"'s \"angles\" must be 3 finite numbers (rad), got [0,\"a\",0]"));
}

TEST_CASE("model files: unknown fields are named with the known ones", "[model]") {
  nlohmann::json j = fourBarJson();
  j["joints"][0]["hii"] = j["joints"][0]["hi"];
  j["joints"][0].erase("hi");
  const ModelFileError e = errorOfJson(j);
  CHECK(e.pointer() == "/joints/0/hii");
  CHECK_THAT(e.what(), Contains("fourbar.json: /joints/0/hii: unknown field \"hii\" in a Revolute (did you mean "
                                "\"hi\"?); its fields are \"type\", \"name\", \"i\", \"j\", \"si\", \"sj\", \"hi\" and \"hj\""));
  j = fourBarJson();
  j["bodys"] = j["bodies"];
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /bodys: unknown field \"bodys\" in the model (did you mean "
                                         "\"bodies\"?)"));
  j = fourBarJson();
  j["drivers"][0]["law"]["slope"] = 1.0;
  CHECK_THAT(errorOfJson(j).what(), Contains("/drivers/0/law/slope: unknown field \"slope\" in a linear law") &&
                                    Contains("\"f0\" and \"rate\""));
}

TEST_CASE("model files: missing fields and wrong types", "[model]") {
  nlohmann::json j = fourBarJson();
  j["joints"][3].erase("hj");
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /joints/3: a Revolute needs the axis \"hj\""));
  j = fourBarJson();
  j.erase("bodies");
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: the model needs the field \"bodies\""));
  j = fourBarJson();
  j["drivers"][0].erase("law");
  CHECK_THAT(errorOfJson(j).what(), Contains("/drivers/0: a RotationDriver needs the field \"law\""));
  j = fourBarJson();
  j["drivers"][0]["law"].erase("rate");
  CHECK_THAT(errorOfJson(j).what(), Contains("/drivers/0/law: a linear law needs the field \"rate\""));
  j = fourBarJson();
  j["bodies"][1]["name"] = 3;
  CHECK_THAT(errorOfJson(j).what(), Contains("/bodies/1/name: a body's \"name\" must be a string, got 3"));
  j = fourBarJson();
  j["joints"] = {{"type", "Revolute"}};
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /joints: \"joints\" must be a list"));
  j = fourBarJson();
  j["drivers"][0]["law"]["f0"] = "0.5";
  CHECK_THAT(errorOfJson(j).what(), Contains("/drivers/0/law/f0: a linear law's \"f0\" (the value at t = 0) must be a "
                                         "finite number, got \"0.5\""));
  CHECK_THAT(errorOf("[1, 2]").what(), Contains("fourbar.json: a model file must be an object"));
}

TEST_CASE("model files: unknown joint, driver and law types list the known ones", "[model]") {
  nlohmann::json j = fourBarJson();
  j["joints"][0]["type"] = "Revolut";
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /joints/0/type: unknown joint type \"Revolut\" (did you "
                                         "mean \"Revolute\"?)") &&
                                    Contains("\"Dot1\" and \"Dot2\""));
  j = fourBarJson();
  j["drivers"][0]["type"] = "Revolute";
  CHECK_THAT(errorOfJson(j).what(), Contains("/drivers/0/type: unknown driver type \"Revolute\" (\"Revolute\" is a "
                                         "joint: list it under \"joints\")") &&
                                    Contains("\"RotationDriver\", \"DistanceDriver\" and \"CoordinateDriver\""));
  j = fourBarJson();
  j["drivers"][0]["law"]["type"] = "ramp";
  CHECK_THAT(errorOfJson(j).what(), Contains("/drivers/0/law/type: unknown law type \"ramp\"; the types are "
                                         "\"constant\", \"linear\", \"polynomial\", \"smoothStep\", \"harmonic\", "
                                         "\"cubicSpline\" and \"input\""));
}

TEST_CASE("model files: bodies by name", "[model]") {
  nlohmann::json j = fourBarJson();
  j["joints"][1]["j"] = "coupeler";
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /joints/1/j: no body named \"coupeler\" (did you mean "
                                         "\"coupler\"?); the bodies are \"crank\", \"coupler\", \"rocker\" and "
                                         "\"ground\""));
  j = fourBarJson();
  j["bodies"][2]["name"] = "crank";
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /bodies/2/name: there is already a body named \"crank\" "
                                         "(/bodies/0)"));
  j = fourBarJson();
  j["bodies"][0]["name"] = "ground";
  CHECK_THAT(errorOfJson(j).what(), Contains("/bodies/0/name: \"ground\" names the fixed frame"));
  j = fourBarJson();
  j["bodies"][0]["euler"] = "Cardan121";
  CHECK_THAT(errorOfJson(j).what(), Contains("/bodies/0/euler: ") && Contains("is not an Euler sequence"));
  j = fourBarJson();
  j["joints"][1]["j"] = "crank";
  CHECK_THAT(errorOfJson(j).what(), Contains("/joints/1/j: a Spherical joins \"crank\" to itself"));
  j = fourBarJson();
  j["joints"][3]["name"] = "crank pin";
  CHECK_THAT(errorOfJson(j).what(), Contains("/joints/3/name: there is already a joint or driver named \"crank pin\" "
                                         "(/joints/0)"));
}

TEST_CASE("model files: units other than SI are refused", "[model]") {
  nlohmann::json j = fourBarJson();
  j["units"] = "mm";
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /units: the units must be \"SI\" (m, rad, s), got \"mm\""));
}

TEST_CASE("model files: a shape's or a law's own check is reported at its pointer", "[model]") {
  nlohmann::json j = fourBarJson();
  j["joints"][0]["hi"] = {0, 0, 0};
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: /joints/0: mbkin::Revolute") && Contains("axis h_i"));
  j = fourBarJson();
  j["drivers"][0]["law"] = {{"type", "smoothStep"}, {"t0", 1.0}, {"f0", 0.0}, {"t1", 0.5}, {"f1", 1.0}};
  const ModelFileError e = errorOfJson(j);
  CHECK(e.pointer() == "/drivers/0/law");
  CHECK_THAT(e.cause(), Contains("smoothStep: t1 must be greater than t0"));
  j = fourBarJson();
  j["drivers"][0]["law"] = {{"type", "cubicSpline"}, {"times", {0.0, 0.5, 0.4}}, {"values", {0.0, 1.0, 2.0}}};
  CHECK_THAT(errorOfJson(j).what(), Contains("/drivers/0/law/times/2: a cubicSpline law's times must increase"));
  j = fourBarJson();
  j["joints"][1] = {{"type", "Distance"}, {"i", "crank"}, {"j", "coupler"}, {"si", {0, 0, 0}}, {"sj", {0, 0, 0}},
                    {"length", -1.0}};
  CHECK_THAT(errorOfJson(j).what(), Contains("/joints/1/length: a Distance's \"length\" must be positive"));
}

TEST_CASE("model files: a mechanism that is not kinematically determined", "[model]") {
  nlohmann::json j = fourBarJson();
  j.erase("drivers");
  CHECK_THAT(errorOfJson(j).what(), Contains("fourbar.json: the mechanism is not kinematically determined: 3 bodies (18 "
                                         "coordinates), 17 equations (17 of joints, 0 of drivers); 1 more equation"));
  j = fourBarJson();
  j["drivers"].push_back(j["drivers"][0]);
  j["drivers"][1]["name"] = "second drive";
  CHECK_THAT(errorOfJson(j).what(), Contains("19 equations (17 of joints, 2 of drivers); 1 equation(s) too many"));
}

TEST_CASE("model files: table files: bad rows and times out of order are named by line", "[model]") {
  const std::string source = kData + "/table_errors.json";  // tables are read from its folder
  nlohmann::json j = fourBarJson();
  j["drivers"][0]["law"] = {{"type", "cubicSpline"}, {"file", "bad_row.csv"}, {"time", "t"}, {"column", "crank"}};
  ModelFileError e = errorOfJson(j, source);
  CHECK(e.pointer() == "/drivers/0/law/file");
  CHECK_THAT(e.what(), Contains(source + ": /drivers/0/law/file: bad_row.csv:3: \"abc\" in column \"crank\" is not "
                                         "a finite number"));
  j["drivers"][0]["law"]["file"] = "decreasing.csv";
  CHECK_THAT(errorOfJson(j, source).what(), Contains("decreasing.csv:4: time 0.3 does not come after 0.4 (line 3)"));
  j["drivers"][0]["law"]["file"] = "missing.csv";
  CHECK_THAT(errorOfJson(j, source).what(), Contains("/drivers/0/law/file: cannot read the table \"missing.csv\""));
  j["drivers"][0]["law"]["file"] = "crank_waypoints.csv";
  j["drivers"][0]["law"]["column"] = "crank angle";
  CHECK_THAT(errorOfJson(j, source).what(), Contains("/drivers/0/law/column: crank_waypoints.csv:2: no column \"crank "
                                                 "angle\" in the header row") &&
                                            Contains("the columns are \"t\", \"rocker\" and \"crank\""));
}

TEST_CASE("model files: an unreadable file", "[model]") {
  try {
    (void)loadModel(kData + "/no_such_file.json");
    FAIL("no error");
  } catch (const ModelFileError& e) {
    CHECK_THAT(e.what(), Contains("no_such_file.json: cannot open the file"));
  }
}
