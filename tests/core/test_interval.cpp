// Interval arithmetic (core/interval.hpp): every operation, on random
// intervals (straddling 0, tiny and huge widths, negative, points), contains
// the result of the point operation at many random points inside, both as
// computed in double and in long double (closer to the exact value, so the
// outward rounding is checked, not only the double evaluation). Then the
// special cases: extrema of sin and cos, division by an interval holding 0,
// domains of sqrt and log, overflow, integer powers, and DualT<Interval>.

#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "contrail/core/dual.hpp"
#include "contrail/core/interval.hpp"

namespace contrail {
namespace {

using Rng = std::mt19937_64;
constexpr double kInf = std::numeric_limits<double>::infinity();

double uniform(Rng& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

/// A random interval of one of several kinds: narrow, moderate, straddling 0,
/// huge, negative, or a point; magnitudes from 1e-3 to 1e3 (1e15 for huge).
Interval random_interval(Rng& rng) {
  const int kind = static_cast<int>(rng() % 6);
  const double sign = rng() % 2 ? 1.0 : -1.0;
  const double c = sign * std::pow(10.0, uniform(rng, -3.0, 3.0));
  switch (kind) {
    case 0: {  // tiny width
      const double w = std::abs(c) * std::pow(10.0, uniform(rng, -16.0, -10.0));
      return {c, c + w};
    }
    case 1: {  // moderate width
      const double w = uniform(rng, 0.0, 10.0);
      return {c, c + w};
    }
    case 2:  // straddling 0
      return {-std::pow(10.0, uniform(rng, -3.0, 2.0)), std::pow(10.0, uniform(rng, -3.0, 2.0))};
    case 3: {  // huge magnitude and width
      const double a = sign * std::pow(10.0, uniform(rng, 5.0, 15.0));
      return {std::min(a, a * 0.5), std::max(a, a * 0.5) + std::pow(10.0, uniform(rng, 0.0, 14.0))};
    }
    case 4: {  // negative
      const double hi = -std::pow(10.0, uniform(rng, -3.0, 2.0));
      return {hi - std::pow(10.0, uniform(rng, -6.0, 2.0)), hi};
    }
    default:  // a point
      return {c, c};
  }
}

/// A random interval inside (0, inf) (for log and sqrt).
Interval random_positive(Rng& rng) {
  const double lo = std::pow(10.0, uniform(rng, -8.0, 6.0));
  const int kind = static_cast<int>(rng() % 3);
  if (kind == 0) return {lo, lo};
  if (kind == 1) return {lo, lo * (1.0 + std::pow(10.0, uniform(rng, -15.0, -8.0)))};
  return {lo, lo + std::pow(10.0, uniform(rng, -6.0, 6.0))};
}

/// `count` points of [a.lo, a.hi]: both endpoints, then uniform ones.
std::vector<double> points_in(const Interval& a, Rng& rng, int count = 40) {
  std::vector<double> p = {a.lo, a.hi};
  for (int k = 2; k < count; ++k) p.push_back(std::clamp(a.lo + uniform(rng, 0.0, 1.0) * (a.hi - a.lo), a.lo, a.hi));
  return p;
}

bool holds(const Interval& r, long double x) {
  return static_cast<long double>(r.lo) <= x && x <= static_cast<long double>(r.hi);
}

std::string show(const Interval& a) {
  std::ostringstream os;
  os.precision(17);
  os << "[" << a.lo << ", " << a.hi << "]";
  return os.str();
}

struct Binary {
  const char* name;
  std::function<Interval(Interval, Interval)> f;
  std::function<double(double, double)> fd;
  std::function<long double(long double, long double)> fl;
};

TEST(Interval, BinaryOperationsContainThePointResults) {
  const std::vector<Binary> ops = {
      {"+", [](Interval a, Interval b) { return a + b; }, [](double x, double y) { return x + y; },
       [](long double x, long double y) { return x + y; }},
      {"-", [](Interval a, Interval b) { return a - b; }, [](double x, double y) { return x - y; },
       [](long double x, long double y) { return x - y; }},
      {"*", [](Interval a, Interval b) { return a * b; }, [](double x, double y) { return x * y; },
       [](long double x, long double y) { return x * y; }},
      {"/", [](Interval a, Interval b) { return a / b; }, [](double x, double y) { return x / y; },
       [](long double x, long double y) { return x / y; }},
  };
  Rng rng(1);
  for (const auto& op : ops) {
    for (int trial = 0; trial < 400; ++trial) {
      const Interval a = random_interval(rng), b = random_interval(rng);
      const Interval r = op.f(a, b);
      ASSERT_FALSE(r.is_nan()) << op.name << " " << show(a) << " " << show(b);
      ASSERT_LE(r.lo, r.hi) << op.name;
      const auto xs = points_in(a, rng, 12), ys = points_in(b, rng, 12);
      for (double x : xs) {
        for (double y : ys) {
          const double d = op.fd(x, y);
          const long double l = op.fl(x, y);
          EXPECT_TRUE(r.contains(d)) << op.name << " " << show(a) << " " << show(b) << " at " << x << ", " << y;
          EXPECT_TRUE(holds(r, l)) << op.name << " (long double) " << show(a) << " " << show(b) << " at " << x << ", "
                                   << y;
        }
      }
    }
  }
}

struct Unary {
  const char* name;
  std::function<Interval(Interval)> f;
  std::function<double(double)> fd;
  std::function<long double(long double)> fl;
  std::function<Interval(Rng&)> domain;
};

TEST(Interval, UnaryFunctionsContainThePointResults) {
  const auto any = [](Rng& r) { return random_interval(r); };
  const auto moderate = [](Rng& r) {  // exp and tanh: |x| up to ~700, not beyond overflow
    Interval a = random_interval(r);
    while (a.mag() > 700.0) a = random_interval(r);
    return a;
  };
  const auto periodic = [](Rng& r) {  // sin, cos: also wide intervals across several extrema
    if (r() % 2) return random_interval(r);
    const double lo = uniform(r, -20.0, 20.0);
    return Interval(lo, lo + uniform(r, 0.0, 7.0));
  };
  const std::vector<Unary> ops = {
      {"-", [](Interval a) { return -a; }, [](double x) { return -x; }, [](long double x) { return -x; }, any},
      {"sqr", [](Interval a) { return sqr(a); }, [](double x) { return x * x; }, [](long double x) { return x * x; },
       any},
      {"abs", [](Interval a) { return abs(a); }, [](double x) { return std::abs(x); },
       [](long double x) { return std::fabs(x); }, any},
      {"sqrt", [](Interval a) { return sqrt(a); }, [](double x) { return std::sqrt(x); },
       [](long double x) { return std::sqrt(x); }, random_positive},
      {"exp", [](Interval a) { return exp(a); }, [](double x) { return std::exp(x); },
       [](long double x) { return std::exp(x); }, moderate},
      {"log", [](Interval a) { return log(a); }, [](double x) { return std::log(x); },
       [](long double x) { return std::log(x); }, random_positive},
      {"tanh", [](Interval a) { return tanh(a); }, [](double x) { return std::tanh(x); },
       [](long double x) { return std::tanh(x); }, moderate},
      {"sin", [](Interval a) { return sin(a); }, [](double x) { return std::sin(x); },
       [](long double x) { return std::sin(x); }, periodic},
      {"cos", [](Interval a) { return cos(a); }, [](double x) { return std::cos(x); },
       [](long double x) { return std::cos(x); }, periodic},
  };
  Rng rng(2);
  for (const auto& op : ops) {
    for (int trial = 0; trial < 2000; ++trial) {
      const Interval a = op.domain(rng);
      const Interval r = op.f(a);
      ASSERT_FALSE(r.is_nan()) << op.name << " " << show(a);
      ASSERT_LE(r.lo, r.hi) << op.name << " " << show(a);
      for (double x : points_in(a, rng)) {
        EXPECT_TRUE(r.contains(op.fd(x))) << op.name << " " << show(a) << " at " << x << ": " << op.fd(x);
        EXPECT_TRUE(holds(r, op.fl(x))) << op.name << " (long double) " << show(a) << " at " << x;
      }
    }
  }
}

// sqrt over an interval straddling 0: the part at or above 0.
TEST(Interval, SqrtOfAnIntervalReachingBelowZeroCoversItsNonnegativePart) {
  const Interval r = sqrt(Interval(-1.0, 4.0));
  EXPECT_EQ(r.lo, 0.0);
  EXPECT_GE(r.hi, 2.0);
  EXPECT_LT(r.hi, 2.0 + 1e-14);
}

// Narrow results stay narrow: the widening is a few ulps, not more.
TEST(Interval, NarrowArgumentsGiveNarrowResults) {
  const auto near = [](const Interval& r, double x) {
    return r.contains(x) && r.width() <= 1e-14 * std::max(1.0, std::abs(x));
  };
  EXPECT_TRUE(near(Interval(0.1) * Interval(3.0), 0.3));
  EXPECT_TRUE(near(sin(Interval(0.7)), std::sin(0.7)));
  EXPECT_TRUE(near(cos(Interval(0.7)), std::cos(0.7)));
  EXPECT_TRUE(near(exp(Interval(1.3)), std::exp(1.3)));
  EXPECT_TRUE(near(log(Interval(2.5)), std::log(2.5)));
  EXPECT_TRUE(near(tanh(Interval(0.4)), std::tanh(0.4)));
  EXPECT_TRUE(near(sqrt(Interval(2.0)), std::sqrt(2.0)));
  EXPECT_TRUE(near(pow(Interval(1.1), 5), std::pow(1.1, 5)));
}

TEST(Interval, SinAndCosReachTheirExtremaInside) {
  const Interval s = sin(Interval(1.5, 1.7));  // pi/2 inside
  EXPECT_EQ(s.hi, 1.0);
  EXPECT_LE(s.lo, std::sin(1.7));
  EXPECT_GT(s.lo, std::sin(1.7) - 1e-12);
  const Interval s2 = sin(Interval(-1.7, -1.5));  // -pi/2 inside
  EXPECT_EQ(s2.lo, -1.0);
  EXPECT_LT(s2.hi, -0.99);
  const Interval c = cos(Interval(3.0, 3.3));  // pi inside
  EXPECT_EQ(c.lo, -1.0);
  const Interval c2 = cos(Interval(-0.1, 0.2));  // 0 inside
  EXPECT_EQ(c2.hi, 1.0);
  EXPECT_LE(c2.lo, std::cos(0.2));
  const Interval c3 = cos(Interval(6.2, 6.4));  // 2 pi inside
  EXPECT_EQ(c3.hi, 1.0);
  for (const Interval& r : {sin(Interval(0.0, 7.0)), cos(Interval(0.0, 7.0)), sin(Interval(-100.0, -90.0))}) {
    EXPECT_EQ(r.lo, -1.0);
    EXPECT_EQ(r.hi, 1.0);
  }
  // No extremum inside: strictly inside (-1, 1), near the endpoint values.
  const Interval m = sin(Interval(0.1, 1.4));
  EXPECT_LT(m.hi, 1.0);
  EXPECT_LE(m.hi, std::sin(1.4) + 1e-12);
  EXPECT_GT(m.lo, -1.0);
  // Extrema far from 0: 1000.5 pi (a maximum of sin: 1000.5 pi = pi/2 + 500 * 2 pi).
  const double x = 1000.5 * M_PI;
  EXPECT_EQ(sin(Interval(x - 0.01, x + 0.01)).hi, 1.0);
  EXPECT_LT(cos(Interval(x - 0.01, x + 0.01)).hi, 0.02);  // cos ~ 0 there
  // Unbounded arguments: [-1, 1]; NaN stays NaN.
  EXPECT_EQ(sin(Interval::entire()).lo, -1.0);
  EXPECT_EQ(cos(Interval(0.0, kInf)).hi, 1.0);
  EXPECT_TRUE(sin(Interval::nan()).is_nan());
}

TEST(Interval, DivisionByAnIntervalHoldingZeroIsUnbounded) {
  for (const Interval& d : {Interval(-1.0, 1.0), Interval(0.0, 2.0), Interval(-3.0, 0.0), Interval(0.0)}) {
    const Interval r = Interval(1.0, 2.0) / d;
    EXPECT_EQ(r.lo, -kInf);
    EXPECT_EQ(r.hi, kInf);
    EXPECT_FALSE(r.is_finite());
  }
  EXPECT_FALSE((1.0 / Interval(-1e-300, 1e-300)).is_finite());
  EXPECT_TRUE((Interval(1.0, 2.0) / Interval(1e-300, 1.0)).is_finite());
}

TEST(Interval, SqrtAndLogOutsideTheirDomainAreNan) {
  EXPECT_TRUE(sqrt(Interval(-2.0, -1.0)).is_nan());
  EXPECT_TRUE(log(Interval(-2.0, -1.0)).is_nan());
  EXPECT_TRUE(log(Interval(-1.0, 0.0)).is_nan());
  EXPECT_TRUE(log(Interval(0.0)).is_nan());
  // log reaching 0: unbounded below.
  const Interval l = log(Interval(0.0, 1.0));
  EXPECT_EQ(l.lo, -kInf);
  EXPECT_GE(l.hi, 0.0);
  // NaN propagates through everything.
  const Interval n = Interval::nan();
  for (const Interval& r : {n + 1.0, n - 1.0, n * 2.0, n / 2.0, sqr(n), abs(n), sqrt(n), exp(n), log(n), tanh(n),
                            sin(n), cos(n), pow(n, 3), Interval::hull(n, Interval(1.0))}) {
    EXPECT_TRUE(r.is_nan());
  }
}

// The exact decimal 0.3 is not a double: 0.1 + 0.2 rounds to 0.30000000000000004,
// and the outward-rounded sum holds both the exact decimal and that.
TEST(Interval, OutwardRoundingHoldsTheExactSum) {
  const Interval s = Interval(0.1) + Interval(0.2);
  EXPECT_TRUE(holds(s, 0.3L));
  EXPECT_TRUE(holds(s, 0.1L + 0.2L));
  EXPECT_TRUE(s.contains(0.1 + 0.2));
  EXPECT_LT(s.lo, 0.3);
  EXPECT_GT(s.hi, 0.1 + 0.2);
  // Also products and quotients: 1/3 and 3 * (1/3).
  EXPECT_TRUE(holds(Interval(1.0) / Interval(3.0), 1.0L / 3.0L));
  EXPECT_TRUE((Interval(3.0) * (Interval(1.0) / Interval(3.0))).contains(1.0));
  // The widening at 0 reaches the subnormals: 1e-320 - 1e-320 holds 0.
  EXPECT_TRUE((Interval(1e-320) - Interval(1e-320)).contains(0.0));
  const Interval u = Interval(1e-320) * Interval(1e-10);  // 1e-330 underflows: the bounds straddle it
  EXPECT_LE(u.lo, 0.0);
  EXPECT_GT(u.hi, 0.0);
}

// A finite result too large for a double rounds to inf: the lower bound stays finite.
TEST(Interval, OverflowKeepsAFiniteLowerBound) {
  const Interval p = Interval(1e200) * Interval(1e200);
  EXPECT_LE(p.lo, std::numeric_limits<double>::max());
  EXPECT_EQ(p.hi, kInf);
  const Interval e = exp(Interval(710.0));  // e^710 ~ 2.2e308: a long double, not a double
  EXPECT_TRUE(holds(e, std::exp(710.0L)));
  const Interval s = Interval(1.7e308) + Interval(1.7e308);
  EXPECT_TRUE(holds(s, 3.4e308L));
  const Interval n = Interval(-1e200) * Interval(1e200);
  EXPECT_TRUE(holds(n, -1e400L));
  const Interval q = Interval(1.0) / Interval(1e-320);  // 1e320
  EXPECT_TRUE(holds(q, 1e320L));
}

TEST(Interval, IntegerPowersContainRepeatedMultiplication) {
  Rng rng(3);
  for (int p = -4; p <= 9; ++p) {
    for (int trial = 0; trial < 300; ++trial) {
      Interval a = random_interval(rng);
      while (a.mag() > 1e30) a = random_interval(rng);
      const Interval r = pow(a, p);
      // The same power by repeated interval multiplication: an enclosure too, never tighter.
      Interval m(1.0);
      for (int k = 0; k < std::abs(p); ++k) m = m * a;
      if (p < 0) m = Interval(1.0) / m;
      if (p < 0 && a.contains_zero()) {
        EXPECT_FALSE(r.is_finite()) << p << " " << show(a);
        continue;
      }
      ASSERT_FALSE(r.is_nan());
      // (up to the widening by a few ulps of the result per multiplication)
      EXPECT_LE(r.width(), m.width() + 1e-14 * std::abs(p) * m.mag() + 1e-300)
          << p << " " << show(a) << " vs " << show(m);
      for (double x : points_in(a, rng, 20)) {
        long double xl = 1.0L, xp = 1.0;
        double xd = 1.0;
        for (int k = 0; k < std::abs(p); ++k) xl *= x, xd *= x;
        if (p < 0) xl = 1.0L / xl, xd = 1.0 / xd;
        xp = std::pow(x, p);
        EXPECT_TRUE(holds(r, xl)) << p << " " << show(a) << " at " << x;
        EXPECT_TRUE(r.contains(xd)) << p << " " << show(a) << " at " << x;
        EXPECT_TRUE(r.contains(static_cast<double>(xp))) << p << " " << show(a) << " at " << x;
      }
    }
  }
  // Odd powers of an interval straddling 0 are monotone: [-1, 2]^3 = [-1, 8], not [-4, 8].
  const Interval c = pow(Interval(-1.0, 2.0), 3);
  EXPECT_LE(c.lo, -1.0);
  EXPECT_GT(c.lo, -1.0 - 1e-12);
  EXPECT_GE(c.hi, 8.0);
  const Interval e = pow(Interval(-3.0, 2.0), 2);
  EXPECT_EQ(e.lo, 0.0);
  EXPECT_GE(e.hi, 9.0);
  EXPECT_EQ(pow(Interval(-3.0, 2.0), 0), Interval(1.0));
  // Extreme exponents: no overflow of -p, and a rigorous (tiny) result.
  const Interval tiny = pow(Interval(2.0), INT_MIN);
  EXPECT_TRUE(tiny.contains(0.0));
  EXPECT_LT(tiny.hi, 1e-300);
  EXPECT_TRUE(pow(Interval(1.0), INT_MAX).contains(1.0));
  EXPECT_EQ(pow(Interval(2.0), INT_MAX).hi, kInf);
}

TEST(Interval, HullAndQueries) {
  const Interval h = Interval::hull(Interval(1.0, 2.0), Interval(-3.0, 0.5));
  EXPECT_EQ(h, Interval(-3.0, 2.0));
  EXPECT_TRUE(h.contains(Interval(-1.0, 1.0)));
  EXPECT_FALSE(h.contains(Interval(-1.0, 3.0)));
  EXPECT_EQ(h.mag(), 3.0);
  EXPECT_TRUE(h.contains_zero());
  const Interval a(0.1, 0.7);
  EXPECT_TRUE(Interval(a.mid() - a.rad(), a.mid() + a.rad()).contains(a));
  EXPECT_EQ(value(a), 0.1);
}

// DualT<Interval>: the derivative of sin(x^2), 2 x cos(x^2), enclosed over a box.
TEST(Interval, DualOfIntervalEnclosesTheDerivative) {
  Rng rng(4);
  for (int trial = 0; trial < 500; ++trial) {
    const double lo = uniform(rng, -4.0, 4.0);
    const Interval X(lo, lo + std::pow(10.0, uniform(rng, -12.0, 0.0)));
    const DualT<Interval> x(X, Interval(1.0));
    const DualT<Interval> f = sin(x * x);
    for (double p : points_in(X, rng, 20)) {
      EXPECT_TRUE(f.v.contains(std::sin(p * p))) << show(X) << " at " << p;
      EXPECT_TRUE(f.d.contains(2.0 * p * std::cos(p * p))) << show(X) << " at " << p;
      EXPECT_TRUE(holds(f.d, 2.0L * p * std::cos(static_cast<long double>(p) * p))) << show(X) << " at " << p;
    }
    // Mixed arithmetic with an Interval parameter: c * exp(x) + c.
    const Interval c(0.5, 0.75);
    const DualT<Interval> g = c * exp(x) + c;
    for (double p : points_in(X, rng, 5)) {
      EXPECT_TRUE(g.d.contains(0.5 * std::exp(p)) && g.d.contains(0.75 * std::exp(p)));
    }
  }
}

// Eigen matrices of intervals: a product holds the double product.
TEST(Interval, EigenMatrixProductHoldsThePointProduct) {
  Rng rng(5);
  IMat A(3, 3);
  IVec v(3);
  Eigen::Matrix3d Ad;
  Eigen::Vector3d vd;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double a = uniform(rng, -2.0, 2.0);
      A(i, j) = Interval(a, a + 0.1);
      Ad(i, j) = a + 0.05;
    }
    const double b = uniform(rng, -2.0, 2.0);
    v[i] = Interval(b - 0.01, b);
    vd[i] = b - 0.005;
  }
  const IVec r = A * v;
  const Eigen::Vector3d rd = Ad * vd;
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(r[i].contains(rd[i])) << i;
}

}  // namespace
}  // namespace contrail
