#pragma once
/// @file
/// Forward-mode dual numbers `v + d epsilon` (epsilon^2 = 0) for exact
/// directional derivatives of the model dynamics. One evaluation of a model
/// templated on Dual gives the value and the derivative along one direction,
/// which is all the incremental controllers of the paper need per geodesic node.

#include <Eigen/Core>
#include <cmath>

namespace contrail {

/// A dual number: value `v` and derivative `d` along one direction.
struct Dual {
  double v = 0.0;
  double d = 0.0;
  constexpr Dual() = default;
  constexpr Dual(double value) : v(value), d(0.0) {}  // NOLINT(google-explicit-constructor)
  constexpr Dual(double value, double deriv) : v(value), d(deriv) {}

  Dual& operator+=(const Dual& o) { v += o.v; d += o.d; return *this; }
  Dual& operator-=(const Dual& o) { v -= o.v; d -= o.d; return *this; }
  Dual& operator*=(const Dual& o) { d = d * o.v + v * o.d; v *= o.v; return *this; }
  Dual& operator/=(const Dual& o) { const double inv = 1.0 / o.v; d = (d - v * o.d * inv) * inv; v *= inv; return *this; }
};

inline Dual operator+(Dual a, const Dual& b) { return a += b; }
inline Dual operator-(Dual a, const Dual& b) { return a -= b; }
inline Dual operator*(Dual a, const Dual& b) { return a *= b; }
inline Dual operator/(Dual a, const Dual& b) { return a /= b; }
inline Dual operator-(const Dual& a) { return {-a.v, -a.d}; }
inline Dual operator+(const Dual& a) { return a; }
inline bool operator<(const Dual& a, const Dual& b) { return a.v < b.v; }
inline bool operator>(const Dual& a, const Dual& b) { return a.v > b.v; }
inline bool operator<=(const Dual& a, const Dual& b) { return a.v <= b.v; }
inline bool operator>=(const Dual& a, const Dual& b) { return a.v >= b.v; }
inline bool operator==(const Dual& a, const Dual& b) { return a.v == b.v && a.d == b.d; }
inline bool operator!=(const Dual& a, const Dual& b) { return !(a == b); }

inline Dual sin(const Dual& a) { return {std::sin(a.v), std::cos(a.v) * a.d}; }
inline Dual cos(const Dual& a) { return {std::cos(a.v), -std::sin(a.v) * a.d}; }
inline Dual exp(const Dual& a) { const double e = std::exp(a.v); return {e, e * a.d}; }
inline Dual log(const Dual& a) { return {std::log(a.v), a.d / a.v}; }
inline Dual sqrt(const Dual& a) { const double s = std::sqrt(a.v); return {s, a.d / (2.0 * s)}; }
inline Dual tanh(const Dual& a) { const double t = std::tanh(a.v); return {t, (1.0 - t * t) * a.d}; }
inline Dual abs(const Dual& a) { return a.v < 0 ? -a : a; }
inline Dual pow(const Dual& a, double p) { const double y = std::pow(a.v, p); return {y, p * std::pow(a.v, p - 1.0) * a.d}; }

/// Value part of a scalar (identity for double).
inline double value(double x) { return x; }
inline double value(const Dual& x) { return x.v; }

}  // namespace contrail

namespace Eigen {
template <>
struct NumTraits<contrail::Dual> : NumTraits<double> {
  using Real = contrail::Dual;
  using NonInteger = contrail::Dual;
  using Nested = contrail::Dual;
  using Literal = contrail::Dual;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 1, ReadCost = 2, AddCost = 2, MulCost = 4 };
};
}  // namespace Eigen
