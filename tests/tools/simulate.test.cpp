// `mbkin simulate` run as a user runs it: its outputs.csv read back against the slider-crank's
// closed form (tests/support/mechanisms.hpp), the pictures drawn, no temporaries left.

#include <catch2/catch.hpp>

#include <sys/wait.h>  // WIFEXITED
#include <unistd.h>    // getpid

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../support/mechanisms.hpp"

using namespace mbkin;
using namespace mbkin_test;
using Catch::Matchers::Contains;

namespace {

const std::string kModels = std::string(MBKIN_TESTS_DIR) + "/../models";

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("mbkin simulate writes outputs.csv as the closed form has it, and the pictures",
          "[tools]") {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / ("mbkin-outputs-test-" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string cmd = std::string("'") + MBKIN_CLI + "' simulate '" + kModels +
                          "/slider_crank.json' --t1 2 --dt 0.01 --out '" + out.string() + "' > '" + out.string() +
                          ".log' 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream in(out / "outputs.csv");
  REQUIRE(in);
  std::string line;
  REQUIRE(std::getline(in, line));
  CHECK(line.rfind("t,crank angle,crank angle.rate,crank angle.acceleration,slider travel,", 0) == 0);
  const SliderCrankGeometry g;
  int rows = 0;
  double err = 0.0;
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::vector<double> v;
    std::string c;
    while (std::getline(cells, c, ',')) v.push_back(std::stod(c));
    REQUIRE(v.size() == 1 + 3 + 3 + 9 + 3);
    const SliderCrankExact x = sliderCrankExact(g, TimeValue{0.3 + v[0], 1.0, 0.0});
    err = std::max({err, std::abs(v[1] - (0.3 + v[0])), std::abs(v[4] - x.x), std::abs(v[5] - x.xd),
                    std::abs(v[16] - x.psi)});
    ++rows;
  }
  CAPTURE(err, readText(out.string() + ".log"));
  CHECK(rows == 201);
  CHECK(err < 1e-11);
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    for (const char* png : {"crank_angle.png", "slider_travel.png", "crank_ball.png", "rod_angle.png"}) {
      CAPTURE(png);
      CHECK(fs::file_size(out / png) > 1000);
    }
  } else {
    WARN("gnuplot is not on PATH: the pictures are not checked");
    CHECK_THAT(readText(out.string() + ".log"), Contains("gnuplot is not on PATH"));
  }
  for (const auto& e : fs::directory_iterator(out)) CHECK(e.path().string().find(".part") == std::string::npos);
  fs::remove_all(out);
  fs::remove(out.string() + ".log");
}

TEST_CASE("mbkin simulate that cannot write its files says why and leaves the previous set as it was",
          "[tools]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mbkin-write-failure-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "run", log = dir / "log.txt";
  const auto simulate = [&](const std::string& limits, const std::string& args) {
    // the shell's file-size limit (ulimit -f, KiB) with SIGXFSZ ignored: a write beyond it fails with
    // EFBIG, as a full disk fails with ENOSPC, and the program goes on to handle it
    const std::string cmd = "bash -c \"" + limits + "'" + MBKIN_CLI + "' simulate '" + kModels + "/backhoe.json' " +
                            args + " --out '" + out.string() + "'\" > '" + log.string() + "' 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  REQUIRE(simulate("", "--t1 0.05 --dt 0.01") == 0);  // the previous set: 6 steps
  const std::string manifest = readText((out / "mbkin-run.json").string());
  const std::string trajectory = readText((out / "trajectory.csv").string());
  REQUIRE(!manifest.empty());

  const int rc = simulate("trap '' XFSZ; ulimit -f 64; ", "--t1 2 --dt 1e-3");  // ~2.6 MB of trajectory
  const std::string said = readText(log.string());
  INFO(said);
  CHECK(rc == 1);
  CHECK_THAT(said, Contains("cannot write '") && Contains("trajectory.csv': File too large") &&
                       Contains(out.string() + " was left as it was"));
  CHECK(readText((out / "mbkin-run.json").string()) == manifest);
  CHECK(readText((out / "trajectory.csv").string()) == trajectory);
  for (const auto& e : fs::directory_iterator(dir)) {  // no temporary folder of the failed run
    CAPTURE(e.path().string());
    CHECK((e.path() == out || e.path() == log));
  }
  fs::remove_all(dir);
}
