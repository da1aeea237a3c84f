#pragma once
/// \file
/// \brief Output sets that are whole or absent: a program's result files written into a private
///        temporary folder beside the target and swapped in as one folder at the end, with a
///        manifest; and single files written under a temporary name and renamed over the target.
///
/// \code
///   mbkin::io::OutputSetOptions o;
///   o.producer = "mbkin simulate";
///   o.arguments = {argv, argv + argc};
///   mbkin::io::OutputSet set("run", o);          // removes dead runs' temporaries beside run/
///   mbkin::io::OutputFile f(set, "trajectory.csv");
///   std::fprintf(f.get(), "t,x\n...");
///   f.close();                                   // throws OutputError with the system's reason
///   set.commit();                                // or set.commitPartial("what failed")
/// \endcode
///
/// What a reader of the target folder sees (docs/robustness.md, "Output folders"):
///  - the folder absent, or one run's whole set: every file the run wrote, and `mbkin-run.json`
///    (the manifest, written last: producer, arguments, times, status, every file with its size);
///  - a failed analysis's set says `"status": "partial"` in its manifest and holds `FAILED.txt`
///    with the failure message; a complete set has no `FAILED.txt`;
///  - never files of two runs: a run writes only inside its own `.<name>.tmp-<pid>-<random>`
///    folder, and only whole folders are renamed. Under concurrent runs the last to finish wins.
///
/// The swap: where Linux offers it (renameat2 with RENAME_EXCHANGE), the new folder and the old
/// set are exchanged in one step, so the target is never absent; elsewhere (or on a file system
/// without it) the old set is renamed aside to `.<name>.old-<pid>-<random>` and the new folder
/// renamed into place, retried when another run's swap comes between the two renames. Either way
/// the old set is then removed.
///
/// Each run holds an advisory lock (flock) on its temporary for as long as it lives, so that a
/// later run tells a dead run's temporary (killed, even by SIGKILL: the kernel drops the lock)
/// from a live one's and removes the dead ones when it starts.
///
/// An existing target is replaced only when it is empty or is an output set (holds the manifest):
/// a folder of other files (`--out $HOME`) is refused with OutputError, never removed.
///
/// POSIX only (open, flock, fsync, kill, sigaction); nothing of the library's core depends on it.

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#if defined(__linux__)
#include <sys/syscall.h>
#endif

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <random>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <mbkin/core/error.hpp>

namespace mbkin::io {

/// \brief A file or folder of the output could not be written, renamed or removed; the message
///        names the path and gives the system's reason (strerror).
class OutputError : public Error {
 public:
  using Error::Error;
};

/// \brief The run was interrupted (SIGINT, SIGTERM, SIGHUP with OutputSet::catchInterrupts()):
///        its temporary is removed and the target keeps what it held before.
class Interrupted : public OutputError {
 public:
  Interrupted(int signal, const std::string& what) : OutputError(what), signal_(signal) {}
  /// \brief The signal that interrupted the run.
  int signal() const noexcept { return signal_; }

 private:
  int signal_;
};

/// \brief The manifest's file name in every output set.
inline constexpr const char* kManifestName = "mbkin-run.json";
/// \brief The file that holds the failure message in a partial set.
inline constexpr const char* kFailureName = "FAILED.txt";

namespace detail::output_set {

inline volatile std::sig_atomic_t interruptSignal = 0;

extern "C" inline void onInterrupt(int sig) {
  if (interruptSignal != 0) {  // the second signal stops at once: the next run removes the temporary
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  interruptSignal = sig;
  static const char kNote[] =
      "\ninterrupted: stopping; the output folder keeps what it held (interrupt again to stop at once)\n";
  const ssize_t ignored = ::write(STDERR_FILENO, kNote, sizeof kNote - 1);
  (void)ignored;
}

inline std::string reason(int err) { return std::strerror(err); }

inline std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

inline std::string randomTag() {
  thread_local std::mt19937_64 gen{std::random_device{}() ^
                             static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count())};
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(gen()));
  return buf;
}

inline std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

inline std::string jsonString(const std::string& s) {
  std::string q = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      q += '\\';
      q += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      q += buf;
    } else {
      q += static_cast<char>(c);
    }
  }
  return q + "\"";
}

// The target made absolute, without a trailing separator, through a symbolic link to the folder it
// names (the link itself stays).
inline std::filesystem::path normalTarget(const std::filesystem::path& target) {
  namespace fs = std::filesystem;
  if (target.empty()) throw OutputError("the output path is empty");
  std::error_code ec;
  fs::path p = fs::absolute(target, ec);
  if (ec) throw OutputError("cannot make " + quoted(target) + " an absolute path: " + ec.message());
  p = p.lexically_normal();
  while (p.has_parent_path() && p.filename().empty()) p = p.parent_path();
  if (fs::is_symlink(p, ec)) {
    const fs::path real = fs::canonical(p, ec);
    if (ec) throw OutputError("cannot follow the symbolic link " + quoted(p) + ": " + ec.message());
    p = real;
  }
  if (p.filename().empty() || p.filename() == "." || p.filename() == ".." || p == p.root_path())
    throw OutputError("cannot write an output set as " + quoted(target) + ": name a folder inside another");
  return p;
}

inline bool processAlive(long pid) {
  if (pid <= 0 || pid > 0x3fffffffL) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

// The pid in "<prefix><pid>-<random>", or -1.
inline long pidOf(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  long pid = 0;
  std::size_t k = prefix.size();
  for (; k < name.size() && name[k] >= '0' && name[k] <= '9' && pid < 0x3fffffffL; ++k) pid = 10 * pid + (name[k] - '0');
  return k > prefix.size() && k < name.size() && name[k] == '-' ? pid : -1;
}

inline double ageSeconds(const std::filesystem::path& p) {
  struct stat st {};
  if (::lstat(p.c_str(), &st) != 0) return 0.0;
  return std::difftime(std::time(nullptr), st.st_mtime);
}

// Removes the temporaries that dead runs left beside \p target: "<.name>.tmp-<pid>-<random>" that
// no process holds locked and whose pid is gone (or that are older than \p staleAfter seconds:
// the pid reused), and "<.name>.old-<pid>-<random>" (an old set renamed aside) whose pid is gone
// or that are older than that; such an old set is renamed back when the target is absent (its run
// died between the rename-aside swap's two steps). Another run's live temporary is never touched.
// Returns how many were removed.
inline int removeStale(const std::filesystem::path& target, double staleAfter) {
  namespace fs = std::filesystem;
  const std::string base = "." + target.filename().string();
  const std::string tmp = base + ".tmp-", old = base + ".old-";
  std::error_code ec;
  int removed = 0;
  fs::directory_iterator it(target.parent_path(), ec);
  if (ec) return 0;
  std::vector<fs::path> candidates;
  for (const fs::directory_entry& e : it) {
    const std::string n = e.path().filename().string();
    if (pidOf(n, tmp) >= 0 || pidOf(n, old) >= 0) candidates.push_back(e.path());
  }
  for (const fs::path& p : candidates) {
    const std::string n = p.filename().string();
    const bool isTemp = pidOf(n, tmp) >= 0;
    const long pid = isTemp ? pidOf(n, tmp) : pidOf(n, old);
    int fd = -1;
    if (isTemp) {
      fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
      if (fd < 0) continue;                      // gone already, or not ours to judge
      if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {  // a live run holds it
        ::close(fd);
        continue;
      }
    }
    // unlocked: a dead run's, or a live run's in the instant between creating and locking it (its
    // pid is alive then, and it is young)
    if (pid != static_cast<long>(::getpid()) && (!processAlive(pid) || ageSeconds(p) > staleAfter)) {
      // a set renamed aside by a run that died before it put its own in place: the target's set again
      if (!isTemp && ::rename(p.c_str(), target.c_str()) == 0) continue;
      fs::remove_all(p, ec);
      if (!ec) ++removed;
    }
    if (fd >= 0) ::close(fd);
  }
  return removed;
}

// true when \p dir may be replaced: an empty folder, an output set (it holds the manifest), or
// nothing (another run's swap has just moved it aside). One open folder is looked at, so that a swap
// between two looks cannot make a set seem a folder of other files.
inline bool replaceable(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno == ENOENT;
  struct stat st {};
  if (::fstatat(fd, kManifestName, &st, AT_SYMLINK_NOFOLLOW) == 0 && S_ISREG(st.st_mode)) {
    ::close(fd);
    return true;
  }
  DIR* d = ::fdopendir(fd);  // owns fd from here
  if (!d) {
    ::close(fd);
    return false;
  }
  bool empty = true;
  while (const dirent* e = ::readdir(d))
    if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0) {
      empty = false;
      break;
    }
  ::closedir(d);
  return empty;
}

inline void refuseForeign(const std::filesystem::path& target) {
  throw OutputError(quoted(target) + " holds files but no " + kManifestName +
                    ": it is not an output set, and a run replaces its output folder whole; remove it or "
                    "choose another folder");
}

inline void syncPath(const std::filesystem::path& p, bool directory) {
  const int fd = ::open(p.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) throw OutputError("cannot open " + quoted(p) + " to flush it to disk: " + reason(errno));
  // a file system that cannot flush a folder (EINVAL) still keeps what was renamed into it
  if (::fsync(fd) != 0 && !(directory && (errno == EINVAL || errno == EROFS))) {
    const int err = errno;
    ::close(fd);
    throw OutputError("cannot flush " + quoted(p) + " to disk: " + reason(err));
  }
  ::close(fd);
}

inline bool lock(int fd) {
  while (::flock(fd, LOCK_EX) != 0)
    if (errno != EINTR) return false;
  return true;
}

// The two paths exchanged in one step; false with errno set where that is not possible.
inline bool exchange(const std::filesystem::path& a, const std::filesystem::path& b) {
#if defined(__linux__) && defined(SYS_renameat2)
  constexpr unsigned kRenameExchange = 1U << 1;  // RENAME_EXCHANGE, <linux/fs.h>
  return ::syscall(SYS_renameat2, AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), kRenameExchange) == 0;
#else
  (void)a;
  (void)b;
  errno = ENOSYS;
  return false;
#endif
}

}  // namespace detail::output_set

/// \brief How an OutputSet describes its run and how it swaps.
struct OutputSetOptions {
  /// \brief The program, as the manifest names it (`mbkin simulate`, `backhoe`).
  std::string producer = "mbkin";
  /// \brief The command line, as the manifest lists it.
  std::vector<std::string> arguments;
  /// \brief Each file and the folder flushed to disk (fsync) before the swap, and the parent after
  ///        it, so that a power cut leaves one whole set too. Off: faster, whole sets still under
  ///        kills and concurrent runs.
  bool sync = true;
  /// \brief The one-step exchange (Linux renameat2) when the file system has it; off: always the
  ///        rename-aside swap (the tests take both ways).
  bool atomicExchange = true;
  /// \brief Unlocked temporaries older than this (seconds) are removed even when their pid is
  ///        alive (a pid the system gave to another process since).
  double staleAfter = 3600.0;
};

/// \brief One run's output folder, written in private and swapped in whole by commit() or
///        commitPartial(); dropped without a trace when destroyed before either.
class OutputSet {
 public:
  /// \brief Prepares the set for \p target: removes dead runs' temporaries beside it, refuses a
  ///        target that is neither a folder nor absent, or a folder of files that is not an output
  ///        set, creates the parent folders and this run's temporary folder (locked).
  /// \throws OutputError naming the path and the system's reason
  explicit OutputSet(const std::filesystem::path& target, OutputSetOptions options = {})
      : options_(std::move(options)), started_(detail::output_set::utcNow()) {
    namespace fs = std::filesystem;
    namespace d = detail::output_set;
    target_ = d::normalTarget(target);
    const fs::path parent = target_.parent_path();
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw OutputError("cannot create the folder " + d::quoted(parent) + ": " + ec.message());
    struct stat st {};
    if (::stat(target_.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode))
        throw OutputError(d::quoted(target_) + " exists and is not a folder: " + d::reason(ENOTDIR));
      if (!d::replaceable(target_)) d::refuseForeign(target_);
    } else if (errno != ENOENT) {
      throw OutputError("cannot look at " + d::quoted(target_) + ": " + d::reason(errno));
    }
    removedStale_ = d::removeStale(target_, options_.staleAfter);
    const std::string stem = "." + target_.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-";
    for (int attempt = 0;; ++attempt) {
      dir_ = parent / (stem + d::randomTag());
      if (::mkdir(dir_.c_str(), 0777) == 0) break;
      if (errno != EEXIST || attempt > 8)
        throw OutputError("cannot create the temporary folder " + d::quoted(dir_) + ": " + d::reason(errno));
    }
    // blocking: a starting run's cleanup may hold the lock for an instant while it looks at the folder
    lock_ = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (lock_ < 0 || !d::lock(lock_)) {
      const int err = errno;
      discard();
      throw OutputError("cannot lock the temporary folder " + d::quoted(dir_) + ": " + d::reason(err));
    }
  }
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  /// \brief Removes the temporary folder unless the set was committed: the target is untouched.
  ~OutputSet() { discard(); }

  /// \brief The folder the set will be (absolute).
  const std::filesystem::path& target() const noexcept { return target_; }
  /// \brief The temporary folder the run writes into (and where a program such as gnuplot runs).
  const std::filesystem::path& directory() const noexcept { return dir_; }
  /// \brief The path of file \p name in the temporary folder; \p name is relative, inside it, and
  ///        not the manifest's or the failure file's.
  /// \throws OutputError for any other name
  std::filesystem::path file(const std::string& name) const {
    const std::filesystem::path n(name);
    bool inside = !name.empty() && n.is_relative();
    for (const std::filesystem::path& part : n) inside = inside && part != ".." && part != ".";
    if (!inside || name == kManifestName || name == kFailureName)
      throw OutputError("'" + name + "' cannot be a file of an output set");
    return dir_ / n;
  }
  /// \brief How many dead runs' temporaries the constructor removed.
  int removedStale() const noexcept { return removedStale_; }

  /// \brief Writes the manifest (status complete) and swaps the set in.
  /// \throws Interrupted when a signal came (the temporary removed), OutputError otherwise
  void commit() { finish(""); }
  /// \brief Writes \p failure to FAILED.txt and the manifest (status partial) and swaps the set
  ///        in: what a failed analysis solved, marked as such.
  void commitPartial(const std::string& failure) { finish(failure.empty() ? "the run failed" : failure); }
  /// \brief Whether commit() or commitPartial() has swapped the set in.
  bool committed() const noexcept { return committed_; }

  /// \brief SIGINT, SIGTERM and SIGHUP only mark the process interrupted (a second one stops it
  ///        at once): the program polls interrupted() and stops; commit() then throws Interrupted
  ///        and the temporary goes. Without this a signal kills the run, and the next run removes
  ///        its temporary.
  static void catchInterrupts() {
    struct sigaction sa {};
    sa.sa_handler = detail::output_set::onInterrupt;
    sigemptyset(&sa.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
  }
  /// \brief The signal that interrupted the run, or 0.
  static int interrupted() noexcept { return static_cast<int>(detail::output_set::interruptSignal); }
  /// \brief Forgets a signal that came: for a program that has handled the interruption and goes
  ///        on to write other sets (a test, an interactive program).
  static void clearInterrupted() noexcept { detail::output_set::interruptSignal = 0; }
  /// \brief When a signal has come (catchInterrupts()), removes the temporary and throws
  ///        Interrupted: the program's way out of a long computation that polls.
  void throwIfInterrupted() {
    if (const int sig = interrupted()) {
      discard();
      dir_.clear();
      throw Interrupted(sig, "interrupted by signal " + std::to_string(sig) + " (" + ::strsignal(sig) + "): " +
                                 detail::output_set::quoted(target_) + " keeps what it held");
    }
  }

 private:
  void discard() noexcept {
    if (lock_ >= 0) ::close(lock_);
    lock_ = -1;
    if (!committed_ && !dir_.empty()) {
      std::error_code ec;
      std::filesystem::remove_all(dir_, ec);
    }
  }

  void finish(const std::string& failure) {
    namespace fs = std::filesystem;
    namespace d = detail::output_set;
    if (committed_ || dir_.empty()) throw OutputError("the output set " + d::quoted(target_) + " was finished already");
    throwIfInterrupted();
    if (!failure.empty()) writeText(dir_ / kFailureName, failure + (failure.back() == '\n' ? "" : "\n"));
    // every file of the run, with its size, in name order
    std::vector<std::pair<std::string, std::uintmax_t>> files;
    std::error_code ec;
    for (fs::recursive_directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
      if (!it->is_regular_file(ec)) continue;
      const std::string rel = it->path().lexically_relative(dir_).generic_string();
      if (rel == kManifestName) continue;
      files.emplace_back(rel, it->file_size(ec));
      if (options_.sync) d::syncPath(it->path(), false);
    }
    if (ec) throw OutputError("cannot list " + d::quoted(dir_) + ": " + ec.message());
    std::sort(files.begin(), files.end());
    std::string m = "{\n  \"producer\": " + d::jsonString(options_.producer) + ",\n  \"arguments\": [";
    for (std::size_t k = 0; k < options_.arguments.size(); ++k)
      m += (k ? ", " : "") + d::jsonString(options_.arguments[k]);
    m += "],\n  \"pid\": " + std::to_string(::getpid()) + ",\n  \"started\": " + d::jsonString(started_) +
         ",\n  \"finished\": " + d::jsonString(d::utcNow()) + ",\n  \"status\": " +
         (failure.empty() ? "\"complete\"" : "\"partial\"");
    if (!failure.empty()) m += ",\n  \"failure\": " + d::jsonString(failure);
    m += ",\n  \"files\": [";
    for (std::size_t k = 0; k < files.size(); ++k)
      m += std::string(k ? "," : "") + "\n    {\"name\": " + d::jsonString(files[k].first) +
           ", \"bytes\": " + std::to_string(files[k].second) + "}";
    m += files.empty() ? "]\n}\n" : "\n  ]\n}\n";
    writeText(dir_ / kManifestName, m);
    if (options_.sync) {
      d::syncPath(dir_ / kManifestName, false);
      d::syncPath(dir_, true);
    }
    throwIfInterrupted();
    swapIn();
    committed_ = true;
    discard();
    if (options_.sync) {
      try {  // the set is in place: a parent that cannot be flushed does not undo that
        d::syncPath(target_.parent_path(), true);
      } catch (const OutputError&) {
      }
    }
  }

  // Puts the temporary folder at the target. Only whole folders move, so whatever a reader finds
  // there is one run's set; when another run's swap comes between two steps, the steps are taken
  // again (the last run to finish wins).
  void swapIn() {
    namespace d = detail::output_set;
    const std::filesystem::path parent = target_.parent_path();
    bool tryExchange = options_.atomicExchange;
    for (int attempt = 0; attempt < 1000; ++attempt) {
      if (::rename(dir_.c_str(), target_.c_str()) == 0) return;  // no set there
      if (errno != EEXIST && errno != ENOTEMPTY)
        throw OutputError("cannot rename " + d::quoted(dir_) + " to " + d::quoted(target_) + ": " + d::reason(errno));
      if (!d::replaceable(target_)) d::refuseForeign(target_);
      std::error_code ec;
      if (tryExchange) {
        if (d::exchange(dir_, target_)) {  // the old set is now at dir_
          std::filesystem::remove_all(dir_, ec);
          return;
        }
        if (errno == ENOENT) continue;  // the set went between the two calls: rename again
        if (errno != EINVAL && errno != ENOSYS && errno != EOPNOTSUPP && errno != ENOTSUP)
          throw OutputError("cannot exchange " + d::quoted(dir_) + " with " + d::quoted(target_) + ": " +
                            d::reason(errno));
        tryExchange = false;  // not on this file system: rename the old set aside instead
      }
      const std::filesystem::path aside =
          parent / ("." + target_.filename().string() + ".old-" + std::to_string(::getpid()) + "-" + d::randomTag());
      if (::rename(target_.c_str(), aside.c_str()) != 0) {
        if (errno == ENOENT) continue;
        throw OutputError("cannot rename " + d::quoted(target_) + " to " + d::quoted(aside) + ": " + d::reason(errno));
      }
      const bool placed = ::rename(dir_.c_str(), target_.c_str()) == 0;
      const int err = errno;
      std::filesystem::remove_all(aside, ec);  // the set that was there, or one a later run replaced
      if (placed) return;
      if (err != EEXIST && err != ENOTEMPTY)
        throw OutputError("cannot rename " + d::quoted(dir_) + " to " + d::quoted(target_) + ": " + d::reason(err));
    }
    throw OutputError("cannot swap " + d::quoted(dir_) + " in as " + d::quoted(target_) +
                      ": other runs replaced it 1000 times in a row");
  }

  static void writeText(const std::filesystem::path& p, const std::string& text) {
    std::FILE* f = std::fopen(p.c_str(), "wb");
    if (!f) throw OutputError("cannot open " + detail::output_set::quoted(p) + " for writing: " + std::strerror(errno));
    const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    int err = wrote ? 0 : errno;
    if (std::fclose(f) != 0 && err == 0) err = errno;
    if (!wrote || err != 0)
      throw OutputError("cannot write " + detail::output_set::quoted(p) + ": " + std::strerror(err ? err : EIO));
  }

  OutputSetOptions options_;
  std::string started_;
  std::filesystem::path target_, dir_;
  int lock_ = -1;
  int removedStale_ = 0;
  bool committed_ = false;
};

/// \brief A file of an output set (or any file) written through stdio, whose errors say why.
class OutputFile {
 public:
  /// \brief Opens \p path for writing (1 MiB buffer).
  /// \throws OutputError naming the path and the system's reason
  explicit OutputFile(const std::filesystem::path& path) : path_(path) {
    file_ = std::fopen(path_.c_str(), "wb");
    if (!file_)
      throw OutputError("cannot open " + detail::output_set::quoted(path_) + " for writing: " + std::strerror(errno));
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  }
  /// \brief Opens file \p name of \p set (OutputSet::file()).
  OutputFile(const OutputSet& set, const std::string& name) : OutputFile(set.file(name)) {}
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile() {
    if (file_) std::fclose(file_);
  }
  /// \brief The stream to write to (until close()).
  std::FILE* get() const noexcept { return file_; }
  /// \brief The file's path.
  const std::filesystem::path& path() const noexcept { return path_; }
  /// \brief Flushes and closes the file.
  /// \throws OutputError when a write, the flush or the close failed (a full disk: "No space left
  ///         on device")
  void close() {
    if (!file_) return;
    const bool bad = std::ferror(file_) != 0;
    int err = bad ? (errno ? errno : EIO) : 0;  // most likely the failed write's errno
    if (std::fflush(file_) != 0 && err == 0) err = errno;
    if (std::fclose(file_) != 0 && err == 0) err = errno;
    file_ = nullptr;
    if (bad || err != 0)
      throw OutputError("cannot write " + detail::output_set::quoted(path_) + ": " + std::strerror(err ? err : EIO));
  }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
};

/// \brief One file written under a temporary name beside its target (`.<name>.tmp-<pid>-<random>`,
///        locked while the writer lives) and renamed over it by commit(): a reader finds the old
///        file or the whole new one. The single-file form of OutputSet (`mbkin sweep --out`).
class AtomicFile {
 public:
  /// \brief Removes dead writers' temporaries of \p target and creates this one's.
  /// \throws OutputError naming the path and the system's reason
  explicit AtomicFile(const std::filesystem::path& target, double staleAfter = 3600.0) {
    namespace d = detail::output_set;
    target_ = d::normalTarget(target);
    std::error_code ec;
    std::filesystem::create_directories(target_.parent_path(), ec);
    if (ec) throw OutputError("cannot create the folder " + d::quoted(target_.parent_path()) + ": " + ec.message());
    if (std::filesystem::is_directory(target_, ec))
      throw OutputError(d::quoted(target_) + " is a folder, not a file: " + d::reason(EISDIR));
    d::removeStale(target_, staleAfter);
    const std::string stem = "." + target_.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-";
    for (int attempt = 0;; ++attempt) {
      temp_ = target_.parent_path() / (stem + d::randomTag());
      fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd_ >= 0) break;
      if (errno != EEXIST || attempt > 8)
        throw OutputError("cannot create " + d::quoted(temp_) + ": " + d::reason(errno));
    }
    if (!d::lock(fd_)) {
      const int err = errno;
      discard();
      throw OutputError("cannot lock " + d::quoted(temp_) + ": " + d::reason(err));
    }
  }
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  /// \brief Removes the temporary unless committed.
  ~AtomicFile() { discard(); }
  /// \brief Where to write (by any means: a std::ofstream, an OutputFile).
  const std::filesystem::path& temporary() const noexcept { return temp_; }
  /// \brief The file the temporary becomes.
  const std::filesystem::path& target() const noexcept { return target_; }
  /// \brief Flushes the written temporary to disk and renames it over the target.
  /// \throws OutputError naming the path and the system's reason (the temporary removed)
  void commit(bool sync = true) {
    namespace d = detail::output_set;
    if (sync && ::fsync(fd_) != 0) {
      const int err = errno;
      discard();
      throw OutputError("cannot flush " + d::quoted(temp_) + " to disk: " + d::reason(err));
    }
    if (::rename(temp_.c_str(), target_.c_str()) != 0) {
      const int err = errno;
      discard();
      throw OutputError("cannot rename " + d::quoted(temp_) + " to " + d::quoted(target_) + ": " + d::reason(err));
    }
    committed_ = true;
    discard();
  }

 private:
  void discard() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    if (!committed_ && !temp_.empty()) {
      std::error_code ec;
      std::filesystem::remove(temp_, ec);
    }
  }

  std::filesystem::path target_, temp_;
  int fd_ = -1;
  bool committed_ = false;
};

}  // namespace mbkin::io
