// What the subcommands of the mbkin command share: exit codes, argument parsing, CSV files whose
// write errors say why, progress on stderr.
#pragma once

#include <unistd.h>  // isatty

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <locale>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <mbkin/core/resources.hpp>

namespace mbkin_cli {

inline constexpr int kOk = 0;
inline constexpr int kAnalysisFailed = 1;
inline constexpr int kBadInput = 2;

inline bool isHelp(const std::string& a) { return a == "-h" || a == "--help"; }

// The resource guards' defaults (docs/robustness.md, "Resource guards"), changed by --max-output
// and --max-memory (0: no limit).
inline constexpr double kDefaultMaxOutput = 1.0 * mbkin::kGiB;
inline constexpr double kDefaultMaxMemory = 2.0 * mbkin::kGiB;
// Bytes a number takes in a CSV row (17 significant digits, a sign, a point, an exponent at times,
// the comma): 20, about the mean where every coordinate moves (mbkin simulate of models/backhoe.json:
// 18.9 in trajectory.csv, 20.6 in outputs.csv). A planar model's zeros take 2 bytes, so for one the
// estimate is high (models/fourbar.json: 7.0 in trajectory.csv).
inline constexpr double kCsvNumberBytes = 20.0;

// A limit as a suggestion for the command line: \p bytes rounded up to whole GiB ("37G").
inline std::string wholeGiB(double bytes) {
  return std::to_string(static_cast<long long>(std::ceil(bytes / mbkin::kGiB))) + "G";
}
// A limit as a message shows it: "limit 1 GiB", or "no limit" for 0.
inline std::string limitText(double bytes) {
  return bytes > 0.0 ? "limit " + mbkin::formatBytes(bytes) : std::string("no limit");
}

// A number argument: finite, all of the text read.
inline bool parseNumber(const std::string& text, double& x) {
  std::istringstream in(text);
  in.imbue(std::locale::classic());
  in >> x;
  return !in.fail() && in.peek() == std::char_traits<char>::eof() && std::isfinite(x);
}

// A CSV cell: as it is, or quoted ("" for a quote inside) when it holds a comma, a quote or a line break.
inline std::string csvCell(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// A CSV file written at \p path: a file of an output set's temporary folder (mbkin simulate) or an
// AtomicFile's temporary (mbkin sweep), which make it visible only when whole
// (mbkin/io/output_set.hpp). A failed write is kept with the system's reason for error().
class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& path, const std::vector<std::string>& header) : path_(path) {
    out_.open(path_, std::ios::binary | std::ios::trunc);
    if (!out_) {
      noteFailure();
      return;
    }
    out_.imbue(std::locale::classic());
    out_.precision(17);
    for (std::size_t k = 0; k < header.size(); ++k) out_ << (k ? "," : "") << csvCell(header[k]);
    out_ << '\n';
  }
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  // false once a write has failed; the first failure's reason stays in error()
  bool good() {
    if (!out_) noteFailure();
    return error_ == 0;
  }
  const std::filesystem::path& path() const { return path_; }
  // one row: t, then the values of each block
  void row(double t, std::initializer_list<std::pair<const double*, std::size_t>> blocks) {
    out_ << t;
    for (const auto& b : blocks)
      for (std::size_t k = 0; k < b.second; ++k) out_ << ',' << b.first[k];
    out_ << '\n';
    ++rows_;
  }
  // a row of the caller's own: the cells written into stream(), then endRow()
  std::ofstream& stream() { return out_; }
  void endRow() {
    out_ << '\n';
    ++rows_;
  }
  long rows() const { return rows_; }
  // flushes and closes; false when any write failed (error() says why)
  bool close() {
    if (out_.is_open()) {
      out_.flush();
      if (!out_) noteFailure();
      out_.close();
      if (!out_) noteFailure();
    }
    return error_ == 0;
  }
  // "cannot write PATH: REASON" (the system's reason, strerror), or "" while every write succeeded
  std::string error() const {
    return error_ == 0 ? std::string() : "cannot write '" + path_.string() + "': " + std::strerror(error_);
  }

 private:
  void noteFailure() {
    if (error_ == 0) error_ = errno != 0 ? errno : EIO;
  }

  std::filesystem::path path_;
  std::ofstream out_;
  long rows_ = 0;
  int error_ = 0;
};

inline std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline bool gnuplotOnPath() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

// Progress on stderr: redrawn in place on a terminal, one line per tenth otherwise.
class Progress {
 public:
  Progress(int steps, const char* what, const char* unit) : steps_(steps), what_(what), unit_(unit), tty_(isatty(fileno(stderr)) != 0) {}
  void step(int k, double t) {
    const int tenth = static_cast<int>(10LL * (k + 1) / std::max(steps_, 1));
    if (tty_) {
      if ((k & 255) == 0 || k + 1 == steps_)
        std::fprintf(stderr, "\r  %s: t = %.4g s, %s %d of %d (%d %%)", what_, t, unit_, k + 1, steps_,
                     static_cast<int>(100LL * (k + 1) / std::max(steps_, 1)));
    } else if (tenth > lastTenth_) {
      std::fprintf(stderr, "  %s: t = %.4g s, %s %d of %d (%d %%)\n", what_, t, unit_, k + 1, steps_, 10 * tenth);
    }
    lastTenth_ = tenth;
  }
  void done() {
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  int steps_;
  const char* what_;
  const char* unit_;
  bool tty_;
  int lastTenth_ = 0;
};

}  // namespace mbkin_cli
