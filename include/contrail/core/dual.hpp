#pragma once
/// @file
/// Forward-mode dual numbers `v + d epsilon` (epsilon^2 = 0) for exact
/// directional derivatives of the model dynamics. One evaluation of a model
/// templated on Dual gives the value and the derivative along one direction,
/// which is all the incremental controllers of the paper need per geodesic
/// node. Nesting (DualT<Dual>) gives the mixed second derivatives needed to
/// differentiate a CBR controller itself (the closed-loop Jacobian, docs/method.md §10.2).

#include <Eigen/Core>
#include <cmath>
#include <type_traits>

namespace contrail {

/// A dual number over the scalar T (double, or a dual number for nesting).
template <class T>
struct DualT {
  T v{};  ///< value
  T d{};  ///< derivative along the direction
  constexpr DualT() = default;
  constexpr DualT(double value) : v(value), d(0.0) {}  // NOLINT(google-explicit-constructor)
  template <class U = T, class = std::enable_if_t<!std::is_same_v<U, double>>>
  constexpr DualT(const T& value) : v(value), d(0.0) {}  // NOLINT(google-explicit-constructor)
  constexpr DualT(const T& value, const T& deriv) : v(value), d(deriv) {}

  DualT& operator+=(const DualT& o) {
    v += o.v;
    d += o.d;
    return *this;
  }
  DualT& operator-=(const DualT& o) {
    v -= o.v;
    d -= o.d;
    return *this;
  }
  DualT& operator*=(const DualT& o) {
    d = d * o.v + v * o.d;
    v *= o.v;
    return *this;
  }
  DualT& operator/=(const DualT& o) {
    const T inv = T(1.0) / o.v;
    d = (d - v * o.d * inv) * inv;
    v *= inv;
    return *this;
  }
};

/// The first-order dual number used throughout.
using Dual = DualT<double>;

template <class T>
DualT<T> operator+(DualT<T> a, const DualT<T>& b) {
  return a += b;
}
template <class T>
DualT<T> operator-(DualT<T> a, const DualT<T>& b) {
  return a -= b;
}
template <class T>
DualT<T> operator*(DualT<T> a, const DualT<T>& b) {
  return a *= b;
}
template <class T>
DualT<T> operator/(DualT<T> a, const DualT<T>& b) {
  return a /= b;
}
template <class T>
DualT<T> operator-(const DualT<T>& a) {
  return {-a.v, -a.d};
}
template <class T>
DualT<T> operator+(const DualT<T>& a) {
  return a;
}

// Mixed arithmetic with plain doubles (model code writes `m * l * sin(q)`).
template <class T>
DualT<T> operator+(const DualT<T>& a, double b) {
  return {a.v + b, a.d};
}
template <class T>
DualT<T> operator+(double a, const DualT<T>& b) {
  return {a + b.v, b.d};
}
template <class T>
DualT<T> operator-(const DualT<T>& a, double b) {
  return {a.v - b, a.d};
}
template <class T>
DualT<T> operator-(double a, const DualT<T>& b) {
  return {a - b.v, -b.d};
}
template <class T>
DualT<T> operator*(const DualT<T>& a, double b) {
  return {a.v * b, a.d * b};
}
template <class T>
DualT<T> operator*(double a, const DualT<T>& b) {
  return {a * b.v, a * b.d};
}
template <class T>
DualT<T> operator/(const DualT<T>& a, double b) {
  return {a.v / b, a.d / b};
}
template <class T>
DualT<T> operator/(double a, const DualT<T>& b) {
  return DualT<T>(a) / b;
}

// Mixed arithmetic with the inner scalar T when it is not double (an
// Interval parameter times a DualT<Interval> coordinate, core/interval.hpp).
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
DualT<T> operator+(const DualT<T>& a, const T& b) {
  return {a.v + b, a.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
DualT<T> operator+(const T& a, const DualT<T>& b) {
  return {a + b.v, b.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
DualT<T> operator-(const DualT<T>& a, const T& b) {
  return {a.v - b, a.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
DualT<T> operator-(const T& a, const DualT<T>& b) {
  return {a - b.v, -b.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
DualT<T> operator*(const DualT<T>& a, const T& b) {
  return {a.v * b, a.d * b};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
DualT<T> operator*(const T& a, const DualT<T>& b) {
  return {a * b.v, a * b.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
DualT<T> operator/(const DualT<T>& a, const T& b) {
  return {a.v / b, a.d / b};
}

template <class T>
bool operator<(const DualT<T>& a, const DualT<T>& b) {
  return a.v < b.v;
}
template <class T>
bool operator>(const DualT<T>& a, const DualT<T>& b) {
  return a.v > b.v;
}
template <class T>
bool operator<=(const DualT<T>& a, const DualT<T>& b) {
  return a.v <= b.v;
}
template <class T>
bool operator>=(const DualT<T>& a, const DualT<T>& b) {
  return a.v >= b.v;
}
template <class T>
bool operator==(const DualT<T>& a, const DualT<T>& b) {
  return a.v == b.v && a.d == b.d;
}
template <class T>
bool operator!=(const DualT<T>& a, const DualT<T>& b) {
  return !(a == b);
}

// sin and cos always inline: a model's sin(x) and cos(x) of one argument then
// fuse into one sincos at every nesting level. Left to the inliner, a large
// caller (the nested kernel of the closed-loop Jacobian) kept one of them out of
// line and paid two sincos calls per level (bench/RESULTS.md).
template <class T>
[[gnu::always_inline]] inline DualT<T> sin(const DualT<T>& a) {
  using std::cos;
  using std::sin;
  return {sin(a.v), cos(a.v) * a.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> cos(const DualT<T>& a) {
  using std::cos;
  using std::sin;
  return {cos(a.v), -sin(a.v) * a.d};
}
template <class T>
DualT<T> exp(const DualT<T>& a) {
  using std::exp;
  const T e = exp(a.v);
  return {e, e * a.d};
}
template <class T>
DualT<T> log(const DualT<T>& a) {
  using std::log;
  return {log(a.v), a.d / a.v};
}
template <class T>
DualT<T> sqrt(const DualT<T>& a) {
  using std::sqrt;
  const T s = sqrt(a.v);
  return {s, a.d / (2.0 * s)};
}
template <class T>
DualT<T> tanh(const DualT<T>& a) {
  using std::tanh;
  const T t = tanh(a.v);
  return {t, (1.0 - t * t) * a.d};
}
template <class T>
DualT<T> abs(const DualT<T>& a) {
  return a.v < T(0.0) ? -a : a;
}
template <class T>
DualT<T> pow(const DualT<T>& a, double p) {
  using std::pow;
  return {pow(a.v, p), p * pow(a.v, p - 1.0) * a.d};
}

/// Value part of a scalar (identity for double).
inline double value(double x) { return x; }
template <class T>
double value(const DualT<T>& x) {
  return value(x.v);
}

}  // namespace contrail

namespace Eigen {
template <class T>
struct NumTraits<contrail::DualT<T>> : NumTraits<double> {
  using Real = contrail::DualT<T>;
  using NonInteger = contrail::DualT<T>;
  using Nested = contrail::DualT<T>;
  using Literal = contrail::DualT<T>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2,
    AddCost = 2,
    MulCost = 4
  };
};
}  // namespace Eigen
