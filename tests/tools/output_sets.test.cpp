// The output-set figure (mbkin/io/output_set.hpp, docs/robustness.md): the real `mbkin simulate`
// run 20 times at once into one --out, and 20 times killed (SIGKILL, SIGTERM) at random moments.
// Every set a reader can see must be one run's whole set: the manifest there, every file it lists
// present with its size and no other, every CSV parseable with one column count and all its rows;
// and no temporary may be left beside --out once the next run has started.

#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kModels = std::string(MBKIN_TESTS_DIR) + "/../models";
constexpr int kRuns = 20;

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// `mbkin simulate` of the four-bar (trajectory.csv and outputs.csv) into \p out, started in the
// background, its output thrown away: 10 + \p k steps of 0.01 s (+1 for t = 0), so that the runs'
// files differ and a mix of two runs' files would show.
pid_t startRun(const fs::path& out, int k) {
  const std::string model = kModels + "/fourbar.json", dir = out.string();
  const std::string t1 = std::to_string(0.1 + 0.01 * k);
  // The child is a copy of this process, with Catch's handlers of fatal signals, until its exec: a
  // SIGTERM in between would make it report a failure of its own. The signals wait until it has
  // the default handlers again.
  sigset_t all, before;
  sigfillset(&all);
  ::sigprocmask(SIG_BLOCK, &all, &before);
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (int sig = 1; sig < NSIG; ++sig)
      if (sig != SIGKILL && sig != SIGSTOP) std::signal(sig, SIG_DFL);
    ::sigprocmask(SIG_SETMASK, &before, nullptr);
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
    ::execl(MBKIN_CLI, MBKIN_CLI, "simulate", model.c_str(), "--t1", t1.c_str(), "--dt", "0.01", "--out", dir.c_str(),
            "--no-plots", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::sigprocmask(SIG_SETMASK, &before, nullptr);
  return pid;
}

int waitFor(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

// "" when every cell of \p path's rows is a number and every row has the header's count of cells,
// and there are \p rows of them; else what is wrong.
std::string csvProblem(const fs::path& path, long rows) {
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return path.string() + ": no header";
  const auto cells = [](const std::string& l) { return 1 + std::count(l.begin(), l.end(), ','); };
  const long columns = cells(line);
  long n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (cells(line) != columns) return path.string() + ": row " + std::to_string(n) + " has another column count";
    std::istringstream row(line);
    for (std::string c; std::getline(row, c, ',');) {
      char* end = nullptr;
      std::strtod(c.c_str(), &end);
      if (c.empty() || *end != '\0') return path.string() + ": row " + std::to_string(n) + ": '" + c + "' is no number";
    }
  }
  if (n != rows) return path.string() + ": " + std::to_string(n) + " rows, not " + std::to_string(rows);
  return "";
}

// "" when \p dir is one run's whole, complete set; else what is wrong. \p pid: the manifest's run.
std::string setProblem(const fs::path& dir, long& pid) {
  const std::string m = readText(dir / "mbkin-run.json");
  if (m.empty()) return "no manifest in " + dir.string();
  if (m.find("\"status\": \"complete\"") == std::string::npos) return "the set is not complete:\n" + m;
  std::smatch match;
  if (!std::regex_search(m, match, std::regex("\"pid\": ([0-9]+)"))) return "no pid in the manifest";
  pid = std::stol(match[1]);
  if (!std::regex_search(m, match, std::regex("\"--t1\", \"([0-9.]+)\""))) return "no --t1 in the manifest";
  const long rows = std::lround(std::stod(match[1]) / 0.01) + 1;  // the steps this run solved
  std::set<std::string> listed;
  const std::regex file("\\{\"name\": \"([^\"]+)\", \"bytes\": ([0-9]+)\\}");
  for (auto it = std::sregex_iterator(m.begin(), m.end(), file); it != std::sregex_iterator(); ++it) {
    const fs::path p = dir / (*it)[1].str();
    listed.insert((*it)[1].str());
    std::error_code ec;
    if (fs::file_size(p, ec) != std::stoull((*it)[2].str()) || ec) return p.string() + " is missing or of another size";
    if (p.extension() == ".csv")
      if (const std::string e = csvProblem(p, rows); !e.empty()) return e;
  }
  if (listed != std::set<std::string>{"outputs.csv", "trajectory.csv"}) return "the manifest lists other files:\n" + m;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n != "mbkin-run.json" && !listed.count(n)) return "a file the manifest does not list: " + n;
  }
  return "";
}

// The entries beside the set that are not the set.
std::vector<std::string> temporaries(const fs::path& root) {
  std::vector<std::string> t;
  for (const auto& e : fs::directory_iterator(root))
    if (e.path().filename() != "run") t.push_back(e.path().filename().string());
  return t;
}

struct Root {
  fs::path dir = fs::temp_directory_path() / ("mbkin-output-sets-" + std::to_string(::getpid()));
  Root() {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Root() { fs::remove_all(dir); }
};

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

TEST_CASE("20 concurrent mbkin simulate runs into one --out leave one run's whole set", "[tools]") {
  Root root;
  const fs::path out = root.dir / "run";
  const auto start = std::chrono::steady_clock::now();
  std::vector<pid_t> runs;
  for (int k = 0; k < kRuns; ++k) runs.push_back(startRun(out, k));
  int succeeded = 0;
  for (pid_t pid : runs) {
    const int status = waitFor(pid);
    succeeded += WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }
  const double seconds = secondsSince(start);
  long pid = 0;
  const std::string problem = setProblem(out, pid);
  CAPTURE(seconds, problem);
  CHECK(succeeded == kRuns);
  CHECK(problem.empty());
  CHECK(std::find(runs.begin(), runs.end(), static_cast<pid_t>(pid)) != runs.end());  // one of these runs
  CHECK(temporaries(root.dir).empty());
  WARN(kRuns << " concurrent runs in " << seconds << " s");
}

TEST_CASE("mbkin simulate runs killed at random moments leave a whole set, and the next run no temporary",
          "[tools]") {
  Root root;
  const fs::path out = root.dir / "run";
  auto start = std::chrono::steady_clock::now();
  REQUIRE(waitFor(startRun(out, kRuns)) == 0);  // the set that the killed runs would replace
  const double one = secondsSince(start);
  long pid = 0;
  REQUIRE(setProblem(out, pid) == "");
  std::mt19937 random(Catch::rngSeed());
  std::uniform_real_distribution<double> moment(0.0, 1.2 * one);
  int replaced = 0, leftTemporaries = 0, stopped = 0;
  start = std::chrono::steady_clock::now();
  for (int k = 0; k < kRuns; ++k) {
    const long before = pid;
    const pid_t run = startRun(out, k);
    std::this_thread::sleep_for(std::chrono::duration<double>(moment(random)));
    const int signal = k % 2 == 0 ? SIGKILL : SIGTERM;
    ::kill(run, signal);
    const int status = waitFor(run);
    CAPTURE(k, signal, status);
    // whole, or (only where the system has no one-step exchange) absent between two renames
    if (fs::exists(out)) {
      const std::string problem = setProblem(out, pid);
      CAPTURE(problem);
      CHECK(problem.empty());
      replaced += pid != before;
    }
    // a run that SIGTERM stopped (rather than killed before its handler was in place) has removed
    // its own temporary, and had removed those of the runs killed before it when it started
    if (WIFEXITED(status) && WEXITSTATUS(status) == 128 + SIGTERM) {
      ++stopped;
      CHECK(temporaries(root.dir).empty());
    }
    leftTemporaries += !temporaries(root.dir).empty();
  }
  const double killed = secondsSince(start);
  REQUIRE(waitFor(startRun(out, kRuns + 1)) == 0);
  const std::string problem = setProblem(out, pid);
  CAPTURE(problem, temporaries(root.dir));
  CHECK(problem.empty());
  CHECK(temporaries(root.dir).empty());  // the last run removed what the killed ones left
  WARN(kRuns << " runs killed in " << killed << " s (one run " << one << " s): " << replaced
             << " had swapped their set in, " << stopped << " were stopped by SIGTERM's handler, "
             << leftTemporaries << " times a temporary was left until the next start");
}
