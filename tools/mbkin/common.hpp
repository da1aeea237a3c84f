// What the subcommands of the mbkin command share: exit codes, argument parsing, CSV files written
// under a temporary name, progress on stderr.
#pragma once

#include <unistd.h>  // isatty

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <locale>
#include <random>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace mbkin_cli {

inline constexpr int kOk = 0;
inline constexpr int kAnalysisFailed = 1;
inline constexpr int kBadInput = 2;

inline bool isHelp(const std::string& a) { return a == "-h" || a == "--help"; }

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

// A CSV file written under a temporary name beside \p final and renamed over it by commit(): a
// reader never sees half a file under the final name.
class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& final, const std::vector<std::string>& header) : final_(final), temp_(final) {
    temp_ += ".part-" + std::to_string(std::random_device{}());
    out_.open(temp_, std::ios::binary | std::ios::trunc);
    out_.imbue(std::locale::classic());
    out_.precision(17);
    for (std::size_t k = 0; k < header.size(); ++k) out_ << (k ? "," : "") << csvCell(header[k]);
    out_ << '\n';
  }
  ~CsvWriter() {
    if (!committed_) {
      out_.close();
      std::error_code ec;
      std::filesystem::remove(temp_, ec);
    }
  }
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  bool good() const { return static_cast<bool>(out_); }
  const std::filesystem::path& path() const { return final_; }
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
  // flushes, closes and renames; false (the temporary removed) when any write failed
  bool commit() {
    out_.flush();
    out_.close();
    std::error_code ec;
    if (!out_.good()) {
      std::filesystem::remove(temp_, ec);
      committed_ = true;
      return false;
    }
    std::filesystem::rename(temp_, final_, ec);
    committed_ = !ec;
    if (ec) std::filesystem::remove(temp_, ec);
    return committed_;
  }

 private:
  std::filesystem::path final_, temp_;
  std::ofstream out_;
  long rows_ = 0;
  bool committed_ = false;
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
