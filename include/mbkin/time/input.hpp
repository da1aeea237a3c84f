#pragma once
/// \file
/// \brief Driver values given directly, pose by pose: the time function Input, which reads the value
///        of its slot from the input frame of the pose being solved (set by KinematicSolver::setInputs
///        or by a batch solve).
///
/// A driver is a function of time, \f$\Phi^D(q, t) = 0\f$. For a batch of independent poses the
/// natural inputs are often the driver values themselves (three cylinder lengths per pose over a
/// grid, say), not times. A system built with `input(k)` as the time function of a driver takes
/// slot k of the pose's inputs as the driver's value (and its rates, when given); time plays no part.
///
/// The inputs travel as a plain argument: the evaluation workspace (SystemData::inputs) points at
/// the pose's InputFrame, the described constraints hand it to their shape's drive(t, inputs), and
/// the drivers call their time function through detail::valueAt(f, t, inputs), which passes the
/// frame to a time function that takes one (Input) and calls every other one as f(t). No state
/// outside the workspace is read, so solvers on different threads never see each other's inputs.

#include <string>
#include <type_traits>

#include "../core/error.hpp"
#include "time_functions.hpp"

namespace mbkin {

/// \brief Thrown when an Input is evaluated for a pose whose inputs have no value for its slot
///        (the system reads more slots than the batch gives). An mbkin::Error, not a ModelError:
///        the system is well built, the inputs handed to the solve do not fit it. Inside a system
///        evaluation it arrives wrapped in an EvaluationError that names the driver; the batch
///        solvers report that pose as Status::InvalidInput.
class InputError : public Error {
 public:
  using Error::Error;
};

namespace detail {

/// \brief The input values of one pose: \p count slots of value, rate and second rate (rates and
///        accelerations may be null: zero). The arrays belong to the caller.
struct InputFrame {
  const double* values = nullptr;         ///< value of each slot
  const double* rates = nullptr;          ///< first time derivative of each slot, or null
  const double* accelerations = nullptr;  ///< second time derivative of each slot, or null
  int count = 0;                          ///< number of slots
};

/// \brief True when the time function \p F reads the pose's inputs: callable as
///        `TimeValue f(double t, const InputFrame* inputs) const`.
template <class F>
inline constexpr bool kReadsInputs = std::is_invocable_r_v<TimeValue, const F&, double, const InputFrame*>;

/// \brief The value of time function \p f at \p t for the pose whose inputs are \p inputs (null:
///        none): `f(t, inputs)` for a time function that reads inputs (Input), `f(t)` for any other.
template <class F>
TimeValue valueAt(const F& f, double t, const InputFrame* inputs) {
  if constexpr (kReadsInputs<F>) {
    return f(t, inputs);
  } else {
    (void)inputs;
    return f(t);
  }
}

}  // namespace detail

/// \brief A time function whose value is slot \p k of the current pose's inputs (see BatchInputs::inputs
///        and KinematicSolver::setInputs), with the slot's rate and second rate when they are given
///        (zero otherwise).
///
/// Evaluated without inputs (no frame: a solver without setInputs, an analysis tool with a workspace
/// of its own, a call as f(t)) it returns its fallback value, a constant. A pose whose inputs have
/// fewer slots makes the evaluation fail with a message naming the slot; the solvers report it as
/// Status::InvalidInput for that pose alone.
class Input {
 public:
  /// \param slot the input slot (0-based), \param fallback the value without inputs
  /// \throws ModelError when \p slot is negative
  explicit Input(int slot, TimeValue fallback = {}) : slot_(slot), fallback_(fallback) {
    if (slot < 0) throw ModelError("mbkin::input: the slot must be 0 or more, but is " + std::to_string(slot));
  }

  /// \brief The slot's value, rate and second rate in \p inputs; the fallback when \p inputs is
  ///        null. \p t plays no part.
  /// \throws InputError when \p inputs has no slot of this number
  TimeValue operator()(double /*t*/, const detail::InputFrame* inputs) const {
    if (!inputs) return fallback_;
    if (slot_ >= inputs->count)
      throw InputError("mbkin::Input: input slot " + std::to_string(slot_) + " is not given: the pose has " +
                       std::to_string(inputs->count) + " input values");
    return TimeValue{inputs->values[slot_], inputs->rates ? inputs->rates[slot_] : 0.0,
                     inputs->accelerations ? inputs->accelerations[slot_] : 0.0};
  }
  /// \brief The fallback value: a call as f(t) carries no inputs.
  TimeValue operator()(double /*t*/) const { return fallback_; }
  /// \brief The slot number.
  int slot() const { return slot_; }
  /// \brief The value (with rates) used when the pose has no inputs.
  const TimeValue& fallback() const { return fallback_; }

 private:
  int slot_;
  TimeValue fallback_;
};

/// \brief The time function Input: the driver's value is slot \p slot of each pose's inputs;
///        \p fallback without inputs.
inline Input input(int slot, double fallback = 0.0) { return Input(slot, TimeValue{fallback, 0.0, 0.0}); }

}  // namespace mbkin
