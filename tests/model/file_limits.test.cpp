// The model loader's size guard (issue 17): a file beyond the limit (kMaxModelFileBytes, 64 MiB, or
// loadModel's maxBytes) is refused before it is read whole, naming the file, its size and the
// limit; a device that never ends (/dev/zero) is read only up to the limit, as a model file and as
// a table file a model names, and so is a FIFO whose writer never stops. The files are made here: a
// sparse file stands for a large one.

#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/stat.h>  // mkfifo
#define MBKIN_TEST_HAVE_FIFO 1
#endif

#include <nlohmann/json.hpp>

#include <mbkin/model/model.hpp>

using namespace mbkin;
using Catch::Matchers::Contains;
namespace fs = std::filesystem;

namespace {

const std::string kModels = std::string(MBKIN_TESTS_DIR) + "/../models";

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A folder of its own under the system's temporary folder, removed at the end of the scope.
struct Scratch {
  fs::path dir = fs::temp_directory_path() /
                 ("mbkin-file-limits-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  Scratch() { fs::create_directories(dir); }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

std::string errorOfLoad(const std::string& path, std::size_t maxBytes = kMaxModelFileBytes) {
  try {
    (void)loadModel(path, true, maxBytes);
  } catch (const ModelFileError& e) {
    return e.what();
  }
  FAIL("no ModelFileError for " << path);
  return "";
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

TEST_CASE("model files: a file beyond maxBytes is refused, naming its size and the limit", "[model][resources]") {
  Scratch s;
  const std::string text = readText(kModels + "/fourbar.json");
  const std::string path = (s.dir / "fourbar.json").string();
  {
    std::ofstream out(path, std::ios::binary);
    out << text;
  }
  CHECK(loadModel(path, true, text.size()).system.coordinates() == 18);  // exactly at the limit: read
  const std::string e = errorOfLoad(path, text.size() - 1);
  CHECK_THAT(e, Contains(path + ": the file holds ") && Contains("(" + std::to_string(text.size()) + " bytes)") &&
                    Contains("more than the limit of " + formatBytes(static_cast<double>(text.size() - 1))) &&
                    Contains("loadModel's maxBytes"));
}

TEST_CASE("model files: a file over 64 MiB is refused before it is read", "[model][resources]") {
  Scratch s;
  const fs::path path = s.dir / "huge.json";
  { std::ofstream out(path, std::ios::binary); }
  fs::resize_file(path, kMaxModelFileBytes + 1);  // sparse: no disk used, 64 MiB + 1 byte long
  const auto start = std::chrono::steady_clock::now();
  const std::string e = errorOfLoad(path.string());
  CHECK(secondsSince(start) < 0.5);  // the size is checked first: nothing read
  CHECK_THAT(e, Contains("huge.json: the file holds 64 MiB (67108865 bytes), more than the limit of 64 MiB") &&
                    Contains("mbkin::kMaxModelFileBytes"));
}

TEST_CASE("model files: /dev/zero is read only up to the limit, as a model file and as a table file",
          "[model][resources]") {
  if (!fs::exists("/dev/zero")) return;
  auto start = std::chrono::steady_clock::now();
  std::string e = errorOfLoad("/dev/zero", 1 << 20);
  CHECK(secondsSince(start) < 5.0);
  CHECK_THAT(e, Contains("/dev/zero: the file is not a regular file and gave more than the limit of 1 MiB without ending"));
  start = std::chrono::steady_clock::now();
  e = errorOfLoad("/dev/zero");  // the default limit: 64 MiB of zeros, then the refusal
  CHECK(secondsSince(start) < 30.0);  // 64 MiB read: not forever, whatever the build
  CHECK_THAT(e, Contains("more than the limit of 64 MiB without ending"));

  nlohmann::json j = nlohmann::json::parse(readText(kModels + "/fourbar.json"), nullptr, true, true);
  j["drivers"][0]["law"] = {{"type", "cubicSpline"}, {"file", "/dev/zero"}, {"time", "t"}, {"column", "crank"}};
  start = std::chrono::steady_clock::now();
  try {
    (void)parseModel(j.dump(), "fourbar.json");
    FAIL("a table file of /dev/zero loaded");
  } catch (const ModelFileError& err) {
    CHECK(err.pointer() == "/drivers/0/law/file");
    CHECK_THAT(err.what(), Contains("cannot read the table \"/dev/zero\"") && Contains("more than the limit of 64 MiB"));
  }
  CHECK(secondsSince(start) < 30.0);  // 64 MiB read: not forever, whatever the build
}

#ifdef MBKIN_TEST_HAVE_FIFO
TEST_CASE("model files: a FIFO whose writer never stops is read only up to the limit", "[model][resources]") {
  Scratch s;
  const fs::path fifo = s.dir / "endless.json";
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  // the writer sends blocks until the reader closes its end (a failed write, not SIGPIPE, ends it)
  const auto previous = std::signal(SIGPIPE, SIG_IGN);
  std::thread writer([&] {
    std::FILE* f = std::fopen(fifo.c_str(), "w");
    if (!f) return;
    std::setvbuf(f, nullptr, _IONBF, 0);
    const std::vector<char> block(65536, ' ');
    while (std::fwrite(block.data(), 1, block.size(), f) == block.size()) {
    }
    std::fclose(f);
  });
  const auto start = std::chrono::steady_clock::now();
  const std::string e = errorOfLoad(fifo.string(), 4 << 20);
  writer.join();
  std::signal(SIGPIPE, previous);
  CHECK(secondsSince(start) < 30.0);
  CHECK_THAT(e, Contains("endless.json: the file is not a regular file and gave more than the limit of 4 MiB without ending"));
}
#endif
