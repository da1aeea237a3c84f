#pragma once
/// \file
/// \brief Compile-time composition of bodies, joints and drivers into one system \f$\Phi(q, t) = 0\f$.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <exception>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "../constraints/constraint_base.hpp"
#include "../constraints/description.hpp"

#include "../core/error.hpp"
#include "../time/input.hpp"

namespace mbkin {

/// \brief Thrown while evaluating a system when a constraint cannot be evaluated (for example a
///        spline driver asked for a time outside its knots). The message names the constraint and time.
class EvaluationError : public Error {
 public:
  /// \param constraint index of the constraint in the system, \param message what went wrong
  EvaluationError(int constraint, const std::string& message) : Error(message), constraint_(constraint) {}
  /// \brief The index of the failing constraint within the system.
  int constraint() const { return constraint_; }

 private:
  int constraint_;
};

namespace detail {
/// \brief What a system's evaluation reports, with the constraint's label, when a user's time
///        function or constraint throws something that is not a std::exception (an int, a string):
///        a failed solve with Status::InvalidInput, never an exception out of the solver.
struct NonStandardException : std::exception {
  const char* what() const noexcept override {
    return "a non-standard exception (an object not derived from std::exception), thrown by a user's time "
           "function or constraint";
  }
};
}  // namespace detail

/// \brief Number of coordinates of a system, as a type so that compiler messages show it by name.
template <int N>
struct Coordinates {};
/// \brief Number of joint equations of a system, as a type for compiler messages.
template <int N>
struct JointEquations {};
/// \brief Number of driver equations of a system, as a type for compiler messages.
template <int N>
struct DriverEquations {};

namespace detail {

/// \brief Fails to compile, in words, unless joints and drivers give as many equations as there
///        are coordinates. The numbers appear in the compiler's "required from" line.
template <class C, class J, class D>
struct KinematicallyDetermined;
template <int C, int J, int D>
struct KinematicallyDetermined<Coordinates<C>, JointEquations<J>, DriverEquations<D>> {
  static_assert(J + D == C,
                "mbkin: the system is not kinematically determined: the number of equations (joints + drivers) "
                "must equal the number of coordinates (6 per moving body). The counts are the template "
                "arguments of mbkin::detail::KinematicallyDetermined<Coordinates<...>, JointEquations<...>, "
                "DriverEquations<...>> in the compiler's \"In instantiation of\" line: the joints leave Coordinates - JointEquations "
                "degrees of freedom, and the drivers must fix exactly that many. More equations than coordinates "
                "can still be a consistent set with redundant joints (four revolutes closing a loop in space): "
                "build it with mbkin::makeRedundantSystem(mbkin::AllowRedundant{}, ...) and solve it with "
                "mbkin::solvePositionLeastSquares (mbkin/analysis/redundancy.hpp), or use joints with fewer "
                "equations (docs/user-guide.md, \"Redundant joints\").");
  static constexpr bool value = true;
};

template <class B>
struct SequenceOfBody {
  using type = typename B::Sequence;
};

/// \brief The Euler sequence of body \p Id among \p Bs (the first occurrence), void if absent.
template <int Id, class... Bs>
struct FindSequence {
  using type = void;
};
template <int Id, class B, class... Bs>
struct FindSequence<Id, B, Bs...> {
  using type = typename std::conditional_t<(B::kId == Id), SequenceOfBody<B>, FindSequence<Id, Bs...>>::type;
};

}  // namespace detail

/// \brief One structural block of \f$\Phi_q\f$: rows [row, row + rows) times the six columns of \p body.
struct JacobianBlock {
  int row;   ///< first row
  int rows;  ///< number of rows (the constraint's equation count)
  int body;  ///< body number; its columns are 6 body ... 6 body + 5
};

/// \brief One structurally non-zero entry of \f$\Phi_q\f$.
struct JacobianEntry {
  int row;  ///< row (equation)
  int col;  ///< column (coordinate)
};

/// \brief Where an evaluation with kEvalJacobianTargets writes \f$\Phi_q\f$: entry n of
///        System::kJacobianEntries goes to values[index[n]].
struct JacobianTargets {
  double* values = nullptr;    ///< the storage written into
  const int* index = nullptr;  ///< the position of each pattern entry in \p values
};

template <class Sys>
struct SystemData;

struct SystemBuffers;

namespace detail {
/// \brief The structural pattern of \f$\Phi_q\f$ as the solver core hands it to a policy: a range of
///        JacobianEntry (System::kJacobianEntries).
struct PatternSpan {
  const JacobianEntry* first = nullptr;  ///< the first entry
  std::size_t count = 0;                 ///< how many
  const JacobianEntry* begin() const { return first; }
  const JacobianEntry* end() const { return first + count; }
  std::size_t size() const { return count; }
};
/// \brief A system as the solver core sees it: its size, its pattern, and its evaluations and names
///        through plain function pointers. One table per system type (SystemTableOf); a system
///        built at run time can fill one of its own.
struct SystemTable {
  int size = 0;         ///< coordinates (= equations)
  PatternSpan pattern;  ///< the structural pattern of Phi_q
  /// evaluate(system, q, qd or null, t, flags, near, data): System::evaluate (with qd), or
  /// System::evaluateNear when \p near
  void (*evaluate)(const void*, const Eigen::VectorXd&, const Eigen::VectorXd*, double, unsigned, bool,
                   SystemBuffers&) = nullptr;
  void (*evaluateAt)(const void*, double, unsigned, SystemBuffers&) = nullptr;  ///< System::evaluateAt
  void (*setVelocities)(const void*, const Eigen::VectorXd&, SystemBuffers&) = nullptr;  ///< System::setVelocities
  std::string (*describeEquation)(const void*, int) = nullptr;                  ///< System::describeEquation
  std::string (*describeCoordinate)(const void*, int) = nullptr;               ///< System::describeCoordinate
  /// wrongRoot(system, data, t): why the converged pose in \p data is not the one asked for (a
  /// rotation driver on its equation's other root), or ""; null for a system without such drivers
  std::string (*wrongRoot)(const void*, const SystemBuffers&, double) = nullptr;
  /// drivenValue(system, row, t, inputs): the value that the one-equation driver owning \p row asks
  /// for at t (its time function's, an Input's slot in \p inputs); NaN for a joint's row. It may throw
  /// a DomainError for a value outside the driver's range.
  double (*drivenValue)(const void*, int, double, const InputFrame*) = nullptr;
};

/// \brief The value a one-equation driver \p c asks for at \p t (NaN for a constraint that is not one).
template <class C>
double drivenValueOf(const C& c, double t, const InputFrame* inputs) {
  if constexpr (!C::kIsDriver || C::kEquations != 1) {
    (void)c, (void)t, (void)inputs;
    return std::numeric_limits<double>::quiet_NaN();
  } else {
    return driveAt(c, t, inputs).f;
  }
}

/// \brief True for a constraint whose equation has a second root where the pose is not the one
///        asked for: a rotation driver (its shape has rootCosine()).
template <class C, class = void>
struct HasRootCosine : std::false_type {};
template <class C>
struct HasRootCosine<C, std::void_t<decltype(std::declval<const C&>().rootCosine(
                            std::declval<const BodyState&>(), std::declval<const BodyState&>(), 0.0, nullptr))>>
    : std::true_type {};
/// \brief The words for a rotation driver \p label on its other root (cosine \p c of angle - theta).
inline std::string wrongRootMessage(const std::string& label, double theta, double c) {
  std::ostringstream m;
  m.precision(6);
  m << "converged to the other root of " << label << ": the angle is the driven " << theta
    << " rad + pi (cos(angle - theta) = " << c << "; the row sin(angle - theta) = 0 holds there too), not the "
    << "pose asked for: start within 90 degrees of the driven angle (the pose before, a simulation's step)";
  return m.str();
}

/// \brief The counts and row layout of a system that the analysis tools read: the compile-time
///        constants of a System here; runtime_system.hpp specializes it for RuntimeSystem.
template <class Sys>
struct SystemFacts {
  static int bodies(const Sys&) { return Sys::kBodies; }
  static int coordinates(const Sys&) { return Sys::kCoordinates; }
  static int equations(const Sys&) { return Sys::kEquations; }
  static int driverEquations(const Sys&) { return Sys::kDriverEquations; }
  static int constraintCount(const Sys&) { return Sys::kConstraintCount; }
  /// the first row of constraint \p k (the equation count for k = constraintCount)
  static int rowOffset(const Sys&, int k) { return Sys::kRowOffsets[static_cast<std::size_t>(k)]; }
  static int constraintOfRow(const Sys&, int row) { return Sys::constraintOfRow(row); }
  static bool isDriver(const Sys& s, int k) {
    bool driver = false;
    s.visit(k, [&](const auto& c, int) { driver = std::decay_t<decltype(c)>::kIsDriver; });
    return driver;
  }
  /// an evaluation workspace for \p s
  static typename Sys::Data data(const Sys&) { return typename Sys::Data(); }
  static std::string describeCoordinate(const Sys&, int index) { return Sys::describeCoordinate(index); }
  /// the global rotation matrix of every body at \p q (6 coordinates per body)
  static std::vector<Mat3> rotations(const Sys&, const Eigen::VectorXd& q) {
    return rotationsOf(q, std::make_index_sequence<static_cast<std::size_t>(Sys::kBodies)>{});
  }
  /// the Euler sequence of body \p b
  static EulerAxes sequence(const Sys&, int b) {
    EulerAxes a;
    eachBody(b, [&](auto s) { a = EulerAxes::of<decltype(s)>(); });
    return a;
  }
  /// \f$|\det G|\f$ of body \p b at Euler angles \p angles
  static double singularityMeasure(const Sys&, int b, const Vec3& angles) {
    double m = 0.0;
    eachBody(b, [&](auto s) { m = decltype(s)::singularityMeasure(angles); });
    return m;
  }

 private:
  // f(sequence of body b), the sequence as a value of its type
  template <class F>
  static void eachBody(int b, F&& f) {
    eachBodyOf(b, f, std::make_index_sequence<static_cast<std::size_t>(Sys::kBodies)>{});
  }
  template <class F, std::size_t... Ids>
  static void eachBodyOf(int b, F& f, std::index_sequence<Ids...>) {
    ((static_cast<int>(Ids) == b ? (f(typename Sys::template SequenceOf<static_cast<int>(Ids)>{}), 0) : 0), ...);
  }
  template <std::size_t... Ids>
  static std::vector<Mat3> rotationsOf(const Eigen::VectorXd& q, std::index_sequence<Ids...>) {
    std::vector<Mat3> a;
    (a.push_back(Sys::template SequenceOf<static_cast<int>(Ids)>::rotation(q.template segment<3>(6 * Ids + 3))), ...);
    return a;
  }
};

}  // namespace detail

/// \brief Tag for makeRedundantSystem(): the system may have redundant (or missing) equations.
struct AllowRedundant {};

/// \brief A kinematic system: a fixed set of joints and drivers on bodies numbered 0 .. kBodies - 1.
///
/// Everything about the system's shape is a compile-time fact: the number of bodies, coordinates and
/// equations, each constraint's row offset, and the block pattern of \f$\Phi_q\f$. A system that is
/// not kinematically determined (equations != coordinates) does not compile. Create one with
/// makeSystem(). This is the immutable model; the buffers an evaluation writes live in SystemData.
///
/// \tparam Cs the constraint types (joints and drivers), in row order
template <class... Cs>
class System {
  static_assert(sizeof...(Cs) > 0, "mbkin: a system needs at least one joint or driver");

 public:
  /// \brief Number of joints and drivers.
  static constexpr int kConstraintCount = static_cast<int>(sizeof...(Cs));
  /// \brief Number of moving bodies: one more than the largest body number used.
  static constexpr int kBodies = std::max({0, (Cs::BodyI::kId + 1)..., (Cs::BodyJ::kId + 1)...});
  /// \brief Number of coordinates, six per moving body.
  static constexpr int kCoordinates = 6 * kBodies;
  /// \brief Number of equations of all joints and drivers.
  static constexpr int kEquations = (0 + ... + Cs::kEquations);
  /// \brief Number of equations of the drivers alone.
  static constexpr int kDriverEquations = (0 + ... + (Cs::kIsDriver ? Cs::kEquations : 0));
  /// \brief Degrees of freedom the joints leave (before drivers).
  static constexpr int kDegreesOfFreedom = kCoordinates - (kEquations - kDriverEquations);

 private:
  static constexpr bool bodyUsed(int id) { return (false || ... || (Cs::BodyI::kId == id || Cs::BodyJ::kId == id)); }
  static constexpr bool bodiesContiguous() {
    for (int id = 0; id < kBodies; ++id)
      if (!bodyUsed(id)) return false;
    return true;
  }
  template <class B>
  static constexpr bool consistentSequence() {
    if constexpr (kIsGround<B>) {
      return true;
    } else {
      return std::is_same_v<typename B::Sequence, typename detail::FindSequence<B::kId, typename Cs::BodyI...,
                                                                                typename Cs::BodyJ...>::type>;
    }
  }
  static_assert(bodiesContiguous(), "mbkin: bodies must be numbered 0, 1, 2, ... without gaps: a body number "
                                    "below the largest one used appears in no joint or driver");
  static_assert((consistentSequence<typename Cs::BodyI>() && ...) && (consistentSequence<typename Cs::BodyJ>() && ...),
                "mbkin: one body number is used with two different Euler sequences; declare each body once "
                "(constexpr Body<N, Sequence> name;) and use that object everywhere");
  static constexpr std::array<int, sizeof...(Cs) + 1> computeOffsets() {
    std::array<int, sizeof...(Cs) + 1> a{};
    const int m[] = {Cs::kEquations...};
    for (std::size_t k = 0; k < sizeof...(Cs); ++k) a[k + 1] = a[k] + m[k];
    return a;
  }

 public:
  /// \brief Row offset of each constraint in \f$\Phi\f$; the last entry is kEquations.
  static constexpr std::array<int, sizeof...(Cs) + 1> kRowOffsets = computeOffsets();
  /// \brief Number of structural 6-column blocks in \f$\Phi_q\f$ (one per constraint and moving body).
  static constexpr int kJacobianBlockCount = (0 + ... + ((kIsGround<typename Cs::BodyI> ? 0 : 1) +
                                                         (kIsGround<typename Cs::BodyJ> ? 0 : 1)));

 private:
  static constexpr std::array<JacobianBlock, kJacobianBlockCount> computeBlocks() {
    std::array<JacobianBlock, kJacobianBlockCount> b{};
    const int ii[] = {Cs::BodyI::kId...};
    const int jj[] = {Cs::BodyJ::kId...};
    const int m[] = {Cs::kEquations...};
    int n = 0;
    for (std::size_t k = 0; k < sizeof...(Cs); ++k) {
      if (ii[k] >= 0) b[n++] = JacobianBlock{kRowOffsets[k], m[k], ii[k]};
      if (jj[k] >= 0) b[n++] = JacobianBlock{kRowOffsets[k], m[k], jj[k]};
    }
    return b;
  }

 public:
  /// \brief The block pattern of \f$\Phi_q\f$: every other entry is structurally zero.
  static constexpr std::array<JacobianBlock, kJacobianBlockCount> kJacobianBlocks = computeBlocks();

 private:
  static constexpr int popcount(unsigned m) {
    int n = 0;
    for (; m; m &= m - 1) ++n;
    return n;
  }
  template <class C>
  static constexpr int entriesOf() {
    int n = 0;
    for (int k = 0; k < C::kEquations; ++k) {
      if constexpr (!kIsGround<typename C::BodyI>) n += popcount(C::columnMaskI(k));
      if constexpr (!kIsGround<typename C::BodyJ>) n += popcount(C::columnMaskJ(k));
    }
    return n;
  }

 public:
  /// \brief Number of structurally non-zero entries of \f$\Phi_q\f$ (from the constraints' column masks).
  static constexpr int kJacobianNonZeros = (0 + ... + entriesOf<Cs>());

 private:
  static constexpr std::array<int, sizeof...(Cs) + 1> computeEntryOffsets() {
    std::array<int, sizeof...(Cs) + 1> a{};
    const int m[] = {entriesOf<Cs>()...};
    for (std::size_t k = 0; k < sizeof...(Cs); ++k) a[k + 1] = a[k] + m[k];
    return a;
  }
  // the first entry of each constraint in kJacobianEntries
  static constexpr std::array<int, sizeof...(Cs) + 1> kEntryOffsets = computeEntryOffsets();

  template <class C>
  static constexpr void addEntries(std::array<JacobianEntry, kJacobianNonZeros>& a, int& n, int offset) {
    for (int k = 0; k < C::kEquations; ++k)
      for (int c = 0; c < 6; ++c) {
        if constexpr (!kIsGround<typename C::BodyI>)
          if (C::columnMaskI(k) & (1u << c)) a[n++] = JacobianEntry{offset + k, 6 * C::BodyI::kId + c};
        if constexpr (!kIsGround<typename C::BodyJ>)
          if (C::columnMaskJ(k) & (1u << c)) a[n++] = JacobianEntry{offset + k, 6 * C::BodyJ::kId + c};
      }
  }
  template <std::size_t... Ks>
  static constexpr std::array<JacobianEntry, kJacobianNonZeros> computeEntries(std::index_sequence<Ks...>) {
    std::array<JacobianEntry, kJacobianNonZeros> a{};
    int n = 0;
    (addEntries<Cs>(a, n, kRowOffsets[Ks]), ...);
    return a;
  }

 public:
  /// \brief The entry-level pattern of \f$\Phi_q\f$, row by row: every other entry is exactly zero.
  ///
  /// Finer than kJacobianBlocks: a dot-1 row, for instance, never involves a body's position.
  static constexpr std::array<JacobianEntry, kJacobianNonZeros> kJacobianEntries =
      computeEntries(std::index_sequence_for<Cs...>{});

  /// \brief The Euler sequence of body \p Id.
  template <int Id>
  using SequenceOf = typename detail::FindSequence<Id, typename Cs::BodyI..., typename Cs::BodyJ...>::type;

  /// \brief The workspace type that evaluate() writes.
  using Data = SystemData<System>;

  /// \brief True when there are as many equations as coordinates (always, unless made by makeRedundantSystem).
  static constexpr bool kDetermined = (kEquations == kCoordinates);

  /// \brief Builds the system from its constraints, in row order; it must be kinematically determined.
  explicit System(Cs... constraints)
      : constraints_(std::move(constraints)...) {
    static_assert(detail::KinematicallyDetermined<Coordinates<kCoordinates>,
                                                  JointEquations<kEquations - kDriverEquations>,
                                                  DriverEquations<kDriverEquations>>::value);
  }
  /// \brief Builds a system that may have more (or fewer) equations than coordinates (see makeRedundantSystem).
  System(AllowRedundant, Cs... constraints)
      : constraints_(std::move(constraints)...) {}

  /// \brief Constraint number \p K.
  template <std::size_t K>
  const auto& constraint() const {
    return std::get<K>(constraints_);
  }

  /// \brief Evaluates the position-level quantities (\f$\Phi\f$, \f$\Phi_q\f$, \f$\nu\f$) that \p flags asks for at (q, t).
  ///
  /// \throws EvaluationError when a constraint cannot be evaluated (it names the constraint and t).
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, double t, unsigned flags, Data& data) const {
    setBodies(q, nullptr, data, std::make_index_sequence<kBodies>{});
    evaluateAll(t, flags & ~unsigned(kEvalGamma), data, std::index_sequence_for<Cs...>{});
  }

  /// \brief Evaluates everything \p flags asks for, \f$\gamma\f$ included, at (q, qdot, t).
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd, double t,
                unsigned flags, Data& data) const {
    setBodies(q, &qd, data, std::make_index_sequence<kBodies>{});
    evaluateAll(t, flags, data, std::index_sequence_for<Cs...>{});
  }

  /// \brief evaluate() at a \p q close to the one \p data was last evaluated at (the next Newton
  ///        iterate, the predicted pose of the next step): the body states are updated from the
  ///        sines and cosines they hold where the angles moved little (BodyState::setPositionNear),
  ///        to within about an ulp of a fresh evaluation.
  void evaluateNear(const Eigen::Ref<const Eigen::VectorXd>& q, double t, unsigned flags, Data& data) const {
    setBodiesNear(q, data, std::make_index_sequence<kBodies>{});
    evaluateAll(t, flags & ~unsigned(kEvalGamma), data, std::index_sequence_for<Cs...>{});
  }

  /// \brief The index of the constraint that owns equation \p row.
  static int constraintOfRow(int row) {
    for (int k = 0; k < kConstraintCount; ++k)
      if (row < kRowOffsets[k + 1]) return k;
    return -1;
  }

  /// \brief "Revolute 'boom pin' (ground - body 0)": the label of constraint \p k.
  std::string label(int k) const {
    std::string s;
    visit(k, [&](const auto& c, int) { s = c.label(); });
    return s;
  }

  /// \brief "Revolute 'boom pin' (ground - body 0), equation 4 of 5 (dot-1 f_i.h_j)": names equation \p row.
  std::string describeEquation(int row) const {
    if (row < 0 || row >= kEquations) return "no equation";
    const int k = constraintOfRow(row);
    if (k < 0) return "no equation";
    const int local = row - kRowOffsets[static_cast<std::size_t>(k)];
    const char* name = "";
    visit(k, [&](const auto& c, int) { name = std::decay_t<decltype(c)>::equationName(local); });
    return detail::equationLabel(label(k), local,
                                 kRowOffsets[static_cast<std::size_t>(k) + 1] - kRowOffsets[static_cast<std::size_t>(k)], name);
  }

  /// \brief Names coordinate \p index of q: "body 2 phi3".
  static std::string describeCoordinate(int index) { return detail::coordinateName(index, kCoordinates); }

  /// \brief Sets the position-level state of every body (A, G: the trigonometry) from q.
  static void setPositions(const Eigen::Ref<const Eigen::VectorXd>& q, Data& data) {
    setBodies(q, nullptr, data, std::make_index_sequence<kBodies>{});
  }
  /// \brief Sets the velocity-level state of every body from qd; call after setPositions.
  static void setVelocities(const Eigen::Ref<const Eigen::VectorXd>& qd, Data& data) {
    setBodyVelocities(qd, data, std::make_index_sequence<kBodies>{});
  }
  /// \brief Evaluates what \p flags asks for at the body states already in \p data (see
  ///        setPositions, setVelocities): lets a solver add \f$\nu\f$ or \f$\gamma\f$ at a pose
  ///        without redoing the trigonometry.
  void evaluateAt(double t, unsigned flags, Data& data) const {
    evaluateAll(t, flags, data, std::index_sequence_for<Cs...>{});
  }

  /// \brief Calls f(constraint, rowOffset) for constraint number \p k.
  template <class F>
  void visit(int k, F&& f) const {
    visitImpl(k, f, std::index_sequence_for<Cs...>{});
  }

 private:
  template <class F, std::size_t... Ks>
  void visitImpl(int k, F& f, std::index_sequence<Ks...>) const {
    ((static_cast<int>(Ks) == k ? (f(std::get<Ks>(constraints_), kRowOffsets[Ks]), 0) : 0), ...);
  }

  // The body states: one out-of-line function per Euler sequence and kind of update, called for
  // each body with its coordinates (bodies of one sequence share the code; see evaluateFixedOne).
  template <std::size_t... Ids>
  static void setBodies(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>* qd,
                        Data& data, std::index_sequence<Ids...>) {
    (positionOf<SequenceOf<static_cast<int>(Ids)>>(data.bodies[Ids], q.data() + 6 * Ids), ...);
    if (qd) setBodyVelocities(*qd, data, std::index_sequence<Ids...>{});
  }

  template <std::size_t... Ids>
  static void setBodiesNear(const Eigen::Ref<const Eigen::VectorXd>& q, Data& data, std::index_sequence<Ids...>) {
    (positionNear<SequenceOf<static_cast<int>(Ids)>>(data.bodies[Ids], q.data() + 6 * Ids), ...);
  }

  template <std::size_t... Ids>
  static void setBodyVelocities(const Eigen::Ref<const Eigen::VectorXd>& qd, Data& data, std::index_sequence<Ids...>) {
    (velocityOf<SequenceOf<static_cast<int>(Ids)>>(data.bodies[Ids], qd.data() + 6 * Ids), ...);
  }

  // q, qd: the body's six coordinates (contiguous: Eigen::Ref<const VectorXd> has unit inner stride)
  template <class S>
  MBKIN_NOINLINE static void positionOf(BodyState& b, const double* q) {
    b.template setPosition<S>(Vec3(q[0], q[1], q[2]), Vec3(q[3], q[4], q[5]));
  }
  template <class S>
  MBKIN_NOINLINE static void positionNear(BodyState& b, const double* q) {
    b.template setPositionNear<S>(Vec3(q[0], q[1], q[2]), Vec3(q[3], q[4], q[5]));
  }
  template <class S>
  MBKIN_NOINLINE static void velocityOf(BodyState& b, const double* qd) {
    b.template setVelocity<S>(Vec3(qd[0], qd[1], qd[2]), Vec3(qd[3], qd[4], qd[5]));
  }

  // Four flag sets get kernels of their own (evaluateKernel): each constraint's evaluation with the
  // flags a constant, so that the branches on the flags fold away (docs/design.md, "Evaluation
  // kernels"). They are the sets the solvers' hot paths ask for: Phi (a Newton iteration with a kept
  // inverse), gamma (the acceleration of a solved step), and Phi, Phi_q and nu together, into the
  // dense Phi_q or into a sparse policy's factors (a full Newton iteration). Any other set is served
  // by those kernels that cover it: its position-level part by the Phi kernel or the Phi, Phi_q, nu
  // kernel (which then also writes what was not asked for, at the same pose and time), its gamma
  // by the gamma kernel. Fewer kernels are less code to compile for every system type.
  template <std::size_t... Ks>
  void evaluateAll(double t, unsigned flags, Data& data, std::index_sequence<Ks...> seq) const {
    constexpr unsigned kDense = kEvalPhi | kEvalJacobian | kEvalNu;
    constexpr unsigned kTargets = kEvalPhi | kEvalJacobianTargets | kEvalNu;
    switch (flags) {
      case kEvalPhi: return evaluateFixed<kEvalPhi>(t, data, seq);
      case kEvalGamma: return evaluateFixed<kEvalGamma>(t, data, seq);
      case kDense: return evaluateFixed<kDense>(t, data, seq);
      case kTargets: return evaluateFixed<kTargets>(t, data, seq);
      default: break;
    }
    const unsigned position = flags & ~unsigned(kEvalGamma);
    if (position == kEvalPhi)
      evaluateFixed<kEvalPhi>(t, data, seq);
    else if (position & kEvalJacobianTargets)
      evaluateFixed<kTargets>(t, data, seq);
    else if (position != 0u)
      evaluateFixed<kDense>(t, data, seq);
    if (flags & kEvalGamma) evaluateFixed<kEvalGamma>(t, data, seq);
  }
  template <unsigned F, std::size_t... Ks>
  void evaluateFixed(double t, Data& data, std::index_sequence<Ks...>) const {
    (evaluateFixedOne<F, Ks>(t, data), ...);
  }
  // What constraint K is evaluated through: its shape, for a described constraint (detail::KernelOf).
  template <std::size_t K>
  const auto& kernelOf() const {
    using C = std::tuple_element_t<K, std::tuple<Cs...>>;
    return static_cast<const typename detail::KernelOf<C>::type::Object&>(std::get<K>(constraints_));
  }

  // Constraint K with the flags F: its kernel out of line, the labelled error in line.
  template <unsigned F, std::size_t K>
  void evaluateFixedOne(double t, Data& data) const {
    using C = std::tuple_element_t<K, std::tuple<Cs...>>;
    using BI = typename C::BodyI;
    using BJ = typename C::BodyJ;
    constexpr int colI = kIsGround<BI> ? 0 : 6 * BI::kId, colJ = kIsGround<BJ> ? 0 : 6 * BJ::kId;
    try {
      evaluateKernel<F, typename detail::KernelOf<C>::type>(kernelOf<K>(), stateOf<BI>(data), stateOf<BJ>(data), t, data,
                                                            kRowOffsets[K], kEntryOffsets[K], colI, colJ);
    } catch (const std::exception& e) {
      rethrowWithLabel(static_cast<int>(K), e, t);
    } catch (...) {
      rethrowWithLabel(static_cast<int>(K), detail::NonStandardException(), t);
    }
  }
  // One constraint's evaluation and its writes into \p data with the flags a constant, out of line:
  // a function for each kernel type C (detail::KernelOf: a shape and a pair of Euler sequences) and
  // flag set, shared by all constraints of one shape and pair of sequences whatever their bodies
  // (row, entry and column offsets are arguments). One flattened function for the whole system
  // would not fit the instruction cache (docs/design.md, "Evaluation kernels").
  template <unsigned F, class C>
  MBKIN_NOINLINE MBKIN_FLATTEN static void evaluateKernel(const typename C::Object& c, const BodyState& bi,
                                                           const BodyState& bj, double t, Data& data, int off,
                                                           int entryOff, int colI, int colJ) {
    constexpr int M = C::kEquations;
    constexpr bool targets = (F & kEvalJacobianTargets) != 0u;
    // A joint does not depend on time (Haug's Phi^K(q)): its nu = -Phi_t is zero, known without
    // evaluating it.
    constexpr unsigned nuOff = C::kIsDriver ? ~0u : ~unsigned(kEvalNu);
    constexpr unsigned G = (targets ? ((F & ~unsigned(kEvalJacobianTargets)) | kEvalJacobian) : F) & nuOff;
    if constexpr (!C::kIsDriver && (F & kEvalNu) != 0u) std::fill_n(data.nu.data() + off, M, 0.0);
    if constexpr (G != 0u) {
      ConstraintRows<M> rows(G);  // only what this evaluation asks for is cleared
      C::evaluate(c, bi, bj, t, G, rows, data.inputs);
      if constexpr (targets)
        writeTargets<C>(rows, data.jacobianTargets, entryOff, std::make_index_sequence<static_cast<std::size_t>(M) * 6>{});
      if constexpr ((G & kEvalPhi) != 0u) copyRows<M>(data.phi.data() + off, rows.phi);
      if constexpr ((G & kEvalNu) != 0u) copyRows<M>(data.nu.data() + off, rows.nu);
      if constexpr ((G & kEvalGamma) != 0u) copyRows<M>(data.gamma.data() + off, rows.gamma);
      if constexpr (!targets && (G & kEvalJacobian) != 0u) {
        if constexpr (!kIsGround<typename C::BodyI>) copyBlock<M>(data.J, off, colI, rows.Ji);
        if constexpr (!kIsGround<typename C::BodyJ>) copyBlock<M>(data.J, off, colJ, rows.Jj);
      }
    }
    (void)colI;
    (void)colJ;
    (void)entryOff;
  }

  template <std::size_t K>
  std::string wrongRootOf(const Data& data, double t) const {
    using C = std::tuple_element_t<K, std::tuple<Cs...>>;
    if constexpr (detail::HasRootCosine<typename detail::KernelOf<C>::type::Object>::value) {
      const auto& shape = kernelOf<K>();
      const double c = shape.rootCosine(stateOf<typename C::BodyI>(data), stateOf<typename C::BodyJ>(data), t, data.inputs);
      if (c < 0.0) return detail::wrongRootMessage(label(static_cast<int>(K)), shape.drive(t, data.inputs).f, c);
    }
    return {};
  }
  template <std::size_t... Ks>
  std::string wrongRootAll(const Data& data, double t, std::index_sequence<Ks...>) const {
    std::string why;
    ((why.empty() ? (void)(why = wrongRootOf<Ks>(data, t)) : (void)0), ...);
    return why;
  }

 public:
  /// \brief True when some constraint's equation has a second root (a rotation driver).
  static constexpr bool kHasSecondRoots =
      (detail::HasRootCosine<typename detail::KernelOf<Cs>::type::Object>::value || ...);
  /// \brief Why the converged pose in \p data (its body states) at \p t is not the one asked for: a
  ///        rotation driver on its equation's other root; "" when it is.
  std::string wrongRoot(const Data& data, double t) const {
    return wrongRootAll(data, t, std::index_sequence_for<Cs...>{});
  }

 private:
  template <class B>
  static const BodyState& stateOf(const Data& data) {
    if constexpr (kIsGround<B>) {
      static const BodyState ground{};
      return ground;
    } else {
      return data.bodies[B::kId];
    }
  }

  // The cold path of the evaluations, kept out of line.
  [[noreturn]] MBKIN_NOINLINE void rethrowWithLabel(int k, const std::exception& e, double t) const {
    std::ostringstream msg;
    msg << label(k) << " at t = " << t << " s: " << e.what();
    throw EvaluationError(k, msg.str());
  }

  // Copies of a constraint's rows into the system's vectors and its 6-column blocks into the dense
  // Phi_q, coefficient by coefficient (no Eigen block expression per row count).
  template <int M>
  static void copyRows(double* to, const Eigen::Matrix<double, M, 1>& from) {
    for (int r = 0; r < M; ++r) to[r] = from[r];
  }
  template <int M>
  static void copyBlock(Eigen::MatrixXd& J, int row, int col, const Eigen::Matrix<double, M, 6>& b) {
    const Eigen::Index ld = J.rows();
    double* p = J.data() + col * ld + row;
    for (int c = 0; c < 6; ++c)
      for (int r = 0; r < M; ++r) p[c * ld + r] = b(r, c);
  }

  // The pattern entries of a constraint's rows, each to its target: entry n of the constraint (in
  // addEntries()'s order, known to the compiler) is entry base + n of kJacobianEntries.
  template <class C, int M, std::size_t... Is>
  static void writeTargets(const ConstraintRows<M>& rows, const JacobianTargets& jt, int base, std::index_sequence<Is...>) {
    (writeTarget<C, static_cast<int>(Is)>(rows, jt, base), ...);
  }
  template <class C, int I, int M>
  static void writeTarget(const ConstraintRows<M>& rows, const JacobianTargets& jt, int base) {
    constexpr int k = I / 6, c = I % 6;
    if constexpr (!kIsGround<typename C::BodyI> && ((C::columnMaskI(k) >> c) & 1u)) {
      constexpr int n = entryOf<C>(k, c, false);
      static_assert(n >= 0, "mbkin: a masked Jacobian entry is missing from kJacobianEntries");
      jt.values[jt.index[base + n]] = rows.Ji(k, c);
    }
    if constexpr (!kIsGround<typename C::BodyJ> && ((C::columnMaskJ(k) >> c) & 1u)) {
      constexpr int n = entryOf<C>(k, c, true);
      static_assert(n >= 0, "mbkin: a masked Jacobian entry is missing from kJacobianEntries");
      jt.values[jt.index[base + n]] = rows.Jj(k, c);
    }
  }
  // The place of entry (row k, column c of body i or j) among constraint type C's entries, counted
  // as addEntries() lays them out.
  template <class C>
  static constexpr int entryOf(int k, int c, bool ofJ) {
    int n = 0;
    for (int kk = 0; kk < C::kEquations; ++kk)
      for (int cc = 0; cc < 6; ++cc) {
        if (!kIsGround<typename C::BodyI> && (C::columnMaskI(kk) & (1u << cc))) {
          if (kk == k && cc == c && !ofJ) return n;
          ++n;
        }
        if (!kIsGround<typename C::BodyJ> && (C::columnMaskJ(kk) & (1u << cc))) {
          if (kk == k && cc == c && ofJ) return n;
          ++n;
        }
      }
    return -1;
  }

  std::tuple<Cs...> constraints_;
};

/// \brief What every system's evaluation workspace holds, whatever the system: \f$\Phi\f$, \f$\Phi_q\f$
///        (dense, entries outside the block pattern stay zero), \f$\nu\f$, \f$\gamma\f$, where \f$\Phi_q\f$
///        goes entry by entry, and the pose's input values. The solvers work on this part alone
///        (SystemData adds the body states of one system type).
struct SystemBuffers {
  Eigen::VectorXd phi;    ///< \f$\Phi\f$
  Eigen::MatrixXd J;      ///< \f$\Phi_q\f$
  Eigen::VectorXd nu;     ///< \f$\nu\f$
  Eigen::VectorXd gamma;  ///< \f$\gamma\f$
  /// Where evaluations with kEvalJacobianTargets write \f$\Phi_q\f$ (set by the solver before each).
  JacobianTargets jacobianTargets{};
  /// The input values of the pose being solved, read by the Input time functions of the drivers
  /// (null: none, an Input gives its fallback). Set by KinematicSolver::setInputs and, pose by pose,
  /// by the batch solvers; the frame and its arrays belong to the one who sets it.
  const detail::InputFrame* inputs = nullptr;

  /// \brief Zero buffers for \p equations equations in \p coordinates coordinates.
  SystemBuffers(int equations, int coordinates)
      : phi(Eigen::VectorXd::Zero(equations)),
        J(Eigen::MatrixXd::Zero(equations, coordinates)),
        nu(Eigen::VectorXd::Zero(equations)),
        gamma(Eigen::VectorXd::Zero(equations)) {}
};

/// \brief The buffers one evaluation of a System writes: SystemBuffers and the body states.
template <class Sys>
struct SystemData : SystemBuffers {
  std::array<BodyState, static_cast<std::size_t>(Sys::kBodies)> bodies{};  ///< state of each moving body
  SystemData() : SystemBuffers(Sys::kEquations, Sys::kCoordinates) {}
};

/// \brief Composes joints and drivers into a System; their order is the row order of \f$\Phi\f$.
///
/// Fails to compile, with a message in words, if the system is not kinematically determined, if the
/// bodies are not numbered without gaps, or if one body number is used with two Euler sequences.
template <class... Cs>
System<Cs...> makeSystem(Cs... constraints) {
  return System<Cs...>(std::move(constraints)...);
}

/// \brief Composes joints and drivers into a System without the kinematic-determinacy check: for
///        redundant joint sets, which the analysis tools (mbkin/analysis/redundancy.hpp) examine and
///        solve by least squares. KinematicSolver accepts only determined systems (kDetermined).
template <class... Cs>
System<Cs...> makeRedundantSystem(AllowRedundant tag, Cs... constraints) {
  return System<Cs...>(tag, std::move(constraints)...);
}

}  // namespace mbkin
