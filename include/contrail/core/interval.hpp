#pragma once
/// @file
/// Closed intervals [lo, hi] of doubles with outward rounding: the interval
/// extension used to *prove* contraction over boxes of (state, parameters,
/// time) (docs/method.md §10.8). Every operation returns an interval that
/// contains the exact result of the operation on every pair of points of its
/// arguments: the computed endpoints are rounded to nearest and then widened
/// by at least one unit in the last place (down()/up() below), which covers the
/// half-ulp rounding error of +, -, *, / and sqrt and the documented accuracy
/// of glibc's exp, log, sin, cos and tanh (< 1 ulp; they are widened by two).
///
/// An operation that leaves its domain returns an unbounded or NaN interval:
/// a quotient by an interval containing 0 is unbounded, sqrt or log of an
/// interval wholly below 0 is NaN, log of one reaching 0 is unbounded below. A
/// consumer that needs a finite result checks is_finite(), so such a box
/// fails its test instead of passing on garbage. sqrt and log of an interval
/// that straddles 0 enclose the function over the part where it is defined
/// (the points below 0 have no value to enclose); the library's own square
/// roots (Cholesky pivots) check that the argument is certainly positive first.
///
/// Interval is an Eigen scalar (the NumTraits below) and nests in DualT
/// (core/dual.hpp): DualT<Interval> encloses a value and a directional
/// derivative over a box, as the models' templated evaluations need.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace contrail {

namespace interval_detail {
constexpr double kInf = std::numeric_limits<double>::infinity();
/// x widened towards -inf by at least one ulp (2^-51 |x| is >= 2 ulp of x
/// for a normal x; 2^-1073 covers subnormals). -inf and NaN pass; +inf, the
/// rounded value of a finite result that overflowed, becomes the largest
/// double (so [down(x), ...] still holds that finite result).
inline double down(double x) {
  if (std::isfinite(x)) return x - (std::abs(x) * 0x1p-51 + 0x1p-1073);
  return x == kInf ? std::numeric_limits<double>::max() : x;
}
/// x widened towards +inf by at least one ulp; +inf and NaN pass, -inf becomes the lowest double.
inline double up(double x) {
  if (std::isfinite(x)) return x + (std::abs(x) * 0x1p-51 + 0x1p-1073);
  return x == -kInf ? std::numeric_limits<double>::lowest() : x;
}
}  // namespace interval_detail

struct Interval {
  double lo = 0.0, hi = 0.0;
  constexpr Interval() = default;
  /// The point interval [x, x] (exact: no widening).
  constexpr Interval(double x) : lo(x), hi(x) {}  // NOLINT(google-explicit-constructor)
  constexpr Interval(double l, double h) : lo(l), hi(h) {}

  static Interval entire() { return {-interval_detail::kInf, interval_detail::kInf}; }
  static Interval nan() { return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()}; }
  /// The smallest interval holding a and b.
  static Interval hull(const Interval& a, const Interval& b) {
    if (a.is_nan() || b.is_nan()) return nan();
    return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
  }

  /// Midpoint (rounded to nearest: a point inside the interval).
  double mid() const { return lo == hi ? lo : 0.5 * lo + 0.5 * hi; }
  /// An upper bound of the radius: [mid() - rad(), mid() + rad()] contains the interval.
  double rad() const { return lo == hi ? 0.0 : interval_detail::up(std::max(mid() - lo, hi - mid())); }
  double width() const { return hi - lo; }
  /// The largest |x| over the interval.
  double mag() const { return std::max(std::abs(lo), std::abs(hi)); }
  bool is_nan() const { return std::isnan(lo) || std::isnan(hi); }
  bool is_finite() const { return std::isfinite(lo) && std::isfinite(hi); }
  bool contains(double x) const { return lo <= x && x <= hi; }
  bool contains(const Interval& o) const { return lo <= o.lo && o.hi <= hi; }
  bool contains_zero() const { return lo <= 0.0 && 0.0 <= hi; }

  Interval& operator+=(const Interval& o);
  Interval& operator-=(const Interval& o);
  Interval& operator*=(const Interval& o);
  Interval& operator/=(const Interval& o);
};

inline Interval operator-(const Interval& a) { return {-a.hi, -a.lo}; }
inline Interval operator+(const Interval& a) { return a; }

inline Interval operator+(const Interval& a, const Interval& b) {
  using namespace interval_detail;
  return {down(a.lo + b.lo), up(a.hi + b.hi)};
}
inline Interval operator-(const Interval& a, const Interval& b) {
  using namespace interval_detail;
  return {down(a.lo - b.hi), up(a.hi - b.lo)};
}
inline Interval operator*(const Interval& a, const Interval& b) {
  using namespace interval_detail;
  if (a.is_nan() || b.is_nan()) return Interval::nan();
  if (a.lo == a.hi && b.lo == b.hi) {  // two points: one product
    const double p = a.lo * b.lo;
    return {down(p), up(p)};
  }
  const double p1 = a.lo * b.lo, p2 = a.lo * b.hi, p3 = a.hi * b.lo, p4 = a.hi * b.hi;
  if (std::isnan(p1) || std::isnan(p2) || std::isnan(p3) || std::isnan(p4)) return Interval::entire();  // 0 * inf
  return {down(std::min(std::min(p1, p2), std::min(p3, p4))), up(std::max(std::max(p1, p2), std::max(p3, p4)))};
}
inline Interval operator/(const Interval& a, const Interval& b) {
  using namespace interval_detail;
  if (a.is_nan() || b.is_nan()) return Interval::nan();
  if (b.contains_zero()) return Interval::entire();
  const double p1 = a.lo / b.lo, p2 = a.lo / b.hi, p3 = a.hi / b.lo, p4 = a.hi / b.hi;
  if (std::isnan(p1) || std::isnan(p2) || std::isnan(p3) || std::isnan(p4)) return Interval::entire();
  return {down(std::min(std::min(p1, p2), std::min(p3, p4))), up(std::max(std::max(p1, p2), std::max(p3, p4)))};
}

inline Interval& Interval::operator+=(const Interval& o) { return *this = *this + o; }
inline Interval& Interval::operator-=(const Interval& o) { return *this = *this - o; }
inline Interval& Interval::operator*=(const Interval& o) { return *this = *this * o; }
inline Interval& Interval::operator/=(const Interval& o) { return *this = *this / o; }

// Mixed arithmetic with doubles (a double is a point interval).
inline Interval operator+(const Interval& a, double b) { return a + Interval(b); }
inline Interval operator+(double a, const Interval& b) { return Interval(a) + b; }
inline Interval operator-(const Interval& a, double b) { return a - Interval(b); }
inline Interval operator-(double a, const Interval& b) { return Interval(a) - b; }
inline Interval operator*(const Interval& a, double b) { return a * Interval(b); }
inline Interval operator*(double a, const Interval& b) { return Interval(a) * b; }
inline Interval operator/(const Interval& a, double b) { return a / Interval(b); }
inline Interval operator/(double a, const Interval& b) { return Interval(a) / b; }

/// Equal endpoints (for Eigen's and the tests' comparisons; no order is defined).
inline bool operator==(const Interval& a, const Interval& b) { return a.lo == b.lo && a.hi == b.hi; }
inline bool operator!=(const Interval& a, const Interval& b) { return !(a == b); }

/// x^2: tighter than x * x (one argument, so the two factors are the same point).
inline Interval sqr(const Interval& a) {
  using namespace interval_detail;
  if (a.is_nan()) return Interval::nan();
  const double l = a.lo * a.lo, h = a.hi * a.hi;
  if (a.contains_zero()) return {0.0, up(std::max(l, h))};
  return {std::max(0.0, down(std::min(l, h))), up(std::max(l, h))};
}
inline Interval abs(const Interval& a) {
  if (a.is_nan()) return Interval::nan();
  if (a.lo >= 0.0) return a;
  if (a.hi <= 0.0) return -a;
  return {0.0, std::max(-a.lo, a.hi)};
}
/// sqrt over the part of `a` at or above 0; NaN when all of `a` is below 0.
inline Interval sqrt(const Interval& a) {
  using namespace interval_detail;
  if (a.is_nan() || a.hi < 0.0) return Interval::nan();
  return {std::max(0.0, down(std::sqrt(std::max(0.0, a.lo)))), up(std::sqrt(a.hi))};
}
inline Interval exp(const Interval& a) {
  using namespace interval_detail;
  if (a.is_nan()) return Interval::nan();
  return {std::max(0.0, down(down(std::exp(a.lo)))), up(up(std::exp(a.hi)))};
}
/// log over the part of `a` above 0 (-inf where `a` reaches 0); NaN when all of `a` is <= 0.
inline Interval log(const Interval& a) {
  using namespace interval_detail;
  if (a.is_nan() || a.hi <= 0.0) return Interval::nan();
  return {a.lo > 0.0 ? down(down(std::log(a.lo))) : -kInf, up(up(std::log(a.hi)))};
}
inline Interval tanh(const Interval& a) {
  using namespace interval_detail;
  if (a.is_nan()) return Interval::nan();
  return {std::max(-1.0, down(down(std::tanh(a.lo)))), std::min(1.0, up(up(std::tanh(a.hi))))};
}

namespace interval_detail {
/// True when some x0 + k * 2 pi (k an integer) may lie in [lo, hi]. Conservative:
/// a point within a small margin of the interval counts (an extremum wrongly
/// included only widens the result).
inline bool may_contain_phase(double lo, double hi, double x0) {
  constexpr double two_pi = 6.283185307179586;
  const double margin = 1e-12 * std::max(1.0, std::max(std::abs(lo), std::abs(hi)));
  const double k = std::ceil((lo - x0 - margin) / two_pi);
  return x0 + k * two_pi <= hi + margin;
}
/// [min, max] of f over [lo, hi] given its endpoint values and which extrema lie inside.
inline Interval periodic_range(double flo, double fhi, bool has_max, bool has_min) {
  double l = std::min(flo, fhi), h = std::max(flo, fhi);
  l = std::max(-1.0, down(down(l)) - 0x1p-60);  // absolute margin for results near 0
  h = std::min(1.0, up(up(h)) + 0x1p-60);
  if (has_max) h = 1.0;
  if (has_min) l = -1.0;
  return {l, h};
}
}  // namespace interval_detail

inline Interval sin(const Interval& a) {
  using namespace interval_detail;
  if (!a.is_finite()) return a.is_nan() ? Interval::nan() : Interval(-1.0, 1.0);
  if (a.hi - a.lo >= 6.283185307179586) return {-1.0, 1.0};
  constexpr double half_pi = 1.5707963267948966;
  return periodic_range(std::sin(a.lo), std::sin(a.hi), may_contain_phase(a.lo, a.hi, half_pi),
                        may_contain_phase(a.lo, a.hi, -half_pi));
}
inline Interval cos(const Interval& a) {
  using namespace interval_detail;
  if (!a.is_finite()) return a.is_nan() ? Interval::nan() : Interval(-1.0, 1.0);
  if (a.hi - a.lo >= 6.283185307179586) return {-1.0, 1.0};
  constexpr double pi = 3.141592653589793;
  return periodic_range(std::cos(a.lo), std::cos(a.hi), may_contain_phase(a.lo, a.hi, 0.0),
                        may_contain_phase(a.lo, a.hi, pi));
}
namespace interval_detail {
/// a^p (p >= 0) by repeated squaring: an enclosure, tight for a narrow `a`.
inline Interval pow_by_squaring(const Interval& a, unsigned long long p) {
  Interval r(1.0), b = a;
  bool first = true;
  while (p > 0) {
    if (p & 1) r = first ? b : r * b, first = false;
    p >>= 1;
    if (p > 0) b = sqr(b);
  }
  return r;
}

/// a^n for n >= 0 (a^0 = 1). x^n is monotone in x for an odd n and in |x|
/// for an even one, so the range runs between the powers of the endpoints
/// (each by repeated squaring of a point interval, an enclosure of it).
inline Interval pow_nonnegative(const Interval& a, unsigned long long n) {
  if (n == 0) return Interval(1.0);
  if (a.is_nan()) return Interval::nan();
  if (n % 2 == 1) return {pow_by_squaring(Interval(a.lo), n).lo, pow_by_squaring(Interval(a.hi), n).hi};
  const Interval m = abs(a);
  return {std::max(0.0, pow_by_squaring(Interval(m.lo), n).lo), pow_by_squaring(Interval(m.hi), n).hi};
}
}  // namespace interval_detail

/// a^p for an integer p (a^0 = 1; p < 0: 1 / a^-p, unbounded when `a` holds 0).
inline Interval pow(const Interval& a, int p) {
  using namespace interval_detail;
  const long long q = p;  // -p overflows int for p = INT_MIN
  if (q < 0) return Interval(1.0) / pow_nonnegative(a, static_cast<unsigned long long>(-q));
  return pow_nonnegative(a, static_cast<unsigned long long>(q));
}

/// The lower bound. The models' SPD checks read `value(x) > 0` as "x is
/// certainly positive", which for an interval holds when its lower bound is.
inline double value(const Interval& x) { return x.lo; }

template <int Rows = Eigen::Dynamic, int Cols = 1>
using IntervalMatrix = Eigen::Matrix<Interval, Rows, Cols>;
using IVec = Eigen::Matrix<Interval, Eigen::Dynamic, 1>;
using IMat = Eigen::Matrix<Interval, Eigen::Dynamic, Eigen::Dynamic>;

}  // namespace contrail

namespace Eigen {
template <>
struct NumTraits<contrail::Interval> : NumTraits<double> {
  using Real = contrail::Interval;
  using NonInteger = contrail::Interval;
  using Nested = contrail::Interval;
  using Literal = contrail::Interval;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 2,
    AddCost = 4,
    MulCost = 8
  };
};
}  // namespace Eigen
