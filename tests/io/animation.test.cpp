// mbkin/io/animation.hpp: the scene comes from the constraint descriptions' points (compile-time
// and run-time systems alike), cylinders and links are found, the quaternions reproduce the
// rotation matrices, the frames are decimated to the display rate within the frame budget with the
// first and last step kept, the data is compact and cannot end the page's script, and the page is
// written with three.js embedded, or refused naming the path and the package. The page in a real
// browser: tests/viewer (label viewer).

#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <mbkin/io/animation.hpp>

namespace fs = std::filesystem;
using namespace mbkin;
using Catch::Matchers::Contains;

namespace {

constexpr Ground ground;
constexpr Body<0, Cardan123> crank;
constexpr Body<1, Cardan123> coupler;
constexpr Body<2, Cardan123> rocker;

// The spatial four-bar of tests/support/mechanisms.hpp (a = 0.05, b = 0.15, c = 0.09, d = 0.12 m).
auto fourBar() {
  return makeSystem(Revolute(ground, crank, {0, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("crank pin"),
                    Spherical(crank, coupler, {0.05, 0, 0}, {0, 0, 0}).named("coupler ball"),
                    Universal(coupler, rocker, {0.15, 0, 0}, {0.09, 0, 0}, axisY, axisZ).named("rocker cross"),
                    Revolute(ground, rocker, {0.12, 0, 0}, {0, 0, 0}, axisZ, axisZ).named("rocker pin"),
                    RotationDriver(ground, crank, axisZ, linear(0.5, 10.0)).named("crank drive"));
}

bool holds(const std::vector<Vec3>& points, const Vec3& p) {
  for (const Vec3& q : points)
    if ((q - p).norm() < 1e-15) return true;
  return false;
}

// A folder with a stand-in three.js (two small scripts where the page expects them).
struct FakeThree {
  fs::path dir = fs::temp_directory_path() / ("mbkin-animation-three-" + std::to_string(::getpid()));
  FakeThree() {
    fs::create_directories(dir / "examples" / "js" / "controls");
    std::ofstream(dir / "three.min.js") << "var THREE = {}; /* three stand-in */";
    std::ofstream(dir / "examples" / "js" / "controls" / "OrbitControls.js") << "/* orbit stand-in */";
  }
  ~FakeThree() { fs::remove_all(dir); }
};

}  // namespace

TEST_CASE("the scene of a compile-time system holds each body's joint points", "[animation]") {
  const auto sys = fourBar();
  const io::AnimationScene s = io::animationScene(sys, "four-bar");
  REQUIRE(s.bodies.size() == 3);
  CHECK(s.name == "four-bar");
  CHECK(s.bodies[0].name == "body 0");
  // crank: the pin at its origin and the ball at a; coupler: ball and cross; rocker: cross and pin
  REQUIRE(s.bodies[0].points.size() == 2);
  CHECK(holds(s.bodies[0].points, Vec3(0, 0, 0)));
  CHECK(holds(s.bodies[0].points, Vec3(0.05, 0, 0)));
  REQUIRE(s.bodies[1].points.size() == 2);
  CHECK(holds(s.bodies[1].points, Vec3(0.15, 0, 0)));
  REQUIRE(s.bodies[2].points.size() == 2);
  CHECK(holds(s.bodies[2].points, Vec3(0.09, 0, 0)));
  // ground's pins, each once (the crank pin and the rocker pin; the driver names no point)
  REQUIRE(s.groundPoints.size() == 2);
  CHECK(holds(s.groundPoints, Vec3(0.12, 0, 0)));
  CHECK(s.sliders.empty());
  CHECK(s.links.empty());
}

TEST_CASE("a run-time system's scene has its sliders and the links not along them", "[animation]") {
  RuntimeSystem sys;
  const auto barrel = sys.addBody("barrel");
  const auto rod = sys.addBody("rod");
  const auto arm = sys.addBody("arm");
  sys.add(shapes::Spherical(Vec3(1, 0, 0), Vec3(0, 0, 0)), RuntimeSystem::ground(), barrel, "base");
  sys.add(shapes::Translational(Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(2, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0),
                                Vec3(0, 1, 0)),
          barrel, rod, "slide");
  sys.add(shapes::Distance<AnyTimeFunction>(Vec3(0, 0, 0), Vec3(0.1, 0, 0), AnyTimeFunction(linear(0.5, 0.1))),
          barrel, rod, "cylinder");
  sys.add(shapes::Distance<Constant>(Vec3(0, 0, 0.3), Vec3(0, 0.2, 0), constant(0.4)), rod, arm, "tie");
  const io::AnimationScene s = io::animationScene(sys);
  REQUIRE(s.bodies.size() == 3);
  CHECK(s.bodies[1].name == "rod");
  CHECK(s.groundPoints.size() == 1);
  CHECK(s.bodies[0].points.size() == 1);  // the base ball, the slide's point and the cylinder's: all at 0
  CHECK(s.bodies[1].points.size() == 2);  // the slide's and cylinder's point (0.1, 0, 0), the tie's
  REQUIRE(s.sliders.size() == 1);
  CHECK(s.sliders[0].bodyI == 0);
  CHECK(s.sliders[0].bodyJ == 1);
  CHECK((s.sliders[0].hi - Vec3(1, 0, 0)).norm() < 1e-15);  // normalized, from the shape's f_i x g_i
  CHECK((s.sliders[0].sj - Vec3(0.1, 0, 0)).norm() == 0.0);
  CHECK_THAT(s.sliders[0].name, Contains("slide"));
  // the cylinder's length driver runs along the slider (the cylinder shows it); the tie is a link
  REQUIRE(s.links.size() == 1);
  CHECK(s.links[0].bodyI == 1);
  CHECK(s.links[0].bodyJ == 2);
  CHECK_THAT(s.links[0].name, Contains("tie"));
}

TEST_CASE("the frames' quaternions reproduce the rotation matrices", "[animation]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.2, 3.2);
  std::vector<Mat3> cases;
  for (int k = 0; k < 200; ++k) {
    const Vec3 a(angle(rng), angle(rng), angle(rng));
    cases.push_back(k % 2 ? Euler313::rotation(a) : Cardan123::rotation(a));
  }
  // half turns, where the trace is -1 and w = 0: the other branches of Shepperd's method
  for (const Vec3& axis : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(1, 1, 0).normalized()})
    cases.push_back(2.0 * axis * axis.transpose() - Mat3::Identity());
  double worst = 0.0;
  for (const Mat3& A : cases) {
    const Eigen::Vector4d q = io::detail::animation::quaternion(A);
    const Eigen::Quaterniond e(q[3], q[0], q[1], q[2]);  // Eigen's order: w, x, y, z
    worst = std::max(worst, (e.toRotationMatrix() - A).cwiseAbs().maxCoeff());
    CHECK(std::abs(q.norm() - 1.0) < 1e-14);
  }
  CHECK(worst < 1e-13);
}

TEST_CASE("frames are decimated to 60 per simulated second, the first and the last step kept", "[animation]") {
  const auto sys = fourBar();
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(18);
  SECTION("10 s at 1 ms: 601 frames, on the grid k / 60 s") {
    io::AnimationWriter w(io::animationScene(sys));
    for (int k = 0; k <= 10000; ++k) w.addStep(sys, 1e-3 * k, q);
    CHECK(w.steps() == 10001);
    CHECK(w.frames() == 601);
    CHECK(w.interval() == Approx(1.0 / 60.0));
  }
  SECTION("a last step off the grid is kept too") {
    io::AnimationWriter w(io::animationScene(sys));
    for (int k = 0; k <= 1005; ++k) w.addStep(sys, 1e-3 * k, q);  // the last at 1.005 s
    CHECK(w.frames() == 62);                                       // 0, 1/60, ..., 1 s, and 1.005 s
    const std::string json = w.json();
    CHECK_THAT(json, Contains(",1.005]"));
  }
  SECTION("a frame budget: every second frame dropped and the spacing doubled when it is full") {
    io::AnimationOptions o;
    o.maxFrames = 100;
    io::AnimationWriter w(io::animationScene(sys), o);
    for (int k = 0; k <= 10000; ++k) w.addStep(sys, 1e-3 * k, q);
    CHECK(w.frames() <= 101);
    CHECK(w.frames() >= 50);
    CHECK(w.interval() == Approx(8.0 / 60.0));  // 601 frames halved three times to fit 100
  }
}

TEST_CASE("the data is compact, escaped, and marks a failure", "[animation]") {
  const auto sys = fourBar();
  io::AnimationScene scene = io::animationScene(sys, "four</script><b>bar \"x\"");
  scene.plots.push_back(io::AnimationPlot{"angle", "rad", {"angle"}});
  io::AnimationWriter w(std::move(scene));
  Eigen::VectorXd q = Eigen::VectorXd::Zero(18);
  q[0] = 0.123456789;
  const double values[1] = {std::nan("")};
  w.addStep(sys, 0.0, q, values);
  w.setFailure(0.51, "no convergence at t = 0.51 s: residual > 1e-10 in <Spherical>");
  const std::string json = w.json();
  CHECK_THAT(json, Contains("\"pose\":[0.123457,0,0,0,0,0,1,"));  // 6 digits; identity quaternion
  CHECK_THAT(json, Contains("\"values\":[null]"));                // NaN has no JSON form
  CHECK_THAT(json, Contains("\"failure\":{\"t\":0.51,\"message\":\"no convergence"));
  CHECK(json.find('<') == std::string::npos);  // '<' written as \u003c: nothing can end the script
  CHECK_THAT(json, Contains("four\\u003c/script>\\u003cb>bar \\\"x\\\""));
  const std::string page = w.html("var THREE = {};", "/* orbit */");
  CHECK_THAT(page, Contains("<title>four&lt;/script>&lt;b>bar \"x\" - mbkin animation</title>"));
  CHECK(page.find("</script><b>") == std::string::npos);
}

TEST_CASE("the page embeds three.js, or the error names the path and the package", "[animation]") {
  const auto sys = fourBar();
  io::AnimationWriter w(io::animationScene(sys, "four-bar"));
  w.addStep(sys, 0.0, Eigen::VectorXd::Zero(18));
  const fs::path out = fs::temp_directory_path() / ("mbkin-animation-" + std::to_string(::getpid()) + ".html");
  SECTION("written whole, with the scripts and the data inside") {
    FakeThree three;
    w.write(out, three.dir.string());
    std::ifstream in(out);
    const std::string page((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK_THAT(page, Contains("var THREE = {}; /* three stand-in */"));
    CHECK_THAT(page, Contains("/* orbit stand-in */"));
    CHECK_THAT(page, Contains("<script id=\"mbkin-data\" type=\"application/json\">{\"format\":\"mbkin-animation 1\""));
    CHECK_THAT(page, Contains("runSelftest"));
    CHECK(!fs::exists(out.string() + ".tmp"));
    fs::remove(out);
  }
  SECTION("three.js missing") {
    const std::string missing = (fs::temp_directory_path() / "mbkin-no-three-js-here").string();
    try {
      w.write(out, missing);
      FAIL("no error");
    } catch (const io::AnimationError& e) {
      CHECK_THAT(e.what(), Contains(missing + "/three.min.js (No such file or directory)"));
      CHECK_THAT(e.what(), Contains("libjs-three"));
    }
    CHECK(!fs::exists(out));
  }
  SECTION("a folder that cannot be written") {
    FakeThree three;
    const fs::path bad = fs::temp_directory_path() / "mbkin-no-such-folder" / "animation.html";
    try {
      w.write(bad, three.dir.string());
      FAIL("no error");
    } catch (const io::AnimationError& e) {
      CHECK_THAT(e.what(), Contains("cannot write " + bad.string() + ".tmp: No such file or directory"));
    }
  }
}
