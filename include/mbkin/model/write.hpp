#pragma once
/// \file
/// \brief A compile-time system written out as a model file (docs/models.md), so that a C++ model
///        and its file cannot drift apart: tests/model writes the backhoe example's system and
///        compares it with models/backhoe.json.
///
/// \code
///   mbkin::ModelWriteOptions o;
///   o.name = "backhoe";
///   o.bodyNames = {"boom", "arm", ...};
///   mbkin::writeModelFile("backhoe.json", mbkin::modelJson(makeDiggingBackhoe(), guess, o));
/// \endcode
///
/// Every built-in joint and driver is written with the fields its loader reads (the reference
/// vectors a shape derived from its axes are written back as the axes: a revolute's h_i is
/// f_i x g_i), and every built-in time function with its parameters. A constraint type or time
/// function without a model-file form (a user's timeFunction(...)) is a ModelError that names it.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "../analysis/outputs.hpp"
#include "../body/euler.hpp"
#include "../constraints/joints.hpp"
#include "../constraints/primitives.hpp"
#include "../core/error.hpp"
#include "../drivers/drivers.hpp"
#include "../system/system.hpp"
#include "../time/input.hpp"
#include "../time/time_functions.hpp"

namespace mbkin {

/// \brief What modelJson() writes besides the system.
struct ModelWriteOptions {
  std::string name;                     ///< the model's "name"
  std::string description;              ///< its "description" ("": none)
  std::vector<std::string> bodyNames;   ///< body k's name ("body k" where none is given)
  double t0 = 0.0;                      ///< the start time, s
  std::string schema = "../schema/mbkin-model.schema.json";  ///< "$schema" ("": none)
  Outputs outputs;                      ///< the named outputs ("outputs"; none when empty)
};

namespace detail {
namespace model_write {

using Json = nlohmann::ordered_json;  // fields in the order written, as a person reads them

inline Json vec(const Vec3& v) { return Json::array({v[0], v[1], v[2]}); }
inline Json rows(const Mat3& m) {
  Json r = Json::array();
  for (int k = 0; k < 3; ++k) r.push_back(Json::array({m(k, 0), m(k, 1), m(k, 2)}));
  return r;
}

// ---- laws ----
inline Json law(const Constant& f) { return Json{{"type", "constant"}, {"value", f.value()}}; }
inline Json law(const Linear& f) { return Json{{"type", "linear"}, {"f0", f.f0()}, {"rate", f.rate()}}; }
inline Json law(const Polynomial& f) { return Json{{"type", "polynomial"}, {"coefficients", f.coefficients()}}; }
inline Json law(const SmoothStep& f) {
  return Json{{"type", "smoothStep"}, {"t0", f.t0()}, {"f0", f.f0()}, {"t1", f.t1()}, {"f1", f.f1()}};
}
inline Json law(const Harmonic& f) {
  return Json{{"type", "harmonic"}, {"amplitude", f.amplitude()}, {"omega", f.omega()}, {"phase", f.phase()},
              {"offset", f.offset()}};
}
inline Json law(const CubicSpline& f) {
  Json j{{"type", "cubicSpline"}, {"times", f.times()}, {"values", f.values()}};
  if (f.end().isClamped()) {
    j["end"] = "clamped";
    j["slopes"] = Json::array({f.end().slope0(), f.end().slope1()});
  } else {
    j["end"] = "natural";
  }
  return j;
}
inline Json law(const Input& f) {
  const TimeValue& v = f.fallback();
  if (v.df != 0.0 || v.ddf != 0.0)
    throw ModelError("mbkin::modelJson: input(" + std::to_string(f.slot()) +
                     ")'s fallback has rates, which a model file's \"fallback\" (a value) cannot hold");
  return Json{{"type", "input"}, {"slot", f.slot()}, {"fallback", v.f}};
}
template <class F>
Json law(const F&) {
  throw ModelError("mbkin::modelJson: a driver's time function has no model-file form (a user's timeFunction(...)); "
                   "give it as one of constant, linear, polynomial, smoothStep, harmonic, cubicSpline, input(k)");
}

// ---- shapes: the type and the fields the loader reads ----
inline void fields(const shapes::Revolute& s, Json& j) {
  j["type"] = "Revolute";
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
  j["hi"] = vec(cross(s.fi, s.gi));  // f_i, g_i = h x f_i: f_i x g_i = h
  j["hj"] = vec(s.hj);
}
inline void fields(const shapes::Universal& s, Json& j) {
  j["type"] = "Universal";
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
  j["hi"] = vec(s.hi);
  j["hj"] = vec(s.hj);
}
inline void axisLine(const shapes::AxisLine& s, Json& j) {
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
  j["hi"] = vec(cross(s.fi, s.gi));
  j["hj"] = vec(s.hj);
}
inline void fields(const shapes::Cylindrical& s, Json& j) {
  j["type"] = "Cylindrical";
  axisLine(s, j);
}
inline void fields(const shapes::Translational& s, Json& j) {
  j["type"] = "Translational";
  axisLine(s, j);
  // g = h x r_i (unit): g x h is r_i's part perpendicular to h, which gives the same g
  j["ri"] = vec(cross(s.gStop, cross(s.fi, s.gi)));
  j["rj"] = vec(s.rj);
}
inline void fields(const shapes::Fixed& s, Json& j) {
  j["type"] = "Fixed";
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
  j["Ci"] = rows(s.Ci);
  j["Cj"] = rows(s.Cj);
}
inline void fields(const shapes::Planar& s, Json& j) {
  j["type"] = "Planar";
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
  j["hi"] = vec(s.hi);
  j["hj"] = vec(s.hj);
}
inline void fields(const shapes::Gear& s, Json& j) {
  j["type"] = "Gear";
  j["ratio"] = s.ratio;
  j["phase"] = s.phase;
}
inline void fields(const shapes::RackPinion& s, Json& j) {
  j["type"] = "RackPinion";
  j["ratio"] = s.ratio;
  j["u"] = vec(s.u);
  j["phase"] = s.phase;
}
inline void fields(const shapes::Spherical& s, Json& j) {
  j["type"] = "Spherical";
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
}
inline void fields(const shapes::Dot1& s, Json& j) {
  j["type"] = "Dot1";
  j["ai"] = vec(s.ai);
  j["aj"] = vec(s.aj);
}
inline void fields(const shapes::Dot2& s, Json& j) {
  j["type"] = "Dot2";
  j["ai"] = vec(s.ai);
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
}
template <class F>
void fields(const shapes::Distance<F>& s, Json& j) {
  constexpr bool driver = shapes::Distance<F>::kIsDriver;
  j["type"] = driver ? "DistanceDriver" : "Distance";
  j["si"] = vec(s.si);
  j["sj"] = vec(s.sj);
  if constexpr (driver)
    j["law"] = law(s.lengthFunction);
  else
    j["length"] = s.fixedLength;
  if (s.lo > 0.0 || std::isfinite(s.hi)) j["range"] = Json::array({s.lo, s.hi});
}
template <class F>
void fields(const shapes::RotationDriver<F>& s, Json& j) {
  j["type"] = "RotationDriver";
  j["hi"] = vec(cross(s.fi, s.gi));
  j["fi"] = vec(s.fi);
  j["fj"] = vec(s.fj);
  j["law"] = law(s.theta);
}
template <class F>
void fields(const shapes::CoordinateDriver<F>& s, Json& j) {
  static const char* const names[] = {"x", "y", "z", "phi1", "phi2", "phi3"};
  j["type"] = "CoordinateDriver";
  j["coordinate"] = names[s.k];
  j["law"] = law(s.value);
}
template <class S>
void fields(const S&, Json&) {
  throw ModelError(std::string("mbkin::modelJson: the constraint type ") + S::kKind +
                   " has no model-file form (the loader knows the built-in joints and drivers)");
}

inline std::string bodyName(int id, const std::vector<std::string>& names) {
  if (id < 0) return "ground";
  if (static_cast<std::size_t>(id) < names.size() && !names[static_cast<std::size_t>(id)].empty())
    return names[static_cast<std::size_t>(id)];
  return "body " + std::to_string(id);
}

/// Whether constraint type \p C is a CoordinateDriver (its body is "body", not "i" and "j").
template <class C, class = void>
struct IsCoordinateDriver : std::false_type {};
template <class C>
struct IsCoordinateDriver<C, std::void_t<decltype(std::declval<const C&>().coordinate())>> : std::true_type {};

template <class C>
Json constraintOf(const C& c, const std::vector<std::string>& names) {
  if constexpr (!kIsDescribed<C>) {
    throw ModelError("mbkin::modelJson: " + c.label() + " is written by hand (no description): it has no model-file form");
  } else {
    Json j;
    j["type"] = "";  // first in the object; fields() sets it
    if (!c.name().empty()) j["name"] = c.name();
    if constexpr (IsCoordinateDriver<C>::value) {
      j["body"] = bodyName(C::BodyJ::kId, names);
    } else {
      j["i"] = bodyName(C::BodyI::kId, names);
      j["j"] = bodyName(C::BodyJ::kId, names);
    }
    fields(c.shape(), j);
    return j;
  }
}

/// The "outputs" list: an angle or slide of a named joint as {"joint": name}, every other by its
/// bodies and vectors.
inline Json outputs(const Outputs& list, const std::vector<std::string>& names) {
  Json out = Json::array();
  for (const OutputQuantity& o : list.quantities()) {
    Json j;
    j["name"] = o.name;
    using T = OutputQuantity::Type;
    switch (o.type) {
      case T::Point:
        j["type"] = "point";
        j["body"] = bodyName(o.bodyI, names);
        j["point"] = vec(o.si);
        break;
      case T::Distance:
        j["type"] = "distance";
        j["i"] = bodyName(o.bodyI, names);
        j["si"] = vec(o.si);
        j["j"] = bodyName(o.bodyJ, names);
        j["sj"] = vec(o.sj);
        break;
      case T::Angle:
        j["type"] = "angle";
        if (!o.joint.empty()) {
          j["joint"] = o.joint;
        } else {
          j["i"] = bodyName(o.bodyI, names);
          j["j"] = bodyName(o.bodyJ, names);
          j["hi"] = vec(o.hi);
          j["fi"] = vec(o.fi);
          j["fj"] = vec(o.fj);
        }
        break;
      case T::Slide:
        j["type"] = "slide";
        if (!o.joint.empty()) {
          j["joint"] = o.joint;
        } else {
          j["i"] = bodyName(o.bodyI, names);
          j["si"] = vec(o.si);
          j["hi"] = vec(o.hi);
          j["j"] = bodyName(o.bodyJ, names);
          j["sj"] = vec(o.sj);
        }
        break;
    }
    out.push_back(std::move(j));
  }
  return out;
}

template <class Sys, std::size_t... Ids>
Json bodies(const Eigen::VectorXd& guess, const std::vector<std::string>& names, std::index_sequence<Ids...>) {
  Json list = Json::array();
  const auto one = [&](int id, const EulerAxes& axes) {
    Json b;
    b["name"] = bodyName(id, names);
    b["euler"] = axes.name();
    const bool have = guess.size() == Sys::kCoordinates;
    b["position"] = have ? vec(Vec3(guess[6 * id], guess[6 * id + 1], guess[6 * id + 2])) : vec(Vec3::Zero());
    b["angles"] = have ? vec(Vec3(guess[6 * id + 3], guess[6 * id + 4], guess[6 * id + 5])) : vec(Vec3::Zero());
    list.push_back(std::move(b));
  };
  (one(static_cast<int>(Ids), EulerAxes::of<typename Sys::template SequenceOf<static_cast<int>(Ids)>>()), ...);
  return list;
}

template <class Sys, std::size_t... Ks>
void constraints(const Sys& sys, const std::vector<std::string>& names, Json& joints, Json& drivers,
                 std::index_sequence<Ks...>) {
  const auto one = [&](const auto& c) {
    using C = std::decay_t<decltype(c)>;
    (C::kIsDriver ? drivers : joints).push_back(constraintOf(c, names));
  };
  (one(sys.template constraint<Ks>()), ...);
}

}  // namespace model_write
}  // namespace detail

/// \brief The model file of compile-time system \p sys (docs/models.md), with \p guess as the
///        bodies' initial positions and angles (zeros when it has not 6 entries per body).
/// \throws ModelError for a constraint type or time function that has no model-file form
template <class... Cs>
nlohmann::ordered_json modelJson(const System<Cs...>& sys, const Eigen::VectorXd& guess,
                                 const ModelWriteOptions& options = {}) {
  namespace w = detail::model_write;
  using Sys = System<Cs...>;
  w::Json root;
  if (!options.schema.empty()) root["$schema"] = options.schema;
  if (!options.name.empty()) root["name"] = options.name;
  if (!options.description.empty()) root["description"] = options.description;
  root["units"] = "SI";
  root["bodies"] = w::bodies<Sys>(guess, options.bodyNames, std::make_index_sequence<static_cast<std::size_t>(Sys::kBodies)>{});
  w::Json joints = w::Json::array(), drivers = w::Json::array();
  w::constraints(sys, options.bodyNames, joints, drivers, std::index_sequence_for<Cs...>{});
  root["joints"] = std::move(joints);
  root["drivers"] = std::move(drivers);
  if (!options.outputs.empty()) root["outputs"] = w::outputs(options.outputs, options.bodyNames);
  root["t0"] = options.t0;
  return root;
}

/// \brief Writes \p model to \p path, indented, through a temporary file in the same folder that
///        is renamed over \p path only when complete: a reader never sees half a file.
/// \throws Error when the file cannot be written (the temporary is removed)
inline void writeModelFile(const std::string& path, const nlohmann::ordered_json& model) {
  const std::filesystem::path target(path);
  std::filesystem::path temp = target;
  temp += ".part-" + std::to_string(std::random_device{}());  // another writer's temporary is not this one
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    out << model.dump(2) << '\n';
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(temp, ec);
      throw Error("mbkin::writeModelFile: cannot write " + temp.string());
    }
  }
  std::error_code ec;
  std::filesystem::rename(temp, target, ec);
  if (ec) {
    std::filesystem::remove(temp, ec);
    throw Error("mbkin::writeModelFile: cannot rename the written file to " + path);
  }
}

}  // namespace mbkin
