#pragma once
/// \file
/// \brief The backhoe excavator of the mbkin example: geometry, body handles, the joint set, the
///        digging cycle, a consistent initial guess, and the quantities the example reports.
///
/// The example program (main.cpp), its tests (tests/backhoe/) and the benchmarks all include this one
/// header, so they analyse the same model. Geometry and joint set: docs/backhoe.md and
/// shared/reference/excavator.md (after the open-source model KennyVilella/excavator_simulator_mujoco).
///
/// Frames. Global (= chassis, the ground): x forward, y to the left, z up; every pin is parallel to y.
/// Each moving body is a 3-1-3 (Euler313) body whose local z is its pin axis, i.e. global -y: its
/// angles are (0, 90 deg, theta), where theta is the body's angle in the x-z plane measured from
/// global x towards global z. That keeps the middle angle at 90 deg, as far from the 3-1-3
/// singularity (body z parallel to global z) as it gets, whatever the links do. A body point whose
/// planar coordinates in the body (along the body, and across it "up") are (x, z) has body
/// coordinates (x, z, 0): body x along the body, body y across it in the plane, body z along the pin.

#include <mbkin/mbkin.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace mbkin::backhoe {

/// \brief A point or vector in the excavator's plane of motion: x forward, z up, in metres.
struct PlanePoint {
  double x = 0.0;  ///< along the body (or global x)
  double z = 0.0;  ///< across the body in the plane (or global z)
};

/// \brief The admissible pin-to-pin lengths of a hydraulic cylinder, in metres.
struct Stroke {
  double min = 0.0;  ///< fully retracted
  double max = 0.0;  ///< fully extended
};

/// \brief The geometry of the source model, in metres. Points of a body are given in that body's
///        planar frame, whose origin is the body's first pin and whose x axis points to the second.
namespace geometry {

// chassis (ground), global x-z
inline constexpr PlanePoint kC{0.326, 0.389};  ///< boom foot pin (chassis)
inline constexpr PlanePoint kD{0.800, 0.152};  ///< boom-cylinder barrel pin (chassis)
// boom: origin C, x towards H
inline constexpr PlanePoint kE{1.532, 0.686};  ///< boom-cylinder rod eye (boom)
inline constexpr PlanePoint kF{2.165, 0.944};  ///< arm-cylinder barrel pin (boom)
inline constexpr PlanePoint kH{3.845, 0.000};  ///< arm pin (boom)
// arm: origin H, x towards M
inline constexpr PlanePoint kG{-0.551, 0.147};  ///< arm-cylinder rod eye (arm)
inline constexpr PlanePoint kI{0.240, 0.378};   ///< bucket-cylinder barrel pin (arm)
inline constexpr PlanePoint kK{1.522, 0.065};   ///< H-link pin (arm)
inline constexpr PlanePoint kM{1.996, 0.000};   ///< bucket pin (arm)
// bucket: origin M, x towards L
inline constexpr PlanePoint kL{0.379, 0.000};  ///< side-link pin (bucket)
/// \brief The bucket tip (cutting edge) in the bucket frame: the point of the source model's bucket
///        side-plate outline (mesh/bucket.obj) farthest from the bucket pin M, 0.982 m from it.
inline constexpr PlanePoint kTip{-0.110, -0.976};
inline constexpr double kHLinkLength = 0.454;     ///< H-link, K to J (J is the common pin)
inline constexpr double kSideLinkLength = 0.449;  ///< side link, L to J

inline constexpr Stroke kBoomStroke{1.396, 1.896};    ///< boom cylinder D-E
inline constexpr Stroke kArmStroke{1.427, 2.077};     ///< arm cylinder F-G
inline constexpr Stroke kBucketStroke{1.016, 1.516};  ///< bucket cylinder I-J, as listed by the source
/// \brief The bucket linkage toggles (the side link and the line M-J fall in line) at a bucket-cylinder
///        length of about this: shorter lengths have no assembly at all, so the lowest ~6 cm of the
///        listed bucket stroke cannot be reached. The exact value is computed by bucketToggleLength().
inline constexpr double kBucketToggleApprox = 1.0767;
/// \brief The shortest bucket-cylinder length the digging cycle and the envelope use (clear of the toggle).
inline constexpr double kBucketWorkingMin = 1.10;
/// \brief Height of the track base (the ground the machine stands on) in the chassis frame: the
///        chassis pin frame B sits 0.767 m above the track frame, which stands 0.04 m above the floor.
inline constexpr double kGroundLevel = -0.807;

}  // namespace geometry

// ------------------------------------------------------------------------------------------------
// Bodies. The chassis is the ground.
// ------------------------------------------------------------------------------------------------

inline constexpr Ground chassis{};                  ///< the chassis (fixed)
inline constexpr Body<0, Euler313> boom{};          ///< boom, origin C
inline constexpr Body<1, Euler313> arm{};           ///< arm (dipper stick), origin H
inline constexpr Body<2, Euler313> bucket{};        ///< bucket, origin M
inline constexpr Body<3, Euler313> boomBarrel{};    ///< boom-cylinder barrel, origin D
inline constexpr Body<4, Euler313> boomRod{};       ///< boom-cylinder rod, origin at its eye E
inline constexpr Body<5, Euler313> armBarrel{};     ///< arm-cylinder barrel, origin F
inline constexpr Body<6, Euler313> armRod{};        ///< arm-cylinder rod, origin at its eye G
inline constexpr Body<7, Euler313> bucketBarrel{};  ///< bucket-cylinder barrel, origin I
inline constexpr Body<8, Euler313> bucketRod{};     ///< bucket-cylinder rod, origin at its eye J
inline constexpr Body<9, Euler313> hLink{};         ///< H-link, origin K (on the arm), x towards J
inline constexpr Body<10, Euler313> sideLink{};     ///< side link, origin L (on the bucket), x towards J

/// \brief Number of moving bodies.
inline constexpr int kBodies = 11;
/// \brief Number of coordinates, 6 per body.
inline constexpr int kCoordinates = 6 * kBodies;
/// \brief The bodies' names in body-number order, as used in column names ("boom_x", "hlink_phi3").
inline const std::array<const char*, kBodies> kBodyNames = {
    "boom", "arm", "bucket", "boom_barrel", "boom_rod", "arm_barrel",
    "arm_rod", "bucket_barrel", "bucket_rod", "hlink", "sidelink"};

/// \brief The body coordinates of a point or vector with planar body coordinates \p p (see the file comment).
inline Vec3 inBody(const PlanePoint& p) { return Vec3(p.x, p.z, 0.0); }
/// \brief The global (chassis) coordinates of the planar global point \p p.
inline Vec3 inChassis(const PlanePoint& p) { return Vec3(p.x, 0.0, p.z); }
/// \brief The pin axis in chassis coordinates: global -y, the direction of every body's local z.
inline Vec3 pinAxis() { return Vec3(0.0, -1.0, 0.0); }
/// \brief The Euler313 angles of a body whose x axis makes the planar angle \p theta with global x.
inline Vec3 planarAngles(double theta) { return Vec3(0.0, 0.5 * std::acos(-1.0), theta); }

// ------------------------------------------------------------------------------------------------
// The model.
// ------------------------------------------------------------------------------------------------

/// \brief The pin positions of the model, each in its body's planar frame (C and D in the chassis'),
///        and the two link lengths: the nominal geometry by default. A tolerance study perturbs them.
struct PinLayout {
  PlanePoint C = geometry::kC, D = geometry::kD;                  ///< chassis: boom foot, boom-cylinder barrel
  PlanePoint E = geometry::kE, F = geometry::kF, H = geometry::kH;  ///< boom: rod eye, arm-cylinder barrel, arm pin
  PlanePoint G = geometry::kG, I = geometry::kI, K = geometry::kK, M = geometry::kM;  ///< arm
  PlanePoint L = geometry::kL;                                    ///< bucket: side-link pin
  double hLink = geometry::kHLinkLength;                      ///< H-link, K to J
  double sideLink = geometry::kSideLinkLength;                ///< side link, L to J
};

/// \brief Builds the excavator with cylinder lengths l(t) given by three time functions (constant,
///        cubicSpline, timeFunction(...) ...), one for each cylinder's pin-to-pin length.
///
/// The joint set has no redundant equation (shared/reference/excavator.md): the main pins are
/// revolute joints; each cylinder is a universal joint at the barrel pin (cross axes: the pin, and
/// the barrel's in-plane normal, so the barrel cannot spin about its own axis), a translational
/// joint barrel-rod, a spherical joint at the rod eye and its length driver between the barrel-pin
/// point and the rod-eye point; the H-link is pinned to the arm by a revolute joint, the side link to
/// the H-link by a spherical joint and to the bucket by a universal joint. Equations:
/// 3 x 5 (main pins) + 3 x (4 + 5 + 3) (cylinders) + 5 + 3 + 4 (bucket linkage) = 63 joint equations,
/// + 3 drivers = 66 = 11 bodies x 6. makeSystem() checks that balance at compile time.
///
/// Each driver accepts only lengths inside its cylinder's stroke (Distance::withRange): a cycle that
/// asks for more fails with Status::InvalidInput naming the cylinder, the length and the time.
template <class BoomLength, class ArmLength, class BucketLength>
auto makeBackhoe(const PinLayout& p, BoomLength boomLength, ArmLength armLength, BucketLength bucketLength) {
  using namespace geometry;
  const Vec3 o = Vec3::Zero();
  const Vec3 pin = pinAxis();
  const Vec3 jInHLink = inBody({p.hLink, 0.0});
  const Vec3 jInSideLink = inBody({p.sideLink, 0.0});
  return makeSystem(
      // main pins
      Revolute(chassis, boom, inChassis(p.C), o, pin, axisZ).named("boom foot pin"),
      Revolute(boom, arm, inBody(p.H), o, axisZ, axisZ).named("arm pin"),
      Revolute(arm, bucket, inBody(p.M), o, axisZ, axisZ).named("bucket pin"),
      // boom cylinder D-E
      Universal(chassis, boomBarrel, inChassis(p.D), o, pin, axisY).named("boom cylinder barrel pin"),
      Translational(boomBarrel, boomRod, o, o, axisX, axisX).named("boom cylinder slide"),
      Spherical(boomRod, boom, o, inBody(p.E)).named("boom cylinder rod eye"),
      DistanceDriver(boomBarrel, boomRod, o, o, std::move(boomLength))
          .withRange(kBoomStroke.min, kBoomStroke.max)
          .named("boom cylinder"),
      // arm cylinder F-G
      Universal(boom, armBarrel, inBody(p.F), o, axisZ, axisY).named("arm cylinder barrel pin"),
      Translational(armBarrel, armRod, o, o, axisX, axisX).named("arm cylinder slide"),
      Spherical(armRod, arm, o, inBody(p.G)).named("arm cylinder rod eye"),
      DistanceDriver(armBarrel, armRod, o, o, std::move(armLength))
          .withRange(kArmStroke.min, kArmStroke.max)
          .named("arm cylinder"),
      // bucket cylinder I-J, its rod eye on the common pin J of H-link and side link
      Universal(arm, bucketBarrel, inBody(p.I), o, axisZ, axisY).named("bucket cylinder barrel pin"),
      Translational(bucketBarrel, bucketRod, o, o, axisX, axisX).named("bucket cylinder slide"),
      Spherical(bucketRod, hLink, o, jInHLink).named("bucket cylinder rod eye"),
      DistanceDriver(bucketBarrel, bucketRod, o, o, std::move(bucketLength))
          .withRange(kBucketStroke.min, kBucketStroke.max)
          .named("bucket cylinder"),
      // bucket linkage: the four-bar arm K-J-L-M with H-link and side link
      Revolute(arm, hLink, inBody(p.K), o, axisZ, axisZ).named("H-link pin"),
      Spherical(hLink, sideLink, jInHLink, jInSideLink).named("side link - H-link pin"),
      Universal(sideLink, bucket, o, inBody(p.L), axisY, axisZ).named("side link - bucket pin"));
}

/// \brief The excavator with the nominal pins (PinLayout{}); see the overload above.
template <class BoomLength, class ArmLength, class BucketLength>
auto makeBackhoe(BoomLength boomLength, ArmLength armLength, BucketLength bucketLength) {
  return makeBackhoe(PinLayout{}, std::move(boomLength), std::move(armLength), std::move(bucketLength));
}

/// \brief The type of makeBackhoe() for the given time-function types.
template <class BoomLength, class ArmLength, class BucketLength>
using BackhoeSystem =
    decltype(makeBackhoe(std::declval<BoomLength>(), std::declval<ArmLength>(), std::declval<BucketLength>()));

// ------------------------------------------------------------------------------------------------
// The digging cycle.
// ------------------------------------------------------------------------------------------------

/// \brief One waypoint of a cylinder-length cycle: a time and the three cylinder lengths.
struct Waypoint {
  double t = 0.0;       ///< time, s
  double boom = 0.0;    ///< boom-cylinder length, m
  double arm = 0.0;     ///< arm-cylinder length, m
  double bucket = 0.0;  ///< bucket-cylinder length, m
  std::string phase;    ///< what the machine has just done on arriving here
};

/// \brief The waypoints of the 10 s digging cycle: start (the source's reference pose: boom 30 deg,
///        arm -60 deg relative, bucket +70 deg relative), reach out, penetrate, curl (drag the bucket
///        through the soil towards the machine while curling it), lift, dump, and return to the start.
///
/// Longer boom cylinder: boom up. Longer arm cylinder: arm pulled in. Longer bucket cylinder:
/// bucket curled (mouth up); shorter: bucket opened (dumping). The splines through these points stay
/// inside the strokes, and the bucket cylinder above kBucketWorkingMin, clear of the linkage toggle
/// (tests/backhoe checks it at every step).
inline const std::vector<Waypoint>& diggingWaypoints() {
  static const std::vector<Waypoint> w = {
      {0.0, 1.676, 1.581, 1.459, "start"},
      {1.8, 1.620, 1.460, 1.220, "reach out"},
      {3.2, 1.530, 1.560, 1.280, "penetrate"},
      {5.0, 1.580, 1.920, 1.440, "curl"},
      {6.5, 1.820, 1.880, 1.440, "lift"},
      {8.2, 1.810, 1.600, 1.130, "dump"},
      {10.0, 1.676, 1.581, 1.459, "return"},
  };
  return w;
}

/// \brief Duration of the digging cycle, s.
inline constexpr double kCycleDuration = 10.0;

/// \brief Three cylinder-length functions: C2 cubic splines through waypoints, clamped with zero end
///        slopes so that the motion starts and ends at rest.
struct DiggingCycle {
  CubicSpline boom;    ///< boom-cylinder length l1(t)
  CubicSpline arm;     ///< arm-cylinder length l2(t)
  CubicSpline bucket;  ///< bucket-cylinder length l3(t)
};

/// \brief The cylinder-length splines through \p waypoints (times strictly increasing, at least two).
/// \throws ModelError for unusable waypoints (see cubicSpline)
inline DiggingCycle cycleThrough(const std::vector<Waypoint>& waypoints) {
  std::vector<double> t, l1, l2, l3;
  for (const Waypoint& w : waypoints) {
    t.push_back(w.t);
    l1.push_back(w.boom);
    l2.push_back(w.arm);
    l3.push_back(w.bucket);
  }
  const SplineEnd rest = SplineEnd::clamped(0.0, 0.0);
  return DiggingCycle{cubicSpline(t, l1, rest), cubicSpline(t, l2, rest), cubicSpline(t, l3, rest)};
}

/// \brief The digging cycle's length functions.
inline DiggingCycle diggingCycle() { return cycleThrough(diggingWaypoints()); }

/// \brief The excavator driven by the cylinder-length splines \p cycle.
inline auto makeBackhoe(DiggingCycle cycle) {
  return makeBackhoe(std::move(cycle.boom), std::move(cycle.arm), std::move(cycle.bucket));
}

/// \brief The excavator driven through the digging cycle.
inline auto makeDiggingBackhoe() { return makeBackhoe(diggingCycle()); }

/// \brief The type of makeDiggingBackhoe() (and of makeBackhoe(cycleThrough(...))).
using DiggingBackhoe = BackhoeSystem<CubicSpline, CubicSpline, CubicSpline>;

// ------------------------------------------------------------------------------------------------
// A consistent initial guess from the planar geometry.
// ------------------------------------------------------------------------------------------------

/// \brief Thrown when cylinder lengths admit no assembly (a circle intersection is empty).
class UnreachableError : public std::domain_error {
 public:
  using std::domain_error::domain_error;
};

/// \brief The planar pose of every body: global position of its origin and its planar angle (rad).
struct PlanarPose {
  std::array<PlanePoint, kBodies> origin{};  ///< body origins in the x-z plane, by body number
  std::array<double, kBodies> angle{};   ///< body x axis angle from global x towards global z
};

namespace detail {

inline PlanePoint plus(PlanePoint a, PlanePoint b) { return {a.x + b.x, a.z + b.z}; }
inline PlanePoint minus(PlanePoint a, PlanePoint b) { return {a.x - b.x, a.z - b.z}; }
inline double length(PlanePoint a) { return std::hypot(a.x, a.z); }
inline double direction(PlanePoint a) { return std::atan2(a.z, a.x); }
inline PlanePoint rotated(double theta, PlanePoint p) {
  const double c = std::cos(theta), s = std::sin(theta);
  return {c * p.x - s * p.z, s * p.x + c * p.z};
}

// The intersection of the circle about p of radius rp with the circle about q of radius rq that lies
// on the left of the direction p -> q (left = true) or on its right.
inline PlanePoint circleIntersection(PlanePoint p, double rp, PlanePoint q, double rq, bool left, const char* what) {
  const PlanePoint pq = minus(q, p);
  const double d = length(pq);
  const double a = (rp * rp - rq * rq + d * d) / (2.0 * d);
  const double h2 = rp * rp - a * a;
  if (!(h2 >= 0.0) || !(d > 0.0)) throw UnreachableError(what);
  const double h = std::sqrt(h2);
  const PlanePoint e{pq.x / d, pq.z / d};
  const double side = left ? 1.0 : -1.0;
  return {p.x + a * e.x - side * h * e.z, p.z + a * e.z + side * h * e.x};
}

// The planar pose by circle intersections; throws UnreachableError naming the loop that fails.
inline PlanarPose planarPoseUnchecked(double l1, double l2, double l3) {
  using namespace geometry;
  PlanarPose p;
  // boom: E on the circle about C (fixed in the boom) and about D (the cylinder)
  const PlanePoint E = circleIntersection(kC, length(kE), kD, l1, true, "boom-cylinder triangle C-D-E");
  const double thBoom = direction(minus(E, kC)) - direction(kE);
  const PlanePoint H = plus(kC, rotated(thBoom, kH));
  const PlanePoint F = plus(kC, rotated(thBoom, kF));
  // arm: G on the circle about H (fixed in the arm) and about F (the cylinder)
  const PlanePoint G = circleIntersection(H, length(kG), F, l2, false, "arm-cylinder triangle F-H-G");
  const double thArm = direction(minus(G, H)) - direction(kG);
  const PlanePoint I = plus(H, rotated(thArm, kI));
  const PlanePoint K = plus(H, rotated(thArm, kK));
  const PlanePoint M = plus(H, rotated(thArm, kM));
  // bucket linkage: J from the cylinder and the H-link, then L from the side link and the bucket
  const PlanePoint J = circleIntersection(I, l3, K, kHLinkLength, true, "bucket-cylinder triangle I-J-K");
  const PlanePoint L = circleIntersection(M, length(kL), J, kSideLinkLength, false,
                                      "bucket four-bar J-L-M");
  const double thBucket = direction(minus(L, M)) - direction(kL);

  auto set = [&p](auto body, PlanePoint origin, double angle) {
    p.origin[static_cast<std::size_t>(decltype(body)::kId)] = origin;
    p.angle[static_cast<std::size_t>(decltype(body)::kId)] = angle;
  };
  set(boom, kC, thBoom);
  set(arm, H, thArm);
  set(bucket, M, thBucket);
  set(boomBarrel, kD, direction(minus(E, kD)));
  set(boomRod, E, direction(minus(E, kD)));
  set(armBarrel, F, direction(minus(G, F)));
  set(armRod, G, direction(minus(G, F)));
  set(bucketBarrel, I, direction(minus(J, I)));
  set(bucketRod, J, direction(minus(J, I)));
  set(hLink, K, direction(minus(J, K)));
  set(sideLink, L, direction(minus(J, L)));
  return p;
}

}  // namespace detail

/// \brief The bucket-cylinder length at the linkage toggle: the minimum of the length over the bucket
///        angle (golden-section search on the closed-form length; about 1.0767 m).
inline double bucketToggleLength() {
  using namespace geometry;
  using detail::circleIntersection;
  using detail::length;
  using detail::minus;
  using detail::plus;
  using detail::rotated;
  // In the arm frame: L at bucket angle b, J from the side link and the H-link, length |IJ|.
  auto lengthAt = [](double b) {
    const PlanePoint L = plus(kM, rotated(b, kL));
    const PlanePoint J = circleIntersection(kK, kHLinkLength, L, kSideLinkLength, true, "bucket four-bar");
    return length(minus(J, kI));
  };
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = 2.0, b = 3.0;  // rad: brackets the minimum near 145 deg relative to the arm
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = lengthAt(x1), f2 = lengthAt(x2);
  for (int k = 0; k < 200 && b - a > 1e-12; ++k) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = lengthAt(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = lengthAt(x2);
    }
  }
  return std::min(f1, f2);
}

/// \brief The planar pose for cylinder lengths \p l1 (boom), \p l2 (arm), \p l3 (bucket), by circle
///        intersections, on the assembly branch of the source's reference pose.
///
/// \throws UnreachableError when the lengths admit no assembly (for example the bucket cylinder
///         shorter than the linkage toggle); the message names the lengths and the loop that fails
inline PlanarPose planarPose(double l1, double l2, double l3) {
  try {
    return detail::planarPoseUnchecked(l1, l2, l3);
  } catch (const UnreachableError& e) {
    std::ostringstream s;
    s.precision(6);
    s << "cylinder lengths boom " << l1 << " m, arm " << l2 << " m, bucket " << l3 << " m admit no assembly: the "
      << e.what() << " cannot be closed";
    if (l3 < bucketToggleLength())
      s << " (the bucket cylinder is shorter than the linkage toggle at " << bucketToggleLength() << " m)";
    throw UnreachableError(s.str());
  }
}
/// \brief The system coordinates q of a planar pose.
inline Eigen::VectorXd coordinates(const PlanarPose& p) {
  Eigen::VectorXd q(kCoordinates);
  for (int b = 0; b < kBodies; ++b) {
    q.segment<3>(6 * b) = inChassis(p.origin[static_cast<std::size_t>(b)]);
    q.segment<3>(6 * b + 3) = planarAngles(p.angle[static_cast<std::size_t>(b)]);
  }
  return q;
}

/// \brief A consistent initial guess (it satisfies every constraint to round-off) for cylinder
///        lengths \p l1, \p l2, \p l3.
/// \throws UnreachableError when the lengths admit no assembly
inline Eigen::VectorXd initialGuess(double l1, double l2, double l3) { return coordinates(planarPose(l1, l2, l3)); }

// ------------------------------------------------------------------------------------------------
// Outputs.
// ------------------------------------------------------------------------------------------------

/// \brief Position, velocity and acceleration of the bucket tip.
struct TipMotion {
  Vec3 position = Vec3::Zero();      ///< m
  Vec3 velocity = Vec3::Zero();      ///< m/s
  Vec3 acceleration = Vec3::Zero();  ///< m/s^2
};

/// \brief The bucket tip's motion in a solved state.
inline TipMotion tipMotion(const State& s) {
  const BodyKinematics k = s.body(bucket);
  const Vec3 tip = inBody(geometry::kTip);
  return TipMotion{k.point(tip), k.pointVelocity(tip), k.pointAcceleration(tip)};
}

/// \brief The bucket tip's position for coordinates \p q.
inline Vec3 tipPosition(const Eigen::VectorXd& q) {
  return bodyKinematics(bucket, q, Eigen::VectorXd(), Eigen::VectorXd()).point(inBody(geometry::kTip));
}

/// \brief Length and extension rate of one cylinder.
struct CylinderMotion {
  double length = 0.0;  ///< pin-to-pin length, m
  double rate = 0.0;    ///< its time derivative, m/s
};

/// \brief The length of a cylinder measured from the solved bodies (barrel origin to rod origin).
inline CylinderMotion cylinderMotion(const BodyKinematics& barrel, const BodyKinematics& rod) {
  const Vec3 d = rod.r - barrel.r;
  const double l = d.norm();
  return CylinderMotion{l, d.dot(rod.rd - barrel.rd) / l};
}

/// \brief Boom, arm and bucket cylinders, in that order.
inline std::array<CylinderMotion, 3> cylinderMotions(const State& s) {
  return {cylinderMotion(s.body(boomBarrel), s.body(boomRod)), cylinderMotion(s.body(armBarrel), s.body(armRod)),
          cylinderMotion(s.body(bucketBarrel), s.body(bucketRod))};
}

/// \brief Joint angles in radians: boom absolute (from global x), arm relative to the boom, bucket
///        relative to the arm; positive from x towards z (anticlockwise in a side view with x to the right).
struct JointAngles {
  double boom = 0.0;    ///< angle of C-H from global x
  double arm = 0.0;     ///< angle of H-M from C-H
  double bucket = 0.0;  ///< angle of M-L from H-M
};

/// \brief The angle from the x axis of body a to the x axis of body b, about a's pin axis (body z).
inline double relativeAngle(const Mat3& Aa, const Mat3& Ab) {
  const Vec3 xa = Aa.col(0), xb = Ab.col(0), n = Aa.col(2);
  return std::atan2(n.dot(xa.cross(xb)), xa.dot(xb));
}

/// \brief The joint angles for coordinates \p q.
inline JointAngles jointAngles(const Eigen::VectorXd& q) {
  const Eigen::VectorXd none;
  const Mat3 Ab = bodyKinematics(boom, q, none, none).A;
  const Mat3 Aa = bodyKinematics(arm, q, none, none).A;
  const Mat3 Ak = bodyKinematics(bucket, q, none, none).A;
  return JointAngles{std::atan2(Ab(2, 0), Ab(0, 0)), relativeAngle(Ab, Aa), relativeAngle(Aa, Ak)};
}

}  // namespace mbkin::backhoe
