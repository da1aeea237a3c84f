// mbkin::Outputs against independent oracles: every quantity's rate and second rate against central
// differences of its own values along a smooth motion q(t) of bodies of different Euler sequences
// (the outputs need no constraint to hold for that), and the values against closed forms: a point
// of a body turned about z, the distance of two points, the angle of a body turned by a known angle,
// and the slide of a point along an axis. The model files' outputs against their mechanisms' closed
// forms and the backhoe example: tests/model.

#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include <mbkin/analysis/outputs.hpp>
#include <mbkin/system/runtime_system.hpp>
#include <mbkin/time/any_function.hpp>

using namespace mbkin;

namespace {

// Two bodies of two different sequences joined by a Revolute and a RotationDriver, so that every
// output type can be taken from a joint as well as given by vectors.
RuntimeSystem twoBodies() {
  RuntimeSystem s;
  const auto a = s.addBody("a", EulerAxes::parse("Cardan123"));
  const auto b = s.addBody("b", EulerAxes::parse("Euler313"));
  s.add(shapes::Revolute(Vec3(0.1, 0.2, 0.0), Vec3(-0.3, 0.0, 0.1), Vec3(0.2, 0.3, 1.0), Vec3(0.0, 0.1, 1.0)), a, b,
        "hinge");
  s.add(shapes::Cylindrical(Vec3(0.0, 0.0, 0.4), Vec3(0.1, 0.0, 0.0), Vec3(1.0, 0.2, 0.0), Vec3(1.0, 0.0, 0.3)),
        RuntimeSystem::ground(), a, "sleeve");
  return s;
}

Outputs allKinds(const RuntimeSystem& s) {
  Outputs o;
  o.addPoint("p", 1, Vec3(0.3, -0.2, 0.5));
  o.addPoint("fixed", -1, Vec3(1.0, 2.0, 3.0));
  o.addDistance("d", 0, Vec3(0.4, 0.1, -0.2), 1, Vec3(-0.1, 0.6, 0.2));
  o.addAngle("theta", 0, Vec3(0.1, 0.2, 1.0), Vec3(1.0, 0.0, 0.0), 1, Vec3(0.7, 0.7, 0.1));
  o.addJointAngle("hinge angle", s, s.findConstraint("hinge"));
  o.addJointAngle("sleeve angle", s, s.findConstraint("sleeve"));
  o.addSlide("s", -1, Vec3(0.2, 0.0, 0.1), Vec3(0.0, 1.0, 1.0), 1, Vec3(0.1, 0.2, 0.3));
  o.addJointSlide("sleeve slide", s, s.findConstraint("sleeve"));
  return o;
}

// q(t), qd(t), qdd(t) of a smooth motion of 12 coordinates
struct Motion {
  Eigen::VectorXd q, qd, qdd;
};
Motion motion(double t) {
  Motion m{Eigen::VectorXd(12), Eigen::VectorXd(12), Eigen::VectorXd(12)};
  for (int k = 0; k < 12; ++k) {
    const double a = 0.3 + 0.1 * k, w = 0.7 + 0.23 * k, c = 0.05 * k - 0.2;
    m.q[k] = c + a * std::sin(w * t + k);
    m.qd[k] = a * w * std::cos(w * t + k);
    m.qdd[k] = -a * w * w * std::sin(w * t + k);
  }
  return m;
}

std::vector<double> row(const Outputs& o, const RuntimeSystem& s, double t) {
  const Motion m = motion(t);
  std::vector<double> r(static_cast<std::size_t>(o.columns()));
  o.evaluate(s, m.q, m.qd, m.qdd, r.data());
  return r;
}

}  // namespace

TEST_CASE("Outputs: every rate and second rate is the central difference of the value before it", "[runtime][outputs]") {
  const RuntimeSystem s = twoBodies();
  const Outputs o = allKinds(s);
  REQUIRE(o.columns() == 2 * 9 + 6 * 3);
  const std::vector<std::string> names = o.columnNames();
  REQUIRE(names.size() == static_cast<std::size_t>(o.columns()));
  CHECK(names[0] == "p.x");
  CHECK(names[5] == "p.vz");
  CHECK(names[8] == "p.az");
  CHECK(names[18] == "d");
  CHECK(names[19] == "d.rate");
  CHECK(names[20] == "d.acceleration");
  CHECK(o.columnUnits()[21] == "rad");
  CHECK(o.columnUnits()[23] == "rad/s^2");
  CHECK(o.columnUnits()[7] == "m/s^2");

  const double h = 1e-5;
  int compared = 0;
  for (double t : {0.0, 0.4, 1.3, 2.9}) {
    const std::vector<double> r0 = row(o, s, t), rm = row(o, s, t - h), rp = row(o, s, t + h);
    int c = 0;
    for (const OutputQuantity& q : o.quantities()) {
      const int n = q.type == OutputQuantity::Type::Point ? 3 : 1;  // values, then rates, then second rates
      for (int k = 0; k < 2 * n; ++k) {
        const std::size_t at = static_cast<std::size_t>(c + k), next = at + static_cast<std::size_t>(n);
        double fd = (rp[at] - rm[at]) / (2 * h);
        if (q.type == OutputQuantity::Type::Angle && k == 0)  // an angle may wrap between the two
          fd = std::remainder(rp[at] - rm[at], 2 * M_PI) / (2 * h);
        CAPTURE(t, q.name, names[at], names[next], fd, r0[next]);
        CHECK(r0[next] == Approx(fd).epsilon(1e-7).margin(1e-8));
        ++compared;
      }
      c += Outputs::columnsOf(q);
    }
  }
  CHECK(compared == 4 * (2 * 2 * 3 + 6 * 2));
}

TEST_CASE("Outputs: values against closed forms", "[runtime][outputs]") {
  RuntimeSystem s;
  const auto a = s.addBody("a", EulerAxes::parse("Cardan123"));
  (void)a;
  Outputs o;
  o.addPoint("p", 0, Vec3(1.0, 0.0, 0.0));
  o.addDistance("d", -1, Vec3(0.0, 0.0, 0.0), 0, Vec3(1.0, 0.0, 0.0));
  o.addAngle("turn", -1, Vec3(0.0, 0.0, 1.0), Vec3(1.0, 0.0, 0.0), 0, Vec3(1.0, 0.0, 0.0));
  o.addSlide("x", -1, Vec3(0.0, 0.0, 0.0), Vec3(2.0, 0.0, 0.0), 0, Vec3(0.0, 0.0, 0.0));
  // body a at (0.5, 0, 0), turning about z at phi3 = 2.5 rad, w = 3 rad/s, dw/dt = -2 rad/s^2, sliding at 0.7 m/s
  Eigen::VectorXd q = Eigen::VectorXd::Zero(6), qd = Eigen::VectorXd::Zero(6), qdd = Eigen::VectorXd::Zero(6);
  const double th = 2.5, w = 3.0, al = -2.0;
  q[0] = 0.5;
  q[5] = th;
  qd[0] = 0.7;
  qd[5] = w;
  qdd[5] = al;
  std::vector<double> r(static_cast<std::size_t>(o.columns()));
  o.evaluate(s, q, qd, qdd, r.data());
  // the point (1, 0, 0) of a: r + (cos th, sin th, 0); v = (0.7, 0, 0) + w x s; a = al x s - w^2 s
  CHECK(r[0] == Approx(0.5 + std::cos(th)).margin(1e-15));
  CHECK(r[1] == Approx(std::sin(th)).margin(1e-15));
  CHECK(r[2] == 0.0);
  CHECK(r[3] == Approx(0.7 - w * std::sin(th)).margin(1e-15));
  CHECK(r[4] == Approx(w * std::cos(th)).margin(1e-15));
  CHECK(r[6] == Approx(-al * std::sin(th) - w * w * std::cos(th)).margin(1e-14));
  CHECK(r[7] == Approx(al * std::cos(th) - w * w * std::sin(th)).margin(1e-14));
  // its distance from the origin: sqrt((0.5 + cos)^2 + sin^2)
  const double l = std::sqrt(1.25 + std::cos(th));
  CHECK(r[9] == Approx(l).epsilon(1e-15));
  // the angle of a about z from ground's x: th, continuing from a previous row near th - 2 pi
  CHECK(r[12] == Approx(th).epsilon(1e-15));
  CHECK(r[13] == Approx(w).epsilon(1e-15));
  CHECK(r[14] == Approx(al).epsilon(1e-15));
  std::vector<double> prev = r, next(r.size());
  prev[12] = th - 2 * M_PI + 0.1;
  o.evaluate(s, q, qd, qdd, next.data(), prev.data());
  CHECK(next[12] == Approx(th - 2 * M_PI).epsilon(1e-15));
  q[5] = th + 1.0;  // past pi: atan2 alone gives th + 1 - 2 pi
  o.evaluate(s, q, qd, qdd, next.data(), r.data());
  CHECK(next[12] == Approx(th + 1.0).epsilon(1e-15));
  o.evaluate(s, q, qd, qdd, next.data());
  CHECK(next[12] == Approx(th + 1.0 - 2 * M_PI).epsilon(1e-15));
  // the slide of a's origin along ground's x: 0.5 m at 0.7 m/s
  CHECK(r[15] == Approx(0.5).epsilon(1e-15));
  CHECK(r[16] == Approx(0.7).epsilon(1e-15));
  CHECK(r[17] == 0.0);
}

TEST_CASE("Outputs: bad definitions are refused by name", "[runtime][outputs]") {
  RuntimeSystem s;
  const auto a = s.addBody("a");
  s.add(shapes::Spherical(Vec3(0, 0, 0), Vec3(0, 0, 0)), RuntimeSystem::ground(), a, "ball");
  Outputs o;
  o.addPoint("p", 0, Vec3(0, 0, 0));
  CHECK_THROWS_WITH(o.addPoint("p", 0, Vec3(1, 0, 0)), Catch::Contains("already an output named 'p'"));
  CHECK_THROWS_WITH(o.addPoint("", 0, Vec3(1, 0, 0)), Catch::Contains("needs a name"));
  CHECK_THROWS_WITH(o.addPoint("nan", 0, Vec3(NAN, 0, 0)), Catch::Contains("not finite"));
  CHECK_THROWS_WITH(o.addJointAngle("x", s, 0), Catch::Contains("Spherical 'ball' (ground - a) has no angle"));
  CHECK_THROWS_WITH(o.addJointSlide("x", s, 0), Catch::Contains("has no slide"));
  CHECK_THROWS_WITH(o.addAngle("x", 0, Vec3(0, 0, 1), Vec3(0, 0, 2), 0, Vec3(1, 0, 0)),
                    Catch::Contains("perpendicular to h_i"));
  Outputs far;
  far.addPoint("far", 3, Vec3(0, 0, 0));
  std::vector<double> r(9);
  CHECK_THROWS_WITH(far.evaluate(s, Eigen::VectorXd::Zero(6), Eigen::VectorXd(), Eigen::VectorXd(), r.data()),
                    Catch::Contains("names body 3"));
  // a zero distance has no rate
  Outputs d;
  d.addDistance("zero", 0, Vec3(0, 0, 0), 0, Vec3(0, 0, 0));
  std::vector<double> z(3);
  d.evaluate(s, Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(6), z.data());
  CHECK(z[0] == 0.0);
  CHECK(std::isnan(z[1]));
}
