#pragma once
/// \file
/// \brief RuntimeSystem: a system whose bodies and constraints are chosen at run time (a model file,
///        a program that builds a mechanism from data), solved by the same KinematicSolver and
///        policies as a compile-time System.
///
/// Each constraint is one of the shapes of mbkin::shapes (or a user's, docs/extending.md) with its
/// two bodies: the same description, and so the same rows of \f$\Phi\f$, \f$\Phi_q\f$, \f$\nu\f$ and
/// \f$\gamma\f$, as in a System. What differs is the dispatch: a System calls each constraint's kernel
/// directly, a RuntimeSystem through a table of four function pointers per shape type (one per flag
/// set of System's kernels), with the column offsets and pattern entries as numbers rather than
/// constants. The kernels do not use the structure of a body's G that a compile-time Euler sequence
/// gives (constraint_base.hpp, angleRow): that only leaves out products with exact zeros and ones,
/// so the rows are the same numbers (docs/design.md, "Run-time systems").
///
/// \code
///   RuntimeSystem sys;
///   const auto crank = sys.addBody("crank");                   // Euler 3-1-3
///   const auto rod = sys.addBody("rod", EulerAxes::parse("Cardan123"));
///   sys.add(shapes::Revolute(Vec3::Zero(), Vec3::Zero(), axisZ, axisZ), RuntimeSystem::ground(), crank, "A");
///   ...
///   KinematicSolver<RuntimeSystem, SparseLUPolicy> solver(sys);
/// \endcode

#include <algorithm>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "../body/body.hpp"
#include "../body/euler.hpp"
#include "../constraints/description.hpp"
#include "../core/error.hpp"
#include "system.hpp"

namespace mbkin {

namespace detail {

/// \brief The body-state updates of one Euler sequence, as System makes them (one out-of-line
///        function per sequence and kind of update).
struct SequenceOps {
  void (*position)(BodyState&, const double* q);  ///< BodyState::setPosition
  void (*near)(BodyState&, const double* q);      ///< BodyState::setPositionNear
  void (*velocity)(BodyState&, const double* qd); ///< BodyState::setVelocity
  Mat3 (*rotation)(const Vec3& angles);           ///< the sequence's rotation matrix
  double (*singularityMeasure)(const Vec3& angles);  ///< |det G| (EulerSequence::singularityMeasure)
};
template <class S>
struct SequenceOpsOf {
  MBKIN_NOINLINE static void position(BodyState& b, const double* q) {
    b.template setPosition<S>(Vec3(q[0], q[1], q[2]), Vec3(q[3], q[4], q[5]));
  }
  MBKIN_NOINLINE static void near(BodyState& b, const double* q) {
    b.template setPositionNear<S>(Vec3(q[0], q[1], q[2]), Vec3(q[3], q[4], q[5]));
  }
  MBKIN_NOINLINE static void velocity(BodyState& b, const double* qd) {
    b.template setVelocity<S>(Vec3(qd[0], qd[1], qd[2]), Vec3(qd[3], qd[4], qd[5]));
  }
  static Mat3 rotation(const Vec3& angles) { return S::rotation(angles); }
  static double singularityMeasure(const Vec3& angles) { return S::singularityMeasure(angles); }
  static constexpr SequenceOps kOps{&position, &near, &velocity, &rotation, &singularityMeasure};
};
/// \brief The updates of sequence number \p N = 9 first + 3 second + third, searched from \p code.
template <int N>
const SequenceOps* sequenceOpsFrom(int code) {
  if constexpr (N == 27) {
    (void)code;
    return nullptr;
  } else {
    constexpr int I = N / 9, J = (N / 3) % 3, K = N % 3;
    if constexpr (I != J && J != K)
      if (code == N) return &SequenceOpsOf<EulerSequence<I, J, K>>::kOps;
    return sequenceOpsFrom<N + 1>(code);
  }
}
/// \brief The body-state updates of sequence \p a (which must be valid).
inline const SequenceOps* sequenceOps(const EulerAxes& a) {
  return sequenceOpsFrom<0>(9 * a.first + 3 * a.second + a.third);
}

/// \brief A moving body whose sequence the kernel does not know: its G is used as a full matrix
///        (RateSequenceOf is void, as for Ground, whose G is zero).
struct AnySequenceBody {};

/// \brief Where one constraint of a RuntimeSystem writes: its first row and pattern entry, and the
///        first column of each body's six (-1 for Ground).
struct RuntimeSlot {
  int row = 0;
  int entry = 0;
  int colI = -1;
  int colJ = -1;
};

/// \brief One flag set's evaluation of a constraint of a RuntimeSystem, into the system's buffers.
using RuntimeEvaluation = void (*)(const void* object, const BodyState& bi, const BodyState& bj, double t,
                                   SystemBuffers& data, const RuntimeSlot& at);

/// \brief What a RuntimeSystem knows of a constraint type: its counts, masks and names, and the
///        evaluations with System's four flag sets (Phi; gamma; Phi, Phi_q and nu, dense or into a
///        sparse policy's factors).
struct RuntimeKernelTable {
  const char* kind;
  int equations;
  bool isDriver;
  unsigned (*maskI)(int);
  unsigned (*maskJ)(int);
  const char* (*equationName)(int);
  RuntimeEvaluation phi, gamma, dense, targets;
  /// cos(angle - theta) of a rotation driver at the two body states (shapes::RotationDriver::rootCosine);
  /// null for a constraint whose equation has no second root
  double (*rootCosine)(const void* object, const BodyState& bi, const BodyState& bj, double t, const InputFrame* inputs);
  /// the driven value at t of a one-equation driver (for messages); null for other constraints
  double (*drivenValue)(const void* object, double t, const InputFrame* inputs);
};

/// \brief The RuntimeKernelTable of kernel type \p K (ShapeKernel or OwnKernel, description.hpp).
template <class K>
struct RuntimeKernelOf {
  using Object = typename K::Object;
  static constexpr int M = K::kEquations;

  // The same steps as System::evaluateKernel, with the offsets and the Ground sides as numbers.
  template <unsigned F>
  MBKIN_NOINLINE MBKIN_FLATTEN static void evaluate(const void* object, const BodyState& bi, const BodyState& bj,
                                                    double t, SystemBuffers& data, const RuntimeSlot& at) {
    constexpr bool targets = (F & kEvalJacobianTargets) != 0u;
    constexpr unsigned nuOff = K::kIsDriver ? ~0u : ~unsigned(kEvalNu);
    constexpr unsigned G = (targets ? ((F & ~unsigned(kEvalJacobianTargets)) | kEvalJacobian) : F) & nuOff;
    if constexpr (!K::kIsDriver && (F & kEvalNu) != 0u) std::fill_n(data.nu.data() + at.row, M, 0.0);
    if constexpr (G != 0u) {
      ConstraintRows<M> rows(G);
      K::evaluate(*static_cast<const Object*>(object), bi, bj, t, G, rows, data.inputs);
      if constexpr ((G & kEvalPhi) != 0u)
        for (int r = 0; r < M; ++r) data.phi[at.row + r] = rows.phi[r];
      if constexpr ((G & kEvalNu) != 0u)
        for (int r = 0; r < M; ++r) data.nu[at.row + r] = rows.nu[r];
      if constexpr ((G & kEvalGamma) != 0u)
        for (int r = 0; r < M; ++r) data.gamma[at.row + r] = rows.gamma[r];
      if constexpr (targets) {
        // the entries in the order RuntimeSystem::add laid them out: row by row, column by column, i before j
        const JacobianTargets& jt = data.jacobianTargets;
        int n = at.entry;
        for (int k = 0; k < M; ++k)
          for (int c = 0; c < 6; ++c) {
            if (at.colI >= 0 && ((K::columnMaskI(k) >> c) & 1u)) jt.values[jt.index[n++]] = rows.Ji(k, c);
            if (at.colJ >= 0 && ((K::columnMaskJ(k) >> c) & 1u)) jt.values[jt.index[n++]] = rows.Jj(k, c);
          }
      } else if constexpr ((G & kEvalJacobian) != 0u) {
        for (int c = 0; c < 6; ++c)
          for (int r = 0; r < M; ++r) {
            if (at.colI >= 0) data.J(at.row + r, at.colI + c) = rows.Ji(r, c);
            if (at.colJ >= 0) data.J(at.row + r, at.colJ + c) = rows.Jj(r, c);
          }
      }
    }
  }
  static unsigned maskI(int k) { return K::columnMaskI(k); }
  static unsigned maskJ(int k) { return K::columnMaskJ(k); }
  static const char* equationName(int k) { return Object::equationName(k); }
  static double rootCosine(const void* object, const BodyState& bi, const BodyState& bj, double t,
                           const InputFrame* inputs) {
    if constexpr (HasRootCosine<Object>::value)
      return static_cast<const Object*>(object)->rootCosine(bi, bj, t, inputs);
    else
      return 1.0;
  }
  static constexpr bool kHasValue = K::kIsDriver && M == 1;
  static double drivenValue(const void* object, double t, const InputFrame* inputs) {
    if constexpr (kHasValue) {
      return driveAt(*static_cast<const Object*>(object), t, inputs).f;
    } else {
      (void)object, (void)t, (void)inputs;
      return std::numeric_limits<double>::quiet_NaN();
    }
  }
  static constexpr RuntimeKernelTable kTable{
      Object::kKind,
      M,
      K::kIsDriver,
      &maskI,
      &maskJ,
      &equationName,
      &evaluate<kEvalPhi>,
      &evaluate<kEvalGamma>,
      &evaluate<kEvalPhi | kEvalJacobian | kEvalNu>,
      &evaluate<kEvalPhi | kEvalJacobianTargets | kEvalNu>,
      HasRootCosine<Object>::value ? &rootCosine : nullptr,
      kHasValue ? &drivenValue : nullptr};
};

/// \brief True when \p S is a constraint shape: numbers with a description (kEquations, kKind, describe()).
template <class S, class = void>
struct IsShape : std::false_type {};
template <class S, class = void>
struct HasBodies : std::false_type {};
template <class S>
struct HasBodies<S, std::void_t<typename S::BodyI>> : std::true_type {};
template <class S>
struct IsShape<S, std::void_t<decltype(S::kEquations), decltype(S::kKind), decltype(&S::equationName)>>
    : std::bool_constant<!HasBodies<S>::value> {};

}  // namespace detail

/// \brief A kinematic system built at run time: named bodies, each with its Euler sequence, and
///        constraints (shapes with their two bodies), in row order. See the file comment.
///
/// KinematicSolver<RuntimeSystem, Policy> solves it with every policy. The solver keeps the system
/// by reference: add no bodies or constraints while a solver uses it.
class RuntimeSystem {
 public:
  /// \brief A body of the system, by number (Ground: -1).
  struct BodyRef {
    int index = -1;  ///< the body's number, -1 for Ground
  };
  /// \brief The fixed frame.
  static constexpr BodyRef ground() { return BodyRef{-1}; }

  RuntimeSystem() = default;
  /// \brief A copy shares the (immutable) shapes and has a table of its own.
  RuntimeSystem(const RuntimeSystem& o)
      : bodies_(o.bodies_), entries_(o.entries_), pattern_(o.pattern_), rows_(o.rows_), driverRows_(o.driverRows_) {
    refreshTable();
  }
  RuntimeSystem(RuntimeSystem&& o) noexcept
      : bodies_(std::move(o.bodies_)),
        entries_(std::move(o.entries_)),
        pattern_(std::move(o.pattern_)),
        rows_(o.rows_),
        driverRows_(o.driverRows_) {
    refreshTable();
  }
  /// \brief Assignment keeps this system's table object, so that a solver bound to it stays
  ///        bound (a batch's geometry variants are assigned into one system, sameStructure() as it).
  RuntimeSystem& operator=(const RuntimeSystem& o) {
    if (this != &o) {
      bodies_ = o.bodies_;
      entries_ = o.entries_;
      pattern_ = o.pattern_;
      rows_ = o.rows_;
      driverRows_ = o.driverRows_;
      refreshTable();
    }
    return *this;
  }
  RuntimeSystem& operator=(RuntimeSystem&& o) noexcept {
    bodies_ = std::move(o.bodies_);
    entries_ = std::move(o.entries_);
    pattern_ = std::move(o.pattern_);
    rows_ = o.rows_;
    driverRows_ = o.driverRows_;
    refreshTable();
    return *this;
  }

  /// \brief True when \p o has the same bodies (sequences), the same constraint types on the same
  ///        bodies in the same order, and so the same pattern: a geometry variant of this system,
  ///        which a solver of this one can solve once it is assigned here.
  bool sameStructure(const RuntimeSystem& o) const {
    if (bodies_.size() != o.bodies_.size() || entries_.size() != o.entries_.size() || rows_ != o.rows_) return false;
    for (std::size_t b = 0; b < bodies_.size(); ++b)
      if (bodies_[b].sequence != o.bodies_[b].sequence) return false;
    for (std::size_t k = 0; k < entries_.size(); ++k) {
      const Entry &a = entries_[k], &c = o.entries_[k];
      if (a.kernel != c.kernel || a.bodyI != c.bodyI || a.bodyJ != c.bodyJ) return false;
    }
    return true;
  }

  /// \brief The buffers one evaluation writes: SystemBuffers and the body states.
  struct Data : SystemBuffers {
    std::vector<BodyState> bodies;  ///< state of each moving body
    /// \brief Zero buffers sized for \p system as it is now.
    explicit Data(const RuntimeSystem& system)
        : SystemBuffers(system.equations(), system.coordinates()),
          bodies(static_cast<std::size_t>(system.bodyCount())) {}
  };

  /// \brief Adds a moving body named \p name (unique, not empty, not "ground") with Euler sequence
  ///        \p sequence; it owns coordinates 6 n .. 6 n + 5 of q, n its number (in the order added).
  BodyRef addBody(const std::string& name, EulerAxes sequence = {}) {
    if (name.empty()) throw ModelError("mbkin::RuntimeSystem: a body needs a name");
    if (name == "ground") throw ModelError("mbkin::RuntimeSystem: 'ground' names the fixed frame, not a body");
    if (findBody(name) != kNoBody)
      throw ModelError("mbkin::RuntimeSystem: there is already a body named '" + name + "'");
    if (!sequence.valid())
      throw ModelError("mbkin::RuntimeSystem: body '" + name + "': axes " + std::to_string(sequence.first) + ", " +
                       std::to_string(sequence.second) + ", " + std::to_string(sequence.third) +
                       " are not an Euler sequence (axes 0..2, consecutive axes different)");
    bodies_.push_back(BodyInfo{name, sequence, detail::sequenceOps(sequence)});
    return BodyRef{static_cast<int>(bodies_.size()) - 1};
  }

  /// \brief The body named \p name ("ground" for the fixed frame); ModelError naming the bodies there are otherwise.
  BodyRef body(const std::string& name) const {
    if (name == "ground") return ground();
    const int k = findBody(name);
    if (k == kNoBody) {
      std::string known;
      for (const BodyInfo& b : bodies_) known += (known.empty() ? "'" : ", '") + b.name + "'";
      throw ModelError("mbkin::RuntimeSystem: no body named '" + name + "' (the bodies are " +
                       (known.empty() ? std::string("none yet") : known) + ", and ground)");
    }
    return BodyRef{k};
  }

  /// \brief Adds a constraint: shape \p shape (mbkin::shapes::Revolute, ..., a driver's shape with its
  ///        time function) between bodies \p i and \p j, named \p name in messages.
  /// \return the constraint's number
  template <class S>
  int add(S shape, BodyRef i, BodyRef j, std::string name = {}) {
    static_assert(detail::IsShape<S>::value,
                  "mbkin::RuntimeSystem::add takes a constraint's shape (mbkin::shapes::Revolute(...), "
                  "shapes::Distance(...), ...); add a whole constraint object with addConstraint()");
    using K = detail::ShapeKernel<S, detail::AnySequenceBody, detail::AnySequenceBody>;
    return push(std::make_shared<const S>(std::move(shape)), &detail::RuntimeKernelOf<K>::kTable, i, j,
                std::move(name));
  }

  /// \brief Adds constraint object \p c (Revolute<BI, BJ>, a user's type with a description or an
  ///        evaluate() of its own) between bodies \p i and \p j, which must have the sequences of its
  ///        body types; its name comes along.
  template <class C>
  int addConstraint(const C& c, BodyRef i, BodyRef j) {
    checkSequence<typename C::BodyI>(i, c.label());
    checkSequence<typename C::BodyJ>(j, c.label());
    if constexpr (kIsDescribed<C>) {
      return add(c.shape(), i, j, c.name());
    } else {
      using K = detail::OwnKernel<C>;
      return push(std::make_shared<const C>(c), &detail::RuntimeKernelOf<K>::kTable, i, j, c.name());
    }
  }

  /// \brief Number of moving bodies.
  int bodyCount() const { return static_cast<int>(bodies_.size()); }
  /// \brief Number of coordinates, 6 per body.
  int coordinates() const { return 6 * bodyCount(); }
  /// \brief Number of equations.
  int equations() const { return rows_; }
  /// \brief Number of driver equations.
  int driverEquations() const { return driverRows_; }
  /// \brief Number of constraints.
  int constraintCount() const { return static_cast<int>(entries_.size()); }
  /// \brief True when there are as many equations as coordinates.
  bool determined() const { return rows_ == coordinates() && !bodies_.empty(); }
  /// \brief The name of body \p k ("ground" for -1).
  const std::string& bodyName(int k) const {
    static const std::string g = "ground";
    return k < 0 ? g : bodies_.at(static_cast<std::size_t>(k)).name;
  }
  /// \brief The Euler sequence of body \p k.
  EulerAxes sequence(int k) const { return bodies_.at(static_cast<std::size_t>(k)).sequence; }
  /// \brief The kind of constraint \p k ("Revolute").
  const char* kind(int k) const { return entries_.at(static_cast<std::size_t>(k)).kernel->kind; }
  /// \brief The name of constraint \p k ("" when it has none).
  const std::string& name(int k) const { return entries_.at(static_cast<std::size_t>(k)).name; }
  /// \brief The number of the constraint named \p name, or -1 when none is.
  int findConstraint(const std::string& name) const {
    for (std::size_t k = 0; k < entries_.size(); ++k)
      if (entries_[k].name == name) return static_cast<int>(k);
    return -1;
  }
  /// \brief The bodies of constraint \p k (-1: Ground).
  std::pair<int, int> bodiesOf(int k) const {
    const Entry& e = entries_.at(static_cast<std::size_t>(k));
    return {e.bodyI, e.bodyJ};
  }
  /// \brief The first row of constraint \p k (the equation count for k = constraintCount()).
  int rowOffset(int k) const {
    return k == constraintCount() ? rows_ : entries_.at(static_cast<std::size_t>(k)).slot.row;
  }
  /// \brief True when constraint \p k is a driver.
  bool isDriver(int k) const { return entries_.at(static_cast<std::size_t>(k)).kernel->isDriver; }
  /// \brief The shape of constraint \p k when it is one of type \p S, else null.
  template <class S>
  const S* shape(int k) const {
    using K = detail::ShapeKernel<S, detail::AnySequenceBody, detail::AnySequenceBody>;
    const Entry& e = entries_.at(static_cast<std::size_t>(k));
    return e.kernel == &detail::RuntimeKernelOf<K>::kTable ? static_cast<const S*>(e.object.get()) : nullptr;
  }

  /// \brief The entry-level pattern of \f$\Phi_q\f$, row by row (as System::kJacobianEntries).
  const std::vector<JacobianEntry>& jacobianEntries() const { return pattern_; }

  /// \brief The index of the constraint that owns equation \p row (-1 outside).
  int constraintOfRow(int row) const {
    if (row < 0 || row >= rows_) return -1;
    const auto it = std::upper_bound(entries_.begin(), entries_.end(), row,
                                     [](int r, const Entry& e) { return r < e.slot.row; });
    return static_cast<int>(it - entries_.begin()) - 1;
  }
  /// \brief "Revolute 'boom pin' (ground - boom)": the label of constraint \p k.
  std::string label(int k) const {
    const Entry& e = entries_.at(static_cast<std::size_t>(k));
    std::string s = e.kernel->kind;
    if (!e.name.empty()) s += " '" + e.name + "'";
    return s + " (" + bodyName(e.bodyI) + " - " + bodyName(e.bodyJ) + ")";
  }
  /// \brief "Revolute 'boom pin' (ground - boom), equation 4 of 5 (dot-1 f_i.h_j)".
  std::string describeEquation(int row) const {
    const int k = constraintOfRow(row);
    if (k < 0) return "no equation";
    const Entry& e = entries_[static_cast<std::size_t>(k)];
    return detail::equationLabel(label(k), row - e.slot.row, e.kernel->equations,
                                 e.kernel->equationName(row - e.slot.row));
  }
  /// \brief "boom phi3": coordinate \p index of q.
  std::string describeCoordinate(int index) const {
    static const char* const names[] = {"x", "y", "z", "phi1", "phi2", "phi3"};
    if (index < 0 || index >= coordinates()) return "no coordinate";
    return bodyName(index / 6) + " " + names[index % 6];
  }

  /// \brief Evaluates the position-level quantities that \p flags asks for at (q, t) (as System::evaluate).
  /// \throws EvaluationError naming the constraint and t when one cannot be evaluated
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, double t, unsigned flags, Data& data) const {
    setPositions(q, data);
    evaluateAll(t, flags & ~unsigned(kEvalGamma), data);
  }
  /// \brief Evaluates everything \p flags asks for, \f$\gamma\f$ included, at (q, qd, t).
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd, double t,
                unsigned flags, Data& data) const {
    setPositions(q, data);
    setVelocities(qd, data);
    evaluateAll(t, flags, data);
  }
  /// \brief evaluate() at a \p q close to the last one (System::evaluateNear).
  void evaluateNear(const Eigen::Ref<const Eigen::VectorXd>& q, double t, unsigned flags, Data& data) const {
    for (std::size_t b = 0; b < bodies_.size(); ++b) bodies_[b].ops->near(data.bodies[b], q.data() + 6 * b);
    evaluateAll(t, flags & ~unsigned(kEvalGamma), data);
  }
  /// \brief Sets the position-level state of every body from q.
  void setPositions(const Eigen::Ref<const Eigen::VectorXd>& q, Data& data) const {
    for (std::size_t b = 0; b < bodies_.size(); ++b) bodies_[b].ops->position(data.bodies[b], q.data() + 6 * b);
  }
  /// \brief Sets the velocity-level state of every body from qd; call after setPositions.
  void setVelocities(const Eigen::Ref<const Eigen::VectorXd>& qd, Data& data) const {
    for (std::size_t b = 0; b < bodies_.size(); ++b) bodies_[b].ops->velocity(data.bodies[b], qd.data() + 6 * b);
  }
  /// \brief \f$|\det G|\f$ of body \p b at Euler angles \p angles: how far they are from the
  ///        sequence's singularity (EulerSequence::singularityMeasure).
  /// \brief Why the converged pose in \p data (its body states) at \p t is not the one asked for: a
  ///        rotation driver on its equation's other root; "" when it is (System::wrongRoot).
  std::string wrongRoot(const Data& data, double t) const {
    static const BodyState kGround{};
    for (std::size_t k = 0; k < entries_.size(); ++k) {
      const Entry& e = entries_[k];
      if (!e.kernel->rootCosine) continue;
      const BodyState& bi = e.bodyI < 0 ? kGround : data.bodies[static_cast<std::size_t>(e.bodyI)];
      const BodyState& bj = e.bodyJ < 0 ? kGround : data.bodies[static_cast<std::size_t>(e.bodyJ)];
      const double c = e.kernel->rootCosine(e.object.get(), bi, bj, t, data.inputs);
      if (c < 0.0)
        return detail::wrongRootMessage(label(static_cast<int>(k)), e.kernel->drivenValue(e.object.get(), t, data.inputs), c);
    }
    return {};
  }
  double singularityMeasure(int b, const Vec3& angles) const {
    return bodies_.at(static_cast<std::size_t>(b)).ops->singularityMeasure(angles);
  }
  /// \brief The global rotation matrix of every body at \p q.
  std::vector<Mat3> rotations(const Eigen::VectorXd& q) const {
    std::vector<Mat3> a;
    for (std::size_t b = 0; b < bodies_.size(); ++b) a.push_back(bodies_[b].ops->rotation(q.segment<3>(6 * b + 3)));
    return a;
  }
  /// \brief Evaluates what \p flags asks for at the body states already in \p data.
  void evaluateAt(double t, unsigned flags, Data& data) const { evaluateAll(t, flags, data); }

  /// \brief What KinematicSolver reaches the system through.
  /// \throws ModelError when the system is not kinematically determined, with the counts
  const detail::SystemTable& table() const {
    if (!determined()) throw ModelError(countsMessage());
    refreshTable();
    return table_;
  }

  /// \brief "11 bodies (66 coordinates), 66 equations (61 of joints, 5 of drivers)".
  std::string counts() const {
    std::ostringstream s;
    s << bodyCount() << (bodyCount() == 1 ? " body (" : " bodies (") << coordinates() << " coordinates), " << rows_
      << " equations (" << rows_ - driverRows_ << " of joints, " << driverRows_ << " of drivers)";
    return s.str();
  }

 private:
  static constexpr int kNoBody = -2;
  struct BodyInfo {
    std::string name;
    EulerAxes sequence;
    const detail::SequenceOps* ops;
  };
  struct Entry {
    std::shared_ptr<const void> object;  // the shape (or constraint), never modified
    const detail::RuntimeKernelTable* kernel;
    int bodyI, bodyJ;
    std::string name;
    detail::RuntimeSlot slot;
  };

  void refreshTable() const {
    table_.size = coordinates();
    table_.pattern = detail::PatternSpan{pattern_.data(), pattern_.size()};
  }

  int findBody(const std::string& name) const {
    for (std::size_t k = 0; k < bodies_.size(); ++k)
      if (bodies_[k].name == name) return static_cast<int>(k);
    return kNoBody;
  }

  std::string countsMessage() const {
    std::string s = "mbkin::RuntimeSystem: the system is not kinematically determined: " + counts();
    if (bodies_.empty()) return s + "; add bodies";
    const int d = coordinates() - rows_;
    return s + (d > 0 ? "; " + std::to_string(d) + " more equation(s) are needed (a driver per degree of freedom)"
                      : "; " + std::to_string(-d) +
                            " equation(s) too many (a redundant joint set: see mbkin/analysis/redundancy.hpp)");
  }

  template <class B>
  void checkSequence(BodyRef r, const std::string& label) const {
    if constexpr (kIsGround<B>) {
      if (r.index != -1)
        throw ModelError("mbkin::RuntimeSystem: " + label + " is on Ground, not on '" + bodyName(r.index) + "'");
    } else {
      if (r.index < 0 || r.index >= bodyCount())
        throw ModelError("mbkin::RuntimeSystem: " + label + ": its body is not a moving body of the system");
      if (bodies_[static_cast<std::size_t>(r.index)].sequence != EulerAxes::of<typename B::Sequence>())
        throw ModelError("mbkin::RuntimeSystem: " + label + " is written for " +
                         EulerAxes::of<typename B::Sequence>().name() + " angles, body '" + bodyName(r.index) +
                         "' has " + bodies_[static_cast<std::size_t>(r.index)].sequence.name());
    }
  }

  int push(std::shared_ptr<const void> object, const detail::RuntimeKernelTable* kernel, BodyRef i, BodyRef j,
           std::string name) {
    const std::string what = std::string(kernel->kind) + (name.empty() ? "" : " '" + name + "'");
    for (BodyRef b : {i, j})
      if (b.index < -1 || b.index >= bodyCount())
        throw ModelError("mbkin::RuntimeSystem: " + what + ": body number " + std::to_string(b.index) +
                         " is not a body of the system (" + std::to_string(bodyCount()) + " bodies, and ground)");
    if (i.index == j.index)
      throw ModelError("mbkin::RuntimeSystem: " + what + " joins " + bodyName(i.index) +
                       " to itself: its two bodies must differ");
    Entry e{std::move(object), kernel, i.index, j.index, std::move(name), {}};
    e.slot.row = rows_;
    e.slot.entry = static_cast<int>(pattern_.size());
    e.slot.colI = i.index < 0 ? -1 : 6 * i.index;
    e.slot.colJ = j.index < 0 ? -1 : 6 * j.index;
    for (int k = 0; k < kernel->equations; ++k)
      for (int c = 0; c < 6; ++c) {
        if (e.slot.colI >= 0 && ((kernel->maskI(k) >> c) & 1u)) pattern_.push_back({rows_ + k, e.slot.colI + c});
        if (e.slot.colJ >= 0 && ((kernel->maskJ(k) >> c) & 1u)) pattern_.push_back({rows_ + k, e.slot.colJ + c});
      }
    rows_ += kernel->equations;
    if (kernel->isDriver) driverRows_ += kernel->equations;
    entries_.push_back(std::move(e));
    return constraintCount() - 1;
  }

  // The four kernels as System::evaluateAll chooses them.
  void evaluateAll(double t, unsigned flags, Data& data) const {
    constexpr unsigned kDense = kEvalPhi | kEvalJacobian | kEvalNu;
    constexpr unsigned kTargets = kEvalPhi | kEvalJacobianTargets | kEvalNu;
    using T = detail::RuntimeKernelTable;
    switch (flags) {
      case kEvalPhi: return run(&T::phi, t, data);
      case kEvalGamma: return run(&T::gamma, t, data);
      case kDense: return run(&T::dense, t, data);
      case kTargets: return run(&T::targets, t, data);
      default: break;
    }
    const unsigned position = flags & ~unsigned(kEvalGamma);
    if (position == kEvalPhi)
      run(&T::phi, t, data);
    else if (position & kEvalJacobianTargets)
      run(&T::targets, t, data);
    else if (position != 0u)
      run(&T::dense, t, data);
    if (flags & kEvalGamma) run(&T::gamma, t, data);
  }
  void run(detail::RuntimeEvaluation detail::RuntimeKernelTable::*which, double t, Data& data) const {
    static const BodyState kGround{};
    for (std::size_t k = 0; k < entries_.size(); ++k) {
      const Entry& e = entries_[k];
      const BodyState& bi = e.bodyI < 0 ? kGround : data.bodies[static_cast<std::size_t>(e.bodyI)];
      const BodyState& bj = e.bodyJ < 0 ? kGround : data.bodies[static_cast<std::size_t>(e.bodyJ)];
      try {
        (e.kernel->*which)(e.object.get(), bi, bj, t, data, e.slot);
      } catch (const std::exception& x) {
        rethrowWithLabel(static_cast<int>(k), x, t);
      } catch (...) {
        rethrowWithLabel(static_cast<int>(k), detail::NonStandardException(), t);
      }
    }
  }
  [[noreturn]] MBKIN_NOINLINE void rethrowWithLabel(int k, const std::exception& e, double t) const {
    std::ostringstream msg;
    msg << label(k) << " at t = " << t << " s: " << e.what();
    throw EvaluationError(k, msg.str());
  }

  std::vector<BodyInfo> bodies_;
  std::vector<Entry> entries_;
  std::vector<JacobianEntry> pattern_;
  int rows_ = 0;
  int driverRows_ = 0;
  mutable detail::SystemTable table_{0,
                                     {},
                                     &tableEvaluate,
                                     &tableEvaluateAt,
                                     &tableSetVelocities,
                                     &tableDescribeEquation,
                                     &tableDescribeCoordinate,
                                     &tableWrongRoot,
                                     &tableDrivenValue};

  static void tableEvaluate(const void* s, const Eigen::VectorXd& q, const Eigen::VectorXd* qd, double t,
                            unsigned flags, bool near, SystemBuffers& d) {
    const auto& sys = *static_cast<const RuntimeSystem*>(s);
    auto& data = static_cast<Data&>(d);
    if (qd)
      sys.evaluate(q, *qd, t, flags, data);
    else if (near)
      sys.evaluateNear(q, t, flags, data);
    else
      sys.evaluate(q, t, flags, data);
  }
  static double tableDrivenValue(const void* s, int row, double t, const detail::InputFrame* inputs) {
    const auto& sys = *static_cast<const RuntimeSystem*>(s);
    if (row < 0 || row >= sys.rows_) return std::numeric_limits<double>::quiet_NaN();
    const Entry& e = sys.entries_[static_cast<std::size_t>(sys.constraintOfRow(row))];
    if (!e.kernel->drivenValue) return std::numeric_limits<double>::quiet_NaN();
    return e.kernel->drivenValue(e.object.get(), t, inputs);
  }
  static std::string tableWrongRoot(const void* s, const SystemBuffers& d, double t) {
    return static_cast<const RuntimeSystem*>(s)->wrongRoot(static_cast<const Data&>(d), t);
  }
  static void tableEvaluateAt(const void* s, double t, unsigned flags, SystemBuffers& d) {
    static_cast<const RuntimeSystem*>(s)->evaluateAt(t, flags, static_cast<Data&>(d));
  }
  static void tableSetVelocities(const void* s, const Eigen::VectorXd& qd, SystemBuffers& d) {
    static_cast<const RuntimeSystem*>(s)->setVelocities(qd, static_cast<Data&>(d));
  }
  static std::string tableDescribeEquation(const void* s, int row) {
    return static_cast<const RuntimeSystem*>(s)->describeEquation(row);
  }
  static std::string tableDescribeCoordinate(const void* s, int index) {
    return static_cast<const RuntimeSystem*>(s)->describeCoordinate(index);
  }
};

namespace detail {
template <class Sys, std::size_t... Ids>
void addBodiesOf(RuntimeSystem& r, std::index_sequence<Ids...>) {
  (r.addBody("body " + std::to_string(Ids), EulerAxes::of<typename Sys::template SequenceOf<static_cast<int>(Ids)>>()),
   ...);
}
template <class Sys, std::size_t... Ks>
void addConstraintsOf(RuntimeSystem& r, const Sys& sys, std::index_sequence<Ks...>) {
  (r.addConstraint(sys.template constraint<Ks>(),
                   RuntimeSystem::BodyRef{std::decay_t<decltype(sys.template constraint<Ks>())>::BodyI::kId},
                   RuntimeSystem::BodyRef{std::decay_t<decltype(sys.template constraint<Ks>())>::BodyJ::kId}),
   ...);
}
}  // namespace detail

namespace detail {
/// \brief SystemFacts (system.hpp) of a RuntimeSystem: its numbers, for the analysis tools.
template <>
struct SystemFacts<RuntimeSystem> {
  static int bodies(const RuntimeSystem& s) { return s.bodyCount(); }
  static int coordinates(const RuntimeSystem& s) { return s.coordinates(); }
  static int equations(const RuntimeSystem& s) { return s.equations(); }
  static int driverEquations(const RuntimeSystem& s) { return s.driverEquations(); }
  static int constraintCount(const RuntimeSystem& s) { return s.constraintCount(); }
  static int rowOffset(const RuntimeSystem& s, int k) { return s.rowOffset(k); }
  static int constraintOfRow(const RuntimeSystem& s, int row) { return s.constraintOfRow(row); }
  static bool isDriver(const RuntimeSystem& s, int k) { return s.isDriver(k); }
  static RuntimeSystem::Data data(const RuntimeSystem& s) { return RuntimeSystem::Data(s); }
  static std::string describeCoordinate(const RuntimeSystem& s, int index) { return s.describeCoordinate(index); }
  static std::vector<Mat3> rotations(const RuntimeSystem& s, const Eigen::VectorXd& q) { return s.rotations(q); }
  static EulerAxes sequence(const RuntimeSystem& s, int b) { return s.sequence(b); }
  static double singularityMeasure(const RuntimeSystem& s, int b, const Vec3& angles) {
    return s.singularityMeasure(b, angles);
  }
};
}  // namespace detail

/// \brief The RuntimeSystem of compile-time system \p sys: bodies "body 0", "body 1", ... with their
///        sequences, and every constraint with its shape (or, written by hand, itself) and name, in
///        row order. Its rows are the same numbers as \p sys's, and so are its labels.
template <class... Cs>
RuntimeSystem toRuntimeSystem(const System<Cs...>& sys) {
  using Sys = System<Cs...>;
  RuntimeSystem r;
  detail::addBodiesOf<Sys>(r, std::make_index_sequence<static_cast<std::size_t>(Sys::kBodies)>{});
  detail::addConstraintsOf(r, sys, std::index_sequence_for<Cs...>{});
  return r;
}


}  // namespace mbkin
