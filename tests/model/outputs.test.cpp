// Named outputs of model files against closed forms: the shipped four-bar's crank, rocker and coupler
// (Freudenstein, tests/support/mechanisms.hpp) and the slider-crank's slide, crank and rod angles
// over a run; and bad output definitions refused with their pointer. `mbkin simulate`'s outputs.csv
// read back: tests/tools/simulate.test.cpp. The backhoe file's outputs against the C++
// example's own functions: backhoe.test.cpp.

#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {

const std::string kModels = std::string(MBKIN_TESTS_DIR) + "/../models";

// Every step's outputs, angles continued from the step before (as mbkin simulate writes them).
std::vector<std::vector<double>> outputRows(const Model& m, const SimulationResult& run) {
  std::vector<std::vector<double>> rows;
  for (const State& s : run.steps) {
    std::vector<double> r(static_cast<std::size_t>(m.outputs.columns()));
    m.outputs.evaluate(m.system, s.q, s.qd, s.qdd, r.data(), rows.empty() ? nullptr : rows.back().data());
    rows.push_back(std::move(r));
  }
  return rows;
}

std::map<std::string, std::size_t> columnsOf(const Outputs& o) {
  std::map<std::string, std::size_t> c;
  const std::vector<std::string> names = o.columnNames();
  for (std::size_t k = 0; k < names.size(); ++k) c[names[k]] = k;
  return c;
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ModelFileError outputError(const nlohmann::json& outputs) {
  nlohmann::json j = nlohmann::json::parse(readText(kModels + "/fourbar.json"), nullptr, true, true);
  j["outputs"] = outputs;
  try {
    (void)parseModel(j.dump(), "fourbar.json");
  } catch (const ModelFileError& e) {
    return e;
  }
  FAIL("no ModelFileError for outputs " << outputs.dump());
  return ModelFileError("", "", "");
}

}  // namespace

TEST_CASE("model outputs: the four-bar's angles, point and coupler length follow the closed form", "[model][outputs]") {
  const Model m = loadModel(kModels + "/fourbar.json");
  REQUIRE(m.outputs.size() == 4);
  const auto col = columnsOf(m.outputs);
  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);
  const SimulationResult run = solver.simulate(m.guess, TimeGrid{0.0, 1.0, 1e-3});  // more than a turn: 10.5 rad
  REQUIRE(run);
  const std::vector<std::vector<double>> rows = outputRows(m, run);
  const FourBarGeometry g;
  double crank = 0.0, rocker = 0.0, rates = 0.0, accelerations = 0.0, point = 0.0, length = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::vector<double>& r = rows[k];
    const TimeValue th{0.5 + 10.0 * run.steps[k].t, 10.0, 0.0};
    const FourBarExact x = fourBarExact(g, th);
    crank = std::max(crank, std::abs(r[col.at("crank angle")] - th.f));  // continuous: no wrapping
    rocker = std::max(rocker, std::abs(wrapAngle(r[col.at("rocker angle")] - x.th4)));
    rates = std::max({rates, std::abs(r[col.at("crank angle.rate")] - 10.0), std::abs(r[col.at("rocker angle.rate")] - x.w4)});
    accelerations = std::max({accelerations, std::abs(r[col.at("crank angle.acceleration")]),
                              std::abs(r[col.at("rocker angle.acceleration")] - x.a4)});
    // the coupler's middle: B + (b/2) e^{i th3}, B the crank pin
    const double px = g.a * std::cos(th.f) + 0.5 * g.b * std::cos(x.th3);
    const double py = g.a * std::sin(th.f) + 0.5 * g.b * std::sin(x.th3);
    const double vx = -g.a * std::sin(th.f) * th.df - 0.5 * g.b * std::sin(x.th3) * x.w3;
    point = std::max({point, std::abs(r[col.at("coupler mid.x")] - px), std::abs(r[col.at("coupler mid.y")] - py),
                      std::abs(r[col.at("coupler mid.z")]), std::abs(r[col.at("coupler mid.vx")] - vx)});
    length = std::max({length, std::abs(r[col.at("coupler length")] - g.b), std::abs(r[col.at("coupler length.rate")]),
                       std::abs(r[col.at("coupler length.acceleration")]) * 1e-3});
  }
  CAPTURE(crank, rocker, rates, accelerations, point, length);
  CHECK(rows.back()[col.at("crank angle")] > 10.0);  // turned on past pi, continuously
  CHECK(crank < 1e-12);
  CHECK(rocker < 1e-10);
  CHECK(rates < 1e-9);
  CHECK(accelerations < 1e-7);
  CHECK(point < 1e-10);
  CHECK(length < 1e-10);
}

TEST_CASE("model outputs: the slider-crank's slide and rod angle follow the closed form", "[model][outputs]") {
  const Model m = loadModel(kModels + "/slider_crank.json");
  const auto col = columnsOf(m.outputs);
  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);
  const SimulationResult run = solver.simulate(m.guess, TimeGrid{0.0, 7.0, 0.01});
  REQUIRE(run);
  const std::vector<std::vector<double>> rows = outputRows(m, run);
  const SliderCrankGeometry g;
  double slide = 0.0, slideRates = 0.0, rod = 0.0, rodRates = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::vector<double>& r = rows[k];
    const SliderCrankExact x = sliderCrankExact(g, TimeValue{0.3 + run.steps[k].t, 1.0, 0.0});
    slide = std::max(slide, std::abs(r[col.at("slider travel")] - x.x));
    slideRates = std::max({slideRates, std::abs(r[col.at("slider travel.rate")] - x.xd),
                           std::abs(r[col.at("slider travel.acceleration")] - x.xdd)});
    rod = std::max(rod, std::abs(r[col.at("rod angle")] - x.psi));
    rodRates = std::max({rodRates, std::abs(r[col.at("rod angle.rate")] - x.psid),
                         std::abs(r[col.at("rod angle.acceleration")] - x.psidd)});
  }
  CAPTURE(slide, slideRates, rod, rodRates);
  CHECK(slide < 1e-12);
  CHECK(slideRates < 1e-10);
  CHECK(rod < 1e-11);
  CHECK(rodRates < 1e-9);
}

TEST_CASE("model outputs: bad definitions are refused at their pointer", "[model][outputs]") {
  using nlohmann::json;
  const auto check = [](const json& outputs, const std::string& pointer, const std::string& cause) {
    const ModelFileError e = outputError(outputs);
    CAPTURE(e.what());
    CHECK(e.pointer() == pointer);
    CHECK_THAT(e.cause(), Contains(cause));
  };
  check(json::object(), "/outputs", "must be a list");
  check(json::array({{{"name", "a"}, {"type", "pointy"}}}), "/outputs/0/type",
        "unknown output type \"pointy\" (did you mean \"point\"?)");
  check(json::array({{{"name", "a"}, {"type", "point"}, {"body", "crank"}}}), "/outputs/0",
        "needs the point \"point\"");
  check(json::array({{{"name", "a"}, {"type", "point"}, {"body", "cronk"}, {"point", {0, 0, 0}}}}), "/outputs/0/body",
        "no body named \"cronk\" (did you mean \"crank\"?)");
  check(json::array({{{"name", "a,b"}, {"type", "point"}, {"body", "crank"}, {"point", {0, 0, 0}}}}), "/outputs/0/name",
        "without commas");
  check(json::array({{{"name", "a"}, {"type", "point"}, {"body", "crank"}, {"point", {0, 0, 0}}},
                     {{"name", "a"}, {"type", "point"}, {"body", "crank"}, {"point", {1, 0, 0}}}}),
        "/outputs/1/name", "already an output named \"a\"");
  check(json::array({{{"name", "a"}, {"type", "angle"}, {"joint", "crank pn"}}}), "/outputs/0/joint",
        "no joint or driver named \"crank pn\" (did you mean \"crank pin\"?)");
  check(json::array({{{"name", "a"}, {"type", "angle"}, {"joint", "coupler ball"}}}), "/outputs/0",
        "Spherical 'coupler ball' (crank - coupler) has no angle");
  check(json::array({{{"name", "a"}, {"type", "slide"}, {"joint", "crank pin"}}}), "/outputs/0", "has no slide");
  check(json::array({{{"name", "a"}, {"type", "angle"}, {"joint", "crank pin"}, {"hi", {0, 0, 1}}}}), "/outputs/0/hi",
        "unknown field \"hi\" in an angle output of a joint");
  check(json::array({{{"name", "a"}, {"type", "angle"}, {"i", "ground"}, {"j", "crank"}, {"hi", {0, 0, 1}},
                      {"fi", {0, 0, 3}}, {"fj", {1, 0, 0}}}}),
        "/outputs/0", "perpendicular to h_i");
  check(json::array({{{"name", "a"}, {"type", "distance"}, {"i", "crank"}, {"si", {0, 0, 0}}, {"j", "rocker"}}}),
        "/outputs/0", "needs the point \"sj\"");
}
