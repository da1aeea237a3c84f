#pragma once
/// \file
/// \brief Model files: a mechanism described in JSON (bodies, joints, drivers by name; SI units),
///        loaded into a RuntimeSystem with its initial guess. The format is docs/models.md, its JSON
///        Schema schema/mbkin-model.schema.json.
///
/// \code
///   const mbkin::Model m = mbkin::loadModel("models/fourbar.json");   // throws ModelFileError
///   mbkin::KinematicSolver<mbkin::RuntimeSystem, mbkin::SparseLUPolicy> solver(m.system);
///   Eigen::VectorXd q = m.guess;
///   const mbkin::SolveReport r = solver.solvePosition(q, m.t0);
/// \endcode
///
/// Loading is all or nothing: every fault throws ModelFileError before a Model is returned, with
/// the file, the line and column (syntax errors) or the JSON pointer of the value at fault
/// (/joints/2/hi), and what to change. Field names are those of the C++ constructors (si, sj, hi,
/// hj, ratio, phase, ...), with the same defaults, and the reference vectors a joint derives from
/// its axes are derived as the C++ class templates derive them, so a file and the C++ model of the
/// same mechanism give the same numbers.
///
/// Needs nlohmann/json 3.10 or later (CMake target mbkin::model).
///
/// **Compiled once.** Header-only by default: every unit that calls the loader compiles it (some
/// 6 s of CPU at -O1, more at -O3). A program of several such units may compile it in one: define
/// MBKIN_MODEL_SEPARATE in every unit (the header then declares the loader's functions and parses
/// only nlohmann/json_fwd.hpp) and compile one unit that defines MBKIN_MODEL_IMPLEMENTATION too
/// before it includes this header (mbkin's own command, Python module and tests do so: the CMake
/// target mbkin_model_loader of the source tree, docs/design.md).

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <locale>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <Eigen/Core>
#if defined(MBKIN_MODEL_SEPARATE) && !defined(MBKIN_MODEL_IMPLEMENTATION)
#include <nlohmann/json_fwd.hpp>  // the loader is compiled elsewhere: its declarations need no more
#else
#include <nlohmann/json.hpp>
#endif

#include "../analysis/outputs.hpp"
#include "../constraints/joints.hpp"
#include "../constraints/primitives.hpp"
#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../core/resources.hpp"
#include "../drivers/drivers.hpp"
#include "../system/runtime_system.hpp"
#include "../time/any_function.hpp"
#include "../time/input.hpp"
#include "../time/time_functions.hpp"

namespace mbkin {

/// \brief A model file cannot be loaded: unreadable, not JSON, or a value that does not describe
///        a mechanism. what() reads "fourbar.json:12:5: syntax error: ..." for syntax errors and
///        "fourbar.json: /joints/2/hi: a Revolute's axis "hi" must be 3 finite numbers, got "z""
///        for the others.
class ModelFileError : public ModelError {
 public:
  /// \param file the file as the caller named it, \param pointer the JSON pointer of the value at
  ///        fault ("" for the whole file), \param cause what is wrong and how to fix it,
  ///        \param line,column the position in the file, 1-based (0 when unknown)
  ModelFileError(std::string file, std::string pointer, std::string cause, std::size_t line = 0,
                 std::size_t column = 0)
      : ModelError(format(file, pointer, cause, line, column)),
        file_(std::move(file)),
        pointer_(std::move(pointer)),
        cause_(std::move(cause)),
        line_(line),
        column_(column) {}

  /// \brief The model file (or table file's model file) as named by the caller.
  const std::string& file() const { return file_; }
  /// \brief The JSON pointer of the value at fault ("" for the whole file or a syntax error).
  const std::string& pointer() const { return pointer_; }
  /// \brief The cause, without file and position.
  const std::string& cause() const { return cause_; }
  /// \brief The line, 1-based (0 when unknown).
  std::size_t line() const { return line_; }
  /// \brief The column, 1-based (0 when unknown).
  std::size_t column() const { return column_; }

 private:
  static std::string format(const std::string& file, const std::string& pointer, const std::string& cause,
                            std::size_t line, std::size_t column) {
    std::string s = file;
    if (line > 0) s += ":" + std::to_string(line) + ":" + std::to_string(column);
    if (!pointer.empty()) s += ": " + pointer;
    return s + ": " + cause;
  }
  std::string file_, pointer_, cause_;
  std::size_t line_, column_;
};

/// \brief A mechanism loaded from a model file: its system, the initial guess of every body's
///        coordinates (q[6n..6n+5] = position, angles of body n) and the start time.
struct Model {
  std::string name;       ///< the file's "name" (the file's stem when it has none)
  RuntimeSystem system;   ///< bodies, joints and drivers, in the file's order
  Eigen::VectorXd guess;  ///< the assembly's starting guess, 6 coordinates per body
  double t0 = 0;          ///< the start time, s
  Outputs outputs;        ///< the named outputs (points, distances, joint angles and slides), in the file's order
};

/// \brief The largest model file loadModel() reads, and the largest table file a model names:
///        64 MiB (the largest model of models/, backhoe.json, has 12 KB). loadModel() and
///        readModelText() take another limit as an argument.
inline constexpr std::size_t kMaxModelFileBytes = std::size_t{64} << 20;

// The loader's functions, declared with their defaults; defined below (header-only, the default,
// or in the unit that defines MBKIN_MODEL_IMPLEMENTATION) or in another unit (MBKIN_MODEL_SEPARATE).
#if defined(MBKIN_MODEL_SEPARATE) || defined(MBKIN_MODEL_IMPLEMENTATION)
#define MBKIN_MODEL_INLINE  // defined once, in the unit with MBKIN_MODEL_IMPLEMENTATION
#else
#define MBKIN_MODEL_INLINE inline
#endif

/// \brief The mechanism described by model-file text \p text; \p sourceName names it in messages
///        (and its folder is where table files are read from).
/// \throws ModelFileError for anything that is not a valid, kinematically determined model
/// \param requireDetermined false: a model that is not kinematically determined loads too (for
///        `mbkin check`, which names a redundant set's repeated equations); a solver refuses it
MBKIN_MODEL_INLINE Model parseModel(const std::string& text, const std::string& sourceName, bool requireDetermined = true);

/// \brief The text of the model file at \p path, refused beyond \p maxBytes (see kMaxModelFileBytes)
///        before it is read whole; a FIFO or a device such as /dev/zero is read only up to the limit.
/// \throws ModelFileError naming the file, its size (or that it gave more) and the limit, or that it
///         cannot be opened or read
MBKIN_MODEL_INLINE std::string readModelText(const std::string& path, std::size_t maxBytes = kMaxModelFileBytes);

/// \brief The mechanism of the model file at \p path (table files are read relative to its folder).
///        Files larger than \p maxBytes (64 MiB, kMaxModelFileBytes) are refused before they are read.
/// \throws ModelFileError when the file cannot be read, is too large, or is not a valid,
///         kinematically determined model
MBKIN_MODEL_INLINE Model loadModel(const std::string& path, bool requireDetermined = true,
                                   std::size_t maxBytes = kMaxModelFileBytes);

/// \brief The JSON of model-file text \p text (comments allowed; an object that gives a key twice
///        is refused), as parseModel() reads it; for programs that edit a model before reading it
///        (readModel()), such as the sweep's geometry variants.
/// \throws ModelFileError naming \p sourceName, the line and the column of a syntax error
MBKIN_MODEL_INLINE nlohmann::json parseModelJson(const std::string& text, const std::string& sourceName);

/// \brief The mechanism of the model-file JSON \p root (parseModelJson()); \p sourceName names it in
///        messages, table files are read from \p folder.
/// \throws ModelFileError for anything that is not a valid (with \p requireDetermined, kinematically
///         determined) model
MBKIN_MODEL_INLINE Model readModel(const nlohmann::json& root, const std::string& sourceName, const std::filesystem::path& folder,
                                   bool requireDetermined = true);

#if !defined(MBKIN_MODEL_SEPARATE) || defined(MBKIN_MODEL_IMPLEMENTATION)

namespace detail {
namespace model_file {

using Json = nlohmann::json;

/// \brief Reads the file at \p path into \p text, at most \p maxBytes of it: false, with \p why
///        saying so, when it cannot be opened or read or holds more. A regular file's size is
///        checked before reading; any other (a FIFO, /dev/zero) is read in blocks and stopped at
///        the limit, so that no file makes the text grow without end (a FIFO with no writer still
///        waits for one at the open, as for any reader). \p raise says how to raise the limit (ends
///        the message of a file beyond it).
inline bool readCapped(const std::filesystem::path& path, std::size_t maxBytes, const std::string& raise,
                       std::string& text, std::string& why) {
  std::error_code ec;
  const bool regular = std::filesystem::is_regular_file(path, ec);
  if (regular) {
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > maxBytes) {
      why = "the file holds " + formatBytes(static_cast<double>(size)) + " (" + std::to_string(size) +
            " bytes), more than the limit of " + formatBytes(static_cast<double>(maxBytes)) + raise;
      return false;
    }
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    why = "cannot open the file";
    return false;
  }
  text.clear();
  std::string block(65536, '\0');
  while (in) {
    in.read(&block[0], static_cast<std::streamsize>(block.size()));
    const std::size_t got = static_cast<std::size_t>(in.gcount());
    if (got > maxBytes - text.size()) {
      why = std::string(regular ? "the file grew" : "the file is not a regular file and gave") +
            " more than the limit of " + formatBytes(static_cast<double>(maxBytes)) + " without ending" + raise;
      return false;
    }
    text.append(block, 0, got);
  }
  if (in.bad()) {
    why = "cannot read the file";
    return false;
  }
  return true;
}

/// \brief Keys allowed in every object of a model file, which the loader does not read.
inline bool isFreeKey(const std::string& key) { return key == "$schema" || key == "description" || key == "comment"; }

/// \brief A key as a JSON pointer token (RFC 6901: '~' as "~0", '/' as "~1").
inline std::string pointerToken(const std::string& key) {
  std::string s;
  for (char c : key) {
    if (c == '~')
      s += "~0";
    else if (c == '/')
      s += "~1";
    else
      s += c;
  }
  return s;
}

/// \brief A value as the file wrote it, shortened for a message.
inline std::string shown(const Json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

/// \brief "\"a\", \"b\" and \"c\"".
inline std::string quotedList(const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (k > 0) s += k + 1 == names.size() ? " and " : ", ";
    s += "\"" + names[k] + "\"";
  }
  return s;
}

/// \brief Edit distance (Levenshtein), for "did you mean" hints.
inline std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// \brief " (did you mean \"hi\"?)" when one of \p known is close to \p word, else "".
inline std::string suggestion(const std::string& word, const std::vector<std::string>& known) {
  std::size_t best = 3;
  std::string pick;
  for (const std::string& k : known) {
    const std::size_t d = editDistance(word, k);
    if (d < best && d < std::max<std::size_t>(k.size(), 2)) {
      best = d;
      pick = k;
    }
  }
  return pick.empty() ? std::string() : " (did you mean \"" + pick + "\"?)";
}

/// \brief Line and column (1-based) of byte \p offset (0-based) of \p text.
inline std::pair<std::size_t, std::size_t> lineColumn(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, start = 0;
  for (std::size_t k = 0; k < offset; ++k)
    if (text[k] == '\n') {
      ++line;
      start = k + 1;
    }
  return {line, offset - start + 1};
}

/// \brief Parses \p text (comments allowed) and rejects an object that gives a key twice, which
///        JSON parsers otherwise resolve silently by keeping the last.
inline Json parseText(const std::string& text, const std::string& source) {
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;
    std::size_t index = 0;
  };
  std::vector<Frame> frames;
  const auto pointerOf = [&frames](std::size_t depth) {
    std::string p;
    for (std::size_t k = 0; k < depth; ++k)
      p += "/" + (frames[k].object ? pointerToken(frames[k].key) : std::to_string(frames[k].index));
    return p;
  };
  const auto childDone = [&frames] {
    if (!frames.empty() && !frames.back().object) ++frames.back().index;
  };
  const Json::parser_callback_t callback = [&](int /*depth*/, Json::parse_event_t event, Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start: frames.push_back(Frame{true, {}, {}, 0}); break;
      case Json::parse_event_t::array_start: frames.push_back(Frame{false, {}, {}, 0}); break;
      case Json::parse_event_t::key: {
        Frame& f = frames.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second)
          throw ModelFileError(source, pointerOf(frames.size()),
                               "the field \"" + f.key + "\" is given twice in the same object");
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        frames.pop_back();
        childDone();
        break;
      case Json::parse_event_t::value: childDone(); break;
    }
    return true;
  };
  try {
    return Json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const Json::parse_error& e) {
    // e.byte counts the bytes read, the last of them the one at fault
    const auto [line, column] = lineColumn(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string what = e.what();
    // nlohmann's text: "[json.exception.parse_error.101] parse error at line 3, column 5: syntax error while ..."
    const std::size_t at = what.find("column ");
    std::size_t colon = at == std::string::npos ? std::string::npos : what.find(": ", at);
    if (colon == std::string::npos) colon = what.find("] ");
    std::string cause = colon == std::string::npos ? what : what.substr(colon + 2);
    if (cause.rfind("syntax error ", 0) == 0)
      cause = "syntax error: " + cause.substr(13);
    else if (cause.rfind("syntax error", 0) != 0)
      cause = "syntax error: " + cause;
    throw ModelFileError(source, "", cause, line, column);
  } catch (const Json::exception& e) {
    // a number too large for a double (1e400), say: nlohmann gives no position for it
    std::string what = e.what();
    const std::size_t close = what.find("] ");
    throw ModelFileError(source, "", "invalid JSON: " + (close == std::string::npos ? what : what.substr(close + 2)));
  }
}

/// \brief What a vector field holds, for messages: its noun and its unit.
struct VectorKind {
  const char* noun;
  const char* unit;
};
inline constexpr VectorKind kPoint{"point", " (m)"};
inline constexpr VectorKind kAxis{"axis", " (a direction, any length)"};
inline constexpr VectorKind kDirection{"vector", " (a direction, any length)"};
inline constexpr VectorKind kPosition{"", " (m)"};
inline constexpr VectorKind kAngles{"", " (rad)"};

/// \brief The fields of one type of joint, driver or law, for the unknown-field check.
struct TypeFields {
  const char* type;
  std::vector<std::string> fields;
};

inline const std::vector<TypeFields>& jointTypes() {
  static const std::vector<TypeFields> t{
      {"Revolute", {"si", "sj", "hi", "hj"}},
      {"Universal", {"si", "sj", "hi", "hj"}},
      {"Cylindrical", {"si", "sj", "hi", "hj"}},
      {"Translational", {"si", "sj", "hi", "hj", "ri", "rj"}},
      {"Fixed", {"si", "sj", "Ci", "Cj"}},
      {"Planar", {"si", "sj", "hi", "hj"}},
      {"Gear", {"ratio", "phase"}},
      {"RackPinion", {"ratio", "u", "phase"}},
      {"Spherical", {"si", "sj"}},
      {"Distance", {"si", "sj", "length", "range"}},
      {"Dot1", {"ai", "aj"}},
      {"Dot2", {"ai", "si", "sj"}}};
  return t;
}
inline const std::vector<TypeFields>& driverTypes() {
  static const std::vector<TypeFields> t{{"RotationDriver", {"hi", "hj", "fi", "fj", "law"}},
                                         {"DistanceDriver", {"si", "sj", "law", "range"}},
                                         {"CoordinateDriver", {"body", "coordinate", "law"}}};
  return t;
}
inline const std::vector<TypeFields>& lawTypes() {
  static const std::vector<TypeFields> t{{"constant", {"value"}},
                                         {"linear", {"f0", "rate"}},
                                         {"polynomial", {"coefficients"}},
                                         {"smoothStep", {"t0", "f0", "t1", "f1"}},
                                         {"harmonic", {"amplitude", "omega", "phase", "offset"}},
                                         {"cubicSpline", {"times", "values", "end", "slopes", "file", "time", "column"}},
                                         {"input", {"slot", "fallback"}}};
  return t;
}
inline std::vector<std::string> typeNames(const std::vector<TypeFields>& types) {
  std::vector<std::string> names;
  for (const TypeFields& t : types) names.push_back(t.type);
  return names;
}

/// \brief Reads one model file's JSON into a Model; every fault throws ModelFileError.
class Reader {
 public:
  Reader(std::string source, std::filesystem::path folder, bool requireDetermined = true)
      : source_(std::move(source)), folder_(std::move(folder)), requireDetermined_(requireDetermined) {}

  Model read(const Json& root) {
    Model m;
    requireObject(root, "", "a model file");
    checkKeys(root, "", "the model", {"name", "units", "bodies", "joints", "drivers", "outputs", "t0"});
    m.name = root.contains("name") ? text(root, "name", "", "the model") : defaultName();
    if (root.contains("units")) {
      const std::string units = text(root, "units", "", "the model");
      if (units != "SI")
        fail("/units", "the units must be \"SI\" (m, rad, s), got \"" + units +
                           "\": convert the file's numbers to metres, radians and seconds");
    }
    m.t0 = root.contains("t0") ? number(root, "t0", "", "the model's start time \"t0\" (s)") : 0.0;

    const Json& bodies = required(root, "bodies", "", "the model", "the list of moving bodies");
    requireArray(bodies, "/bodies", "\"bodies\"");
    std::vector<double> guess;
    for (std::size_t k = 0; k < bodies.size(); ++k) readBody(bodies[k], "/bodies/" + std::to_string(k), m, guess);
    m.guess = Eigen::Map<const Eigen::VectorXd>(guess.data(), static_cast<Eigen::Index>(guess.size()));

    for (const char* list : {"joints", "drivers"}) {
      if (!root.contains(list)) continue;
      const Json& items = root.at(list);
      const std::string ptr = std::string("/") + list;
      requireArray(items, ptr, std::string("\"") + list + "\"");
      const bool drivers = list[0] == 'd';
      for (std::size_t k = 0; k < items.size(); ++k)
        readConstraint(items[k], ptr + "/" + std::to_string(k), drivers, m.system);
    }

    if (requireDetermined_ && !m.system.determined()) {
      const RuntimeSystem& s = m.system;
      std::string cause = "the mechanism is not kinematically determined: " + s.counts();
      const int d = s.coordinates() - s.equations();
      if (s.bodyCount() == 0)
        cause += "; add bodies";
      else if (d > 0)
        cause += "; " + std::to_string(d) + " more equation(s) are needed (a driver per degree of freedom: " +
                 std::to_string(s.coordinates() - (s.equations() - s.driverEquations())) +
                 " degree(s) of freedom, " + std::to_string(s.driverEquations()) + " driven)";
      else
        cause += "; " + std::to_string(-d) +
                 " equation(s) too many (a redundant joint set, or a driver on a locked motion)";
      fail("", cause);
    }
    // after the counts, which say more about a file whose outputs name a driver it lacks
    if (root.contains("outputs")) {
      const Json& items = root.at("outputs");
      requireArray(items, "/outputs", "\"outputs\"");
      for (std::size_t k = 0; k < items.size(); ++k) readOutput(items[k], "/outputs/" + std::to_string(k), m);
    }
    return m;
  }

 private:
  [[noreturn]] void fail(const std::string& pointer, const std::string& cause) const {
    throw ModelFileError(source_, pointer, cause);
  }

  std::string defaultName() const {
    const std::string stem = std::filesystem::path(source_).stem().string();
    return stem.empty() ? source_ : stem;
  }

  void requireObject(const Json& v, const std::string& ptr, const std::string& what) const {
    if (!v.is_object()) fail(ptr, what + " must be an object { ... }, got " + shown(v));
  }
  void requireArray(const Json& v, const std::string& ptr, const std::string& what) const {
    if (!v.is_array()) fail(ptr, what + " must be a list [ ... ], got " + shown(v));
  }

  /// Rejects every key of \p obj outside \p known (and the free keys), naming the known ones.
  void checkKeys(const Json& obj, const std::string& ptr, const std::string& what,
                 const std::vector<std::string>& known) const {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      const std::string& key = it.key();
      if (isFreeKey(key) || std::find(known.begin(), known.end(), key) != known.end()) continue;
      fail(ptr + "/" + pointerToken(key), "unknown field \"" + key + "\" in " + what + suggestion(key, known) +
                                              "; its fields are " + quotedList(known) +
                                              " (and \"description\", \"comment\" anywhere)");
    }
  }

  const Json& required(const Json& obj, const std::string& key, const std::string& ptr, const std::string& owner,
                       const std::string& meaning) const {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(ptr, owner + " needs the field \"" + key + "\" (" + meaning + ")");
    return *it;
  }

  std::string text(const Json& obj, const std::string& key, const std::string& ptr, const std::string& owner) const {
    const Json& v = obj.at(key);
    if (!v.is_string()) fail(ptr + "/" + key, owner + "'s \"" + key + "\" must be a string, got " + shown(v));
    return v.get<std::string>();
  }

  double numberValue(const Json& v, const std::string& ptr, const std::string& what) const {
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(ptr, what + " must be a finite number, got " + shown(v));
    return v.get<double>();
  }
  /// The number \p key of \p obj, which must be there.
  double number(const Json& obj, const std::string& key, const std::string& ptr, const std::string& what) const {
    return numberValue(obj.at(key), ptr + "/" + key, what);
  }
  /// The number \p key of \p obj; \p fallback when it is not there.
  double numberOr(const Json& obj, const std::string& key, const std::string& ptr, const std::string& what,
                  double fallback) const {
    return obj.contains(key) ? number(obj, key, ptr, what) : fallback;
  }
  double numberNeeded(const Json& obj, const std::string& key, const std::string& ptr, const std::string& owner,
                      const std::string& meaning) const {
    required(obj, key, ptr, owner, meaning);
    return number(obj, key, ptr, owner + "'s \"" + key + "\" (" + meaning + ")");
  }

  std::vector<double> numbers(const Json& v, const std::string& ptr, const std::string& what) const {
    if (!v.is_array()) fail(ptr, what + " must be a list of finite numbers, got " + shown(v));
    std::vector<double> out;
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (!v[k].is_number() || !std::isfinite(v[k].get<double>()))
        fail(ptr + "/" + std::to_string(k), what + " must be a list of finite numbers, got " + shown(v[k]) +
                                                " at position " + std::to_string(k));
      out.push_back(v[k].get<double>());
    }
    return out;
  }

  Vec3 vec3Value(const Json& v, const std::string& ptr, const std::string& what, const char* unit = "") const {
    const bool ok = v.is_array() && v.size() == 3 &&
                    std::all_of(v.begin(), v.end(), [](const Json& x) { return x.is_number() && std::isfinite(x.get<double>()); });
    if (!ok) fail(ptr, what + " must be 3 finite numbers" + unit + ", got " + shown(v));
    return Vec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  }
  /// The vector \p key of \p obj (a Revolute's axis "hi"); \p fallback (or an error) when it is not there.
  Vec3 vec3(const Json& obj, const std::string& key, const std::string& ptr, const std::string& owner,
            const VectorKind& kind, const Vec3* fallback = nullptr) const {
    const std::string noun = *kind.noun ? std::string(kind.noun) + " " : std::string();
    const auto it = obj.find(key);
    if (it == obj.end()) {
      if (fallback) return *fallback;
      fail(ptr, owner + " needs the " + noun + "\"" + key + "\"" + kind.unit);
    }
    return vec3Value(*it, ptr + "/" + key, owner + "'s " + noun + "\"" + key + "\"", kind.unit);
  }
  /// A 3x3 matrix, written as its three rows; \p fallback when it is not there.
  Mat3 mat3(const Json& obj, const std::string& key, const std::string& ptr, const std::string& owner,
            const Mat3& fallback) const {
    const auto it = obj.find(key);
    if (it == obj.end()) return fallback;
    const std::string p = ptr + "/" + key;
    const std::string what = owner + "'s triad \"" + key + "\" (3 rows of 3 numbers, columns u, v, w)";
    if (!it->is_array() || it->size() != 3) fail(p, what + " must be 3 rows of 3 finite numbers, got " + shown(*it));
    Mat3 m;
    for (int r = 0; r < 3; ++r) {
      const Vec3 row = vec3Value((*it)[static_cast<std::size_t>(r)], p + "/" + std::to_string(r), what + ", row " + std::to_string(r));
      for (int c = 0; c < 3; ++c) m(r, c) = row[c];
    }
    return m;
  }

  RuntimeSystem::BodyRef bodyRef(const Json& obj, const std::string& key, const std::string& ptr,
                                 const std::string& owner, const RuntimeSystem& sys) const {
    required(obj, key, ptr, owner, key == "body" ? "the body's name" : "the name of body " + key + ", or \"ground\"");
    const std::string name = text(obj, key, ptr, owner);
    if (name == "ground") return RuntimeSystem::ground();
    std::vector<std::string> names;
    for (int b = 0; b < sys.bodyCount(); ++b) {
      if (sys.bodyName(b) == name) return RuntimeSystem::BodyRef{b};
      names.push_back(sys.bodyName(b));
    }
    names.push_back("ground");
    fail(ptr + "/" + key, "no body named \"" + name + "\"" + suggestion(name, names) + "; the bodies are " +
                              quotedList(names));
  }

  void readBody(const Json& b, const std::string& ptr, Model& m, std::vector<double>& guess) const {
    requireObject(b, ptr, "a body");
    checkKeys(b, ptr, "a body", {"name", "euler", "position", "angles"});
    required(b, "name", ptr, "a body", "its name, used by the joints");
    const std::string name = text(b, "name", ptr, "a body");
    const std::string owner = "body \"" + name + "\"";
    if (name.empty()) fail(ptr + "/name", "a body's name must not be empty");
    if (name == "ground") fail(ptr + "/name", "\"ground\" names the fixed frame: give the body another name");
    for (int k = 0; k < m.system.bodyCount(); ++k)
      if (m.system.bodyName(k) == name)
        fail(ptr + "/name", "there is already a body named \"" + name + "\" (/bodies/" + std::to_string(k) +
                                "): body names must be unique");
    EulerAxes axes;  // Euler 3-1-3, as a Body's default
    if (b.contains("euler")) {
      const std::string e = text(b, "euler", ptr, owner);
      try {
        axes = EulerAxes::parse(e);
      } catch (const ModelError& x) {
        fail(ptr + "/euler", x.what());
      }
    }
    const Vec3 zero = Vec3::Zero();
    const Vec3 r = vec3(b, "position", ptr, owner, kPosition, &zero);
    const Vec3 p = vec3(b, "angles", ptr, owner, kAngles, &zero);
    try {
      m.system.addBody(name, axes);
    } catch (const ModelFileError&) {
      throw;
    } catch (const ModelError& x) {
      fail(ptr, x.what());
    }
    for (int k = 0; k < 3; ++k) guess.push_back(r[k]);
    for (int k = 0; k < 3; ++k) guess.push_back(p[k]);
  }

  /// One named output: a point, a distance, a joint's angle or slide (mbkin::Outputs).
  void readOutput(const Json& o, const std::string& ptr, Model& m) const {
    requireObject(o, ptr, "an output");
    required(o, "name", ptr, "an output", "its name, the first part of its column names");
    const std::string name = text(o, "name", ptr, "an output");
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos)
      fail(ptr + "/name", "an output's name must be non-empty, without commas, quotes or line breaks (it heads CSV "
                          "columns), got " + shown(o.at("name")));
    for (const OutputQuantity& x : m.outputs.quantities())
      if (x.name == name) fail(ptr + "/name", "there is already an output named \"" + name + "\": names must be unique");
    const std::string owner = "output \"" + name + "\"";
    required(o, "type", ptr, owner, "point, distance, angle or slide");
    const std::string type = text(o, "type", ptr, owner);
    const std::vector<std::string> types{"point", "distance", "angle", "slide"};
    const RuntimeSystem& sys = m.system;
    const auto point = [&](const char* key) { return vec3(o, key, ptr, owner, kPoint); };
    const auto vector = [&](const char* key) { return vec3(o, key, ptr, owner, kDirection); };
    // an angle or slide from a joint ("joint": its name), else from bodies and vectors
    const auto joint = [&]() -> int {
      const std::string j = text(o, "joint", ptr, owner);
      const int k = sys.findConstraint(j);
      if (k < 0) {
        std::vector<std::string> names;
        for (int c = 0; c < sys.constraintCount(); ++c)
          if (!sys.name(c).empty()) names.push_back(sys.name(c));
        fail(ptr + "/joint", "no joint or driver named \"" + j + "\"" + suggestion(j, names) +
                                 (names.empty() ? std::string("; none has a name") : "; the named ones are " + quotedList(names)));
      }
      return k;
    };
    try {
      if (type == "point") {
        checkKeys(o, ptr, "a point output", {"name", "type", "body", "point"});
        const RuntimeSystem::BodyRef b = bodyRef(o, "body", ptr, owner, sys);
        m.outputs.addPoint(name, b.index, point("point"));
      } else if (type == "distance") {
        checkKeys(o, ptr, "a distance output", {"name", "type", "i", "si", "j", "sj"});
        const RuntimeSystem::BodyRef bi = bodyRef(o, "i", ptr, owner, sys), bj = bodyRef(o, "j", ptr, owner, sys);
        m.outputs.addDistance(name, bi.index, point("si"), bj.index, point("sj"));
      } else if (type == "angle") {
        if (o.contains("joint")) {
          checkKeys(o, ptr, "an angle output of a joint", {"name", "type", "joint"});
          m.outputs.addJointAngle(name, sys, joint());
        } else {
          checkKeys(o, ptr, "an angle output", {"name", "type", "joint", "i", "j", "hi", "fi", "fj"});
          const RuntimeSystem::BodyRef bi = bodyRef(o, "i", ptr, owner, sys), bj = bodyRef(o, "j", ptr, owner, sys);
          m.outputs.addAngle(name, bi.index, vec3(o, "hi", ptr, owner, kAxis), vector("fi"), bj.index, vector("fj"));
        }
      } else if (type == "slide") {
        if (o.contains("joint")) {
          checkKeys(o, ptr, "a slide output of a joint", {"name", "type", "joint"});
          m.outputs.addJointSlide(name, sys, joint());
        } else {
          checkKeys(o, ptr, "a slide output", {"name", "type", "joint", "i", "si", "hi", "j", "sj"});
          const RuntimeSystem::BodyRef bi = bodyRef(o, "i", ptr, owner, sys), bj = bodyRef(o, "j", ptr, owner, sys);
          m.outputs.addSlide(name, bi.index, point("si"), vec3(o, "hi", ptr, owner, kAxis), bj.index, point("sj"));
        }
      } else {
        fail(ptr + "/type", "unknown output type \"" + type + "\"" + suggestion(type, types) + "; the types are " +
                                quotedList(types));
      }
    } catch (const ModelFileError&) {
      throw;
    } catch (const ModelError& x) {
      fail(ptr, x.what());
    }
  }

  static const TypeFields* findType(const std::vector<TypeFields>& types, const std::string& type) {
    for (const TypeFields& t : types)
      if (type == t.type) return &t;
    return nullptr;
  }

  void readConstraint(const Json& c, const std::string& ptr, bool driver, RuntimeSystem& sys) {
    const char* item = driver ? "a driver" : "a joint";
    requireObject(c, ptr, item);
    required(c, "type", ptr, item, driver ? "RotationDriver, DistanceDriver or CoordinateDriver" : "Revolute, Spherical, ...");
    const std::string type = text(c, "type", ptr, item);
    const std::vector<TypeFields>& types = driver ? driverTypes() : jointTypes();
    const TypeFields* t = findType(types, type);
    if (!t) {
      std::string hint;
      if (findType(driver ? jointTypes() : driverTypes(), type))
        hint = driver ? " (\"" + type + "\" is a joint: list it under \"joints\")"
                      : " (\"" + type + "\" is a driver: list it under \"drivers\")";
      fail(ptr + "/type", "unknown " + std::string(driver ? "driver" : "joint") + " type \"" + type + "\"" + hint +
                              suggestion(type, typeNames(types)) + "; the types are " + quotedList(typeNames(types)));
    }
    std::vector<std::string> known{"type", "name"};
    if (type != "CoordinateDriver") {
      known.push_back("i");
      known.push_back("j");
    }
    known.insert(known.end(), t->fields.begin(), t->fields.end());
    const std::string article = "a ";  // every type name starts with a consonant sound (Universal too)
    checkKeys(c, ptr, article + type, known);

    std::string name;
    if (c.contains("name")) name = text(c, "name", ptr, article + type);
    if (!name.empty()) {
      const auto seen = names_.find(name);
      if (seen != names_.end())
        fail(ptr + "/name", "there is already a joint or driver named \"" + name + "\" (" + seen->second +
                                "): names must be unique");
      names_.emplace(name, ptr);
    }
    const std::string owner = article + type;
    RuntimeSystem::BodyRef bi = RuntimeSystem::ground(), bj = RuntimeSystem::ground();
    if (type != "CoordinateDriver") {
      bi = bodyRef(c, "i", ptr, owner, sys);
      bj = bodyRef(c, "j", ptr, owner, sys);
      if (bi.index == bj.index) fail(ptr + "/j", owner + " joins \"" + sys.bodyName(bi.index) + "\" to itself: \"i\" and \"j\" must differ");
    }
    try {
      addShape(c, ptr, type, owner, name, bi, bj, sys);
    } catch (const ModelFileError&) {
      throw;
    } catch (const ModelError& x) {
      fail(ptr, x.what());
    }
  }

  // The shapes, with the reference vectors derived as the C++ class templates derive them.
  void addShape(const Json& c, const std::string& ptr, const std::string& type, const std::string& owner,
                const std::string& name, RuntimeSystem::BodyRef bi, RuntimeSystem::BodyRef bj, RuntimeSystem& sys) {
    const auto point = [&](const char* key) { return vec3(c, key, ptr, owner, kPoint); };
    const auto axis = [&](const char* key) { return vec3(c, key, ptr, owner, kAxis); };
    const auto moving = [&](RuntimeSystem::BodyRef b, const char* key, const char* role) {
      if (b.index < 0) fail(ptr + "/" + key, owner + " couples two moving bodies: \"" + key + "\" (the " + role + ") must not be ground");
    };
    if (type == "Revolute") {
      sys.add(shapes::Revolute(point("si"), point("sj"), axis("hi"), axis("hj")), bi, bj, name);
    } else if (type == "Universal") {
      sys.add(shapes::Universal(point("si"), point("sj"), axis("hi"), axis("hj")), bi, bj, name);
    } else if (type == "Cylindrical") {
      sys.add(shapes::Cylindrical(point("si"), point("sj"), axis("hi"), axis("hj")), bi, bj, name);
    } else if (type == "Translational") {
      const Vec3 si = point("si"), sj = point("sj"), hi = axis("hi"), hj = axis("hj");
      const Vec3 pi = perpendicular(hi), pj = perpendicular(hj);  // Translational(bi, bj, si, sj, hi, hj)
      const Vec3 ri = vec3(c, "ri", ptr, owner, kDirection, &pi), rj = vec3(c, "rj", ptr, owner, kDirection, &pj);
      sys.add(shapes::Translational(si, sj, hi, hj, ri, rj), bi, bj, name);
    } else if (type == "Fixed") {
      const Vec3 si = point("si"), sj = point("sj");
      const Mat3 identity = diagonalMatrix(1.0);  // Fixed(bi, bj, si, sj): the body frames
      sys.add(shapes::Fixed(si, sj, mat3(c, "Ci", ptr, owner, identity), mat3(c, "Cj", ptr, owner, identity)), bi, bj,
              name);
    } else if (type == "Planar") {
      sys.add(shapes::Planar(point("si"), point("sj"), axis("hi"), axis("hj")), bi, bj, name);
    } else if (type == "Gear") {
      moving(bi, "i", "first gear");
      moving(bj, "j", "second gear");
      const double ratio = numberNeeded(c, "ratio", ptr, owner, "theta_j = ratio theta_i");
      sys.add(shapes::Gear(ratio, numberOr(c, "phase", ptr, owner + "'s \"phase\" (rad)", 0.0)), bi, bj, name);
    } else if (type == "RackPinion") {
      moving(bi, "i", "pinion");
      moving(bj, "j", "rack");
      const double ratio = numberNeeded(c, "ratio", ptr, owner, "m of rack travel per rad of pinion");
      const Vec3 u = vec3(c, "u", ptr, owner, kDirection);
      sys.add(shapes::RackPinion(ratio, u, numberOr(c, "phase", ptr, owner + "'s \"phase\" (m)", 0.0)), bi, bj, name);
    } else if (type == "Spherical") {
      sys.add(shapes::Spherical(point("si"), point("sj")), bi, bj, name);
    } else if (type == "Distance") {
      const Vec3 si = point("si"), sj = point("sj");
      const double length = numberNeeded(c, "length", ptr, owner, "the fixed distance, m");
      if (!(length > 0.0)) fail(ptr + "/length", owner + "'s \"length\" must be positive (m), got " + shown(c.at("length")));
      shapes::Distance<Constant> shape(si, sj, constant(length));
      range(c, ptr, owner, shape);
      sys.add(std::move(shape), bi, bj, name);
    } else if (type == "Dot1") {
      sys.add(shapes::Dot1(vec3(c, "ai", ptr, owner, kDirection), vec3(c, "aj", ptr, owner, kDirection)), bi, bj, name);
    } else if (type == "Dot2") {
      const Vec3 ai = vec3(c, "ai", ptr, owner, kDirection);
      sys.add(shapes::Dot2(ai, point("si"), point("sj")), bi, bj, name);
    } else if (type == "RotationDriver") {
      const Vec3 hi = axis("hi");
      if (c.contains("fi") || c.contains("fj")) {
        // RotationDriver(bi, bj, hi, fi, fj, theta): the references given
        if (c.contains("hj")) fail(ptr + "/hj", owner + " with references \"fi\", \"fj\" takes no \"hj\" (hi, fi, fj define the angle)");
        const Vec3 fi = vec3(c, "fi", ptr, owner, kDirection), fj = vec3(c, "fj", ptr, owner, kDirection);
        sys.add(shapes::RotationDriver<AnyTimeFunction>(hi, fi, fj, law(c, ptr, owner)), bi, bj, name);
      } else {
        // RotationDriver(bi, bj, hi, hj, theta): references from perpendicular() of the unit axes
        const Vec3 hj = vec3(c, "hj", ptr, owner, kAxis, &hi);
        const Vec3 fi = perpendicular(unitAxis(hi, "axis h_i")), fj = perpendicular(unitAxis(hj, "axis h_j"));
        sys.add(shapes::RotationDriver<AnyTimeFunction>(hi, fi, fj, law(c, ptr, owner)), bi, bj, name);
      }
    } else if (type == "DistanceDriver") {
      const Vec3 si = point("si"), sj = point("sj");
      shapes::Distance<AnyTimeFunction> shape(si, sj, law(c, ptr, owner));
      range(c, ptr, owner, shape);
      sys.add(std::move(shape), bi, bj, name);
    } else if (type == "CoordinateDriver") {
      const RuntimeSystem::BodyRef b = bodyRef(c, "body", ptr, owner, sys);
      if (b.index < 0) fail(ptr + "/body", owner + " drives a moving body, not ground");
      required(c, "coordinate", ptr, owner, "x, y, z, phi1, phi2 or phi3");
      const std::string which = text(c, "coordinate", ptr, owner);
      const std::vector<std::string> coords{"x", "y", "z", "phi1", "phi2", "phi3"};
      const auto at = std::find(coords.begin(), coords.end(), which);
      if (at == coords.end())
        fail(ptr + "/coordinate", "unknown coordinate \"" + which + "\"" + suggestion(which, coords) +
                                      "; the coordinates are " + quotedList(coords));
      sys.add(shapes::CoordinateDriver<AnyTimeFunction>(static_cast<int>(at - coords.begin()), law(c, ptr, owner)),
              RuntimeSystem::ground(), b, name);
    }
  }

  static Vec3 unitAxis(const Vec3& h, const char* what) { return detail::unitAxis(h, what, "RotationDriver"); }

  /// A distance's admissible lengths, field "range": [lo, hi] (m; a cylinder's stroke), as
  /// Distance::withRange() sets them: a length outside fails the evaluation by name.
  template <class F>
  void range(const Json& c, const std::string& ptr, const std::string& owner, shapes::Distance<F>& shape) const {
    if (!c.contains("range")) return;
    const std::vector<double> r = numbers(c.at("range"), ptr + "/range", owner + "'s \"range\" (m)");
    if (r.size() != 2 || !(0.0 < r[0] && r[0] <= r[1]))
      fail(ptr + "/range", owner + "'s \"range\" must be [lo, hi] with 0 < lo <= hi (m), the admissible lengths, got " +
                               shown(c.at("range")));
    shape.lo = r[0];
    shape.hi = r[1];
  }

  /// The driver's time function, field "law".
  AnyTimeFunction law(const Json& c, const std::string& driverPtr, const std::string& owner) const {
    const Json& l = required(c, "law", driverPtr, owner, "its time function, {\"type\": \"linear\", ...}");
    const std::string ptr = driverPtr + "/law";
    requireObject(l, ptr, owner + "'s \"law\"");
    required(l, "type", ptr, "a law", quotedList(typeNames(lawTypes())));
    const std::string type = text(l, "type", ptr, "a law");
    const TypeFields* t = findType(lawTypes(), type);
    if (!t)
      fail(ptr + "/type", "unknown law type \"" + type + "\"" + suggestion(type, typeNames(lawTypes())) +
                              "; the types are " + quotedList(typeNames(lawTypes())));
    std::vector<std::string> known{"type"};
    known.insert(known.end(), t->fields.begin(), t->fields.end());
    const std::string lawName = (type == "input" ? "an " : "a ") + type + " law";
    checkKeys(l, ptr, lawName, known);
    const auto need = [&](const char* key, const char* meaning) { return numberNeeded(l, key, ptr, lawName, meaning); };
    try {
      if (type == "constant") return constant(need("value", "the value"));
      if (type == "linear") {
        const double f0 = need("f0", "the value at t = 0");
        return linear(f0, need("rate", "the rate, per s"));
      }
      if (type == "polynomial") {
        const Json& k = required(l, "coefficients", ptr, lawName, "c0, c1, ... of c0 + c1 t + c2 t^2 + ...");
        return polynomial(numbers(k, ptr + "/coefficients", lawName + "'s \"coefficients\""));
      }
      if (type == "smoothStep") {
        const double t0 = need("t0", "the start time, s"), f0 = need("f0", "the value before t0");
        const double t1 = need("t1", "the end time, s"), f1 = need("f1", "the value after t1");
        return smoothStep(t0, f0, t1, f1);
      }
      if (type == "harmonic") {
        const double amplitude = need("amplitude", "the amplitude"), omega = need("omega", "the angular frequency, rad/s");
        return harmonic(amplitude, omega, numberOr(l, "phase", ptr, lawName + "'s \"phase\" (rad)", 0.0),
                        numberOr(l, "offset", ptr, lawName + "'s \"offset\"", 0.0));
      }
      if (type == "input") {
        // input(slot, fallback): the value of the pose's input slot (KinematicSolver::setInputs)
        const Json& s = required(l, "slot", ptr, lawName, "the input slot, 0-based");
        // nlohmann reads a non-negative integer as unsigned; a negative one, 1.5 or 1e0 is not one
        if (!s.is_number_unsigned() ||
            s.get<Json::number_unsigned_t>() > static_cast<Json::number_unsigned_t>(std::numeric_limits<int>::max()))
          fail(ptr + "/slot", lawName + "'s \"slot\" must be an integer 0 or more (the index of the pose's input "
                                        "value), got " + shown(s));
        const int slot = static_cast<int>(s.get<Json::number_unsigned_t>());
        return input(slot, numberOr(l, "fallback", ptr, lawName + "'s \"fallback\" (the value without inputs)", 0.0));
      }
      return spline(l, ptr, lawName);
    } catch (const ModelFileError&) {
      throw;
    } catch (const ModelError& x) {
      fail(ptr, x.what());
    }
  }

  AnyTimeFunction spline(const Json& l, const std::string& ptr, const std::string& lawName) const {
    SplineEnd end = SplineEnd::clamped();  // cubicSpline's default: starts and stops at rest
    std::string endName = "clamped";
    if (l.contains("end")) {
      endName = text(l, "end", ptr, lawName);
      if (endName != "natural" && endName != "clamped")
        fail(ptr + "/end", lawName + "'s \"end\" must be \"natural\" or \"clamped\", got \"" + endName + "\"");
    }
    if (l.contains("slopes")) {
      if (endName != "clamped") fail(ptr + "/slopes", "\"slopes\" are the clamped ends' slopes: a natural spline takes none");
      const std::vector<double> s = numbers(l.at("slopes"), ptr + "/slopes", lawName + "'s \"slopes\"");
      if (s.size() != 2) fail(ptr + "/slopes", lawName + "'s \"slopes\" must be 2 numbers (f' at the first and the last knot), got " + shown(l.at("slopes")));
      end = SplineEnd::clamped(s[0], s[1]);
    } else if (endName == "natural") {
      end = SplineEnd::natural();
    }
    std::vector<double> times, values;
    if (l.contains("file")) {
      for (const char* key : {"times", "values"})
        if (l.contains(key)) fail(ptr + "/" + key, lawName + " reads its knots from \"file\": give either \"file\" or \"times\" and \"values\"");
      required(l, "time", ptr, lawName, "the name of the table's time column");
      required(l, "column", ptr, lawName, "the name of the table's value column");
      readTable(text(l, "file", ptr, lawName), text(l, "time", ptr, lawName), text(l, "column", ptr, lawName), ptr,
                times, values);
    } else {
      for (const char* key : {"time", "column"})
        if (l.contains(key)) fail(ptr + "/" + key, "\"" + std::string(key) + "\" names a column of a table \"file\", which " + lawName + " does not have");
      const Json& tj = required(l, "times", ptr, lawName, "the knot times, s (or a table \"file\")");
      const Json& vj = required(l, "values", ptr, lawName, "the values at the knots");
      times = numbers(tj, ptr + "/times", lawName + "'s \"times\"");
      values = numbers(vj, ptr + "/values", lawName + "'s \"values\"");
      if (times.size() != values.size())
        fail(ptr + "/values", lawName + " has " + std::to_string(times.size()) + " times but " +
                                  std::to_string(values.size()) + " values: give one value per time");
      for (std::size_t k = 1; k < times.size(); ++k)
        if (!(times[k] > times[k - 1]))
          fail(ptr + "/times/" + std::to_string(k), lawName + "'s times must increase: " + formatNumber(times[k]) +
                                                        " follows " + formatNumber(times[k - 1]));
    }
    return cubicSpline(std::move(times), std::move(values), end);
  }

  static std::string trim(const std::string& s) {
    const std::size_t a = s.find_first_not_of(" \t\r\n");
    if (a == std::string::npos) return {};
    std::string t = s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
    if (t.size() >= 2 && t.front() == '"' && t.back() == '"') t = t.substr(1, t.size() - 2);
    return t;
  }
  static std::vector<std::string> splitRow(const std::string& line) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, ',')) cells.push_back(trim(cell));
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
  }
  static bool parseNumber(const std::string& s, double& x) {
    if (s.empty()) return false;
    std::istringstream in(s);
    in.imbue(std::locale::classic());  // a '.' decimal point, whatever the program's locale
    in >> x;
    return !in.fail() && in.peek() == std::char_traits<char>::eof() && std::isfinite(x);
  }

  /// The knots of a spline from a CSV table with a header row (blank lines and '#' lines skipped).
  void readTable(const std::string& file, const std::string& timeColumn, const std::string& valueColumn,
                 const std::string& ptr, std::vector<double>& times, std::vector<double>& values) const {
    const std::filesystem::path path = folder_ / file;
    std::string text, why;
    if (!readCapped(path, kMaxModelFileBytes, " (mbkin::kMaxModelFileBytes)", text, why))
      fail(ptr + "/file", "cannot read the table \"" + file + "\" (looked for " + path.string() + "): " + why);
    std::istringstream in(text);
    std::string line;
    std::size_t lineNo = 0, timeAt = 0, valueAt = 0, columns = 0, lastTimeLine = 0;
    bool header = false;
    while (std::getline(in, line)) {
      ++lineNo;
      const std::string t = trim(line);
      if (t.empty() || t[0] == '#') continue;
      const std::vector<std::string> cells = splitRow(line);
      const std::string where = file + ":" + std::to_string(lineNo) + ": ";
      if (!header) {
        header = true;
        columns = cells.size();
        const auto find = [&](const std::string& col, const char* key) {
          const auto it = std::find(cells.begin(), cells.end(), col);
          if (it == cells.end())
            fail(ptr + "/" + key, where + "no column \"" + col + "\" in the header row" + suggestion(col, cells) +
                                      "; the columns are " + quotedList(cells));
          return static_cast<std::size_t>(it - cells.begin());
        };
        timeAt = find(timeColumn, "time");
        valueAt = find(valueColumn, "column");
        continue;
      }
      if (cells.size() != columns)
        fail(ptr + "/file", where + "the row has " + std::to_string(cells.size()) + " cells, the header " +
                                std::to_string(columns));
      double tk = 0.0, vk = 0.0;
      if (!parseNumber(cells[timeAt], tk))
        fail(ptr + "/file", where + "\"" + cells[timeAt] + "\" in column \"" + timeColumn + "\" is not a finite number");
      if (!parseNumber(cells[valueAt], vk))
        fail(ptr + "/file", where + "\"" + cells[valueAt] + "\" in column \"" + valueColumn + "\" is not a finite number");
      if (!times.empty() && !(tk > times.back()))
        fail(ptr + "/file", where + "time " + formatNumber(tk) + " does not come after " + formatNumber(times.back()) +
                                " (line " + std::to_string(lastTimeLine) + "): the times must increase");
      times.push_back(tk);
      values.push_back(vk);
      lastTimeLine = lineNo;
    }
    if (!header) fail(ptr + "/file", file + ": the table is empty (it needs a header row and at least 2 rows)");
    if (times.size() < 2)
      fail(ptr + "/file", file + ": the table has " + std::to_string(times.size()) + " row(s): a spline needs at least 2");
  }

  std::string source_;
  std::filesystem::path folder_;
  bool requireDetermined_;
  std::map<std::string, std::string> names_;  // joint and driver names -> where they were given
};

}  // namespace model_file
}  // namespace detail

MBKIN_MODEL_INLINE nlohmann::json parseModelJson(const std::string& text, const std::string& sourceName) {
  return detail::model_file::parseText(text, sourceName);
}

MBKIN_MODEL_INLINE Model readModel(const nlohmann::json& root, const std::string& sourceName,
                                   const std::filesystem::path& folder, bool requireDetermined) {
  detail::model_file::Reader reader(sourceName, folder, requireDetermined);
  return reader.read(root);
}

MBKIN_MODEL_INLINE Model parseModel(const std::string& text, const std::string& sourceName, bool requireDetermined) {
  return readModel(detail::model_file::parseText(text, sourceName), sourceName,
                   std::filesystem::path(sourceName).parent_path(), requireDetermined);
}

MBKIN_MODEL_INLINE std::string readModelText(const std::string& path, std::size_t maxBytes) {
  std::string text, why;
  const std::string raise = " (mbkin::kMaxModelFileBytes; loadModel's maxBytes argument sets another)";
  if (!detail::model_file::readCapped(path, maxBytes, raise, text, why)) throw ModelFileError(path, "", why);
  return text;
}

MBKIN_MODEL_INLINE Model loadModel(const std::string& path, bool requireDetermined, std::size_t maxBytes) {
  return parseModel(readModelText(path, maxBytes), path, requireDetermined);
}

#endif  // !MBKIN_MODEL_SEPARATE || MBKIN_MODEL_IMPLEMENTATION

#undef MBKIN_MODEL_INLINE

}  // namespace mbkin
