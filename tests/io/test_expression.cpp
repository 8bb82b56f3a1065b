// The interval extension of user expressions (Expression::enclose,
// contrail/expr/expression.hpp): on random boxes, muParser's value at random
// points inside lies in the enclosure; the precedence agrees with muParser's
// (-2^2 = -4, 2^3^2 = 512); constructs without an interval extension say so.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "contrail/core/time_function.hpp"
#include "contrail/expr/expression.hpp"

namespace contrail {
namespace {

using Rng = std::mt19937_64;

double uniform(Rng& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

/// A random box coordinate: a centre in [-4, 4] and a width from 1e-12 to ~3 (a point one time in ten).
Interval random_coordinate(Rng& rng) {
  const double c = uniform(rng, -4.0, 4.0);
  if (rng() % 10 == 0) return Interval(c);
  const double w = std::pow(10.0, uniform(rng, -12.0, 0.5));
  return {c - 0.5 * w, c + 0.5 * w};
}

std::string show(const std::vector<Interval>& box) {
  std::ostringstream os;
  os.precision(17);
  for (const auto& b : box) os << "[" << b.lo << ", " << b.hi << "] ";
  return os.str();
}

/// For `boxes` random boxes and 30 random points in each: muParser's finite
/// values lie in the enclosure. Returns the number of points checked.
int check_enclosure(const Expression& e, Rng& rng, int boxes = 300) {
  const std::size_t n = e.variables().size();
  int checked = 0;
  std::vector<Interval> box(n);
  std::vector<double> x(n);
  for (int b = 0; b < boxes; ++b) {
    for (auto& c : box) c = random_coordinate(rng);
    Interval r;
    EXPECT_TRUE(e.enclose(box.data(), &r)) << e.source();
    EXPECT_FALSE(r.lo > r.hi) << e.source();
    for (int k = 0; k < 30; ++k) {
      for (std::size_t i = 0; i < n; ++i) {
        const double u = k == 0 ? 0.0 : k == 1 ? 1.0 : uniform(rng, 0.0, 1.0);  // the corners, then inside
        x[i] = std::clamp(box[i].lo + u * (box[i].hi - box[i].lo), box[i].lo, box[i].hi);
      }
      const double v = e.eval(x.data());
      if (!std::isfinite(v)) continue;  // outside the domain (sqrt of a negative, a pole)
      ++checked;
      EXPECT_TRUE(r.contains(v)) << e.source() << " on " << show(box) << "at x[0] = " << x[0] << ": muParser " << v
                                 << ", enclosure [" << r.lo << ", " << r.hi << "]";
    }
  }
  return checked;
}

TEST(ExpressionEnclosure, MuParserValuesLieInTheEnclosure) {
  const std::vector<std::string> sources = {
      "9.8 + sin(t)",
      "-t^2",
      "2^3^2",
      "sin(t)*cos(2*t) + exp(-t)/(1+t^2)",
      "sqrt(abs(t))",
      "tanh(3*t) - t/2",
      "t^3 - 2*t",
      "-2^2 + t",
      "2^-t",
      "t^-2",
      "(1 + t^2)^0.5",
      "exp(t)^1.5",
      "t^t",
      "abs(t)^(-0.5)",
      "cosh(t) - sinh(t)",
      "tan(t)",
      "atan(5*t)",
      "asin(t/5)",
      "acos(t/5)",
      "log(1 + t^2)",
      "ln(2 + sin(t))",
      "log10(1 + abs(t))",
      "log2(3 + t^2)",
      "min(t, 1 - t)",
      "max(sin(t), cos(t), 0.1)",
      "sum(t, t^2, 1)",
      "avg(t, -t^3, 3)",
      "1e-3*t + .5 - 2.5E+1",
      "pi*t - e",
      "_pi + t*_e",
      "t*-t",
      "1--t",
      "2*+t",
      "-(-t)^2",
      "-t^-2^-1",
      "2^-2^t",
      "1/(t - 1) + 1/(t + 1)",
      "sqrt(t) + log(t)",
      "exp(10*t)",
      "  sin( t ) ^ 2 + cos( t )^2 ",
  };
  Rng rng(11);
  for (const auto& s : sources) {
    const Expression e(s, {"t"}, "test");
    ASSERT_TRUE(e.has_enclosure()) << s << ": " << e.enclosure_note();
    EXPECT_TRUE(e.enclosure_note().empty());
    EXPECT_GT(check_enclosure(e, rng), 1000) << s;
  }
}

TEST(ExpressionEnclosure, SeveralVariables) {
  const std::vector<std::string> names = {"t", "q1", "q2", "dq1", "dq2"};
  Rng rng(12);
  for (const char* s : {"q1*dq1 - sin(t)*q2^2", "dq2/(1 + q1^2) + t - dq1", "9.8*sin(q1) + 0.1*tanh(dq1/0.05)",
                        "max(q1, q2) * min(dq1, dq2)"}) {
    const Expression e(s, names, "test");
    ASSERT_TRUE(e.has_enclosure()) << s << ": " << e.enclosure_note();
    EXPECT_GT(check_enclosure(e, rng, 200), 3000) << s;
  }
}

// Each function against its long double value (closer to the exact one than
// muParser's double): the outward rounding is checked, not only that the
// enclosure holds the same libm's double.
TEST(ExpressionEnclosure, FunctionsHoldTheLongDoubleValues) {
  struct Case {
    const char* source;
    long double (*f)(long double);
    double lo, hi;  // where the boxes lie
  };
  const std::vector<Case> cases = {
      {"sin(t)", [](long double x) { return std::sin(x); }, -10.0, 10.0},
      {"cos(t)", [](long double x) { return std::cos(x); }, -10.0, 10.0},
      {"tan(t)", [](long double x) { return std::tan(x); }, -1.5, 1.5},
      {"exp(t)", [](long double x) { return std::exp(x); }, -20.0, 20.0},
      {"log(t)", [](long double x) { return std::log(x); }, 1e-6, 50.0},
      {"ln(t)", [](long double x) { return std::log(x); }, 1e-6, 50.0},
      {"log2(t)", [](long double x) { return std::log2(x); }, 1e-6, 50.0},
      {"log10(t)", [](long double x) { return std::log10(x); }, 1e-6, 50.0},
      {"sqrt(t)", [](long double x) { return std::sqrt(x); }, 0.0, 50.0},
      {"tanh(t)", [](long double x) { return std::tanh(x); }, -5.0, 5.0},
      {"sinh(t)", [](long double x) { return std::sinh(x); }, -5.0, 5.0},
      {"cosh(t)", [](long double x) { return std::cosh(x); }, -5.0, 5.0},
      {"atan(t)", [](long double x) { return std::atan(x); }, -5.0, 5.0},
      {"asin(t)", [](long double x) { return std::asin(x); }, -1.0, 1.0},
      {"acos(t)", [](long double x) { return std::acos(x); }, -1.0, 1.0},
      {"t^0.37", [](long double x) { return std::pow(x, 0.37L); }, 0.0, 30.0},
  };
  Rng rng(14);
  for (const auto& c : cases) {
    const Expression e(c.source, {"t"}, "test");
    ASSERT_TRUE(e.has_enclosure()) << c.source;
    for (int b = 0; b < 400; ++b) {
      double lo = uniform(rng, c.lo, c.hi), hi = b % 4 == 0 ? lo : uniform(rng, c.lo, c.hi);
      if (hi < lo) std::swap(lo, hi);
      Interval r;
      ASSERT_TRUE(e.enclose(Interval(lo, hi), &r));
      for (int k = 0; k < 20; ++k) {
        const double x = k == 0 ? lo : k == 1 ? hi : std::clamp(lo + uniform(rng, 0.0, 1.0) * (hi - lo), lo, hi);
        const long double v = c.f(x);
        EXPECT_TRUE(static_cast<long double>(r.lo) <= v && v <= static_cast<long double>(r.hi))
            << c.source << " on [" << lo << ", " << hi << "] at " << x;
      }
    }
  }
}

// At a point the enclosure is a few ulps wide: not trivially unbounded.
TEST(ExpressionEnclosure, PointBoxesGiveNarrowEnclosures) {
  Rng rng(13);
  for (const char* s : {"9.8 + sin(t)", "sin(t)*cos(2*t) + exp(-t)/(1+t^2)", "tanh(3*t) - t/2", "t^3 - 2*t", "2^-t",
                        "cosh(t)", "atan(t)"}) {
    const Expression e(s, {"t"}, "test");
    for (int k = 0; k < 100; ++k) {
      const double t = uniform(rng, -3.0, 3.0);
      Interval r;
      ASSERT_TRUE(e.enclose(Interval(t), &r));
      const double v = e(t);
      EXPECT_TRUE(r.contains(v)) << s << " at " << t;
      EXPECT_LE(r.width(), 1e-12 * (1.0 + std::abs(v))) << s << " at " << t;
    }
  }
}

// muParser's precedence: a sign binds looser than ^ (-2^2 = -4; also in an
// exponent: 2^-2^2 = 2^-(2^2)), ^ is right-associative (2^3^2 = 2^9), * / + -
// left-associative. The enclosure and muParser agree on each.
TEST(ExpressionEnclosure, PrecedenceMatchesMuParser) {
  const std::vector<std::pair<std::string, double>> cases = {
      {"-2^2", -4.0},     {"2^3^2", 512.0},  {"2^-2", 0.25},     {"2^-2^2", 0.0625},
      {"-2^-2", -0.25},   {"-2^2^2", -16.0}, {"1-2^2", -3.0},    {"2*-3^2", -18.0},
      {"-2*-3^2", 18.0},  {"6/2/3", 1.0},    {"2-3-4", -5.0},    {"2^2*3", 12.0},
      {"3-2^2*2", -5.0},  {"(-2)^2", 4.0},   {"-(2)^2", -4.0},   {"2^2^-1", std::sqrt(2.0)},
      {"+2^2", 4.0},      {"1+-2^2", -3.0},  {"(-8)^3", -512.0}, {"4^0.5", 2.0},
      {"-8^(1/3)", -2.0},
  };
  for (const auto& [s, want] : cases) {
    const Expression e(s, {}, "test");
    EXPECT_NEAR(e.eval(nullptr), want, 1e-12 * std::abs(want)) << s << " (muParser)";
    Interval r;
    ASSERT_TRUE(e.enclose(nullptr, &r)) << s << ": " << e.enclosure_note();
    EXPECT_TRUE(r.contains(want)) << s << ": [" << r.lo << ", " << r.hi << "]";
    EXPECT_LT(r.width(), 1e-12 * std::abs(want)) << s;
  }
  // With a variable: -t^2 is -(t^2).
  const Expression e("-t^2", {"t"}, "test");
  Interval r;
  ASSERT_TRUE(e.enclose(Interval(3.0), &r));
  EXPECT_TRUE(r.contains(-9.0));
  EXPECT_DOUBLE_EQ(e(3.0), -9.0);
}

// Decimal literals enclose their exact decimal value (0.1 is not a double).
TEST(ExpressionEnclosure, LiteralsAreExactDecimals) {
  const Expression e("0.1*3", {}, "test");
  Interval r;
  ASSERT_TRUE(e.enclose(nullptr, &r));
  EXPECT_TRUE(r.contains(e.eval(nullptr)));  // 0.30000000000000004
  EXPECT_LE(static_cast<long double>(r.lo), 0.3L);
  EXPECT_GE(static_cast<long double>(r.hi), 0.3L);
  EXPECT_LT(r.lo, 0.3);
  // A literal alone: its double rounds off the decimal, the enclosure holds both.
  for (const auto& [src, exact] : std::vector<std::pair<const char*, long double>>{
           {"0.1", 0.1L}, {"-0.1", -0.1L}, {"1e-3", 1e-3L}, {"2.675", 2.675L}, {"1.1e1", 11.0L}}) {
    const Expression lit(src, {}, "test");
    ASSERT_TRUE(lit.enclose(nullptr, &r)) << src;
    EXPECT_TRUE(static_cast<long double>(r.lo) <= exact && exact <= static_cast<long double>(r.hi)) << src;
    EXPECT_TRUE(r.contains(lit.eval(nullptr))) << src;
  }
  // Exact decimals stay points.
  for (const char* src : {"0.5", "0.25", "2.0", "1.5e3", "-0.125", "100"}) {
    const Expression lit(src, {}, "test");
    ASSERT_TRUE(lit.enclose(nullptr, &r)) << src;
    EXPECT_EQ(r.lo, r.hi) << src;
    EXPECT_EQ(r.lo, lit.eval(nullptr)) << src;
  }
  // Exact literals stay points: t^2.0 is an integer power (negative t allowed).
  const Expression p("t^2.0 + 0.5", {"t"}, "test");
  ASSERT_TRUE(p.enclose(Interval(-3.0), &r));
  EXPECT_TRUE(r.contains(9.5));
  EXPECT_LT(r.width(), 1e-13);
  ASSERT_TRUE(p.enclose(Interval(-3.0, 2.0), &r));
  EXPECT_GE(r.lo, 0.5 - 1e-15);
  EXPECT_LE(r.lo, 0.5);
}

TEST(ExpressionEnclosure, LeavingTheDomain) {
  Interval r;
  // sqrt over the part at or above 0 (as core/interval.hpp's sqrt).
  ASSERT_TRUE(Expression("sqrt(t)", {"t"}, "test").enclose(Interval(-1.0, 4.0), &r));
  EXPECT_EQ(r.lo, 0.0);
  EXPECT_GE(r.hi, 2.0);
  // A pole or log reaching 0: unbounded.
  ASSERT_TRUE(Expression("1/t", {"t"}, "test").enclose(Interval(-1.0, 1.0), &r));
  EXPECT_FALSE(r.is_finite());
  ASSERT_TRUE(Expression("log(t)", {"t"}, "test").enclose(Interval(0.0, 1.0), &r));
  EXPECT_FALSE(r.is_finite());
  ASSERT_TRUE(Expression("tan(t)", {"t"}, "test").enclose(Interval(1.5, 1.6), &r));  // pi/2 inside
  EXPECT_FALSE(r.is_finite());
  ASSERT_TRUE(Expression("tan(t)", {"t"}, "test").enclose(Interval(1.5, 1.55), &r));
  EXPECT_TRUE(r.is_finite());
  // A negative base with a non-integer exponent: NaN (muParser: NaN).
  ASSERT_TRUE(Expression("t^0.5", {"t"}, "test").enclose(Interval(-2.0, -1.0), &r));
  EXPECT_TRUE(r.is_nan());
  ASSERT_TRUE(Expression("t^0.5", {"t"}, "test").enclose(Interval(-2.0, 1.0), &r));
  EXPECT_FALSE(r.is_finite());
}

TEST(ExpressionEnclosure, UnsupportedConstructsHaveNoEnclosure) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"rint(t)", "uses 'rint', which has no interval extension"},
      {"2*sign(t)", "uses 'sign', which has no interval extension"},
      {"atan2(t, 1)", "uses 'atan2'"},
      {"asinh(t)", "uses 'asinh'"},
      {"t > 1 ? 1 : 0", "uses '>'"},
      {"(t < 1) * t", "uses '<'"},
      {"t <= 1", "uses '<='"},
      {"t == 1", "uses '=='"},
      {"t != 1", "uses '!='"},
      {"(t > 0) && (t < 1)", "uses '>'"},
      {"1 ? t : 2", "uses '?'"},
      {"1, t", "uses ','"},
  };
  for (const auto& [s, note] : cases) {
    const Expression e(s, {"t"}, "test");
    EXPECT_FALSE(e.has_enclosure()) << s;
    EXPECT_NE(e.enclosure_note().find(note), std::string::npos) << s << ": " << e.enclosure_note();
    Interval r(7.0);
    EXPECT_FALSE(e.enclose(Interval(0.5), &r)) << s;
    EXPECT_EQ(r, Interval(7.0));  // untouched
    (void)e(0.5);                 // muParser still evaluates it
  }
}

// The safety net: where the tree and muParser disagree at a test point, no
// enclosure. min(1/(t - 0.3), 2) is 2 for muParser at t = 0.3 (min(inf, 2))
// and unbounded for the interval tree there.
TEST(ExpressionEnclosure, DisagreementWithMuParserDisablesTheEnclosure) {
  const Expression e("min(1/(t - 0.3), 2)", {"t"}, "test");
  EXPECT_FALSE(e.has_enclosure());
  EXPECT_EQ(e.enclosure_note().rfind("interval parse disagrees with muParser at t = 0.3", 0), 0u) << e.enclosure_note();
  Interval r;
  EXPECT_FALSE(e.enclose(Interval(1.0), &r));
}

// The parser and the evaluation recurse: sources nesting deeper than 500
// levels get no enclosure (and no stack overflow); 400 levels are fine.
TEST(ExpressionEnclosure, DeepNestingIsRefusedNotOverflowed) {
  std::string sum = "t", parens = "t";
  for (int k = 1; k < 400; ++k) sum += "+t";
  for (int k = 0; k < 400; ++k) parens = std::string("(").append(parens).append(")");
  for (const std::string& s : {sum, parens}) {
    const Expression e(s, {"t"}, "test");
    ASSERT_TRUE(e.has_enclosure()) << e.enclosure_note();
    Interval r;
    ASSERT_TRUE(e.enclose(Interval(1.0, 2.0), &r));
    EXPECT_TRUE(r.contains(e(1.5)));
  }
  std::string long_sum = "t", deep = "t";
  for (int k = 1; k < 5000; ++k) long_sum += "+t";
  for (int k = 0; k < 5000; ++k) deep = std::string("(").append(deep).append(")");
  for (const std::string& s : {long_sum, deep}) {
    const Expression e(s, {"t"}, "test");
    EXPECT_FALSE(e.has_enclosure());
    EXPECT_NE(e.enclosure_note().find("nests deeper than the interval parser's 500 levels"), std::string::npos)
        << e.enclosure_note();
  }
}

TEST(ExpressionEnclosure, SingleVariableConvenienceNeedsOneVariable) {
  const Expression e("t + q", {"t", "q"}, "test");
  EXPECT_TRUE(e.has_enclosure());
  Interval r;
  EXPECT_FALSE(e.enclose(Interval(1.0), &r));
  const Interval box[2] = {Interval(1.0, 2.0), Interval(10.0, 20.0)};
  ASSERT_TRUE(e.enclose(box, &r));
  EXPECT_TRUE(r.contains(Interval(11.0, 22.0)));
}

// Copies share the immutable tree; enclose is thread-safe on one object.
TEST(ExpressionEnclosure, CopiesAndThreads) {
  const Expression e("sin(t)*cos(2*t) + exp(-t)/(1+t^2)", {"t"}, "test");
  Expression copy = e;
  Expression assigned("1", {"t"}, "other");
  assigned = e;
  Expression moved = Expression(e);
  Interval a, b, c, d;
  const Interval box(0.2, 0.9);
  ASSERT_TRUE(e.enclose(box, &a));
  ASSERT_TRUE(copy.enclose(box, &b));
  ASSERT_TRUE(assigned.enclose(box, &c));
  ASSERT_TRUE(moved.enclose(box, &d));
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  EXPECT_EQ(a, d);
  const Expression moved_from = std::move(moved);
  EXPECT_TRUE(moved_from.has_enclosure());

  std::vector<std::thread> threads;
  std::vector<int> failures(4, 0);
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (int i = 0; i < 2000; ++i) {
        const double lo = -2.0 + 0.001 * i;
        Interval r, again;
        if (!e.enclose(Interval(lo, lo + 0.1), &r) || !e.enclose(Interval(lo, lo + 0.1), &again) || !(r == again))
          ++failures[static_cast<std::size_t>(k)];
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int f : failures) EXPECT_EQ(f, 0);
}

// A TimeFunction made from an Expression captures its enclosure (core/time_function.hpp).
TEST(ExpressionEnclosure, TimeFunctionCapturesTheExpressionsEnclosure) {
  const TimeFunction g = Expression("9.8 + sin(t)", {"t"}, "g");
  ASSERT_TRUE(g.has_enclosure());
  EXPECT_DOUBLE_EQ(g(0.5), 9.8 + std::sin(0.5));
  Interval r;
  ASSERT_TRUE(g.enclose(Interval(1.0, 2.0), &r));
  EXPECT_GE(r.hi, 10.8);  // sin reaches 1 at pi/2
  EXPECT_LE(r.lo, 9.8 + std::sin(1.0));
  const TimeFunction copy = g;
  ASSERT_TRUE(copy.enclose(Interval(1.0, 2.0), &r));
  EXPECT_TRUE(r.contains(copy(1.5)));
  // An expression without an interval extension: no enclosure, still a function.
  const TimeFunction h = Expression("rint(t)", {"t"}, "h");
  EXPECT_TRUE(static_cast<bool>(h));
  EXPECT_FALSE(h.has_enclosure());
  EXPECT_FALSE(h.enclose(Interval(0.0, 1.0), &r));
  EXPECT_EQ(h(1.4), 1.0);
  // A lambda capturing an expression: a plain callable, no enclosure.
  const Expression e("t", {"t"}, "e");
  const TimeFunction l = [e](double t) { return e(t); };
  EXPECT_FALSE(l.has_enclosure());
}

}  // namespace
}  // namespace contrail
