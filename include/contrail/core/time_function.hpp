#pragma once
/// @file
/// A known scalar function of time, f(t): a time-varying parameter of the true
/// plant (models/true_plant.hpp) or of the declared uncertainty set
/// (models/uncertainty.hpp). The core takes any copyable callable; the scenario
/// reader passes its expressions (contrail/expr/expression.hpp).
///
/// The callable need not be thread-safe (an Expression is; other callables may
/// not be): objects that hold one are copied per thread, and a copy must give
/// an independent evaluator. A TimeFunction copies the callable it holds, so a callable held
/// by value (an Expression, a lambda capturing one by value) satisfies this;
/// one that shares mutable state (e.g. captures a shared_ptr) must not.
///
/// A TimeFunction may also enclose f over an interval of time (enclose(), for
/// the proofs over boxes, core/interval.hpp): when its callable has a member
/// `bool enclose(Interval, Interval*) const` (an Expression has), or when it is
/// built from a function and an enclosure explicitly.

#include <concepts>
#include <cstddef>
#include <functional>
#include <memory>
#include <type_traits>
#include <utility>

#include "contrail/core/interval.hpp"

namespace contrail {

namespace time_function_detail {
/// A callable with `bool enclose(Interval t, Interval* out) const`.
template <class F>
concept HasEnclose = requires(const F& f, Interval t, Interval* out) {
  { f.enclose(t, out) } -> std::convertible_to<bool>;
};
/// A callable that says whether its enclose() is available (Expression::has_enclosure()).
template <class F>
concept HasEnclosureQuery = requires(const F& f) {
  { f.has_enclosure() } -> std::convertible_to<bool>;
};
template <class F>
struct IsStdFunction : std::false_type {};
template <class Sig>
struct IsStdFunction<std::function<Sig>> : std::true_type {};
}  // namespace time_function_detail

/// A copyable function of time, double(double), like std::function (empty by
/// default; `if (fn)` tests it; calling an empty one throws
/// std::bad_function_call), plus an optional rigorous enclosure over time intervals.
class TimeFunction {
 public:
  /// The empty function.
  TimeFunction() = default;
  TimeFunction(std::nullptr_t) {}  // NOLINT(google-explicit-constructor): `fn = nullptr` empties
  /// Holds a copy of `f` (any callable invocable as double(double)). When `f`
  /// has `bool enclose(Interval, Interval*) const`, enclose() calls the copy's
  /// (and has_enclosure() asks its has_enclosure() when it has one). An empty
  /// std::function or null function pointer gives the empty TimeFunction.
  template <class F>
  requires(!std::is_same_v<std::remove_cvref_t<F>, TimeFunction> &&
           !std::is_same_v<std::remove_cvref_t<F>, std::nullptr_t> &&
           std::is_invocable_r_v<double, std::decay_t<F>&, double>)
      TimeFunction(F&& f) {  // NOLINT(google-explicit-constructor): lambdas and expressions convert
    using D = std::decay_t<F>;
    if constexpr (std::is_pointer_v<std::remove_reference_t<F>> || time_function_detail::IsStdFunction<D>::value) {
      if (!f) return;
    }
    impl_ = std::make_unique<Holder<D>>(std::forward<F>(f));
  }
  /// f with an explicit enclosure: `enclose(t, out)` must set *out to an
  /// interval holding f over [t.lo, t.hi] (rigorously) and return true, or
  /// return false. An empty `enclose` gives no enclosure; an empty `f`, the empty TimeFunction.
  TimeFunction(std::function<double(double)> f, std::function<bool(Interval, Interval*)> enclose) {
    if (f) impl_ = std::make_unique<Holder<Pair>>(Pair{std::move(f), std::move(enclose)});
  }

  TimeFunction(const TimeFunction& other) : impl_(other.impl_ ? other.impl_->clone() : nullptr) {}
  TimeFunction& operator=(const TimeFunction& other) {
    if (this != &other) impl_ = other.impl_ ? other.impl_->clone() : nullptr;
    return *this;
  }
  TimeFunction(TimeFunction&&) noexcept = default;
  TimeFunction& operator=(TimeFunction&&) noexcept = default;
  ~TimeFunction() = default;

  /// f(t). Throws std::bad_function_call when empty.
  double operator()(double t) const {
    if (!impl_) throw std::bad_function_call();
    return impl_->call(t);
  }
  /// Whether a function is held.
  explicit operator bool() const { return impl_ != nullptr; }

  /// Range of f over [t.lo, t.hi]: true (and *out set, rigorously: it holds
  /// f(s) for every s in t) when the callable provides one; false (*out
  /// untouched) when it has none or the function is empty.
  bool enclose(Interval t, Interval* out) const { return impl_ && impl_->enclose(t, out); }
  /// Whether enclose() can succeed: the callable has an enclosure (and, when
  /// it can say so, reports it available: an Expression of a construct
  /// without an interval extension does not).
  bool has_enclosure() const { return impl_ && impl_->has_enclosure(); }

 private:
  struct Base {
    virtual ~Base() = default;
    virtual double call(double t) const = 0;
    virtual bool enclose(Interval t, Interval* out) const = 0;
    virtual bool has_enclosure() const = 0;
    virtual std::unique_ptr<Base> clone() const = 0;
  };
  template <class F>
  struct Holder final : Base {
    template <class G>
    explicit Holder(G&& g) : f(std::forward<G>(g)) {}
    double call(double t) const override { return static_cast<double>(std::invoke(f, t)); }
    bool enclose(Interval t, Interval* out) const override {
      if constexpr (time_function_detail::HasEnclose<F>) {
        return static_cast<bool>(f.enclose(t, out));
      } else {
        return false;
      }
    }
    bool has_enclosure() const override {
      if constexpr (time_function_detail::HasEnclose<F> && time_function_detail::HasEnclosureQuery<F>) {
        return static_cast<bool>(f.has_enclosure());
      } else {
        return time_function_detail::HasEnclose<F>;
      }
    }
    std::unique_ptr<Base> clone() const override { return std::make_unique<Holder>(f); }
    mutable F f;  // mutable: a callable with a non-const operator() is called as std::function calls it
  };
  /// The (function, enclosure) pair of the explicit constructor.
  struct Pair {
    std::function<double(double)> f;
    std::function<bool(Interval, Interval*)> e;
    double operator()(double t) const { return f(t); }
    bool enclose(Interval t, Interval* out) const { return e && e(t, out); }
    bool has_enclosure() const { return static_cast<bool>(e); }
  };
  std::unique_ptr<Base> impl_;
};

}  // namespace contrail
