#pragma once
/// \file
/// \brief The exceptions mbkin throws: one base, mbkin::Error, so that `catch (const mbkin::Error&)`
///        catches everything the library throws, and ModelError for every fault in a model's data.

#include <stdexcept>
#include <string>

namespace mbkin {

/// \brief The base of every exception mbkin throws (it is a std::runtime_error, so a plain
///        `catch (const std::exception&)` sees it too).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// \brief A model cannot be built from the data it was given (a zero-length axis, a NaN point, a
///        time function with knots out of order ...); thrown by constructors and factories, never
///        by a solve. The message names the type and the parameter at fault.
class ModelError : public Error {
 public:
  using Error::Error;
};

/// \brief A constraint cannot be evaluated where it was asked to be: a distance whose two points
///        coincide, a cylinder asked for a length outside its stroke. Thrown by a constraint's
///        evaluate(); System::evaluate wraps it into an EvaluationError that names the constraint
///        and the time, which the solvers report as a status.
class DomainError : public Error {
 public:
  using Error::Error;
};

}  // namespace mbkin
