// `mbkin sweep` run as a user runs it, its CSV read back and checked against closed forms: a full
// turn of the four-bar's crank on every core (its rotation driver's other root and the thread
// shares' starts far from the nominal pose included), coupler lengths as geometry variants
// (Freudenstein with that length), a time grid of the slider-crank, a samples table; and the
// OpenCL device batch against the CPU batch on the backhoe's workspace, where a pose started from
// the nominal pose may converge onto another assembly mode of the bucket linkage.

#include <catch2/catch.hpp>

#include <unistd.h>  // getpid

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <mbkin/batch/samples.hpp>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;

namespace {

namespace fs = std::filesystem;
const std::string kModels = std::string(MBKIN_TESTS_DIR) + "/../models";

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t col(const std::string& name) const {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return k;
    FAIL("no column " << name);
    return 0;
  }
  double num(std::size_t row, const std::string& name) const { return std::stod(rows[row][col(name)]); }
  const std::string& text(std::size_t row, const std::string& name) const { return rows[row][col(name)]; }
};

// A CSV line's cells (a quoted cell may hold commas).
std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> c(1);
  bool quoted = false;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char ch = line[k];
    if (quoted) {
      if (ch == '"' && k + 1 < line.size() && line[k + 1] == '"') {
        c.back() += '"';
        ++k;
      } else if (ch == '"') {
        quoted = false;
      } else {
        c.back() += ch;
      }
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      c.emplace_back();
    } else {
      c.back() += ch;
    }
  }
  return c;
}

std::string readText(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `mbkin sweep ARGS --out FILE` and reads FILE; \p log gets stdout and stderr.
Table sweep(const std::string& args, int expectExit, std::string& log) {
  static int run = 0;
  const fs::path dir = fs::temp_directory_path() / ("mbkin-sweep-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / ("run" + std::to_string(++run) + ".csv"), logFile = dir / "log.txt";
  const std::string cmd = std::string("'") + MBKIN_CLI + "' sweep " + args + " --out '" + out.string() + "' > '" +
                          logFile.string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  log = readText(logFile);
  INFO(cmd << "\n" << log);
  REQUIRE(WIFEXITED(rc));
  REQUIRE(WEXITSTATUS(rc) == expectExit);
  Table t;
  std::ifstream in(out);
  REQUIRE(in);
  std::string line;
  REQUIRE(std::getline(in, line));
  t.header = cells(line);
  while (std::getline(in, line)) {
    t.rows.push_back(cells(line));
    REQUIRE(t.rows.back().size() == t.header.size());
  }
  fs::remove(out);
  return t;
}

}  // namespace

TEST_CASE("mbkin sweep: a full turn of the four-bar's crank follows Freudenstein on every core", "[tools]") {
  std::string log;
  const Table t = sweep("'" + kModels + "/fourbar.json' --grid 'crank drive=0:6.2:100' --threads 2", 0, log);
  REQUIRE(t.rows.size() == 100);
  CHECK(t.header[1] == "crank drive");
  const FourBarGeometry g;
  double err = 0.0, coupler = 0.0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    REQUIRE(t.text(k, "status") == "success");
    const double th = t.num(k, "crank drive");
    CHECK(th == Approx(6.2 * static_cast<double>(k) / 99.0).margin(1e-15));
    const FourBarExact x = fourBarExact(g, TimeValue{th, 0.0, 0.0});
    err = std::max({err, std::abs(wrapAngle(t.num(k, "rocker angle") - x.th4)),
                    std::abs(wrapAngle(t.num(k, "crank angle") - th))});
    coupler = std::max(coupler, std::abs(t.num(k, "coupler length") - g.b));
  }
  CAPTURE(err, coupler, log);
  CHECK(err < 1e-10);
  CHECK(coupler < 1e-12);
}

TEST_CASE("mbkin sweep: coupler lengths as geometry variants follow Freudenstein with that length", "[tools]") {
  std::string log;
  // /joints/2/si/0: the x of the rocker cross in the coupler's frame, the coupler's length
  const Table t = sweep("'" + kModels + "/fourbar.json' --grid /joints/2/si/0=0.14:0.16:5 --grid 'crank drive=0.2:1:3'",
                        0, log);
  REQUIRE(t.rows.size() == 15);
  double err = 0.0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    REQUIRE(t.text(k, "status") == "success");
    FourBarGeometry g;
    g.b = t.num(k, "/joints/2/si/0");
    const FourBarExact x = fourBarExact(g, TimeValue{t.num(k, "crank drive"), 0.0, 0.0});
    err = std::max({err, std::abs(wrapAngle(t.num(k, "rocker angle") - x.th4)), std::abs(t.num(k, "coupler length") - g.b)});
  }
  CAPTURE(err, log);
  CHECK(err < 1e-10);
  // the serpentine walk: consecutive rows differ in one axis by one step
  for (std::size_t k = 1; k < t.rows.size(); ++k) {
    const int changed = (t.num(k, "/joints/2/si/0") != t.num(k - 1, "/joints/2/si/0")) +
                        (t.num(k, "crank drive") != t.num(k - 1, "crank drive"));
    CHECK(changed == 1);
  }
}

TEST_CASE("mbkin sweep: a time grid of the slider-crank, with the drivers' rates", "[tools]") {
  std::string log;
  const Table t = sweep("'" + kModels + "/slider_crank.json' --grid t=0:7:36 --coordinates", 0, log);
  REQUIRE(t.rows.size() == 36);
  const SliderCrankGeometry g;
  double err = 0.0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    REQUIRE(t.text(k, "status") == "success");
    const SliderCrankExact x = sliderCrankExact(g, TimeValue{0.3 + t.num(k, "t"), 1.0, 0.0});
    err = std::max({err, std::abs(t.num(k, "slider travel") - x.x), std::abs(t.num(k, "slider travel.rate") - x.xd),
                    std::abs(t.num(k, "slider travel.acceleration") - x.xdd), std::abs(t.num(k, "slider x") - x.x)});
  }
  CAPTURE(err, log);
  CHECK(err < 1e-10);
}

TEST_CASE("mbkin sweep: a samples table, comments and all", "[tools]") {
  const fs::path samples = fs::temp_directory_path() / ("mbkin-samples-" + std::to_string(::getpid()) + ".csv");
  {
    std::ofstream f(samples);
    f << "crank drive, /joints/2/si/0\n0.3, 0.15\n# a comment\n\n0.9, 0.14\n0.6, 0.16\n";
  }
  std::string log;
  const Table t = sweep("'" + kModels + "/fourbar.json' --samples '" + samples.string() + "'", 0, log);
  fs::remove(samples);
  REQUIRE(t.rows.size() == 3);
  double err = 0.0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    REQUIRE(t.text(k, "status") == "success");
    CHECK(t.num(k, "pose") == static_cast<double>(k));
    FourBarGeometry g;
    g.b = t.num(k, "/joints/2/si/0");
    err = std::max(err, std::abs(wrapAngle(t.num(k, "rocker angle") -
                                           fourBarExact(g, TimeValue{t.num(k, "crank drive"), 0.0, 0.0}).th4)));
  }
  CHECK(t.num(1, "crank drive") == 0.9);
  CAPTURE(err, log);
  CHECK(err < 1e-10);
}

TEST_CASE("mbkin sweep: Monte-Carlo poses from --random are the generator's values, each solved", "[tools]") {
  // value k of each NAME is mbkin::sampleValue(spec, k, j) (Philox4x32-10 from the seed), written
  // to the table to the last bit; each pose follows Freudenstein with its coupler length
  InputSamples spec;
  spec.seed = 11;
  spec.count = 40;
  spec.slots = {SampleDistribution::uniform(0.2, 1.0), SampleDistribution::normal(0.15, 0.002)};
  const std::string args = "'" + kModels + "/fourbar.json' --random 'crank drive=uniform:0.2:1.0' "
                           "--random '/joints/2/si/0=normal:0.15:0.002' --count 40 --seed 11";
  std::string log;
  const Table t = sweep(args, 0, log);
  REQUIRE(t.rows.size() == 40);
  double err = 0.0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    REQUIRE(t.text(k, "status") == "success");
    CHECK(t.num(k, "crank drive") == sampleValue(spec, static_cast<Eigen::Index>(k), 0));
    CHECK(t.num(k, "/joints/2/si/0") == sampleValue(spec, static_cast<Eigen::Index>(k), 1));
    FourBarGeometry g;
    g.b = t.num(k, "/joints/2/si/0");
    err = std::max(err, std::abs(wrapAngle(t.num(k, "rocker angle") -
                                           fourBarExact(g, TimeValue{t.num(k, "crank drive"), 0.0, 0.0}).th4)));
  }
  CAPTURE(err, log);
  CHECK(err < 1e-10);
  CHECK_THAT(log, Catch::Contains("40 poses, 40 solved, 0 failed"));
  // the same seed, the same table; another seed, other values
  std::string again;
  CHECK(sweep(args, 0, again).rows == t.rows);
  const Table other = sweep("'" + kModels + "/fourbar.json' --random 'crank drive=uniform:0.2:1.0' --count 40 --seed 12",
                            0, again);
  CHECK(other.num(0, "crank drive") != t.num(0, "crank drive"));
}

TEST_CASE("mbkin sweep: crank angles beyond a four-bar's toggle are failed rows, the others solved", "[tools]") {
  // issue 17's four-bar (a = 60, b = 70, c = 50, d = 100 mm): the crank reaches only
  // th* = acos((a^2 + d^2 - (b + c)^2) / (2 a d)) = 1.6375 rad; the poses beyond have no assembly, and
  // the walk towards them from a solved neighbour cannot arrive
  const FourBarGeometry g{0.06, 0.07, 0.05, 0.1};
  const double toggle = std::acos((g.a * g.a + g.d * g.d - (g.b + g.c) * (g.b + g.c)) / (2 * g.a * g.d));
  const Eigen::VectorXd q = fourBarGuess(g, 0.5, 0.0, 0.0);
  std::ostringstream m;
  m.precision(17);
  const auto body = [&](const char* name, int k) {
    m << "{\"name\": \"" << name << "\", \"euler\": \"Cardan123\", \"position\": [" << q[6 * k] << ", "
      << q[6 * k + 1] << ", " << q[6 * k + 2] << "], \"angles\": [0, 0, " << q[6 * k + 5] << "]}";
  };
  m << "{\"name\": \"toggle four-bar\", \"bodies\": [";
  body("crank", 0);
  m << ", ";
  body("coupler", 1);
  m << ", ";
  body("rocker", 2);
  m << "], \"joints\": ["
    << "{\"type\": \"Revolute\", \"name\": \"crank pin\", \"i\": \"ground\", \"j\": \"crank\", \"si\": [0, 0, 0], "
    << "\"sj\": [0, 0, 0], \"hi\": [0, 0, 1], \"hj\": [0, 0, 1]}, "
    << "{\"type\": \"Spherical\", \"name\": \"coupler ball\", \"i\": \"crank\", \"j\": \"coupler\", \"si\": [" << g.a
    << ", 0, 0], \"sj\": [0, 0, 0]}, "
    << "{\"type\": \"Universal\", \"name\": \"rocker cross\", \"i\": \"coupler\", \"j\": \"rocker\", \"si\": [" << g.b
    << ", 0, 0], \"sj\": [" << g.c << ", 0, 0], \"hi\": [0, 1, 0], \"hj\": [0, 0, 1]}, "
    << "{\"type\": \"Revolute\", \"name\": \"rocker pin\", \"i\": \"ground\", \"j\": \"rocker\", \"si\": [" << g.d
    << ", 0, 0], \"sj\": [0, 0, 0], \"hi\": [0, 0, 1], \"hj\": [0, 0, 1]}], "
    << "\"drivers\": [{\"type\": \"RotationDriver\", \"name\": \"crank drive\", \"i\": \"ground\", \"j\": \"crank\", "
    << "\"hi\": [0, 0, 1], \"hj\": [0, 0, 1], \"law\": {\"type\": \"linear\", \"f0\": 0.5, \"rate\": 0}}], "
    << "\"outputs\": [{\"name\": \"rocker angle\", \"type\": \"angle\", \"joint\": \"rocker pin\"}]}";
  const fs::path file = fs::temp_directory_path() / ("mbkin-toggle-fourbar-" + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(file);
    out << m.str();
  }
  std::string log;
  const Table t = sweep("'" + file.string() + "' --grid 'crank drive=0.7:2.2:16'", 1, log);
  fs::remove(file);
  REQUIRE(t.rows.size() == 16);
  int solved = 0, failed = 0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const double th = t.num(k, "crank drive");
    CAPTURE(th, t.text(k, "status"), t.text(k, "message"));
    if (th < toggle) {
      REQUIRE(t.text(k, "status") == "success");
      CHECK(wrapAngle(t.num(k, "rocker angle") - fourBarExact(g, TimeValue{th, 0.0, 0.0}).th4) ==
            Approx(0.0).margin(1e-9));
      ++solved;
    } else {
      CHECK(t.text(k, "status") != "success");
      CHECK_FALSE(t.text(k, "message").empty());
      CHECK(t.text(k, "rocker angle").empty());
      ++failed;
    }
  }
  CHECK(solved == 10);  // 0.7 .. 1.6 rad
  CHECK(failed == 6);   // 1.7 .. 2.2 rad
  CHECK_THAT(log, Catch::Contains("16 poses, 10 solved, 6 failed"));
}

TEST_CASE("mbkin sweep: poses out of stroke are rows with their status, the others solved", "[tools]") {
  std::string log;
  // the boom cylinder's stroke is [1.396, 1.896] m
  const Table t = sweep("'" + kModels + "/backhoe.json' --grid 'boom cylinder=1.3:1.6:4'", 1, log);
  REQUIRE(t.rows.size() == 4);
  CHECK(t.text(0, "status") == "invalid input");
  CHECK_THAT(t.text(0, "message"), Catch::Contains("outside the admissible range [1.396, 1.896] m"));
  CHECK(t.text(0, "bucket tip.x").empty());
  for (std::size_t k = 1; k < 4; ++k) CHECK(t.text(k, "status") == "success");
  CHECK_THAT(log, Catch::Contains("4 poses, 3 solved, 1 failed (1 invalid input)"));
}

TEST_CASE("mbkin sweep: the three policies give the same poses on a slider-crank grid", "[tools]") {
  // the CPU batch and its walks with each linear-algebra policy: the same poses (the dense and the
  // classical solvers are independent of the sparse LU), to 1e-12 in every coordinate
  const std::string grid = "'" + kModels + "/slider_crank.json' --grid 'crank drive=0.3:6.5:25' --coordinates --threads 2";
  std::string logSparse, logEigen, logClassical;
  const Table sparse = sweep(grid + " --policy sparse", 0, logSparse);
  const Table eigen = sweep(grid + " --policy eigen", 0, logEigen);
  const Table classical = sweep(grid + " --policy classical", 0, logClassical);
  REQUIRE(sparse.rows.size() == 25);
  REQUIRE(eigen.header == sparse.header);
  REQUIRE(classical.header == sparse.header);
  const std::size_t first = sparse.col("message") + 1;  // the outputs, then the coordinates
  REQUIRE(sparse.header.size() > first + 12);
  double err = 0.0;
  for (std::size_t k = 0; k < sparse.rows.size(); ++k) {
    REQUIRE(sparse.text(k, "status") == "success");
    REQUIRE(eigen.text(k, "status") == "success");
    REQUIRE(classical.text(k, "status") == "success");
    for (std::size_t c = first; c < sparse.header.size(); ++c) {
      const double x = std::stod(sparse.rows[k][c]);
      err = std::max({err, std::abs(std::stod(eigen.rows[k][c]) - x), std::abs(std::stod(classical.rows[k][c]) - x)});
    }
  }
  CAPTURE(err);
  CHECK(err < 1e-12);
  // and each policy's slider travel is the closed form's
  const SliderCrankGeometry g;
  double exact = 0.0;
  for (const Table* t : {&sparse, &eigen, &classical})
    for (std::size_t k = 0; k < t->rows.size(); ++k)
      exact = std::max(exact, std::abs(t->num(k, "slider travel") -
                                       sliderCrankExact(g, TimeValue{t->num(k, "crank drive"), 0.0, 0.0}).x));
  CAPTURE(exact);
  CHECK(exact < 1e-10);
}

#ifdef MBKIN_CLI_OPENCL
TEST_CASE("mbkin sweep: the OpenCL device batch gives the CPU batch's workspace", "[tools][opencl]") {
  const std::string grid = "'" + kModels +
                           "/backhoe.json' --grid 'boom cylinder=1.4:1.89:12' --grid 'arm cylinder=1.5:2.0:12' "
                           "--grid 'bucket cylinder=1.1:1.5:10'";
  std::string logCpu, logDevice;
  const Table cpu = sweep(grid, 0, logCpu);
  const Table dev = sweep(grid + " --device opencl", 0, logDevice);
  if (logDevice.find("device:") == std::string::npos) {
    // no OpenCL device here: reported as skipped (SKIP_RETURN_CODE 77), never as passed
    std::cout << "SKIPPED: no OpenCL device for mbkin sweep --device opencl: " << logDevice << std::endl;
    std::exit(77);
  }
  REQUIRE(cpu.rows.size() == 1440);
  REQUIRE(dev.rows.size() == cpu.rows.size());
  double err = 0.0;
  for (std::size_t k = 0; k < cpu.rows.size(); ++k) {
    REQUIRE(cpu.text(k, "status") == "success");
    REQUIRE(dev.text(k, "status") == "success");
    for (const char* c : {"bucket tip.x", "bucket tip.z", "bucket angle", "arm angle"})
      err = std::max(err, std::abs(cpu.num(k, c) - dev.num(k, c)));
  }
  CAPTURE(err, logDevice);
  CHECK(err < 1e-10);
}
#endif

