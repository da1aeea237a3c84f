// mbkin/io/output_set.hpp: a set is swapped in whole (by either swap), a partial set carries its
// failure, a dropped or interrupted set leaves the target as it was, I/O errors give the system's
// reason, dead runs' temporaries are removed and live ones kept, and AtomicFile replaces one file.

#include <catch2/catch.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <mbkin/io/output_set.hpp>

namespace fs = std::filesystem;
using mbkin::io::AtomicFile;
using mbkin::io::OutputError;
using mbkin::io::OutputFile;
using mbkin::io::OutputSet;
using mbkin::io::OutputSetOptions;
using Catch::Matchers::Contains;

namespace {

// A fresh folder for one test case, removed at its end.
struct Scratch {
  fs::path dir;
  explicit Scratch(const std::string& name)
      : dir(fs::temp_directory_path() / ("mbkin-io-" + name + "-" + std::to_string(::getpid()))) {
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  ~Scratch() {
    std::error_code ec;
    fs::permissions(dir, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir, ec);
  }
};

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeFile(const OutputSet& set, const std::string& name, const std::string& text) {
  OutputFile f(set, name);
  std::fputs(text.c_str(), f.get());
  f.close();
}

// The names in \p dir, sorted.
std::vector<std::string> names(const fs::path& dir) {
  std::vector<std::string> n;
  for (const auto& e : fs::directory_iterator(dir)) n.push_back(e.path().filename().string());
  std::sort(n.begin(), n.end());
  return n;
}

// A pid that no process has: a child that has exited and been reaped.
long deadPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return static_cast<long>(pid);
}

}  // namespace

TEST_CASE("a complete set is swapped in whole, with its manifest, and replaces the set before it", "[io]") {
  Scratch s("complete");
  const fs::path target = s.dir / "run";
  OutputSetOptions o;
  o.producer = "test \"producer\"";
  o.arguments = {"prog", "--out", target.string()};
  o.atomicExchange = GENERATE(true, false);
  CAPTURE(o.atomicExchange);
  {
    OutputSet set(target, o);
    CHECK(set.directory().parent_path() == s.dir);
    CHECK_THAT(set.directory().filename().string(), Contains(".run.tmp-" + std::to_string(::getpid()) + "-"));
    writeFile(set, "a.csv", "t,x\n0,1\n");
    writeFile(set, "b.txt", "hello\n");
    CHECK_FALSE(fs::exists(target));  // nothing is visible before the swap
    set.commit();
    CHECK(set.committed());
  }
  CHECK(names(s.dir) == std::vector<std::string>{"run"});  // no temporary left beside it
  CHECK(names(target) == std::vector<std::string>{"a.csv", "b.txt", "mbkin-run.json"});
  const std::string m = readText(target / "mbkin-run.json");
  CHECK_THAT(m, Contains("\"producer\": \"test \\\"producer\\\"\""));
  CHECK_THAT(m, Contains("\"status\": \"complete\""));
  CHECK_THAT(m, Contains("{\"name\": \"a.csv\", \"bytes\": 8}"));
  CHECK_THAT(m, Contains("{\"name\": \"b.txt\", \"bytes\": 6}"));
  CHECK_THAT(m, Contains("\"arguments\": [\"prog\", \"--out\", "));
  CHECK_FALSE(fs::exists(target / "FAILED.txt"));

  // the next run's set replaces the whole folder: no file of the first is left
  {
    OutputSet set(target, o);
    writeFile(set, "c.csv", "t\n1\n");
    set.commit();
  }
  CHECK(names(s.dir) == std::vector<std::string>{"run"});
  CHECK(names(target) == std::vector<std::string>{"c.csv", "mbkin-run.json"});
}

TEST_CASE("a failed analysis's partial set holds what it solved and the failure message", "[io]") {
  Scratch s("partial");
  const fs::path target = s.dir / "run";
  {
    OutputSet set(target);
    writeFile(set, "trajectory.csv", "t,x\n0,1\n");
    set.commitPartial("position analysis failed at t = 0.51 s: no convergence");
  }
  CHECK(names(target) == std::vector<std::string>{"FAILED.txt", "mbkin-run.json", "trajectory.csv"});
  CHECK(readText(target / "FAILED.txt") == "position analysis failed at t = 0.51 s: no convergence\n");
  const std::string m = readText(target / "mbkin-run.json");
  CHECK_THAT(m, Contains("\"status\": \"partial\""));
  CHECK_THAT(m, Contains("\"failure\": \"position analysis failed at t = 0.51 s: no convergence\""));
  CHECK_THAT(m, Contains("{\"name\": \"FAILED.txt\", \"bytes\": " + std::to_string(fs::file_size(target / "FAILED.txt")) + "}"));
  // the names the set keeps for itself cannot be written by the program
  OutputSet next(target);
  CHECK_THROWS_AS(next.file("FAILED.txt"), OutputError);
  CHECK_THROWS_AS(next.file("mbkin-run.json"), OutputError);
  CHECK_THROWS_AS(next.file("../escape.csv"), OutputError);
  CHECK_THROWS_AS(next.file("/etc/passwd"), OutputError);
}

TEST_CASE("a set dropped before its commit, or interrupted, leaves the target as it was", "[io]") {
  Scratch s("dropped");
  const fs::path target = s.dir / "run";
  {
    OutputSet set(target);
    writeFile(set, "old.csv", "t\n0\n");
    set.commit();
  }
  {
    OutputSet set(target);
    writeFile(set, "new.csv", "t\n1\n");
    // an exception, an early return: the set goes out of scope uncommitted
  }
  CHECK(names(s.dir) == std::vector<std::string>{"run"});
  CHECK(names(target) == std::vector<std::string>{"mbkin-run.json", "old.csv"});

  OutputSet::catchInterrupts();
  OutputSet set(target);
  writeFile(set, "new.csv", "t\n1\n");
  std::raise(SIGTERM);  // the handler only marks it
  CHECK(OutputSet::interrupted() == SIGTERM);
  try {
    set.commit();
    FAIL("commit() after a signal must throw Interrupted");
  } catch (const mbkin::io::Interrupted& e) {
    CHECK(e.signal() == SIGTERM);
    CHECK_THAT(e.what(), Contains("keeps what it held"));
  }
  CHECK_FALSE(set.committed());
  CHECK(names(s.dir) == std::vector<std::string>{"run"});
  CHECK(names(target) == std::vector<std::string>{"mbkin-run.json", "old.csv"});
  OutputSet::clearInterrupted();
  CHECK(OutputSet::interrupted() == 0);
  std::signal(SIGTERM, SIG_DFL);
}

TEST_CASE("SIGINT and SIGHUP mark the run interrupted as SIGTERM does; a second signal stops it at once", "[io]") {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    CAPTURE(sig);
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      ::close(fds[0]);
      OutputSet::catchInterrupts();
      std::raise(sig);  // marked only: the run goes on to its next time step
      const char marked = OutputSet::interrupted() == sig ? 'm' : 'x';
      if (::write(fds[1], &marked, 1) != 1) ::_exit(3);
      std::raise(sig);  // the second: the default action, at once
      ::_exit(4);
    }
    ::close(fds[1]);
    char said = 0;
    const ssize_t got = ::read(fds[0], &said, 1);
    ::close(fds[0]);
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    CHECK(got == 1);  // the first signal did not end the process ...
    CHECK(said == 'm');  // ... and marked it interrupted by that signal
    CHECK((WIFEXITED(status) ? WEXITSTATUS(status) : 0) == 0);  // 4: the second did not stop it
    REQUIRE(WIFSIGNALED(status));
    CHECK(WTERMSIG(status) == sig);
  }
}

TEST_CASE("I/O errors name the path and give the system's reason", "[io]") {
  Scratch s("errors");
  // a file where the parent folder should be
  std::ofstream(s.dir / "plain").put('x');
  try {
    OutputSet set(s.dir / "plain" / "run");
    FAIL("a set under a file must not be made");
  } catch (const OutputError& e) {
    CHECK_THAT(e.what(), Contains(s.dir.string() + "/plain") && Contains("Not a directory"));
  }
  // a file where the set should be
  try {
    OutputSet set(s.dir / "plain");
    FAIL("a set over a file must not be made");
  } catch (const OutputError& e) {
    CHECK_THAT(e.what(), Contains("exists and is not a folder") && Contains("Not a directory"));
  }
  // a folder of other files is never replaced
  fs::create_directories(s.dir / "home");
  std::ofstream(s.dir / "home" / "thesis.tex").put('x');
  try {
    OutputSet set(s.dir / "home");
    FAIL("a folder that is not an output set must not be replaced");
  } catch (const OutputError& e) {
    CHECK_THAT(e.what(), Contains("holds files but no mbkin-run.json"));
  }
  CHECK(names(s.dir / "home") == std::vector<std::string>{"thesis.tex"});
  // a full disk: /dev/full fails every write with ENOSPC
  if (fs::exists("/dev/full")) {
    OutputFile f(fs::path("/dev/full"));
    for (int k = 0; k < 100000; ++k) std::fputs("0.123456789,0.123456789\n", f.get());
    try {
      f.close();
      FAIL("writing /dev/full must fail");
    } catch (const OutputError& e) {
      CHECK_THAT(e.what(), Contains("/dev/full") && Contains("No space left on device"));
    }
  }
  // a folder nobody may write in (root may write anywhere: not checked then)
  if (::geteuid() != 0) {
    fs::create_directories(s.dir / "locked");
    fs::permissions(s.dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
    try {
      OutputSet set(s.dir / "locked" / "run");
      FAIL("a set in a read-only folder must not be made");
    } catch (const OutputError& e) {
      CHECK_THAT(e.what(), Contains("cannot create the temporary folder") && Contains("Permission denied"));
    }
    fs::permissions(s.dir / "locked", fs::perms::owner_all);
  }
  // a file of a set that cannot be opened: its folder is gone
  OutputSet set(s.dir / "run");
  fs::remove_all(set.directory());
  try {
    OutputFile f(set, "trajectory.csv");
    FAIL("a file in a missing folder must not open");
  } catch (const OutputError& e) {
    CHECK_THAT(e.what(), Contains("trajectory.csv") && Contains("No such file or directory"));
  }
}

TEST_CASE("a run's start removes dead runs' temporaries and keeps live ones", "[io]") {
  Scratch s("stale");
  const fs::path target = s.dir / "run";
  {
    OutputSet set(target);  // a set there: an old set renamed aside is removed, not put back
    set.commit();
  }
  const std::string dead = std::to_string(deadPid());
  const fs::path deadTemp = s.dir / (".run.tmp-" + dead + "-0123456789abcdef");
  const fs::path deadAside = s.dir / (".run.old-" + dead + "-0123456789abcdef");
  const fs::path deadLocked = s.dir / (".run.tmp-" + dead + "-locked");
  for (const fs::path& p : {deadTemp, deadAside, deadLocked}) {
    fs::create_directories(p);
    std::ofstream(p / "trajectory.csv") << "t,x\n0,";  // half a file
  }
  std::ofstream(s.dir / (".run.tmp-" + dead + "-file")) << "half a table";  // AtomicFile's kind
  // a live process's temporary, unlocked (its creator between mkdir and flock): kept while young
  const pid_t sleeper = ::fork();
  if (sleeper == 0) {
    ::execlp("sleep", "sleep", "30", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const fs::path liveTemp = s.dir / (".run.tmp-" + std::to_string(sleeper) + "-young");
  fs::create_directories(liveTemp);
  // a dead pid's temporary that a process still holds locked (a child that inherited it): kept
  const int fd = ::open(deadLocked.c_str(), O_RDONLY | O_DIRECTORY);
  REQUIRE(fd >= 0);
  REQUIRE(::flock(fd, LOCK_EX) == 0);
  // another target's temporaries are not this one's to judge
  const fs::path otherTarget = s.dir / (".other.tmp-" + dead + "-0123456789abcdef");
  fs::create_directories(otherTarget);

  {
    OutputSet set(target);
    CHECK(set.removedStale() == 3);
    set.commit();
  }
  CHECK_FALSE(fs::exists(deadTemp));
  CHECK_FALSE(fs::exists(deadAside));
  CHECK_FALSE(fs::exists(s.dir / (".run.tmp-" + dead + "-file")));
  CHECK(fs::exists(deadLocked));
  CHECK(fs::exists(liveTemp));
  CHECK(fs::exists(otherTarget));
  ::close(fd);  // the lock released: the next start removes it
  ::kill(sleeper, SIGKILL);
  int status = 0;
  ::waitpid(sleeper, &status, 0);
  {
    OutputSet set(target);
    CHECK(set.removedStale() == 2);
  }
  CHECK(names(s.dir) == std::vector<std::string>{".other.tmp-" + dead + "-0123456789abcdef", "run"});
}

TEST_CASE("AtomicFile replaces one file whole, or leaves it", "[io]") {
  Scratch s("atomic");
  const fs::path target = s.dir / "table.csv";
  {
    AtomicFile f(target);
    std::ofstream(f.temporary()) << "pose,x\n0,1\n";
    CHECK_FALSE(fs::exists(target));
    f.commit();
  }
  CHECK(readText(target) == "pose,x\n0,1\n");
  {
    AtomicFile f(target);
    std::ofstream(f.temporary()) << "pose,x\n0,";  // abandoned half-way
  }
  CHECK(readText(target) == "pose,x\n0,1\n");
  CHECK(names(s.dir) == std::vector<std::string>{"table.csv"});
  fs::create_directories(s.dir / "folder.csv");
  CHECK_THROWS_WITH(AtomicFile(s.dir / "folder.csv"), Contains("is a folder") && Contains("Is a directory"));
}

TEST_CASE("a set renamed aside by a run that died before its own was in place is put back", "[io]") {
  Scratch s("restore");
  const fs::path target = s.dir / "run";
  const fs::path aside = s.dir / (".run.old-" + std::to_string(deadPid()) + "-0123456789abcdef");
  fs::create_directories(aside);
  std::ofstream(aside / "mbkin-run.json") << "{}\n";
  std::ofstream(aside / "a.csv") << "t\n0\n";
  {
    OutputSet set(target);  // dropped: only its start's cleanup acts
    CHECK(set.removedStale() == 0);
  }
  CHECK(names(s.dir) == std::vector<std::string>{"run"});
  CHECK(names(target) == std::vector<std::string>{"a.csv", "mbkin-run.json"});
}

TEST_CASE("the manifest names the run's pid and its start and finish times in UTC", "[io]") {
  Scratch s("manifest");
  const fs::path target = s.dir / "run";
  const std::time_t before = std::time(nullptr);
  {
    OutputSet set(target);
    writeFile(set, "a.csv", "t\n0\n");
    set.commit();
  }
  const std::time_t after = std::time(nullptr);
  const std::string m = readText(target / "mbkin-run.json");
  CHECK_THAT(m, Contains("\"pid\": " + std::to_string(::getpid()) + ","));
  // "started" and "finished" are times of this run, written as 2026-12-21T22:55:03Z
  for (const char* key : {"started", "finished"}) {
    INFO(key << " in " << m);
    const std::string k = std::string("\"") + key + "\": \"";
    const std::size_t at = m.find(k);
    REQUIRE(at != std::string::npos);
    const std::string when = m.substr(at + k.size(), 20);
    std::tm tm{};
    REQUIRE(::strptime(when.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm) != nullptr);
    const std::time_t t = ::timegm(&tm);
    CHECK(t >= before);
    CHECK(t <= after);
  }
}

TEST_CASE("a target that is a symbolic link to a folder stays a link; the folder it names is replaced", "[io]") {
  Scratch s("symlink");
  const fs::path real = s.dir / "real", link = s.dir / "link";
  {
    OutputSet set(real);
    writeFile(set, "old.csv", "t\n0\n");
    set.commit();
  }
  fs::create_directory_symlink(real, link);
  {
    OutputSet set(link);
    writeFile(set, "new.csv", "t\n1\n");
    set.commit();
  }
  CHECK(fs::is_symlink(link));
  CHECK(fs::read_symlink(link) == real);
  CHECK(names(real) == std::vector<std::string>{"mbkin-run.json", "new.csv"});
  CHECK(names(s.dir) == std::vector<std::string>{"link", "real"});  // no temporary left beside either
}

TEST_CASE("an unlocked temporary older than an hour is removed even though its pid is alive", "[io]") {
  Scratch s("old");
  const fs::path target = s.dir / "run";
  CHECK(OutputSetOptions{}.staleAfter == 3600.0);
  // a pid that lives (this process's parent) but holds no lock on the folder: its number may have been
  // given to another process since the run that made the folder died
  const std::string live = std::to_string(::getppid());
  const fs::path young = s.dir / (".run.tmp-" + live + "-young"), old = s.dir / (".run.tmp-" + live + "-old");
  fs::create_directories(young);
  fs::create_directories(old);
  fs::last_write_time(old, fs::file_time_type::clock::now() - std::chrono::hours(2));
  {
    OutputSet set(target);
    CHECK(set.removedStale() == 1);
  }
  CHECK_FALSE(fs::exists(old));
  CHECK(fs::exists(young));
}

namespace {

// A child process that writes a set of \p k rows into \p target and commits it, then exits.
pid_t startChild(const fs::path& target, int k, bool exchange) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (int sig = 1; sig < NSIG; ++sig)  // not Catch's handlers: a killed child reports nothing
      if (sig != SIGKILL && sig != SIGSTOP) std::signal(sig, SIG_DFL);
    try {
      OutputSetOptions o;
      o.atomicExchange = exchange;
      o.sync = false;
      OutputSet set(target, o);
      for (const char* name : {"a.csv", "b.csv"}) {
        OutputFile f(set, name);
        for (int r = 0; r <= k; ++r) std::fprintf(f.get(), "%d\n", k);
        f.close();
      }
      set.commit();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child %d: %s\n", k, e.what());
      ::_exit(1);
    }
    ::_exit(0);
  }
  return pid;
}

// "" when \p dir is one child's whole set: both files of k + 1 rows "k", as the manifest lists them.
std::string childSetProblem(const fs::path& dir) {
  const std::string m = readText(dir / "mbkin-run.json");
  if (m.empty()) return "no manifest";
  std::string first;
  for (const char* name : {"a.csv", "b.csv"}) {
    const std::string text = readText(dir / name);
    if (m.find(std::string("{\"name\": \"") + name + "\", \"bytes\": " + std::to_string(text.size()) + "}") ==
        std::string::npos)
      return std::string(name) + " is not as the manifest lists it";
    if (first.empty()) first = text;
    if (text != first) return "a.csv and b.csv are of two runs";
  }
  return names(dir) == std::vector<std::string>{"a.csv", "b.csv", "mbkin-run.json"} ? "" : "other files";
}

}  // namespace

TEST_CASE("concurrent and killed swaps leave one whole set, by the exchange and by the rename aside", "[io]") {
  Scratch s("concurrent");
  const fs::path target = s.dir / "run";
  const bool exchange = GENERATE(true, false);
  CAPTURE(exchange);
  std::vector<pid_t> children;
  for (int k = 0; k < 20; ++k) children.push_back(startChild(target, 10 + k, exchange));
  int ok = 0;
  for (pid_t pid : children) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    ok += WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }
  CHECK(ok == 20);
  CHECK(childSetProblem(target) == "");
  CHECK(names(s.dir) == std::vector<std::string>{"run"});

  // killed at random moments: whole (or, by the rename aside, absent until the next start)
  std::mt19937 random(Catch::rngSeed());
  std::uniform_int_distribution<int> micros(0, 3000);
  int absent = 0;
  for (int k = 0; k < 20; ++k) {
    const pid_t pid = startChild(target, 100 + k, exchange);
    ::usleep(static_cast<useconds_t>(micros(random)));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    if (!fs::exists(target)) {
      ++absent;
      continue;
    }
    CAPTURE(k);
    CHECK(childSetProblem(target) == "");
  }
  if (exchange) CHECK(absent == 0);
  { OutputSet next(target); }  // its start removes the temporaries, and puts an old set back
  CHECK(childSetProblem(target) == "");
  CHECK(names(s.dir) == std::vector<std::string>{"run"});
}
