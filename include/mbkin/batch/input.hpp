#pragma once
/// \file
/// \brief Driver values given directly, pose by pose: the time function Input, which reads the value
///        of its slot from the pose being solved (set by a batch solve or by an InputScope).
///
/// A driver is a function of time, \f$\Phi^D(q, t) = 0\f$. For a batch of independent poses the
/// natural inputs are often the driver values themselves (three cylinder lengths per pose over a
/// grid, say), not times. A system built with `input(k)` as the time function of a driver takes
/// slot k of the pose's inputs as the driver's value (and its rates, when given); time plays no part.

#include <string>

#include "../core/error.hpp"
#include "../time/time_functions.hpp"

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

/// \brief The input values of the pose being solved on this thread: \p count slots of value, rate and
///        second rate (rates and accelerations may be null: zero).
struct InputFrame {
  const double* values = nullptr;         ///< value of each slot
  const double* rates = nullptr;          ///< first time derivative of each slot, or null
  const double* accelerations = nullptr;  ///< second time derivative of each slot, or null
  int count = 0;                          ///< number of slots
};

/// \brief This thread's current frame (null outside any batch solve or InputScope).
///
/// Ambient state, on purpose: an Input is reached only as a time function, called f(t) by its
/// driver from inside the constraint evaluation (System::evaluate -> constraint.evaluate(bi, bj, t,
/// ...) -> f(t)), and nothing but t travels down that path. One system (and so one Input) serves
/// all the worker threads of a batch, so the frame cannot live in the Input either. Passing the
/// values as an argument needs that evaluation path to carry them: an evaluation point (t and the
/// pose's input frame) in place of t in System::evaluate, the constraints' evaluate() and the
/// drivers' call of their time function, with f(t) kept for time functions that ignore inputs.
inline const InputFrame*& currentInputFrame() {
  thread_local const InputFrame* frame = nullptr;
  return frame;
}

}  // namespace detail

/// \brief Makes \p values (and optionally \p rates, \p accelerations) the inputs that Input time
///        functions read on this thread, for as long as the scope lives; restores the previous ones.
///
/// The batch solvers set one per pose themselves; use an InputScope to solve one pose of an
/// input-driven system with a plain KinematicSolver. The arrays must outlive the scope.
class InputScope {
 public:
  /// \param values \p count slot values, \param rates their rates (or null), \param accelerations
  ///        their second rates (or null)
  InputScope(const double* values, int count, const double* rates = nullptr, const double* accelerations = nullptr)
      : frame_{values, rates, accelerations, count}, previous_(detail::currentInputFrame()) {
    detail::currentInputFrame() = &frame_;
  }
  ~InputScope() { detail::currentInputFrame() = previous_; }
  InputScope(const InputScope&) = delete;
  InputScope& operator=(const InputScope&) = delete;

 private:
  detail::InputFrame frame_;
  const detail::InputFrame* previous_;
};

/// \brief A time function whose value is slot \p k of the current pose's inputs (see BatchInputs::inputs),
///        with the slot's rate and second rate when the batch gives them (zero otherwise).
///
/// Outside a batch solve or an InputScope it returns its fallback value (constant). A pose whose
/// inputs have fewer slots makes the evaluation fail with a message naming the slot; the solvers
/// report it as Status::InvalidInput for that pose alone.
class Input {
 public:
  /// \param slot the input slot (0-based), \param fallback the value outside any batch
  /// \throws ModelError when \p slot is negative
  explicit Input(int slot, TimeValue fallback = {}) : slot_(slot), fallback_(fallback) {
    if (slot < 0) throw ModelError("mbkin::input: the slot must be 0 or more, but is " + std::to_string(slot));
  }

  /// \brief The slot's value, rate and second rate for the pose being solved; \p t plays no part.
  /// \throws InputError when the pose's inputs have no slot of this number
  TimeValue operator()(double /*t*/) const {
    const detail::InputFrame* f = detail::currentInputFrame();
    if (!f) return fallback_;
    if (slot_ >= f->count)
      throw InputError("mbkin::Input: input slot " + std::to_string(slot_) + " is not given: the pose has " +
                       std::to_string(f->count) + " input values");
    return TimeValue{f->values[slot_], f->rates ? f->rates[slot_] : 0.0,
                     f->accelerations ? f->accelerations[slot_] : 0.0};
  }
  /// \brief The slot number.
  int slot() const { return slot_; }

 private:
  int slot_;
  TimeValue fallback_;
};

/// \brief The time function Input: the driver's value is slot \p slot of each pose's inputs;
///        \p fallback outside a batch.
inline Input input(int slot, double fallback = 0.0) { return Input(slot, TimeValue{fallback, 0.0, 0.0}); }

}  // namespace mbkin
