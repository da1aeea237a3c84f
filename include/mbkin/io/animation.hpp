#pragma once
/// \file
/// \brief animation.html: one self-contained web page that plays a run in 3D (three.js), with the
///        named outputs plotted against time beside it. It opens from disk in a browser, with no
///        network: the script (three.js and its OrbitControls, read from a libjs-three installation)
///        and the run's data are written into the page.
///
/// \code
///   mbkin::io::AnimationWriter anim(mbkin::io::animationScene(system));   // bodies from the joint points
///   anim.scene().addOutputs(outputs);                                      // plots and point paths
///   solver.simulate(guess, grid, [&](const mbkin::State& s) {
///     anim.addStep(system, s.t, s.q, row);   // kept when the decimation takes it (60 per simulated s)
///     return true;
///   });
///   if (!report) anim.setFailure(t, report.message);     // the page marks where and why
///   anim.write("run/animation.html", mbkin::io::threeJsDirectory());
/// \endcode
///
/// What the page draws comes from the system's constraint descriptions (description.hpp): a walker
/// over each shape's describe() collects the body-fixed points it names (x.point(side, &Shape::s)),
/// so every joint of every described type gives its attachment points on body i and j without code
/// per joint type. A body is drawn through its points (a bar between two, an outline and a plate
/// through more), with a sphere at each joint; ground points are pins. A Translational or Cylindrical
/// joint between two moving bodies is drawn as a hydraulic cylinder (body i the barrel, body j the
/// rod, along the joint's axis); one to ground as a guide rail. Distance constraints and drivers
/// between other bodies are drawn as lines. Each frame carries every body's position and orientation
/// (a unit quaternion from its rotation matrix, so the page needs no Euler sequences).
///
/// The page layout, the data format, the decimation rule and the self-test hook (#selftest) are in
/// docs/viewer.md and docs/design.md ("The viewer").

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "../analysis/outputs.hpp"
#include "../constraints/description.hpp"
#include "../constraints/joints.hpp"
#include "../constraints/primitives.hpp"
#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../drivers/drivers.hpp"
#include "../system/runtime_system.hpp"
#include "../system/system.hpp"
#include "../time/any_function.hpp"
#include "animation_page.hpp"
#ifndef MBKIN_THREE_JS_DIR
/// \brief Where the page's three.js comes from unless told otherwise: Debian's libjs-three (CMake
///        sets it from the cache variable MBKIN_THREE_JS_DIR for the programs it builds).
#define MBKIN_THREE_JS_DIR "/usr/share/javascript/three"
#endif

namespace mbkin::io {

/// \brief The animation cannot be written: three.js missing, a file that cannot be written; what()
///        names the path, the cause (errno text) and, for three.js, the package that provides it.
class AnimationError : public Error {
 public:
  using Error::Error;
};

/// \brief A body as the page draws it: its name and the body-fixed points its joints name.
struct AnimationBody {
  std::string name;          ///< shown in the page's legend
  std::vector<Vec3> points;  ///< attachment points in the body's frame (m), without repeats
};

/// \brief A Translational or Cylindrical joint: drawn as a cylinder (barrel on body i, rod on body
///        j) between two moving bodies, as a guide rail on body i when one of them is ground.
struct AnimationSlider {
  int bodyI = -1, bodyJ = -1;  ///< the bodies (-1: ground)
  Vec3 si{0, 0, 0};            ///< the joint's point on the axis in body i
  Vec3 hi{1, 0, 0};            ///< the axis in body i (unit)
  Vec3 sj{0, 0, 0};            ///< the joint's point of body j
  Vec3 hj{1, 0, 0};            ///< the axis in body j (unit)
  std::string name;            ///< the joint's label
};

/// \brief A line between a point of body i and a point of body j (a distance constraint or driver).
struct AnimationLink {
  int bodyI = -1, bodyJ = -1;  ///< the bodies (-1: ground)
  Vec3 si{0, 0, 0}, sj{0, 0, 0};  ///< the points in their bodies' frames
  std::string name;               ///< the constraint's label
};

/// \brief A body-fixed point whose path the page draws (a named point output).
struct AnimationTrace {
  std::string name;  ///< the output's name
  int body = -1;     ///< its body (-1: ground)
  Vec3 s{0, 0, 0};   ///< the point in the body's frame
};

/// \brief A plot beside the 3D view: one or more series against time, all of one unit.
struct AnimationPlot {
  std::string name;                 ///< the plot's title
  std::string unit;                 ///< "m", "rad", ...
  std::vector<std::string> series;  ///< the series' names ("x", "y", "z"; or the output's name)
};

/// \brief What the page shows: the bodies with their points, ground's points (pins), sliders,
///        links, traces and plots. animationScene() makes one from a system; a program may edit it.
struct AnimationScene {
  std::string name;                      ///< the model's name (the page's title)
  std::vector<AnimationBody> bodies;     ///< the moving bodies, by number
  std::vector<Vec3> groundPoints;        ///< points of ground that joints name (fixed pins)
  std::vector<AnimationSlider> sliders;  ///< translational and cylindrical joints
  std::vector<AnimationLink> links;      ///< distance constraints and drivers not along a slider
  std::vector<AnimationTrace> traces;    ///< point paths
  std::vector<AnimationPlot> plots;      ///< plots, in the order of each frame's values

  /// \brief How many values a frame carries: the sum of the plots' series.
  int valueCount() const {
    int n = 0;
    for (const AnimationPlot& p : plots) n += static_cast<int>(p.series.size());
    return n;
  }

  /// \brief Adds the named outputs: a plot each (a point: its x, y and z; any other: its value) and
  ///        the path of each point. outputPlotValues() picks a frame's values from a row of
  ///        Outputs::evaluate().
  void addOutputs(const Outputs& outputs) {
    for (const OutputQuantity& o : outputs.quantities()) {
      AnimationPlot p;
      p.name = o.name;
      switch (o.type) {
        case OutputQuantity::Type::Point:
          p.unit = "m";
          p.series = {"x", "y", "z"};
          traces.push_back(AnimationTrace{o.name, o.bodyI, o.si});
          break;
        case OutputQuantity::Type::Angle:
          p.unit = "rad";
          p.series = {o.name};
          break;
        default:
          p.unit = "m";
          p.series = {o.name};
          break;
      }
      plots.push_back(std::move(p));
    }
  }
};

/// \brief The values of the plots that AnimationScene::addOutputs() made, from \p row (a row of
///        Outputs::evaluate(), outputs.columns() numbers), into \p values (resized).
inline void outputPlotValues(const Outputs& outputs, const double* row, std::vector<double>& values) {
  values.clear();
  for (const OutputQuantity& o : outputs.quantities()) {
    const int n = Outputs::columnsOf(o);
    if (o.type == OutputQuantity::Type::Point)
      values.insert(values.end(), row, row + 3);  // x, y, z (not the rates)
    else
      values.push_back(row[0]);  // the value (not its rates)
    row += n;
  }
}

namespace detail {
namespace animation {

/// \brief Walks a constraint's description (describe()) and collects the body-fixed points it names,
///        on body i and on body j, and the point pairs of its distance rows. It reads the shape
///        object through the description's member pointers; everything else is ignored.
template <class S>
struct PointCollector {
  static constexpr BodyISide i{};
  static constexpr BodyJSide j{};
  struct Point {
    Vec3 s;
  };
  struct Vector {};
  const S& shape;
  std::vector<Vec3> pointsI, pointsJ;
  std::vector<std::pair<Vec3, Vec3>> distances;

  explicit PointCollector(const S& s) : shape(s) {}

  Point point(BodyISide, Vec3 S::*m) {
    pointsI.push_back(shape.*m);
    return {shape.*m};
  }
  Point point(BodyJSide, Vec3 S::*m) {
    pointsJ.push_back(shape.*m);
    return {shape.*m};
  }
  Vector vector(BodyISide, Vec3 S::*) const { return {}; }
  Vector vector(BodyJSide, Vec3 S::*) const { return {}; }
  Vector vector(BodyISide, Mat3 S::*, int) const { return {}; }
  Vector vector(BodyJSide, Mat3 S::*, int) const { return {}; }
  mbkin::detail::CoordinateTerm<0> coordinate(BodyISide, int S::*) const { return {}; }
  mbkin::detail::CoordinateTerm<1> coordinate(BodyJSide, int S::*) const { return {}; }
  template <int K>
  mbkin::detail::CoordinateTerm<0, K> coordinate(BodyISide, CoordinateAt<K>) const {
    return {};
  }
  template <int K>
  mbkin::detail::CoordinateTerm<1, K> coordinate(BodyJSide, CoordinateAt<K>) const {
    return {};
  }
  double number(double S::*) const { return 0.0; }
  double number(Vec3 S::*, int) const { return 0.0; }
  static double number(double v) { return v; }
  TimeValue driven() const { return {}; }
  TimeValue fixed(double S::*) const { return {}; }
  TimeValue bounded(double S::*, double S::*, double S::*) const { return {}; }

  void spherical(const Point&, const Point&) {}
  void dot1(const Vector&, const Vector&) {}
  void dot2(const Vector&, const Point&, const Point&) {}
  void distance(const Point& a, const Point& b, const TimeValue&) { distances.emplace_back(a.s, b.s); }
  void rotation(const Vector&, const Vector&, const Vector&, const TimeValue&) {}
  template <class... T>
  void linear(const TimeValue&, const T&...) {}
};

/// \brief Adds \p p to \p list unless a point within 1e-9 m is there.
inline void addPoint(std::vector<Vec3>& list, const Vec3& p) {
  for (const Vec3& q : list)
    if ((q - p).norm() <= 1e-9) return;
  list.push_back(p);
}

/// \brief Adds what shape \p s of a constraint between bodies \p bi and \p bj (-1: ground) shows.
template <class S>
void addShape(AnimationScene& scene, const S& s, int bi, int bj, const std::string& label) {
  PointCollector<S> x(s);
  S::describe(x);
  const auto pointsOf = [&](int b) -> std::vector<Vec3>& {
    return b < 0 ? scene.groundPoints : scene.bodies[static_cast<std::size_t>(b)].points;
  };
  for (const Vec3& p : x.pointsI) addPoint(pointsOf(bi), p);
  for (const Vec3& p : x.pointsJ) addPoint(pointsOf(bj), p);
  if constexpr (std::is_base_of_v<shapes::AxisLine, S>) {
    // the axis of i is f_i x g_i (AxisLine keeps the references g_i = h_i x f_i)
    scene.sliders.push_back(AnimationSlider{bi, bj, s.si, cross(s.fi, s.gi), s.sj, s.hj, label});
  }
  for (const auto& d : x.distances) scene.links.push_back(AnimationLink{bi, bj, d.first, d.second, label});
}

/// \brief The built-in shapes that a RuntimeSystem may hold (a model file's; RuntimeSystem::shape<S>
///        finds a constraint's only by its exact type): tried in turn on each constraint.
template <class... S>
struct ShapeList {};
using RuntimeShapes =
    ShapeList<shapes::Revolute, shapes::Universal, shapes::Cylindrical, shapes::Translational, shapes::Fixed,
              shapes::Planar, shapes::Gear, shapes::RackPinion, shapes::Spherical, shapes::Dot1, shapes::Dot2,
              shapes::Distance<Constant>, shapes::Distance<AnyTimeFunction>, shapes::RotationDriver<AnyTimeFunction>,
              shapes::CoordinateDriver<AnyTimeFunction>>;

template <class... S>
bool addRuntimeShape(AnimationScene& scene, const RuntimeSystem& sys, int k, ShapeList<S...>) {
  // plain variables, not a structured binding: C++17 lambdas cannot capture those (clang rejects it)
  const std::pair<int, int> bodies = sys.bodiesOf(k);
  const int bi = bodies.first, bj = bodies.second;
  const auto one = [&](const auto* shape) {
    if (!shape) return false;
    addShape(scene, *shape, bi, bj, sys.label(k));
    return true;
  };
  return (one(sys.template shape<S>(k)) || ...);
}

/// \brief Drops the links that run along a slider (a cylinder's length driver): the cylinder shows them.
inline void dropSliderLinks(AnimationScene& scene) {
  const auto alongSlider = [&](const AnimationLink& l) {
    for (const AnimationSlider& s : scene.sliders)
      if ((s.bodyI == l.bodyI && s.bodyJ == l.bodyJ) || (s.bodyI == l.bodyJ && s.bodyJ == l.bodyI)) return true;
    return false;
  };
  scene.links.erase(std::remove_if(scene.links.begin(), scene.links.end(), alongSlider), scene.links.end());
}

}  // namespace animation
}  // namespace detail

/// \brief The scene of run-time system \p sys: its bodies by name, with the points of every joint
///        and driver of a built-in type (a shape of another type, a user's, adds no points).
inline AnimationScene animationScene(const RuntimeSystem& sys, std::string name = {}) {
  AnimationScene scene;
  scene.name = std::move(name);
  for (int b = 0; b < sys.bodyCount(); ++b) scene.bodies.push_back(AnimationBody{sys.bodyName(b), {}});
  for (int k = 0; k < sys.constraintCount(); ++k)
    detail::animation::addRuntimeShape(scene, sys, k, detail::animation::RuntimeShapes{});
  detail::animation::dropSliderLinks(scene);
  return scene;
}

/// \brief The scene of compile-time system \p sys: bodies named "body 0", "body 1", ... (rename
///        them in scene.bodies), with the points of every described constraint (kIsDescribed); a
///        hand-written constraint type adds no points.
template <class... Cs>
AnimationScene animationScene(const System<Cs...>& sys, std::string name = {}) {
  using Sys = System<Cs...>;
  AnimationScene scene;
  scene.name = std::move(name);
  for (int b = 0; b < Sys::kBodies; ++b) scene.bodies.push_back(AnimationBody{"body " + std::to_string(b), {}});
  for (int k = 0; k < Sys::kConstraintCount; ++k)
    sys.visit(k, [&](const auto& c, int) {
      using C = std::decay_t<decltype(c)>;
      if constexpr (kIsDescribed<C>)
        detail::animation::addShape(scene, c.shape(), C::BodyI::kId, C::BodyJ::kId, c.label());
    });
  detail::animation::dropSliderLinks(scene);
  return scene;
}

/// \brief How the page's frames are chosen and written.
struct AnimationOptions {
  /// at most this many frames per simulated second: the frames are due on the grid t_first + k / fps,
  /// and the first step at or after each due time is kept (the first step and the last are always kept)
  double framesPerSecond = 60.0;
  /// at most this many frames in all: when the budget is full, every second frame is dropped and the
  /// spacing doubles, so that a long run keeps an even spacing and bounded memory and size
  std::size_t maxFrames = 6000;
  /// significant digits of the numbers written (positions, quaternions, values)
  int digits = 6;
};

/// \brief The directory of three.js: $MBKIN_THREE_JS_DIR when set (and not empty), else the one the
///        program was built with (MBKIN_THREE_JS_DIR, by default Debian's /usr/share/javascript/three).
inline std::string threeJsDirectory() {
  const char* e = std::getenv("MBKIN_THREE_JS_DIR");
  return e && *e ? std::string(e) : std::string(MBKIN_THREE_JS_DIR);
}

/// \brief The two scripts the page embeds, from three.js directory \p dir: three.min.js and
///        examples/js/controls/OrbitControls.js (the non-module build, which attaches
///        THREE.OrbitControls).
/// \throws AnimationError naming the file, the cause and the package (libjs-three) when one is missing
inline std::pair<std::string, std::string> readThreeJs(const std::string& dir) {
  const std::filesystem::path base(dir);
  const auto read = [&](const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in) {
      const int err = errno;
      throw AnimationError("cannot read three.js from " + p.string() + " (" + std::strerror(err) +
                           "): install Debian's package libjs-three (apt-get install libjs-three), or point "
                           "MBKIN_THREE_JS_DIR (CMake cache variable or environment) at a directory holding "
                           "three.min.js and examples/js/controls/OrbitControls.js (three.js r111 or a later "
                           "release with examples/js)");
    }
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  std::string three = read(base / "three.min.js");
  std::string orbit = read(base / "examples" / "js" / "controls" / "OrbitControls.js");
  if (three.find("</script") != std::string::npos || orbit.find("</script") != std::string::npos)
    throw AnimationError("three.js in " + dir + " contains '</script', which cannot be embedded in a page");
  return {std::move(three), std::move(orbit)};
}

namespace detail {
namespace animation {

/// \brief Appends \p x with \p digits significant digits (JSON: null for NaN and infinities).
inline void appendNumber(std::string& out, double x, int digits) {
  if (!std::isfinite(x)) {
    out += "null";
    return;
  }
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  // the C locale's decimal point is '.'; a program that set another LC_NUMERIC gets it replaced
  for (int k = 0; k < n; ++k)
    if (buf[k] == ',') buf[k] = '.';
  out.append(buf, static_cast<std::size_t>(n));
}

/// \brief Appends \p s as a JSON string; '<' is written as \u003c, so that no text can end the
///        page's script element.
inline void appendString(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c == '<') {
      out += "\\u003c";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += '"';
}

inline void appendVec(std::string& out, const Vec3& v, int digits) {
  out += '[';
  for (int k = 0; k < 3; ++k) {
    if (k) out += ',';
    appendNumber(out, v[k], digits);
  }
  out += ']';
}

/// \brief The unit quaternion (x, y, z, w) of rotation matrix \p A (Shepperd's method: from the
///        largest of the four squared components, so that no division is by a small number).
inline Eigen::Vector4d quaternion(const Mat3& A) {
  const double tr = A(0, 0) + A(1, 1) + A(2, 2);
  Eigen::Vector4d q;
  if (tr >= A(0, 0) && tr >= A(1, 1) && tr >= A(2, 2)) {
    const double w = 0.5 * std::sqrt(std::max(0.0, 1.0 + tr));
    const double f = 0.25 / w;
    q << f * (A(2, 1) - A(1, 2)), f * (A(0, 2) - A(2, 0)), f * (A(1, 0) - A(0, 1)), w;
  } else if (A(0, 0) >= A(1, 1) && A(0, 0) >= A(2, 2)) {
    const double x = 0.5 * std::sqrt(std::max(0.0, 1.0 + A(0, 0) - A(1, 1) - A(2, 2)));
    const double f = 0.25 / x;
    q << x, f * (A(0, 1) + A(1, 0)), f * (A(0, 2) + A(2, 0)), f * (A(2, 1) - A(1, 2));
  } else if (A(1, 1) >= A(2, 2)) {
    const double y = 0.5 * std::sqrt(std::max(0.0, 1.0 - A(0, 0) + A(1, 1) - A(2, 2)));
    const double f = 0.25 / y;
    q << f * (A(0, 1) + A(1, 0)), y, f * (A(1, 2) + A(2, 1)), f * (A(0, 2) - A(2, 0));
  } else {
    const double z = 0.5 * std::sqrt(std::max(0.0, 1.0 - A(0, 0) - A(1, 1) + A(2, 2)));
    const double f = 0.25 / z;
    q << f * (A(0, 2) + A(2, 0)), f * (A(1, 2) + A(2, 1)), z, f * (A(1, 0) - A(0, 1));
  }
  return q / q.norm();
}

}  // namespace animation
}  // namespace detail

/// \brief Collects a run's frames, decimated to the display rate (AnimationOptions), and writes
///        the page. See the file comment.
class AnimationWriter {
 public:
  /// \param scene what the page shows (animationScene()), \param options the decimation and digits
  explicit AnimationWriter(AnimationScene scene, AnimationOptions options = {})
      : scene_(std::move(scene)), options_(options) {
    if (!(options_.framesPerSecond > 0.0)) options_.framesPerSecond = 60.0;
    options_.maxFrames = std::max<std::size_t>(options_.maxFrames, 2);
    options_.digits = std::min(std::max(options_.digits, 3), 17);
    interval_ = 1.0 / options_.framesPerSecond;
  }

  /// \brief The scene (to add plots and traces before the first step, or rename bodies).
  AnimationScene& scene() { return scene_; }
  /// \brief The scene.
  const AnimationScene& scene() const { return scene_; }

  /// \brief True when a step at time \p t would be kept now: the first step, or one at or after the
  ///        next frame's due time (the grid t_first + k interval()).
  bool wants(double t) const { return frames_ == 0 || t >= due_ - 1e-9 * interval_; }

  /// \brief Offers solved coordinates \p q of system \p sys (System or RuntimeSystem) at \p t, with
  ///        the plots' values \p values (scene().valueCount() numbers, or null when there are none).
  template <class Sys>
  void addStep(const Sys& sys, double t, const Eigen::VectorXd& q, const double* values = nullptr) {
    offer(t, q, mbkin::detail::SystemFacts<Sys>::rotations(sys, q), values);
  }

  /// \brief Offers a frame given by every body's position \p r and rotation matrix \p A (global) at
  ///        \p t, with the plots' values \p values (or null).
  void addFrame(double t, const std::vector<Vec3>& r, const std::vector<Mat3>& A, const double* values = nullptr) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(6 * r.size()));
    for (std::size_t b = 0; b < r.size(); ++b) q.segment<3>(static_cast<Eigen::Index>(6 * b)) = r[b];
    offer(t, q, A, values);
  }

  /// \brief Marks the run failed at time \p t (the step that could not be solved) with \p message.
  void setFailure(double t, std::string message) {
    failed_ = true;
    failureTime_ = t;
    failure_ = std::move(message);
  }

  /// \brief Frames kept so far (the last step offered, if not kept, is added when written).
  std::size_t frames() const { return frames_ + (havePending_ ? 1 : 0); }
  /// \brief Steps offered.
  long steps() const { return offered_; }
  /// \brief The spacing of the frames now (s): 1 / framesPerSecond, doubled each time the budget filled.
  double interval() const { return interval_; }

  /// \brief The page's data, the JSON object that the viewer reads (docs/viewer.md).
  std::string json() const {
    const int d = options_.digits;
    std::string o;
    using detail::animation::appendNumber;
    using detail::animation::appendString;
    using detail::animation::appendVec;
    o.reserve(stride() * frames() * 9 + 4096);
    o += "{\"format\":\"mbkin-animation 1\",\"name\":";
    appendString(o, scene_.name);
    o += ",\"bodies\":[";
    for (std::size_t b = 0; b < scene_.bodies.size(); ++b) {
      o += b ? ",{\"name\":" : "{\"name\":";
      appendString(o, scene_.bodies[b].name);
      o += ",\"points\":[";
      for (std::size_t k = 0; k < scene_.bodies[b].points.size(); ++k) {
        if (k) o += ',';
        appendVec(o, scene_.bodies[b].points[k], d);
      }
      o += "]}";
    }
    o += "],\"ground\":[";
    for (std::size_t k = 0; k < scene_.groundPoints.size(); ++k) {
      if (k) o += ',';
      appendVec(o, scene_.groundPoints[k], d);
    }
    o += "],\"sliders\":[";
    for (std::size_t k = 0; k < scene_.sliders.size(); ++k) {
      const AnimationSlider& s = scene_.sliders[k];
      o += k ? ",{\"i\":" : "{\"i\":";
      o += std::to_string(s.bodyI) + ",\"j\":" + std::to_string(s.bodyJ) + ",\"si\":";
      appendVec(o, s.si, d);
      o += ",\"hi\":";
      appendVec(o, s.hi, d);
      o += ",\"sj\":";
      appendVec(o, s.sj, d);
      o += ",\"hj\":";
      appendVec(o, s.hj, d);
      o += ",\"name\":";
      appendString(o, s.name);
      o += '}';
    }
    o += "],\"links\":[";
    for (std::size_t k = 0; k < scene_.links.size(); ++k) {
      const AnimationLink& l = scene_.links[k];
      o += k ? ",{\"i\":" : "{\"i\":";
      o += std::to_string(l.bodyI) + ",\"j\":" + std::to_string(l.bodyJ) + ",\"si\":";
      appendVec(o, l.si, d);
      o += ",\"sj\":";
      appendVec(o, l.sj, d);
      o += ",\"name\":";
      appendString(o, l.name);
      o += '}';
    }
    o += "],\"traces\":[";
    for (std::size_t k = 0; k < scene_.traces.size(); ++k) {
      const AnimationTrace& tr = scene_.traces[k];
      o += k ? ",{\"name\":" : "{\"name\":";
      appendString(o, tr.name);
      o += ",\"body\":" + std::to_string(tr.body) + ",\"s\":";
      appendVec(o, tr.s, d);
      o += '}';
    }
    o += "],\"plots\":[";
    for (std::size_t k = 0; k < scene_.plots.size(); ++k) {
      const AnimationPlot& p = scene_.plots[k];
      o += k ? ",{\"name\":" : "{\"name\":";
      appendString(o, p.name);
      o += ",\"unit\":";
      appendString(o, p.unit);
      o += ",\"series\":[";
      for (std::size_t s = 0; s < p.series.size(); ++s) {
        if (s) o += ',';
        appendString(o, p.series[s]);
      }
      o += "]}";
    }
    o += "],\"steps\":" + std::to_string(offered_) + ",\"frameInterval\":";
    appendNumber(o, interval_, d);
    o += ",\"failure\":";
    if (failed_) {
      o += "{\"t\":";
      appendNumber(o, failureTime_, 10);
      o += ",\"message\":";
      appendString(o, failure_);
      o += '}';
    } else {
      o += "null";
    }
    // frames: "t" the times; "pose" per frame and body x, y, z, qx, qy, qz, qw; "values" per frame
    // the plots' series, in order
    const std::size_t nb = scene_.bodies.size(), nv = static_cast<std::size_t>(scene_.valueCount());
    const auto each = [&](auto&& f) {
      for (std::size_t k = 0; k < frames_; ++k) f(&data_[k * stride()]);
      if (havePending_) f(pending_.data());
    };
    o += ",\"t\":[";
    bool first = true;
    each([&](const double* row) {
      if (!first) o += ',';
      first = false;
      appendNumber(o, row[0], 10);
    });
    o += "],\"pose\":[";
    first = true;
    each([&](const double* row) {
      for (std::size_t k = 0; k < 7 * nb; ++k) {
        if (!first) o += ',';
        first = false;
        appendNumber(o, row[1 + k], d);
      }
    });
    o += "],\"values\":[";
    first = true;
    each([&](const double* row) {
      for (std::size_t k = 0; k < nv; ++k) {
        if (!first) o += ',';
        first = false;
        appendNumber(o, row[1 + 7 * nb + k], d);
      }
    });
    o += "]}";
    return o;
  }

  /// \brief The whole page, with the scripts \p three (three.min.js) and \p orbit (OrbitControls.js)
  ///        embedded (readThreeJs()).
  std::string html(const std::string& three, const std::string& orbit) const {
    std::string page = detail::animation::pageHead();
    const std::string title = scene_.name.empty() ? std::string("mbkin run") : scene_.name;
    std::string escaped;
    for (char c : title) escaped += c == '<' ? std::string("&lt;") : c == '&' ? std::string("&amp;") : std::string(1, c);
    const std::string marker = "@TITLE@";
    page.replace(page.find(marker), marker.size(), escaped);
    page += "<script>\n";
    page += three;
    page += "\n</script>\n<script>\n";
    page += orbit;
    page += "\n</script>\n<script id=\"mbkin-data\" type=\"application/json\">";
    page += json();
    page += "</script>\n<script>\n";
    page += detail::animation::pageViewer();
    page += "</script>\n</body>\n</html>\n";
    return page;
  }

  /// \brief Writes the page to \p file, with three.js from directory \p threeDir (threeJsDirectory()):
  ///        into a temporary file beside it, renamed over \p file when complete.
  /// \throws AnimationError when three.js is missing (naming the package) or the file cannot be written
  void write(const std::filesystem::path& file, const std::string& threeDir) const {
    const auto scripts = readThreeJs(threeDir);
    const std::string page = html(scripts.first, scripts.second);
    std::filesystem::path tmp = file;
    tmp += ".tmp";
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) {
        const int err = errno;
        throw AnimationError("cannot write " + tmp.string() + ": " + std::strerror(err));
      }
      out.write(page.data(), static_cast<std::streamsize>(page.size()));
      out.close();
      if (!out) {
        const int err = errno;
        std::error_code ec;
        std::filesystem::remove(tmp, ec);
        throw AnimationError("cannot write " + tmp.string() + ": " + std::strerror(err));
      }
    }
    std::error_code ec;
    std::filesystem::rename(tmp, file, ec);
    if (ec) {
      std::filesystem::remove(tmp, ec);
      throw AnimationError("cannot rename " + tmp.string() + " to " + file.string() + ": " + ec.message());
    }
  }

 private:
  std::size_t stride() const {
    return 1 + 7 * scene_.bodies.size() + static_cast<std::size_t>(scene_.valueCount());
  }
  // A step is kept as a frame when the decimation takes it; otherwise it waits as the pending last
  // step (its poses are computed all the same: the last step offered is always written).
  void offer(double t, const Eigen::VectorXd& q, const std::vector<Mat3>& A, const double* values) {
    ++offered_;
    if (wants(t)) {
      fillRow(scratch_, t, q, A, values);
      push(scratch_);
    } else {
      fillRow(pending_, t, q, A, values);
      havePending_ = true;
    }
  }
  void fillRow(std::vector<double>& row, double t, const Eigen::VectorXd& q, const std::vector<Mat3>& A,
               const double* values) const {
    const std::size_t nb = scene_.bodies.size(), nv = static_cast<std::size_t>(scene_.valueCount());
    row.assign(stride(), 0.0);
    row[0] = t;
    for (std::size_t b = 0; b < nb && b < A.size(); ++b) {
      const Eigen::Vector4d qu = detail::animation::quaternion(A[b]);
      for (int k = 0; k < 3; ++k) row[1 + 7 * b + static_cast<std::size_t>(k)] = q[static_cast<Eigen::Index>(6 * b) + k];
      for (int k = 0; k < 4; ++k) row[1 + 7 * b + 3 + static_cast<std::size_t>(k)] = qu[k];
    }
    for (std::size_t k = 0; k < nv; ++k) row[1 + 7 * nb + k] = values ? values[k] : 0.0;
  }
  void push(const std::vector<double>& row) {
    if (frames_ >= options_.maxFrames) {
      // the budget is full: keep every second frame (the first among them) and double the spacing
      const std::size_t s = stride();
      std::size_t kept = 0;
      for (std::size_t k = 0; k < frames_; k += 2, ++kept)
        if (k != kept)  // frame k moves down to place kept (< k): a forward copy, no overlap
          std::copy_n(data_.begin() + static_cast<std::ptrdiff_t>(k * s), s,
                      data_.begin() + static_cast<std::ptrdiff_t>(kept * s));
      frames_ = kept;
      data_.resize(frames_ * s);
      interval_ *= 2.0;
      schedule(data_[(frames_ - 1) * s]);
      if (!wants(row[0])) {  // the new step is now too close to the last frame kept
        pending_ = row;
        havePending_ = true;
        return;
      }
    }
    if (frames_ == 0) first_ = row[0];
    data_.insert(data_.end(), row.begin(), row.end());
    ++frames_;
    schedule(row[0]);
    havePending_ = false;
  }
  // the next due time after a frame kept at t: the first grid time t_first + k interval beyond it
  void schedule(double t) {
    due_ = first_ + interval_ * (std::floor((t - first_) / interval_ + 1e-9) + 1.0);
  }

  AnimationScene scene_;
  AnimationOptions options_;
  double interval_ = 1.0 / 60.0;
  double first_ = 0.0;  // the first frame's time
  double due_ = 0.0;    // the next frame's due time
  std::vector<double> data_;  // frames_ rows of stride() numbers: t, poses, values
  std::size_t frames_ = 0;
  std::vector<double> scratch_, pending_;
  bool havePending_ = false;
  long offered_ = 0;
  bool failed_ = false;
  double failureTime_ = 0.0;
  std::string failure_;
};

}  // namespace mbkin::io

