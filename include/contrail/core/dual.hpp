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
  [[gnu::always_inline]] DualT& operator*=(const DualT& o) {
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

// The operators below are always inlined: over DualT<DualN<4>> (the nested
// dual of the CBR closed-loop Jacobian) a value is 80 bytes, and an
// out-of-line call passed and returned it through memory; inlined, the CBR
// input Jacobian takes 2.95 us instead of 4.00 (bench/RESULTS.md, session 17).
template <class T>
[[gnu::always_inline]] inline DualT<T> operator+(DualT<T> a, const DualT<T>& b) {
  return a += b;
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator-(DualT<T> a, const DualT<T>& b) {
  return a -= b;
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator*(DualT<T> a, const DualT<T>& b) {
  return a *= b;
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator/(DualT<T> a, const DualT<T>& b) {
  return a /= b;
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator-(const DualT<T>& a) {
  return {-a.v, -a.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator+(const DualT<T>& a) {
  return a;
}

// Mixed arithmetic with plain doubles (model code writes `m * l * sin(q)`).
template <class T>
[[gnu::always_inline]] inline DualT<T> operator+(const DualT<T>& a, double b) {
  return {a.v + b, a.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator+(double a, const DualT<T>& b) {
  return {a + b.v, b.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator-(const DualT<T>& a, double b) {
  return {a.v - b, a.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator-(double a, const DualT<T>& b) {
  return {a - b.v, -b.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator*(const DualT<T>& a, double b) {
  return {a.v * b, a.d * b};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator*(double a, const DualT<T>& b) {
  return {a * b.v, a * b.d};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator/(const DualT<T>& a, double b) {
  return {a.v / b, a.d / b};
}
template <class T>
[[gnu::always_inline]] inline DualT<T> operator/(double a, const DualT<T>& b) {
  return DualT<T>(a) / b;
}

// Mixed arithmetic with the inner scalar T when it is not double (an
// Interval parameter times a DualT<Interval> coordinate, core/interval.hpp).
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
[[gnu::always_inline]] inline DualT<T> operator+(const DualT<T>& a, const T& b) {
  return {a.v + b, a.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
[[gnu::always_inline]] inline DualT<T> operator+(const T& a, const DualT<T>& b) {
  return {a + b.v, b.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
[[gnu::always_inline]] inline DualT<T> operator-(const DualT<T>& a, const T& b) {
  return {a.v - b, a.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
[[gnu::always_inline]] inline DualT<T> operator-(const T& a, const DualT<T>& b) {
  return {a - b.v, -b.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
[[gnu::always_inline]] inline DualT<T> operator*(const DualT<T>& a, const T& b) {
  return {a.v * b, a.d * b};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
[[gnu::always_inline]] inline DualT<T> operator*(const T& a, const DualT<T>& b) {
  return {a * b.v, a * b.d};
}
template <class T, class = std::enable_if_t<!std::is_same_v<T, double>>>
[[gnu::always_inline]] inline DualT<T> operator/(const DualT<T>& a, const T& b) {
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

/// The N derivatives of a DualN (one per direction), with the vector
/// arithmetic the derivative rules need.
template <int N>
struct Tangent {
  double c[N] = {};
  Tangent& operator+=(const Tangent& o) {
    for (int i = 0; i < N; ++i) c[i] += o.c[i];
    return *this;
  }
  Tangent& operator-=(const Tangent& o) {
    for (int i = 0; i < N; ++i) c[i] -= o.c[i];
    return *this;
  }
};
template <int N>
Tangent<N> operator+(Tangent<N> a, const Tangent<N>& b) {
  return a += b;
}
template <int N>
Tangent<N> operator-(Tangent<N> a, const Tangent<N>& b) {
  return a -= b;
}
template <int N>
Tangent<N> operator-(const Tangent<N>& a) {
  Tangent<N> r;
  for (int i = 0; i < N; ++i) r.c[i] = -a.c[i];
  return r;
}
template <int N>
Tangent<N> operator*(const Tangent<N>& a, double b) {
  Tangent<N> r;
  for (int i = 0; i < N; ++i) r.c[i] = a.c[i] * b;
  return r;
}
template <int N>
Tangent<N> operator*(double a, const Tangent<N>& b) {
  Tangent<N> r;
  for (int i = 0; i < N; ++i) r.c[i] = a * b.c[i];
  return r;
}
template <int N>
Tangent<N> operator/(const Tangent<N>& a, double b) {
  Tangent<N> r;
  for (int i = 0; i < N; ++i) r.c[i] = a.c[i] / b;
  return r;
}
template <int N>
bool operator==(const Tangent<N>& a, const Tangent<N>& b) {
  for (int i = 0; i < N; ++i)
    if (a.c[i] != b.c[i]) return false;
  return true;
}

/// Vector mode: a value and its derivatives along N directions at once. Each
/// derivative follows the rule DualT<double> applies along its direction
/// alone, operation for operation, so one evaluation over DualN<N> gives bit
/// for bit what N evaluations over Dual give, while computing the value (and
/// every sine, cosine and division of it) once instead of N times: the
/// closed-loop Jacobian of a two-degree-of-freedom CBR controller takes one
/// pass through the geodesic instead of four (bench/RESULTS.md, session 14).
/// Nests like double: DualT<DualN<N>>.
template <int N>
struct DualN {
  double v = 0.0;  ///< value
  Tangent<N> d;    ///< derivatives, one per direction
  constexpr DualN() = default;
  constexpr DualN(double value) : v(value) {}  // NOLINT(google-explicit-constructor)
  constexpr DualN(double value, const Tangent<N>& deriv) : v(value), d(deriv) {}

  DualN& operator+=(const DualN& o) {
    v += o.v;
    d += o.d;
    return *this;
  }
  DualN& operator-=(const DualN& o) {
    v -= o.v;
    d -= o.d;
    return *this;
  }
  DualN& operator*=(const DualN& o) {
    for (int i = 0; i < N; ++i) d.c[i] = d.c[i] * o.v + v * o.d.c[i];
    v *= o.v;
    return *this;
  }
  DualN& operator/=(const DualN& o) {
    const double inv = 1.0 / o.v;
    for (int i = 0; i < N; ++i) d.c[i] = (d.c[i] - v * o.d.c[i] * inv) * inv;
    v *= inv;
    return *this;
  }
};

template <int N>
DualN<N> operator+(DualN<N> a, const DualN<N>& b) {
  return a += b;
}
template <int N>
DualN<N> operator-(DualN<N> a, const DualN<N>& b) {
  return a -= b;
}
template <int N>
DualN<N> operator*(DualN<N> a, const DualN<N>& b) {
  return a *= b;
}
template <int N>
DualN<N> operator/(DualN<N> a, const DualN<N>& b) {
  return a /= b;
}
template <int N>
DualN<N> operator-(const DualN<N>& a) {
  return {-a.v, -a.d};
}
template <int N>
DualN<N> operator+(const DualN<N>& a) {
  return a;
}
template <int N>
DualN<N> operator+(const DualN<N>& a, double b) {
  return {a.v + b, a.d};
}
template <int N>
DualN<N> operator+(double a, const DualN<N>& b) {
  return {a + b.v, b.d};
}
template <int N>
DualN<N> operator-(const DualN<N>& a, double b) {
  return {a.v - b, a.d};
}
template <int N>
DualN<N> operator-(double a, const DualN<N>& b) {
  return {a - b.v, -b.d};
}
template <int N>
DualN<N> operator*(const DualN<N>& a, double b) {
  return {a.v * b, a.d * b};
}
template <int N>
DualN<N> operator*(double a, const DualN<N>& b) {
  return {a * b.v, a * b.d};
}
template <int N>
DualN<N> operator/(const DualN<N>& a, double b) {
  return {a.v / b, a.d / b};
}
template <int N>
DualN<N> operator/(double a, const DualN<N>& b) {
  return DualN<N>(a) / b;
}
template <int N>
bool operator<(const DualN<N>& a, const DualN<N>& b) {
  return a.v < b.v;
}
template <int N>
bool operator>(const DualN<N>& a, const DualN<N>& b) {
  return a.v > b.v;
}
template <int N>
bool operator<=(const DualN<N>& a, const DualN<N>& b) {
  return a.v <= b.v;
}
template <int N>
bool operator>=(const DualN<N>& a, const DualN<N>& b) {
  return a.v >= b.v;
}
template <int N>
bool operator==(const DualN<N>& a, const DualN<N>& b) {
  return a.v == b.v && a.d == b.d;
}
template <int N>
bool operator!=(const DualN<N>& a, const DualN<N>& b) {
  return !(a == b);
}
template <int N>
[[gnu::always_inline]] inline DualN<N> sin(const DualN<N>& a) {
  return {std::sin(a.v), std::cos(a.v) * a.d};
}
template <int N>
[[gnu::always_inline]] inline DualN<N> cos(const DualN<N>& a) {
  return {std::cos(a.v), -std::sin(a.v) * a.d};
}
template <int N>
DualN<N> exp(const DualN<N>& a) {
  const double e = std::exp(a.v);
  return {e, e * a.d};
}
template <int N>
DualN<N> log(const DualN<N>& a) {
  return {std::log(a.v), a.d / a.v};
}
template <int N>
DualN<N> sqrt(const DualN<N>& a) {
  const double s = std::sqrt(a.v);
  return {s, a.d / (2.0 * s)};
}
template <int N>
DualN<N> tanh(const DualN<N>& a) {
  const double t = std::tanh(a.v);
  return {t, (1.0 - t * t) * a.d};
}
template <int N>
DualN<N> abs(const DualN<N>& a) {
  return a.v < 0.0 ? -a : a;
}
template <int N>
DualN<N> pow(const DualN<N>& a, double p) {
  return {std::pow(a.v, p), p * std::pow(a.v, p - 1.0) * a.d};
}

/// Value part of a scalar (identity for double).
inline double value(double x) { return x; }
template <int N>
double value(const DualN<N>& x) {
  return x.v;
}
template <class T>
double value(const DualT<T>& x) {
  return value(x.v);
}

}  // namespace contrail

namespace Eigen {
template <int N>
struct NumTraits<contrail::DualN<N>> : NumTraits<double> {
  using Real = contrail::DualN<N>;
  using NonInteger = contrail::DualN<N>;
  using Nested = contrail::DualN<N>;
  using Literal = contrail::DualN<N>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = N + 1,
    AddCost = N + 1,
    MulCost = 2 * N + 1
  };
};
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
