// models/backhoe.json against the C++ example it was written from: the file is what modelJson()
// writes for examples/backhoe's system (so the two cannot drift apart), and loaded as a
// RuntimeSystem it solves the digging cycle as the compile-time example does, step by step.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/model/write.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>

#include "backhoe_model.hpp"

using namespace mbkin;
using namespace mbkin::backhoe;

namespace {

const std::string kModelFile = std::string(MBKIN_TESTS_DIR) + "/../models/backhoe.json";

Eigen::VectorXd startGuess() {
  const Waypoint& w0 = diggingWaypoints().front();
  return initialGuess(w0.boom, w0.arm, w0.bucket);
}

/// What examples/backhoe writes in bucket_tip.csv, as named outputs: the bucket tip, the three
/// cylinders' pin-to-pin lengths (barrel origin to rod origin) and the boom, arm and bucket angles
/// (about the pins; the angles of the joints "boom foot pin", "arm pin" and "bucket pin").
Outputs exampleOutputs() {
  const RuntimeSystem rt = toRuntimeSystem(makeDiggingBackhoe());
  const auto joint = [&](const char* name) {
    const int k = rt.findConstraint(name);
    REQUIRE(k >= 0);
    return k;
  };
  Outputs o;
  o.addPoint("bucket tip", bucket.kId, inBody(geometry::kTip));
  const Vec3 origin(0.0, 0.0, 0.0);
  o.addDistance("boom cylinder length", boomBarrel.kId, origin, boomRod.kId, origin);
  o.addDistance("arm cylinder length", armBarrel.kId, origin, armRod.kId, origin);
  o.addDistance("bucket cylinder length", bucketBarrel.kId, origin, bucketRod.kId, origin);
  o.addJointAngle("boom angle", rt, joint("boom foot pin"));
  o.addJointAngle("arm angle", rt, joint("arm pin"));
  o.addJointAngle("bucket angle", rt, joint("bucket pin"));
  return o;
}

/// The backhoe example's system as a model file: what models/backhoe.json must hold.
nlohmann::ordered_json writtenBackhoe() {
  ModelWriteOptions o;
  o.name = "backhoe";
  o.description =
      "The backhoe excavator of examples/backhoe (docs/backhoe.md): 11 bodies, 66 coordinates, three "
      "hydraulic cylinders driven through the 10 s digging cycle, a four-bar bucket linkage. Written by "
      "mbkin::modelJson from examples/backhoe/backhoe_model.hpp (tests/model/backhoe.test.cpp checks that "
      "the two agree). The chassis is ground.";
  o.bodyNames = {"boom",      "arm",           "bucket",     "boom barrel", "boom rod", "arm barrel",
                 "arm rod",   "bucket barrel", "bucket rod", "H-link",      "side link"};
  o.outputs = exampleOutputs();
  return modelJson(makeDiggingBackhoe(), startGuess(), o);
}

}  // namespace

TEST_CASE("models/backhoe.json is the backhoe example's system, written out", "[model]") {
  const nlohmann::ordered_json written = writtenBackhoe();
  std::ifstream in(kModelFile);
  std::ostringstream text;
  text << in.rdbuf();
  const nlohmann::json expected = nlohmann::json::parse(written.dump());  // the doubles as the file holds them
  if (!in || nlohmann::json::parse(text.str(), nullptr, false, true) != expected) {
    const std::string fresh = (std::filesystem::temp_directory_path() / "mbkin-backhoe.json").string();
    writeModelFile(fresh, written);
    FAIL("models/backhoe.json differs from the C++ model (examples/backhoe/backhoe_model.hpp); the file the "
         "C++ model writes is "
         << fresh << ": copy it over models/backhoe.json if the change to the C++ model is meant");
  }
}

TEST_CASE("models/backhoe.json solves the digging cycle as the compile-time example does", "[model]") {
  const Model m = loadModel(kModelFile);
  CHECK(m.name == "backhoe");
  REQUIRE(m.system.bodyCount() == 11);
  REQUIRE(m.system.equations() == 66);
  REQUIRE(m.system.driverEquations() == 3);
  CHECK((m.guess - startGuess()).lpNorm<Eigen::Infinity>() == 0.0);

  const DiggingBackhoe sys = makeDiggingBackhoe();
  KinematicSolver<DiggingBackhoe, SparseLUPolicy> fixed(sys);
  KinematicSolver<RuntimeSystem, SparseLUPolicy> file(m.system);
  const TimeGrid grid{0.0, kCycleDuration, 1e-3};
  const SimulationResult a = fixed.simulate(startGuess(), grid);
  const SimulationResult b = file.simulate(m.guess, grid);
  REQUIRE(a);
  REQUIRE(b);
  REQUIRE(a.steps.size() == 10001);
  REQUIRE(b.steps.size() == a.steps.size());
  double dq = 0.0, dqd = 0.0, dqdd = 0.0;
  for (std::size_t k = 0; k < a.steps.size(); ++k) {
    dq = std::max(dq, (a.steps[k].q - b.steps[k].q).lpNorm<Eigen::Infinity>());
    dqd = std::max(dqd, (a.steps[k].qd - b.steps[k].qd).lpNorm<Eigen::Infinity>());
    dqdd = std::max(dqdd, (a.steps[k].qdd - b.steps[k].qdd).lpNorm<Eigen::Infinity>());
  }
  CAPTURE(dq, dqd, dqdd);
  CHECK(dq <= 1e-12);
  CHECK(dqd <= 1e-12);
  CHECK(dqdd <= 1e-12);

  // the file's named outputs are the example's bucket_tip.csv columns, computed by the example's own
  // functions from the compile-time run
  REQUIRE(m.outputs.size() == 7);
  REQUIRE(m.outputs.columns() == 9 + 6 * 3);
  double tip = 0.0, cylinders = 0.0, angles = 0.0;
  std::vector<double> row(static_cast<std::size_t>(m.outputs.columns())), previous(row.size());
  for (std::size_t k = 0; k < b.steps.size(); ++k) {
    const State& s = b.steps[k];
    m.outputs.evaluate(m.system, s.q, s.qd, s.qdd, row.data(), k ? previous.data() : nullptr);
    const TipMotion x = tipMotion(a.steps[k]);
    for (int c = 0; c < 3; ++c)
      tip = std::max({tip, std::abs(row[c] - x.position[c]), std::abs(row[3 + c] - x.velocity[c]),
                      std::abs(row[6 + c] - x.acceleration[c]) * 0.1});
    const auto cyl = cylinderMotions(a.steps[k]);
    for (int c = 0; c < 3; ++c)
      cylinders = std::max({cylinders, std::abs(row[9 + 3 * c] - cyl[c].length), std::abs(row[10 + 3 * c] - cyl[c].rate)});
    const JointAngles ja = jointAngles(a.steps[k].q);
    angles = std::max({angles, std::abs(row[18] - ja.boom), std::abs(row[21] - ja.arm), std::abs(row[24] - ja.bucket)});
    std::swap(row, previous);
  }
  CAPTURE(tip, cylinders, angles);
  CHECK(tip <= 1e-11);
  CHECK(cylinders <= 1e-12);
  CHECK(angles <= 1e-12);
  // the cylinders' strokes came along: a length outside is refused by name
  RuntimeSystem::Data d(m.system);
  Eigen::VectorXd q = startGuess();
  CHECK_NOTHROW(m.system.evaluate(q, 0.0, kEvalPhi, d));
  const int boomCylinder = [&] {
    for (int k = 0; k < m.system.constraintCount(); ++k)
      if (m.system.name(k) == "boom cylinder") return k;
    return -1;
  }();
  REQUIRE(boomCylinder >= 0);
  CHECK(std::string(m.system.kind(boomCylinder)) == "DistanceDriver");
}
