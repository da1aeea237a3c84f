#pragma once
/// \file
/// \brief Named outputs: the quantities a designer reads off a solved pose (a point of a body, the
///        distance between two points, a joint's angle or slide), each with its first and second
///        time derivatives, from q, qdot and qddot.
///
/// \code
///   mbkin::Outputs out;
///   out.addPoint("bucket tip", bucket, {1.2, 0.0, -0.3});
///   out.addJointAngle("arm angle", system, system.findConstraint("arm pin"));
///   std::vector<double> row(out.columns());
///   out.evaluate(system, q, qd, qdd, row.data());   // tip x, y, z, vx, ..., az; angle, rate, acceleration
/// \endcode
///
/// Every value is exact for the pose given (no finite differences): body-fixed vectors a = A a'
/// move as \f$\dot a = \omega \times a\f$ and \f$\ddot a = \alpha \times a + \omega \times (\omega
/// \times a)\f$, with \f$\omega = G\dot\phi\f$ and \f$\alpha = G\ddot\phi + \dot G\dot\phi\f$
/// (Haug's angular velocity, Eq. 9.2.36, in Euler angles; docs/theory.md). Units are SI: m, m/s, m/s^2, rad, rad/s, rad/s^2.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "../body/kinematics.hpp"
#include "../core/error.hpp"
#include "../core/math.hpp"
#include "../drivers/drivers.hpp"
#include "../constraints/joints.hpp"
#include "../system/runtime_system.hpp"
#include "../time/any_function.hpp"

namespace mbkin {

/// \brief One named output quantity (see Outputs).
struct OutputQuantity {
  /// \brief What it measures.
  enum class Type {
    Point,     ///< a body-fixed point s_i of body i: position, velocity, acceleration (9 columns)
    Distance,  ///< |P_j - P_i| between a point of body i and one of body j, its rate and second rate
    Angle,     ///< the rotation of body j relative to body i about axis h_i: atan2(g_i . f_j, f_i . f_j)
    Slide      ///< the travel of point j along the axis of i: h_i . (P_j - P_i)
  };
  Type type = Type::Point;
  std::string name;       ///< the output's name, the first part of its column names
  int bodyI = -1;         ///< body i (-1: ground)
  int bodyJ = -1;         ///< body j (-1: ground; unused by a point)
  Vec3 si{0, 0, 0};       ///< the point of body i (body coordinates, m)
  Vec3 sj{0, 0, 0};       ///< the point of body j (Distance, Slide)
  Vec3 fi{1, 0, 0};       ///< Angle: unit reference of body i, perpendicular to the axis; Slide: unused
  Vec3 gi{0, 1, 0};       ///< Angle: h_i x f_i; with fi, the plane the angle is measured in
  Vec3 hi{0, 0, 1};       ///< Slide: the unit axis of body i
  Vec3 fj{1, 0, 0};       ///< Angle: unit reference of body j (its angle from f_i is the output)
  std::string source;     ///< the joint or driver an Angle or Slide was taken from ("Revolute 'B'"), or empty
  std::string joint;      ///< that joint's or driver's name, when it has one (a model file writes "joint": name)
};

/// \brief A list of named outputs and their evaluation at solved poses: a row of columns() numbers
///        per pose (see columnNames() for their order and units).
class Outputs {
 public:
  /// \brief Adds a point: body \p body's point \p s (body coordinates, m; -1: a fixed point of ground).
  void addPoint(const std::string& name, int body, const Vec3& s) {
    OutputQuantity o;
    o.type = OutputQuantity::Type::Point;
    o.name = name;
    o.bodyI = body;
    o.si = finite(s, name, "point");
    push(std::move(o));
  }
  /// \brief Adds the distance between point \p si of body \p bi and point \p sj of body \p bj.
  void addDistance(const std::string& name, int bi, const Vec3& si, int bj, const Vec3& sj) {
    OutputQuantity o;
    o.type = OutputQuantity::Type::Distance;
    o.name = name;
    o.bodyI = bi;
    o.bodyJ = bj;
    o.si = finite(si, name, "point s_i");
    o.sj = finite(sj, name, "point s_j");
    push(std::move(o));
  }
  /// \brief Adds the angle of body \p bj relative to body \p bi about the axis \p hi of i, from
  ///        reference \p fi of i (its part perpendicular to hi) to reference \p fj of j, as a
  ///        RotationDriver measures it (Haug's relative rotation, Eq. 9.5.4): zero where f_j is along f_i.
  void addAngle(const std::string& name, int bi, const Vec3& hi, const Vec3& fi, int bj, const Vec3& fj,
                std::string source = {}) {
    OutputQuantity o;
    o.type = OutputQuantity::Type::Angle;
    o.name = name;
    o.bodyI = bi;
    o.bodyJ = bj;
    const Vec3 h = detail::unitAxis(finite(hi, name, "axis h_i"), "axis h_i", "angle output");
    o.fi = detail::unitAxis(sub(fi, scale(dot(fi, h), h)), "reference f_i (its part perpendicular to h_i)",
                            "angle output");
    o.gi = cross(h, o.fi);
    o.hi = h;
    o.fj = detail::unitAxis(finite(fj, name, "reference f_j"), "reference f_j", "angle output");
    o.source = std::move(source);
    push(std::move(o));
  }
  /// \brief Adds the travel of point \p sj of body \p bj along axis \p hi of body \p bi, measured from
  ///        point \p si of i.
  void addSlide(const std::string& name, int bi, const Vec3& si, const Vec3& hi, int bj, const Vec3& sj,
                std::string source = {}) {
    OutputQuantity o;
    o.type = OutputQuantity::Type::Slide;
    o.name = name;
    o.bodyI = bi;
    o.bodyJ = bj;
    o.si = finite(si, name, "point s_i");
    o.sj = finite(sj, name, "point s_j");
    o.hi = detail::unitAxis(finite(hi, name, "axis h_i"), "axis h_i", "slide output");
    o.source = std::move(source);
    push(std::move(o));
  }

  /// \brief The angle of joint or driver \p k of \p system: a Revolute's or Cylindrical's rotation
  ///        about its axis (zero where the references perpendicular() derives from h_i and h_j are
  ///        aligned: where the bodies' frames are, if h_i and h_j are the same body vector) or a
  ///        RotationDriver's angle.
  /// \throws ModelError when constraint \p k has no angle
  void addJointAngle(const std::string& name, const RuntimeSystem& system, int k) {
    const auto [bi, bj] = system.bodiesOf(k);
    const std::string label = system.label(k);
    if (const auto* r = system.shape<shapes::Revolute>(k)) {
      addAngle(name, bi, cross(r->fi, r->gi), r->fi, bj, perpendicular(r->hj), label);
    } else if (const auto* c = system.shape<shapes::Cylindrical>(k)) {
      addAngle(name, bi, cross(c->fi, c->gi), c->fi, bj, perpendicular(c->hj), label);
    } else if (const auto* d = system.shape<shapes::RotationDriver<AnyTimeFunction>>(k)) {
      addAngle(name, bi, cross(d->fi, d->gi), d->fi, bj, d->fj, label);
    } else {
      throw ModelError("mbkin::Outputs: " + label + " has no angle (an angle output takes a Revolute, a Cylindrical "
                       "or a RotationDriver)");
    }
    list_.back().joint = system.name(k);
  }
  /// \brief The slide of joint \p k of \p system: a Translational's or Cylindrical's travel of s_j
  ///        along the axis of i from s_i.
  /// \throws ModelError when constraint \p k has no slide
  void addJointSlide(const std::string& name, const RuntimeSystem& system, int k) {
    const auto [bi, bj] = system.bodiesOf(k);
    const std::string label = system.label(k);
    const shapes::AxisLine* a = system.shape<shapes::Translational>(k);
    if (!a) a = system.shape<shapes::Cylindrical>(k);
    if (!a)
      throw ModelError("mbkin::Outputs: " + label + " has no slide (a slide output takes a Translational or a "
                       "Cylindrical)");
    addSlide(name, bi, a->si, cross(a->fi, a->gi), bj, a->sj, label);
    list_.back().joint = system.name(k);
  }

  /// \brief The outputs, in the order added.
  const std::vector<OutputQuantity>& quantities() const { return list_; }
  bool empty() const { return list_.empty(); }
  int size() const { return static_cast<int>(list_.size()); }
  /// \brief How many numbers evaluate() writes: 9 per point, 3 per other quantity.
  int columns() const {
    int n = 0;
    for (const OutputQuantity& o : list_) n += columnsOf(o);
    return n;
  }
  static int columnsOf(const OutputQuantity& o) { return o.type == OutputQuantity::Type::Point ? 9 : 3; }

  /// \brief The column names: "tip.x", "tip.y", "tip.z", "tip.vx", ..., "tip.az" for a point (m,
  ///        m/s, m/s^2); "L", "L.rate", "L.acceleration" for a distance, slide (m, m/s, m/s^2) or
  ///        angle (rad, rad/s, rad/s^2).
  std::vector<std::string> columnNames() const {
    std::vector<std::string> c;
    for (const OutputQuantity& o : list_) {
      if (o.type == OutputQuantity::Type::Point) {
        for (const char* p : {"", "v", "a"})
          for (const char* x : {"x", "y", "z"}) c.push_back(o.name + "." + p + x);
      } else {
        c.push_back(o.name);
        c.push_back(o.name + ".rate");
        c.push_back(o.name + ".acceleration");
      }
    }
    return c;
  }
  /// \brief The unit of each column ("m", "m/s", "rad/s^2", ...), in the order of columnNames().
  std::vector<std::string> columnUnits() const {
    std::vector<std::string> u;
    for (const OutputQuantity& o : list_) {
      const bool angle = o.type == OutputQuantity::Type::Angle;
      const int n = o.type == OutputQuantity::Type::Point ? 3 : 1;
      for (const char* s : {"", "/s", "/s^2"})
        for (int k = 0; k < n; ++k) u.push_back(std::string(angle ? "rad" : "m") + s);
    }
    return u;
  }

  /// \brief Writes every output at the pose (\p q, \p qd, \p qdd of \p system; qd and qdd may be
  ///        empty, then the rates are 0) into \p out (columns() numbers).
  ///
  /// With \p previous (the row of an earlier, nearby pose), each angle is given the multiple of 2 pi
  /// that puts it nearest to its previous value, so that an angle that turns on past pi stays
  /// continuous; without, angles lie in (-pi, pi]. A distance of zero has no rate direction: its
  /// rate and acceleration are NaN.
  template <class Sys>
  void evaluate(const Sys& system, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& qdd,
                double* out, const double* previous = nullptr) const {
    const int nb = detail::SystemFacts<Sys>::bodies(system);
    if (q.size() != 6 * nb)
      throw ModelError("mbkin::Outputs::evaluate: q has " + std::to_string(q.size()) + " entries, the system " +
                       std::to_string(6 * nb) + " coordinates");
    for (const OutputQuantity& o : list_)
      if (o.bodyI >= nb || o.bodyJ >= nb)
        throw ModelError("mbkin::Outputs: output '" + o.name + "' names body " +
                         std::to_string(std::max(o.bodyI, o.bodyJ)) + ", and the system has " + std::to_string(nb));
    std::vector<BodyKinematics> k(static_cast<std::size_t>(nb));
    for (int b = 0; b < nb; ++b) k[static_cast<std::size_t>(b)] = kinematicsOf(system, b, q, qd, qdd);
    const BodyKinematics ground;
    const auto body = [&](int b) -> const BodyKinematics& { return b < 0 ? ground : k[static_cast<std::size_t>(b)]; };
    int c = 0;
    for (const OutputQuantity& o : list_) {
      const BodyKinematics& ki = body(o.bodyI);
      const BodyKinematics& kj = body(o.bodyJ);
      double* v = out + c;
      switch (o.type) {
        case OutputQuantity::Type::Point: {
          const Vec3 p = ki.point(o.si), pd = ki.pointVelocity(o.si), pdd = ki.pointAcceleration(o.si);
          for (int x = 0; x < 3; ++x) {
            v[x] = p[x];
            v[3 + x] = pd[x];
            v[6 + x] = pdd[x];
          }
          break;
        }
        case OutputQuantity::Type::Distance: {
          const Vec3 d = sub(kj.point(o.sj), ki.point(o.si));
          const Vec3 dd = sub(kj.pointVelocity(o.sj), ki.pointVelocity(o.si));
          const Vec3 ddd = sub(kj.pointAcceleration(o.sj), ki.pointAcceleration(o.si));
          const double l = norm(d);
          v[0] = l;
          if (l > 0.0) {
            v[1] = dot(d, dd) / l;  // d/dt sqrt(d.d)
            v[2] = (dot(dd, dd) + dot(d, ddd) - v[1] * v[1]) / l;
          } else {
            v[1] = v[2] = std::numeric_limits<double>::quiet_NaN();
          }
          break;
        }
        case OutputQuantity::Type::Angle: {
          // theta = atan2(s, c), s = g_i . f_j, c = f_i . f_j, every vector moving with its body
          Vec3 u[3], g[3], w[3];  // f_i, g_i, f_j and their first and second rates
          moving(ki, o.fi, u);
          moving(ki, o.gi, g);
          moving(kj, o.fj, w);
          const double s = dot(g[0], w[0]), cc = dot(u[0], w[0]);
          const double sd = dot(g[1], w[0]) + dot(g[0], w[1]), cd = dot(u[1], w[0]) + dot(u[0], w[1]);
          const double sdd = dot(g[2], w[0]) + 2.0 * dot(g[1], w[1]) + dot(g[0], w[2]);
          const double cdd = dot(u[2], w[0]) + 2.0 * dot(u[1], w[1]) + dot(u[0], w[2]);
          const double r2 = s * s + cc * cc;
          double theta = std::atan2(s, cc);
          if (previous) {
            constexpr double kTwoPi = 6.283185307179586476925286766559;
            theta += kTwoPi * std::round((previous[c] - theta) / kTwoPi);
          }
          v[0] = theta;
          if (r2 > 0.0) {
            const double n = cc * sd - s * cd;  // theta' = n / r2
            v[1] = n / r2;
            v[2] = ((cc * sdd - s * cdd) * r2 - n * 2.0 * (s * sd + cc * cd)) / (r2 * r2);
          } else {
            v[1] = v[2] = std::numeric_limits<double>::quiet_NaN();
          }
          break;
        }
        case OutputQuantity::Type::Slide: {
          Vec3 h[3];
          moving(ki, o.hi, h);
          const Vec3 d = sub(kj.point(o.sj), ki.point(o.si));
          const Vec3 dd = sub(kj.pointVelocity(o.sj), ki.pointVelocity(o.si));
          const Vec3 ddd = sub(kj.pointAcceleration(o.sj), ki.pointAcceleration(o.si));
          v[0] = dot(h[0], d);
          v[1] = dot(h[1], d) + dot(h[0], dd);
          v[2] = dot(h[2], d) + 2.0 * dot(h[1], dd) + dot(h[0], ddd);
          break;
        }
      }
      c += columnsOf(o);
    }
  }

  /// \brief The kinematics of body \p b of \p system (its sequence's A, omega and alpha); qd and qdd
  ///        may be empty (then zero).
  template <class Sys>
  static BodyKinematics kinematicsOf(const Sys& system, int b, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                     const Eigen::VectorXd& qdd) {
    const detail::SequenceOps* ops = detail::sequenceOps(detail::SystemFacts<Sys>::sequence(system, b));
    const Eigen::Index at = 6 * static_cast<Eigen::Index>(b);
    BodyState s;
    ops->position(s, q.data() + at);
    BodyKinematics k;
    k.r = s.r;
    k.angles = s.phi;
    k.A = s.A;
    if (qd.size() >= at + 6) {
      ops->velocity(s, qd.data() + at);
      k.rd = s.rd;
      k.omega = s.omega;
      if (qdd.size() >= at + 6) {
        k.rdd = Vec3(qdd[at], qdd[at + 1], qdd[at + 2]);
        k.alpha = add(mul(s.G, Vec3(qdd[at + 3], qdd[at + 4], qdd[at + 5])), s.bias);
      }
    }
    return k;
  }

 private:
  // a body-fixed vector a' of a body: a = A a', its rate and its second rate
  static void moving(const BodyKinematics& k, const Vec3& local, Vec3 (&a)[3]) {
    a[0] = mul(k.A, local);
    a[1] = cross(k.omega, a[0]);
    a[2] = add(cross(k.alpha, a[0]), cross(k.omega, a[1]));
  }
  static Vec3 finite(const Vec3& v, const std::string& name, const char* what) {
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(v[k])) throw ModelError("mbkin::Outputs: output '" + name + "': " + what + " is not finite");
    return v;
  }
  void push(OutputQuantity o) {
    if (o.name.empty()) throw ModelError("mbkin::Outputs: an output needs a name");
    for (const OutputQuantity& x : list_)
      if (x.name == o.name) throw ModelError("mbkin::Outputs: there is already an output named '" + o.name + "'");
    list_.push_back(std::move(o));
  }
  std::vector<OutputQuantity> list_;
};

}  // namespace mbkin
