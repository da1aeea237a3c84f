#pragma once
/// \file
/// \brief AnyTimeFunction: any time function behind one type, for drivers whose law is chosen at run
///        time (a model file, a RuntimeSystem built from data).
///
/// A compile-time driver keeps its time function's type (CoordinateDriver<B, SmoothStep>), so that
/// the call inlines. A driver of a RuntimeSystem has one shape type per driver kind, and the law
/// sits behind this wrapper: one indirect call per evaluation of the driver's row.

#include <memory>
#include <type_traits>
#include <utility>

#include "input.hpp"
#include "time_functions.hpp"

namespace mbkin {

/// \brief A time function of any type (Constant, CubicSpline, Input, a user's timeFunction(...)),
///        held by shared pointer: copies share the one function, which is never modified.
///
/// It reads the pose's inputs (detail::kReadsInputs) and hands them to the function it holds when
/// that one reads them (Input); every other function is called as f(t).
class AnyTimeFunction {
 public:
  /// \brief Holds \p f, a time function (kIsTimeFunction).
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, AnyTimeFunction>>>
  AnyTimeFunction(F f)  // NOLINT: implicit, so that a law of any type passes where one is expected
      : f_(std::make_shared<const Holder<std::decay_t<F>>>(std::move(f))) {
    static_assert(kIsTimeFunction<std::decay_t<F>>,
                  "mbkin::AnyTimeFunction: the argument must be a time function (constant, linear, "
                  "smoothStep, cubicSpline, timeFunction(...))");
  }

  /// \brief {f, f', f''} at \p t, without input values (an Input gives its fallback).
  TimeValue operator()(double t) const { return f_->value(t, nullptr); }
  /// \brief {f, f', f''} at \p t for the pose whose input values are \p inputs (null: none).
  TimeValue operator()(double t, const detail::InputFrame* inputs) const { return f_->value(t, inputs); }

 private:
  struct Base {
    virtual ~Base() = default;
    virtual TimeValue value(double t, const detail::InputFrame* inputs) const = 0;
  };
  template <class F>
  struct Holder final : Base {
    explicit Holder(F fn) : f(std::move(fn)) {}
    TimeValue value(double t, const detail::InputFrame* inputs) const override {
      return detail::valueAt(f, t, inputs);
    }
    F f;
  };
  std::shared_ptr<const Base> f_;
};

}  // namespace mbkin
