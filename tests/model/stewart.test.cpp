// models/stewart.json, the 6-6 Stewart-Gough platform, against its inverse kinematics in closed
// form: a platform pose trajectory p(t), phi(t) is prescribed, the six leg lengths and their exact
// first and second time derivatives are computed from it, the model is driven with them through
// its "input" laws (KinematicSolver::setInputs), and the solved platform pose, velocity and
// acceleration must be the prescribed ones. The closed-form derivatives are themselves checked
// against central differences, the mechanism against the redundancy check at its home pose, and
// the loader's "input" law type on a mechanism whose coordinates are its inputs. Near Fichter's
// singular pose (the platform turned 90 degrees about the vertical) no Success may be wrong.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <mbkin/analysis/redundancy.hpp>
#include <mbkin/body/euler.hpp>
#include <mbkin/linalg/sparse_policy.hpp>
#include <mbkin/model/model.hpp>
#include <mbkin/solvers/kinematic_solver.hpp>

#include "../support/policies.hpp"

using namespace mbkin;
using Catch::Matchers::Contains;

namespace {

const std::string kModelFile = std::string(MBKIN_TESTS_DIR) + "/../models/stewart.json";

constexpr double kPi = 3.14159265358979323846;

// The geometry of docs/models.md, written here from its numbers (not read from the file): base
// joints on a circle of 0.5 m at z = 0, platform joints on a circle of 0.3 m in the platform's
// plane z = 0, leg k from base angle kBaseDeg[k] to platform angle kPlatformDeg[k].
constexpr double kBaseRadius = 0.5, kPlatformRadius = 0.3, kHomeHeight = 0.7;
constexpr double kBaseDeg[6] = {15, 105, 135, 225, 255, 345};
constexpr double kPlatformDeg[6] = {50, 70, 170, 190, 290, 310};

Vec3 baseJoint(int k) {
  const double a = kBaseDeg[k] * kPi / 180.0;
  return Vec3(kBaseRadius * std::cos(a), kBaseRadius * std::sin(a), 0.0);
}
Vec3 platformJoint(int k) {
  const double a = kPlatformDeg[k] * kPi / 180.0;
  return Vec3(kPlatformRadius * std::cos(a), kPlatformRadius * std::sin(a), 0.0);
}

// The prescribed platform pose: each coordinate (x, y, z, phi1, phi2, phi3, Cardan 1-2-3) is
// c + a sin(w t + s), so c' = a w cos(w t + s) and c'' = -a w^2 sin(w t + s) exactly.
struct Wave {
  double offset, amplitude, omega, phase;
};
constexpr Wave kWaves[6] = {{0.0, 0.05, 1.3, 0.0},         {0.0, 0.04, 0.9, 0.3}, {kHomeHeight, 0.03, 1.7, 0.0},
                            {0.0, 0.08, 1.1, 0.2},         {0.0, 0.06, 1.5, 0.0}, {0.0, 0.10, 0.7, 0.5}};

// The six platform coordinates and their first and second rates.
struct Pose {
  Eigen::Matrix<double, 6, 1> q, qd, qdd;
  Vec3 p() const { return q.head<3>(); }
};
Pose prescribed(double t) {
  Pose x;
  for (int k = 0; k < 6; ++k) {
    const Wave& w = kWaves[k];
    const double s = std::sin(w.omega * t + w.phase), c = std::cos(w.omega * t + w.phase);
    x.q[k] = w.offset + w.amplitude * s;
    x.qd[k] = w.amplitude * w.omega * c;
    x.qdd[k] = -w.amplitude * w.omega * w.omega * s;
  }
  return x;
}

// The elementary rotation about coordinate axis `axis` by theta and its first and second
// derivatives with respect to theta (each entry cos -> -sin -> -cos, sin -> cos -> -sin).
void elementary(int axis, double theta, Mat3& r, Mat3& dr, Mat3& ddr) {
  const double c = std::cos(theta), s = std::sin(theta);
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  r.setZero();
  dr.setZero();
  ddr.setZero();
  r(axis, axis) = 1.0;
  r(a, a) = c;
  r(a, b) = -s;
  r(b, a) = s;
  r(b, b) = c;
  dr(a, a) = -s;
  dr(a, b) = -c;
  dr(b, a) = c;
  dr(b, b) = -s;
  ddr(a, a) = -c;
  ddr(a, b) = s;
  ddr(b, a) = -s;
  ddr(b, b) = -c;
}

// A(phi(t)) = R_x(phi1) R_y(phi2) R_z(phi3) with its exact first and second time derivatives, by
// the product rule: R_i' = R_i,theta phi_i', R_i'' = R_i,theta theta phi_i'^2 + R_i,theta phi_i''.
struct Rotation {
  Mat3 A, dA, ddA;
};
Rotation platformRotation(const Pose& x) {
  Mat3 r[3], d[3], dd[3];
  for (int i = 0; i < 3; ++i) {
    Mat3 rt, rtt;
    elementary(i, x.q[3 + i], r[i], rt, rtt);
    d[i] = rt * x.qd[3 + i];
    dd[i] = rtt * (x.qd[3 + i] * x.qd[3 + i]) + rt * x.qdd[3 + i];
  }
  Rotation R;
  R.A = r[0] * r[1] * r[2];
  R.dA = d[0] * r[1] * r[2] + r[0] * d[1] * r[2] + r[0] * r[1] * d[2];
  R.ddA = dd[0] * r[1] * r[2] + r[0] * dd[1] * r[2] + r[0] * r[1] * dd[2] +
          2.0 * (d[0] * d[1] * r[2] + d[0] * r[1] * d[2] + r[0] * d[1] * d[2]);
  return R;
}

// The inverse kinematics: leg k's length l = |d|, d = p + A b_k - a_k, and its rates
// l' = d.d' / l and l'' = (d'.d' + d.d'' - l'^2) / l, from d' = p' + A' b_k, d'' = p'' + A'' b_k.
struct Legs {
  double l[6], dl[6], ddl[6];
};
Legs legsOf(const Pose& x) {
  const Rotation R = platformRotation(x);
  Legs g;
  for (int k = 0; k < 6; ++k) {
    const Vec3 b = platformJoint(k);
    const Vec3 d = x.p() + R.A * b - baseJoint(k);
    const Vec3 dDot = x.qd.head<3>() + R.dA * b;
    const Vec3 dDdot = x.qdd.head<3>() + R.ddA * b;
    g.l[k] = d.norm();
    g.dl[k] = d.dot(dDot) / g.l[k];
    g.ddl[k] = (dDot.dot(dDot) + d.dot(dDdot) - g.dl[k] * g.dl[k]) / g.l[k];
  }
  return g;
}
Legs legLengths(double t) { return legsOf(prescribed(t)); }

int bodyIndex(const RuntimeSystem& s, const std::string& name) {
  for (int b = 0; b < s.bodyCount(); ++b)
    if (s.bodyName(b) == name) return b;
  FAIL("no body named " << name);
  return -1;
}

}  // namespace

TEST_CASE("Stewart platform: the closed-form leg rates are the derivatives of the leg lengths",
          "[model][stewart]") {
  // a test of the oracle: central differences of A(t) and l(t) against A', A'', l', l''
  const double h1 = 1e-5, h2 = 1e-4;  // truncation h^2 and round-off eps / h (eps / h^2) both below 1e-8
  double worstA = 0.0, worstdl = 0.0, worstddl = 0.0;
  for (int n = 0; n <= 20; ++n) {
    const double t = 0.1 * n;
    const Rotation R = platformRotation(prescribed(t));
    const Mat3 plus1 = platformRotation(prescribed(t + h1)).A, minus1 = platformRotation(prescribed(t - h1)).A;
    const Mat3 plus2 = platformRotation(prescribed(t + h2)).A, minus2 = platformRotation(prescribed(t - h2)).A;
    worstA = std::max(worstA, ((plus1 - minus1) / (2 * h1) - R.dA).cwiseAbs().maxCoeff());
    worstA = std::max(worstA, ((plus2 - 2.0 * R.A + minus2) / (h2 * h2) - R.ddA).cwiseAbs().maxCoeff());

    const Legs g = legLengths(t), p1 = legLengths(t + h1), m1 = legLengths(t - h1);
    const Legs p2 = legLengths(t + h2), m2 = legLengths(t - h2);
    for (int k = 0; k < 6; ++k) {
      worstdl = std::max(worstdl, std::abs((p1.l[k] - m1.l[k]) / (2 * h1) - g.dl[k]));
      worstddl = std::max(worstddl, std::abs((p2.l[k] - 2.0 * g.l[k] + m2.l[k]) / (h2 * h2) - g.ddl[k]));
    }
  }
  CHECK(worstA <= 1e-6);
  CHECK(worstdl <= 1e-6);
  CHECK(worstddl <= 1e-6);

  // the rotation is the platform body's: Cardan 1-2-3 as mbkin defines it
  const Pose x = prescribed(0.37);
  const Vec3 phi(x.q[3], x.q[4], x.q[5]);
  const Mat3 A = Cardan123::rotation(phi);
  const Mat3 mine = platformRotation(x).A;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) CHECK(std::abs(A(r, c) - mine(r, c)) <= 1e-15);
}

TEST_CASE("Stewart platform: driven by the inverse kinematics, the platform follows the prescribed pose",
          "[model][stewart]") {
  const Model m = loadModel(kModelFile);
  REQUIRE(m.system.bodyCount() == 13);
  REQUIRE(m.system.coordinates() == 78);
  REQUIRE(m.system.equations() == 78);
  REQUIRE(m.system.driverEquations() == 6);
  const int platform = bodyIndex(m.system, "platform");
  int rods[6];
  for (int k = 0; k < 6; ++k) rods[k] = bodyIndex(m.system, "rod " + std::to_string(k + 1));

  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);
  State state;
  state.q = m.guess;  // the home pose; every later step starts from the one before
  double worst[3] = {0, 0, 0}, worstRod = 0.0;
  int steps = 0;
  for (int n = 0; n <= 200; ++n) {
    const double t = 0.01 * n;
    const Legs g = legLengths(t);
    solver.setInputs(g.l, 6, g.dl, g.ddl);
    const SolveReport r = solver.solve(state, t);
    INFO("t = " << t << ": " << r.message);
    REQUIRE(r);
    const Pose x = prescribed(t);
    const Eigen::Index at = 6 * platform;
    worst[0] = std::max(worst[0], (state.q.segment<6>(at) - x.q).cwiseAbs().maxCoeff());
    worst[1] = std::max(worst[1], (state.qd.segment<6>(at) - x.qd).cwiseAbs().maxCoeff());
    worst[2] = std::max(worst[2], (state.qdd.segment<6>(at) - x.qdd).cwiseAbs().maxCoeff());
    // each rod's eye (its frame's origin) sits on its platform joint
    const Mat3 A = platformRotation(x).A;
    for (int k = 0; k < 6; ++k) {
      const Vec3 eye = x.p() + A * platformJoint(k);
      worstRod = std::max(worstRod, (state.q.segment<3>(6 * rods[k]) - eye).cwiseAbs().maxCoeff());
    }
    ++steps;
  }
  CHECK(steps == 201);
  CHECK(worst[0] <= 1e-10);  // position (m) and Cardan angles (rad)
  CHECK(worst[1] <= 1e-10);  // their rates
  CHECK(worst[2] <= 1e-10);  // their second rates
  CHECK(worstRod <= 1e-10);
}

TEST_CASE("Stewart platform: the home pose is assembled from the fallbacks, with no redundant equation",
          "[model][stewart]") {
  const Model m = loadModel(kModelFile);
  const int platform = bodyIndex(m.system, "platform");

  // the file's guess is the home pose in closed form: the residual is round-off
  const RedundancyReport rep = checkRedundancy(m.system, m.guess, m.t0);
  INFO(rep.message);
  CHECK(rep.residual <= 1e-13);
  CHECK(rep.independent());
  CHECK(rep.rank == 78);
  CHECK(rep.jointRank == 72);
  CHECK(rep.degreesOfFreedom == 6);  // the platform's six, no passive spin of a leg

  // without inputs every leg has its fallback, the home length: the platform stays at home
  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);
  Eigen::VectorXd q = m.guess;
  q.segment<3>(6 * platform) += Vec3(0.01, -0.02, 0.015);  // start away from home
  REQUIRE(solver.solvePosition(q, m.t0));
  Eigen::Matrix<double, 6, 1> home;
  home << 0.0, 0.0, kHomeHeight, 0.0, 0.0, 0.0;
  CHECK((q.segment<6>(6 * platform) - home).cwiseAbs().maxCoeff() <= 1e-12);
  for (int k = 0; k < 6; ++k) {
    const double l = (Vec3(0, 0, kHomeHeight) + platformJoint(k) - baseJoint(k)).norm();
    const int rod = bodyIndex(m.system, "rod " + std::to_string(k + 1));
    const int barrel = bodyIndex(m.system, "barrel " + std::to_string(k + 1));
    CHECK(std::abs((q.segment<3>(6 * rod) - q.segment<3>(6 * barrel)).norm() - l) <= 1e-12);
  }
}

namespace {

// One body whose six coordinates are driven by input laws: q = the inputs (fallbacks without).
std::string inputsModel(const std::string& firstLaw) {
  return R"({ "bodies": [ { "name": "b", "euler": "Cardan123" } ],
    "drivers": [
      { "type": "CoordinateDriver", "body": "b", "coordinate": "x", "law": )" +
         firstLaw + R"( },
      { "type": "CoordinateDriver", "body": "b", "coordinate": "y", "law": { "type": "input", "slot": 1, "fallback": -0.2 } },
      { "type": "CoordinateDriver", "body": "b", "coordinate": "z", "law": { "type": "input", "slot": 2, "fallback": 0.3 } },
      { "type": "CoordinateDriver", "body": "b", "coordinate": "phi1", "law": { "type": "input", "slot": 3, "fallback": 0.4 } },
      { "type": "CoordinateDriver", "body": "b", "coordinate": "phi2", "law": { "type": "input", "slot": 4 } },
      { "type": "CoordinateDriver", "body": "b", "coordinate": "phi3", "law": { "type": "input", "slot": 5, "fallback": 0.6 } }
    ] })";
}

ModelFileError inputsError(const std::string& firstLaw) {
  try {
    (void)parseModel(inputsModel(firstLaw), "inputs.json");
  } catch (const ModelFileError& e) {
    return e;
  }
  FAIL("no ModelFileError for the law " << firstLaw);
  return ModelFileError("", "", "");
}

}  // namespace

TEST_CASE("model files: the input law reads the pose's input slot, its fallback without inputs",
          "[model][stewart]") {
  const Model m = parseModel(inputsModel(R"({ "type": "input", "slot": 0, "fallback": 0.1 })"), "inputs.json");
  KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(m.system);

  State s;
  s.q = Eigen::VectorXd::Zero(6);
  REQUIRE(solver.solve(s, 0.0));
  const double fallbacks[6] = {0.1, -0.2, 0.3, 0.4, 0.0, 0.6};  // phi2's fallback is the default, 0
  for (int k = 0; k < 6; ++k) {
    CHECK(std::abs(s.q[k] - fallbacks[k]) <= 1e-14);
    CHECK(s.qd[k] == 0.0);
  }

  const double values[6] = {1.0, 2.0, 3.0, 0.1, 0.2, 0.3}, rates[6] = {-1, -2, -3, -4, -5, -6},
               accelerations[6] = {7, 8, 9, 10, 11, 12};
  solver.setInputs(values, 6, rates, accelerations);
  REQUIRE(solver.solve(s, 5.0));  // time plays no part
  for (int k = 0; k < 6; ++k) {
    CHECK(std::abs(s.q[k] - values[k]) <= 1e-12);
    CHECK(std::abs(s.qd[k] - rates[k]) <= 1e-12);
    CHECK(std::abs(s.qdd[k] - accelerations[k]) <= 1e-12);
  }
}

TEST_CASE("model files: a bad input law is named at its pointer", "[model][stewart]") {
  CHECK_THAT(inputsError(R"({ "type": "input", "slot": -1 })").what(),
             Contains("inputs.json: /drivers/0/law/slot: an input law's \"slot\" must be an integer 0 or more") &&
                 Contains("got -1"));
  CHECK_THAT(inputsError(R"({ "type": "input", "slot": 1.5 })").what(),
             Contains("/drivers/0/law/slot: an input law's \"slot\" must be an integer 0 or more"));
  CHECK_THAT(inputsError(R"({ "type": "input", "slot": "0" })").what(), Contains("/drivers/0/law/slot: "));
  CHECK_THAT(inputsError(R"({ "type": "input", "slot": 3000000000 })").what(), Contains("/drivers/0/law/slot: "));
  CHECK_THAT(inputsError(R"({ "type": "input", "fallback": 1 })").what(),
             Contains("/drivers/0/law: an input law needs the field \"slot\""));
  CHECK_THAT(inputsError(R"({ "type": "input", "slot": 0, "fallback": "x" })").what(),
             Contains("/drivers/0/law/fallback: an input law's \"fallback\" (the value without inputs) must be a "
                      "finite number"));
  CHECK_THAT(inputsError(R"({ "type": "input", "slots": 0 })").what(),
             Contains("/drivers/0/law/slots: unknown field \"slots\" in an input law (did you mean \"slot\"?)"));
}

namespace {

// The Jacobian of the six leg lengths over the platform's twist (velocity of its frame's origin,
// angular velocity, both in the ground frame): row k = [u_k^T, (A b_k x u_k)^T], u_k the unit
// vector along leg k. The forward kinematics is singular where it is (Gough-Stewart theory).
Eigen::Matrix<double, 6, 6> legJacobian(const Pose& x) {
  const Mat3 A = platformRotation(x).A;
  Eigen::Matrix<double, 6, 6> J;
  for (int k = 0; k < 6; ++k) {
    const Vec3 arm = A * platformJoint(k);
    const Vec3 u = (x.p() + arm - baseJoint(k)).normalized();
    J.row(k).head<3>() = u.transpose();
    J.row(k).tail<3>() = arm.cross(u).transpose();
  }
  return J;
}

// The platform turned by \p yaw about the vertical at height \p z, at rest. At 0.6 m the legs stay
// within their strokes (0.6 to 0.95 m) from yaw 0 to pi/2: 0.63 to 0.93 m.
constexpr double kLowHeight = 0.6;
Pose yawed(double yaw, double z = kLowHeight) {
  Pose x;
  x.q << 0.0, 0.0, z, 0.0, 0.0, yaw;
  x.qd.setZero();
  x.qdd.setZero();
  return x;
}

}  // namespace

TEST_CASE("Stewart platform: the leg Jacobian is singular at the platform turned 90 degrees (Fichter)",
          "[model][stewart][conditioning]") {
  // the oracle of the near-singular test below: at 0.6 m, det J changes sign at yaw = pi/2 and
  // nowhere between 0 and there; J's smallest singular value vanishes like the distance to pi/2
  const auto det = [](double yaw) { return legJacobian(yawed(yaw)).determinant(); };
  CHECK(det(0.0) > 0.0);
  for (int n = 0; n < 90; ++n) CHECK(det(n * kPi / 180.0) * det(0.0) > 0.0);
  CHECK(det(kPi / 2 - 1e-3) * det(kPi / 2 + 1e-3) < 0.0);
  const auto smallest = [](double yaw) {
    return Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>>(legJacobian(yawed(yaw))).singularValues()[5];
  };
  CHECK(smallest(kPi / 2) <= 1e-14);
  CHECK(smallest(kPi / 2 - 1e-4) / smallest(kPi / 2 - 1e-3) == Approx(0.1).epsilon(1e-2));
}

TEMPLATE_TEST_CASE("Stewart platform: near its singular pose no Success is wrong", "[model][stewart][conditioning]",
                   MBKIN_TEST_POLICIES) {
  // The platform 0.6 m high turned by yaw = pi/2 - 10^-e about the vertical, e uniform in [1, 10],
  // with a random velocity and acceleration; its leg lengths and their rates from the inverse
  // kinematics (closed form) drive the model, and the forward solve must give back the platform's
  // rates or refuse them (IllConditioned). The poses are taken from far to near, each solve
  // starting from the one before, after a march from home: down to 0.6 m, then in 2-degree steps.
  const Model m = loadModel(kModelFile);
  const int platform = bodyIndex(m.system, "platform");
  const SolverOptions opt;
  KinematicSolver<RuntimeSystem, TestType> solver(m.system);
  State state;
  state.q = m.guess;
  const double singular = kPi / 2;
  std::vector<Pose> march;
  for (int n = 1; n <= 5; ++n) march.push_back(yawed(0.0, kHomeHeight - n * (kHomeHeight - kLowHeight) / 5));
  for (int n = 2; n <= 80; n += 2) march.push_back(yawed(n * kPi / 180.0));
  for (const Pose& x : march) {
    const Legs g = legsOf(x);
    solver.setInputs(g.l, 6, g.dl, g.ddl);
    const SolveReport r = solver.solve(state, 0.0);
    INFO("march to z = " << x.q[2] << " m, yaw " << x.q[5] << " rad: " << r.message);
    REQUIRE(r);
  }

  std::mt19937 rng(20261222);
  std::uniform_real_distribution<double> exponent(1.0, 10.0), rate(-0.2, 0.2);
  std::vector<double> distances(40);
  for (double& d : distances) d = std::pow(10.0, -exponent(rng));
  std::sort(distances.begin(), distances.end(), std::greater<double>());
  int successes = 0, illConditioned = 0, other = 0, wrong = 0;
  for (const double d : distances) {
    Pose x = yawed(singular - d);
    for (int k = 0; k < 6; ++k) {
      x.qd[k] = rate(rng);
      x.qdd[k] = rate(rng);
    }
    const Legs g = legsOf(x);
    solver.setInputs(g.l, 6, g.dl, g.ddl);
    State s = state;
    const SolveReport rep = solver.solve(s, 0.0);
    const Eigen::Index at = 6 * platform;
    const double placed = (s.q.segment<6>(at) - x.q).cwiseAbs().maxCoeff();
    if (rep.status == Status::Success && placed < 1e-6) {
      ++successes;
      // the error relative to the scales of resultTolerance: |qd|_inf and max(|qdd|_inf, |qd|_inf^2)
      const double v = s.qd.lpNorm<Eigen::Infinity>();
      const double av = std::max(s.qdd.lpNorm<Eigen::Infinity>(), v * v);
      const double e = std::max((s.qd.segment<6>(at) - x.qd).cwiseAbs().maxCoeff() / v,
                                (s.qdd.segment<6>(at) - x.qdd).cwiseAbs().maxCoeff() / av);
      INFO("yaw " << d << " rad before pi/2, error " << e << ", rcond " << rep.reciprocalCondition);
      // a factor of 100 separates the check's estimate from the errors it exists to catch (order 1)
      if (e > 100 * opt.resultTolerance) ++wrong;
      CHECK(e <= 100 * opt.resultTolerance);
      state = s;
    } else if (rep.status == Status::IllConditioned) {
      ++illConditioned;
      INFO(rep.message);
      CHECK_THAT(rep.message, Contains("leg") || Contains("platform ball") || Contains("base cross"));
    } else {
      ++other;  // a position solve that found the pose singular, or the other assembly branch
    }
  }
  INFO(successes << " successes, " << illConditioned << " ill-conditioned, " << other << " other");
  CHECK(wrong == 0);
  CHECK(successes >= 5);        // the check does not refuse everything near the singular pose ...
  CHECK(illConditioned >= 5);  // ... nor nothing
  WARN("policy " << TestType::kName << ": " << successes << " Success (none wrong), " << illConditioned
                 << " IllConditioned, " << other << " other of 40 poses near the Stewart platform's singular pose");
}
