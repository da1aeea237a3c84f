#pragma once

/// \file
/// \brief Time functions for kinematic drivers.
///
/// A driver constraint Phi^D(q, t) = q_i - f(t) = 0 enters the velocity and
/// acceleration equations through f'(t) and f''(t) (Haug 1989).
/// Finite-difference derivatives would pollute the solver with truncation
/// error, so every time function here returns its value and its first and
/// second derivatives in closed form.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <limits>
#include <locale>
#include <sstream>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "../core/config.hpp"
#include "../core/error.hpp"

namespace mbkin {

/// \brief Value of a time function together with its exact time derivatives.
struct TimeValue {
  double f = 0.0;    ///< \brief Value f(t).
  double df = 0.0;   ///< \brief First time derivative f'(t).
  double ddf = 0.0;  ///< \brief Second time derivative f''(t).
};

/// \brief Thrown when a time function is evaluated at a time where it is not
/// defined: a non-finite time, or a time outside a spline's knot range.
///
/// An mbkin::Error, not a ModelError: the function is well built, the time it
/// was asked for is at fault. Inside a system evaluation it arrives wrapped in
/// an EvaluationError that names the driver; the solvers report that as a status.
class TimeRangeError : public Error {
 public:
  /// \brief Creates the error.
  /// \param message Text that names the offending time and the valid range.
  explicit TimeRangeError(const std::string& message) : Error(message) {}
};

namespace detail {

/// \brief Formats a double with the fewest significant digits that still
/// round-trip, so messages read "2" rather than "2.0000000000000000" yet never
/// hide the difference between two nearly equal knots.
/// \param x Number to format.
/// \return The formatted number; "nan", "inf" or "-inf" for non-finite input.
MBKIN_NOINLINE inline std::string formatNumber(double x) {
  if (std::isnan(x)) {
    return "nan";
  }
  if (std::isinf(x)) {
    return x > 0.0 ? "inf" : "-inf";
  }
  std::string text;
  for (int precision = 6; precision <= std::numeric_limits<double>::max_digits10; ++precision) {
    std::ostringstream out;
    // The classic locale keeps the decimal point a '.', whatever the user set.
    out.imbue(std::locale::classic());
    out.precision(precision);
    out << x;
    text = out.str();
    std::istringstream in(text);
    in.imbue(std::locale::classic());
    double parsed = 0.0;
    in >> parsed;
    if (parsed == x) {
      break;
    }
  }
  return text;
}

/// \brief Rejects a non-finite construction parameter.
/// \param where Name of the user-facing factory, e.g. "mbkin::harmonic".
/// \param name Name of the parameter as it appears in the factory signature.
/// \param value Value to check.
/// \throws ModelError if value is NaN or infinite.
inline void requireFiniteParameter(const char* where, const char* name, double value) {
  if (!std::isfinite(value)) {
    throw ModelError(std::string(where) + ": parameter '" + name +
                     "' must be finite, but is " + formatNumber(value));
  }
}

/// \brief Rejects a non-finite evaluation time.
/// \param where Name of the time-function type, e.g. "mbkin::Harmonic".
/// \param t Time to check.
/// \throws TimeRangeError if t is NaN or infinite.
[[noreturn]] MBKIN_NOINLINE inline void throwNonFiniteTime(const char* where, double t) {
  throw TimeRangeError(std::string(where) + ": time t must be finite, but is " + formatNumber(t));
}
inline void requireFiniteTime(const char* where, double t) {
  if (!std::isfinite(t)) throwNonFiniteTime(where, t);
}

/// \brief Primary template of the time-function detector: not a time function.
/// \tparam T Candidate type.
template <class T, class = void>
struct IsTimeFunction : std::false_type {};

/// \brief Detector specialisation for types callable as f(double) on a const
/// object; a time function only if the result is exactly TimeValue.
/// \tparam T Candidate type.
template <class T>
struct IsTimeFunction<T, std::void_t<decltype(std::declval<const T&>()(std::declval<double>()))>>
    : std::is_same<decltype(std::declval<const T&>()(std::declval<double>())), TimeValue> {};

/// \brief Primary template: the decayed result of calling a const F with a
/// double, or void when F cannot be called that way.
/// \tparam F Callable type.
template <class F, class = void>
struct UserResult {
  using Type = void;  ///< \brief void: F is not callable as f(double) const.
};

/// \brief Specialisation for callables that accept a double on a const object.
/// \tparam F Callable type.
template <class F>
struct UserResult<F, std::enable_if_t<std::is_invocable_v<const F&, double>>> {
  using Type = std::decay_t<std::invoke_result_t<const F&, double>>;  ///< \brief Decayed result.
};

/// \brief True for the result types UserFunction knows how to convert.
/// \tparam R Decayed result type of the user callable.
template <class R>
inline constexpr bool kIsUserResult = std::is_same_v<R, TimeValue> ||
                                      std::is_same_v<R, std::array<double, 3>> ||
                                      std::is_same_v<R, std::tuple<double, double, double>>;

}  // namespace detail

/// \brief True for every type usable as a time function, i.e. every T with a
/// member or call operator `TimeValue operator()(double) const`.
///
/// A plain lambda that returns TimeValue qualifies too; lambdas returning
/// std::array or std::tuple must first be wrapped with timeFunction().
/// \tparam T Candidate type.
template <class T>
inline constexpr bool kIsTimeFunction = detail::IsTimeFunction<T>::value;

/// \brief Constant time function f(t) = c; drives a coordinate to a fixed value.
class Constant {
 public:
  /// \brief Creates f(t) = c.
  /// \param c Constant value.
  /// \throws ModelError if c is not finite.
  explicit Constant(double c) : c_(c) { detail::requireFiniteParameter("mbkin::constant", "c", c); }

  /// \brief Evaluates the function.
  /// \param t Time.
  /// \return {c, 0, 0}.
  /// \throws TimeRangeError if t is not finite.
  TimeValue operator()(double t) const {
    detail::requireFiniteTime("mbkin::Constant", t);
    return TimeValue{c_, 0.0, 0.0};
  }

  /// \brief The constant c (for writing a model out).
  double value() const { return c_; }

 private:
  double c_;
};

/// \brief Linear time function f(t) = f0 + rate * t, e.g. a crank turning at
/// constant angular velocity.
class Linear {
 public:
  /// \brief Creates f(t) = f0 + rate * t.
  /// \param f0 Value at t = 0.
  /// \param rate Constant slope df/dt.
  /// \throws ModelError if a parameter is not finite.
  Linear(double f0, double rate) : f0_(f0), rate_(rate) {
    detail::requireFiniteParameter("mbkin::linear", "f0", f0);
    detail::requireFiniteParameter("mbkin::linear", "rate", rate);
  }

  /// \brief Evaluates the function.
  /// \param t Time.
  /// \return {f0 + rate t, rate, 0}.
  /// \throws TimeRangeError if t is not finite.
  TimeValue operator()(double t) const {
    detail::requireFiniteTime("mbkin::Linear", t);
    return TimeValue{f0_ + rate_ * t, rate_, 0.0};
  }

  /// \brief f0 and the rate (for writing a model out).
  double f0() const { return f0_; }
  double rate() const { return rate_; }

 private:
  double f0_;
  double rate_;
};

/// \brief Polynomial time function f(t) = sum_k c_k t^k of any degree.
class Polynomial {
 public:
  /// \brief Creates the polynomial.
  /// \param coefficients c_0, c_1, ..., lowest degree first; at least one.
  /// \throws ModelError if coefficients is empty or has a
  ///         non-finite entry.
  explicit Polynomial(std::vector<double> coefficients) : coefficients_(std::move(coefficients)) {
    if (coefficients_.empty()) {
      throw ModelError(
          "mbkin::polynomial: needs at least one coefficient, but got none");
    }
    for (std::size_t k = 0; k < coefficients_.size(); ++k) {
      if (!std::isfinite(coefficients_[k])) {
        throw ModelError("mbkin::polynomial: parameter 'coefficients[" +
                         std::to_string(k) + "]' must be finite, but is " +
                         detail::formatNumber(coefficients_[k]));
      }
    }
  }

  /// \brief Evaluates the polynomial and its derivatives.
  /// \param t Time.
  /// \return {p(t), p'(t), p''(t)}.
  /// \throws TimeRangeError if t is not finite.
  TimeValue operator()(double t) const {
    detail::requireFiniteTime("mbkin::Polynomial", t);
    // Horner's scheme extended to derivatives: one pass, no powers of t, and
    // the same round-off behaviour as plain Horner for the value.
    double p = coefficients_.back();
    double dp = 0.0;
    double halfDdp = 0.0;
    for (std::size_t k = coefficients_.size() - 1; k-- > 0;) {
      halfDdp = halfDdp * t + dp;
      dp = dp * t + p;
      p = p * t + coefficients_[k];
    }
    return TimeValue{p, dp, 2.0 * halfDdp};
  }

  /// \brief c_0, c_1, ..., lowest degree first (for writing a model out).
  const std::vector<double>& coefficients() const { return coefficients_; }

 private:
  std::vector<double> coefficients_;
};

/// \brief Smooth step from (t0, f0) to (t1, f1) by the 3-4-5 polynomial
/// f0 + (f1 - f0)(10 s^3 - 15 s^4 + 6 s^5), s = (t - t0)/(t1 - t0).
///
/// The function is f0 before t0 and f1 after t1. Because f' and f'' vanish at
/// both ends the step is C2 continuous, so a driven mechanism starts and stops
/// without jumps in acceleration.
class SmoothStep {
 public:
  /// \brief Creates the step.
  /// \param t0 Start time of the transition.
  /// \param f0 Value up to t0.
  /// \param t1 End time of the transition; must exceed t0.
  /// \param f1 Value from t1 on.
  /// \throws ModelError if a parameter is not finite, if t1 <= t0,
  ///         or if t1 - t0 overflows.
  SmoothStep(double t0, double f0, double t1, double f1) : t0_(t0), f0_(f0), t1_(t1), f1_(f1) {
    const char* where = "mbkin::smoothStep";
    detail::requireFiniteParameter(where, "t0", t0);
    detail::requireFiniteParameter(where, "f0", f0);
    detail::requireFiniteParameter(where, "t1", t1);
    detail::requireFiniteParameter(where, "f1", f1);
    if (!(t1 > t0)) {
      throw ModelError(std::string(where) + ": t1 must be greater than t0, but t0 = " +
                       detail::formatNumber(t0) + " and t1 = " + detail::formatNumber(t1));
    }
    duration_ = t1 - t0;
    if (!std::isfinite(duration_)) {
      throw ModelError(std::string(where) + ": the duration t1 - t0 overflows (t0 = " +
                       detail::formatNumber(t0) + ", t1 = " + detail::formatNumber(t1) +
                       ")");
    }
  }

  /// \brief Evaluates the step.
  /// \param t Time.
  /// \return Value and exact derivatives; {f0, 0, 0} for t <= t0 and
  ///         {f1, 0, 0} for t >= t1.
  /// \throws TimeRangeError if t is not finite.
  TimeValue operator()(double t) const {
    detail::requireFiniteTime("mbkin::SmoothStep", t);
    // Returning the end values exactly (rather than evaluating the polynomial
    // at s = 0 or 1) keeps the plateaus free of round-off.
    if (t <= t0_) {
      return TimeValue{f0_, 0.0, 0.0};
    }
    if (t >= t1_) {
      return TimeValue{f1_, 0.0, 0.0};
    }
    const double s = (t - t0_) / duration_;
    const double rise = f1_ - f0_;
    const double u = 1.0 - s;
    const double shape = s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
    const double dShape = 30.0 * s * s * u * u;
    const double ddShape = 60.0 * s * u * (1.0 - 2.0 * s);
    return TimeValue{f0_ + rise * shape, rise * dShape / duration_,
                     rise * ddShape / (duration_ * duration_)};
  }

  /// \brief The step's parameters (for writing a model out).
  double t0() const { return t0_; }
  double f0() const { return f0_; }
  double t1() const { return t1_; }
  double f1() const { return f1_; }

 private:
  double t0_;
  double f0_;
  double t1_;
  double f1_;
  double duration_ = 1.0;
};

/// \brief Harmonic time function f(t) = offset + amplitude sin(omega t + phase).
class Harmonic {
 public:
  /// \brief Creates the harmonic function.
  /// \param amplitude Amplitude.
  /// \param omega Angular frequency in rad per unit time.
  /// \param phase Phase angle in rad.
  /// \param offset Mean value.
  /// \throws ModelError if a parameter is not finite.
  Harmonic(double amplitude, double omega, double phase, double offset)
      : amplitude_(amplitude), omega_(omega), phase_(phase), offset_(offset) {
    const char* where = "mbkin::harmonic";
    detail::requireFiniteParameter(where, "amplitude", amplitude);
    detail::requireFiniteParameter(where, "omega", omega);
    detail::requireFiniteParameter(where, "phase", phase);
    detail::requireFiniteParameter(where, "offset", offset);
  }

  /// \brief Evaluates the function.
  /// \param t Time.
  /// \return Value and exact derivatives.
  /// \throws TimeRangeError if t is not finite.
  TimeValue operator()(double t) const {
    detail::requireFiniteTime("mbkin::Harmonic", t);
    const double angle = omega_ * t + phase_;
    const double s = std::sin(angle);
    const double c = std::cos(angle);
    return TimeValue{offset_ + amplitude_ * s, amplitude_ * omega_ * c,
                     -amplitude_ * omega_ * omega_ * s};
  }

  /// \brief The parameters (for writing a model out).
  double amplitude() const { return amplitude_; }
  double omega() const { return omega_; }
  double phase() const { return phase_; }
  double offset() const { return offset_; }

 private:
  double amplitude_;
  double omega_;
  double phase_;
  double offset_;
};

/// \brief End conditions of a cubic spline.
class SplineEnd {
 public:
  /// \brief Natural ends: f'' = 0 at the first and the last knot.
  /// \return The end condition.
  static SplineEnd natural() { return SplineEnd(false, 0.0, 0.0); }

  /// \brief Clamped ends: prescribed slopes at the first and the last knot.
  ///
  /// The default slopes of 0 make a driven motion start and stop at rest.
  /// \param slope0 f' at the first knot.
  /// \param slope1 f' at the last knot.
  /// \return The end condition.
  /// \throws ModelError if a slope is not finite.
  static SplineEnd clamped(double slope0 = 0.0, double slope1 = 0.0) {
    detail::requireFiniteParameter("mbkin::SplineEnd::clamped", "slope0", slope0);
    detail::requireFiniteParameter("mbkin::SplineEnd::clamped", "slope1", slope1);
    return SplineEnd(true, slope0, slope1);
  }

  /// \brief Whether the ends are clamped (true) or natural (false).
  /// \return True for clamped ends.
  bool isClamped() const { return clamped_; }

  /// \brief Prescribed slope at the first knot; 0 for natural ends.
  /// \return The slope.
  double slope0() const { return slope0_; }

  /// \brief Prescribed slope at the last knot; 0 for natural ends.
  /// \return The slope.
  double slope1() const { return slope1_; }

 private:
  SplineEnd(bool clamped, double slope0, double slope1)
      : clamped_(clamped), slope0_(slope0), slope1_(slope1) {}

  bool clamped_;
  double slope0_;
  double slope1_;
};

/// \brief C2 cubic spline through waypoints (t_k, y_k), k = 0..n-1.
///
/// The second derivatives at the knots are solved for once at construction;
/// evaluation finds the interval by binary search and differentiates the
/// cubic piece exactly. With 2 knots a clamped spline is the cubic Hermite
/// segment and a natural spline the straight line through both points.
class CubicSpline {
 public:
  /// \brief Relative tolerance, as a fraction of the span t_last - t_first, by
  /// which an evaluation time may lie outside the knot range. It lets times
  /// computed as t0 + k * dt hit the end knots despite round-off.
  static constexpr double kRangeTolerance = 1e-12;

  /// \brief Builds the spline.
  /// \param times Knot times, strictly increasing, at least 2.
  /// \param values Values at the knots, same count as times.
  /// \param end End conditions; clamped with zero slopes by default.
  /// \throws ModelError if there are fewer than 2 knots, the sizes
  ///         differ, a time or value is not finite, the times are not
  ///         strictly increasing, the span overflows, or the data are so large
  ///         that the second derivatives overflow.
  CubicSpline(std::vector<double> times, std::vector<double> values,
              SplineEnd end = SplineEnd::clamped())
      : times_(std::move(times)), values_(std::move(values)), end_(end) {
    validate();
    solveSecondDerivatives(end);
  }

  /// \brief First knot time.
  /// \return t_0.
  double tBegin() const { return times_.front(); }

  /// \brief Last knot time.
  /// \return t_{n-1}.
  double tEnd() const { return times_.back(); }

  /// \brief Evaluates the spline.
  /// \param t Time in [tBegin(), tEnd()], widened by kRangeTolerance of the
  ///        span; within that margin the end pieces are extrapolated.
  /// \return Value and exact derivatives of the cubic piece containing t; at
  ///         an interior knot, the piece to its right (all agree there).
  /// \throws TimeRangeError if t is not finite or lies outside the range.
  TimeValue operator()(double t) const {
    detail::requireFiniteTime("mbkin::CubicSpline", t);
    const double margin = kRangeTolerance * (tEnd() - tBegin());
    if (t < tBegin() - margin || t > tEnd() + margin) {
      throw TimeRangeError("mbkin::CubicSpline: time t = " + detail::formatNumber(t) +
                           " is outside the spline range [" + detail::formatNumber(tBegin()) +
                           ", " + detail::formatNumber(tEnd()) + "]");
    }
    const std::size_t last = times_.size() - 1;
    const auto above = std::upper_bound(times_.begin(), times_.end(), t);
    std::size_t i = static_cast<std::size_t>(above - times_.begin());
    i = (i == 0) ? 0 : std::min(i - 1, last - 1);

    const double h = times_[i + 1] - times_[i];
    // At a knot a and b are exactly 1 and 0, so the spline reproduces y_k
    // without round-off.
    const double a = (times_[i + 1] - t) / h;
    const double b = (t - times_[i]) / h;
    const double m0 = secondDerivatives_[i];
    const double m1 = secondDerivatives_[i + 1];
    const double y0 = values_[i];
    const double y1 = values_[i + 1];
    const double f = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * (h * h) / 6.0;
    const double df = (y1 - y0) / h - (3.0 * a * a - 1.0) * h * m0 / 6.0 +
                      (3.0 * b * b - 1.0) * h * m1 / 6.0;
    const double ddf = a * m0 + b * m1;
    return TimeValue{f, df, ddf};
  }

  /// \brief The knot times, the values there and the end conditions (for writing a model out).
  const std::vector<double>& times() const { return times_; }
  const std::vector<double>& values() const { return values_; }
  const SplineEnd& end() const { return end_; }

 private:
  void validate() const {
    const std::string where = "mbkin::cubicSpline";
    if (times_.size() != values_.size()) {
      throw ModelError(where + ": times and values must have the same size, but there are " +
                       std::to_string(times_.size()) + " times and " +
                       std::to_string(values_.size()) + " values");
    }
    if (times_.size() < 2) {
      throw ModelError(where + ": needs at least 2 knots, but got " +
                       std::to_string(times_.size()));
    }
    for (std::size_t k = 0; k < times_.size(); ++k) {
      if (!std::isfinite(times_[k])) {
        throw ModelError(where + ": knot time t[" + std::to_string(k) +
                         "] must be finite, but is " + detail::formatNumber(times_[k]));
      }
      if (!std::isfinite(values_[k])) {
        throw ModelError(where + ": knot value y[" + std::to_string(k) +
                         "] must be finite, but is " + detail::formatNumber(values_[k]));
      }
    }
    for (std::size_t k = 1; k < times_.size(); ++k) {
      if (!(times_[k] > times_[k - 1])) {
        throw ModelError(
 where + ": knot times must be strictly increasing, but t[" + std::to_string(k) +
 "] = " + detail::formatNumber(times_[k]) + " follows t[" + std::to_string(k - 1) +
 "] = " + detail::formatNumber(times_[k - 1]));
      }
    }
    if (!std::isfinite(times_.back() - times_.front())) {
      throw ModelError(where + ": the knot span t[last] - t[0] overflows (t[0] = " +
                       detail::formatNumber(times_.front()) + ", t[last] = " +
                       detail::formatNumber(times_.back()) + ")");
    }
  }

  // Tridiagonal system for the knot second derivatives M_k (continuity of f'
  // at interior knots plus one end condition per side). Its matrix is strictly
  // diagonally dominant, so the Thomas algorithm needs no pivoting.
  void solveSecondDerivatives(const SplineEnd& end) {
    const std::size_t n = times_.size();
    std::vector<double> sub(n, 0.0);
    std::vector<double> diag(n, 1.0);
    std::vector<double> super(n, 0.0);
    std::vector<double> rhs(n, 0.0);

    const auto width = [this](std::size_t k) { return times_[k + 1] - times_[k]; };
    const auto slope = [this, &width](std::size_t k) {
      return (values_[k + 1] - values_[k]) / width(k);
    };

    for (std::size_t k = 1; k + 1 < n; ++k) {
      sub[k] = width(k - 1);
      diag[k] = 2.0 * (width(k - 1) + width(k));
      super[k] = width(k);
      rhs[k] = 6.0 * (slope(k) - slope(k - 1));
    }
    if (end.isClamped()) {
      diag[0] = 2.0 * width(0);
      super[0] = width(0);
      rhs[0] = 6.0 * (slope(0) - end.slope0());
      sub[n - 1] = width(n - 2);
      diag[n - 1] = 2.0 * width(n - 2);
      rhs[n - 1] = 6.0 * (end.slope1() - slope(n - 2));
    }
    // Natural ends keep the rows M_0 = 0 and M_{n-1} = 0 set up above.

    for (std::size_t k = 1; k < n; ++k) {
      const double factor = sub[k] / diag[k - 1];
      diag[k] -= factor * super[k - 1];
      rhs[k] -= factor * rhs[k - 1];
    }
    secondDerivatives_.assign(n, 0.0);
    secondDerivatives_[n - 1] = rhs[n - 1] / diag[n - 1];
    for (std::size_t k = n - 1; k-- > 0;) {
      secondDerivatives_[k] = (rhs[k] - super[k] * secondDerivatives_[k + 1]) / diag[k];
    }

    for (std::size_t k = 0; k < n; ++k) {
      if (!std::isfinite(secondDerivatives_[k])) {
        throw ModelError(
 "mbkin::cubicSpline: the knot second derivative M[" + std::to_string(k) +
 "] overflows (is " + detail::formatNumber(secondDerivatives_[k]) +
 "); the values or end slopes are too large for the knot spacing");
      }
    }
  }

  std::vector<double> times_;
  std::vector<double> values_;
  SplineEnd end_;
  std::vector<double> secondDerivatives_;
};

/// \brief Adapts a user callable to the time-function interface.
///
/// The callable is invoked as `f(t)` on a const object and may return
/// TimeValue, std::array<double, 3> or std::tuple<double, double, double>,
/// each holding {f, f', f''}. The wrapper does not check the returned numbers:
/// a callable that returns NaN or infinity passes it on unchanged, and the
/// solver, which checks its results for NaN, reports it there.
/// \tparam F Callable type (decayed); copyable if F is.
template <class F>
class UserFunction {
  using Result = typename detail::UserResult<F>::Type;
  static_assert(std::is_invocable_v<const F&, double>,
                "mbkin::timeFunction: the callable must be invocable as f(double) on a const object");
  static_assert(std::is_void_v<Result> || detail::kIsUserResult<Result>,
                "mbkin::timeFunction: the callable must return mbkin::TimeValue, "
                "std::array<double, 3> or std::tuple<double, double, double>");

 public:
  /// \brief Wraps a callable.
  /// \param f Callable returning {f, f', f''}.
  explicit UserFunction(F f) : f_(std::move(f)) {}

  /// \brief Evaluates the callable and converts its result.
  /// \param t Time.
  /// \return {f, f', f''} as returned by the callable, unchecked.
  /// \throws TimeRangeError if t is not finite; anything the callable throws.
  TimeValue operator()(double t) const {
    detail::requireFiniteTime("mbkin::UserFunction", t);
    if constexpr (std::is_same_v<Result, TimeValue>) {
      return std::invoke(f_, t);
    } else if constexpr (std::is_same_v<Result, std::array<double, 3>>) {
      const std::array<double, 3> r = std::invoke(f_, t);
      return TimeValue{r[0], r[1], r[2]};
    } else {
      const std::tuple<double, double, double> r = std::invoke(f_, t);
      return TimeValue{std::get<0>(r), std::get<1>(r), std::get<2>(r)};
    }
  }

 private:
  F f_;
};

/// \brief Creates the constant time function f(t) = c.
/// \param c Constant value.
/// \return The time function.
/// \throws ModelError if c is not finite.
inline Constant constant(double c) { return Constant(c); }

/// \brief Creates the linear time function f(t) = f0 + rate * t.
/// \param f0 Value at t = 0.
/// \param rate Slope.
/// \return The time function.
/// \throws ModelError if a parameter is not finite.
inline Linear linear(double f0, double rate) { return Linear(f0, rate); }

/// \brief Creates the polynomial f(t) = sum_k c_k t^k.
/// \param coefficients c_0, c_1, ..., lowest degree first; at least one.
/// \return The time function.
/// \throws ModelError if empty or a coefficient is not finite.
inline Polynomial polynomial(std::vector<double> coefficients) {
  return Polynomial(std::move(coefficients));
}

/// \brief Creates a C2 3-4-5 polynomial step from (t0, f0) to (t1, f1).
/// \param t0 Start time of the transition.
/// \param f0 Value up to t0.
/// \param t1 End time of the transition; must exceed t0.
/// \param f1 Value from t1 on.
/// \return The time function.
/// \throws ModelError if a parameter is not finite or t1 <= t0.
inline SmoothStep smoothStep(double t0, double f0, double t1, double f1) {
  return SmoothStep(t0, f0, t1, f1);
}

/// \brief Creates f(t) = offset + amplitude sin(omega t + phase).
/// \param amplitude Amplitude.
/// \param omega Angular frequency in rad per unit time.
/// \param phase Phase angle in rad.
/// \param offset Mean value.
/// \return The time function.
/// \throws ModelError if a parameter is not finite.
inline Harmonic harmonic(double amplitude, double omega, double phase = 0.0, double offset = 0.0) {
  return Harmonic(amplitude, omega, phase, offset);
}

/// \brief Creates a C2 cubic spline through (times[k], values[k]).
/// \param times Knot times, strictly increasing, at least 2.
/// \param values Values at the knots, same count as times.
/// \param end SplineEnd::natural() or SplineEnd::clamped(slope0, slope1);
///        clamped with zero slopes by default, so motion starts and stops at rest.
/// \return The time function.
/// \throws ModelError for invalid knots or values (see CubicSpline).
inline CubicSpline cubicSpline(std::vector<double> times, std::vector<double> values,
                               SplineEnd end = SplineEnd::clamped()) {
  return CubicSpline(std::move(times), std::move(values), end);
}

/// \brief Wraps a callable returning TimeValue, std::array<double, 3> or
/// std::tuple<double, double, double> as a time function.
/// \param f Callable invoked as f(t); copied or moved into the wrapper.
/// \return The time function.
template <class F>
UserFunction<std::decay_t<F>> timeFunction(F&& f) {
  return UserFunction<std::decay_t<F>>(std::forward<F>(f));
}

}  // namespace mbkin
