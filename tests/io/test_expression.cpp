// User expressions (contrail/expr/expression.hpp): their values against
// muParser's, an independent evaluator of the same grammar, on fixed cases
// (precedence, -2^2 = -4, 2^3^2 = 512) and on thousands of random
// expressions; errors that say what and where; the interval extension
// (enclose): on random boxes, the values at random points inside lie in the
// enclosure; constructs without an interval extension say so.

#include <gtest/gtest.h>
#include <muParser.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "contrail/core/error.hpp"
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

/// For `boxes` random boxes and 30 random points in each: the finite values
/// (eval) lie in the enclosure. Returns the number of points checked.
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
      EXPECT_TRUE(r.contains(v)) << e.source() << " on " << show(box) << "at x[0] = " << x[0] << ": value " << v
                                 << ", enclosure [" << r.lo << ", " << r.hi << "]";
    }
  }
  return checked;
}

TEST(ExpressionEnclosure, ValuesLieInTheEnclosure) {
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
      {"(t > 0) || (t < 1)", "uses '>'"},
      {"t || 1", "uses '||'"},
      {"t && 1", "uses '&&'"},
  };
  for (const auto& [s, note] : cases) {
    const Expression e(s, {"t"}, "test");
    EXPECT_FALSE(e.has_enclosure()) << s;
    EXPECT_NE(e.enclosure_note().find(note), std::string::npos) << s << ": " << e.enclosure_note();
    Interval r(7.0);
    EXPECT_FALSE(e.enclose(Interval(0.5), &r)) << s;
    EXPECT_EQ(r, Interval(7.0));              // untouched
    EXPECT_TRUE(std::isfinite(e(0.5))) << s;  // still evaluates
  }
  // Their values.
  const std::vector<std::pair<std::string, double>> values = {
      {"rint(2.5)", 3.0},
      {"rint(-2.5)", -2.0},
      {"rint(t)", 1.0},
      {"sign(-3)", -1.0},
      {"sign(0)", 0.0},
      {"sign(t)", 1.0},
      {"atan2(1, -1)", 0.75 * std::numbers::pi},
      {"asinh(t)", std::asinh(0.7)},
      {"acosh(1 + t)", std::acosh(1.7)},
      {"atanh(t)", std::atanh(0.7)},
      {"t > 0.5 ? 10 : 20", 10.0},
      {"t < 0.5 ? 10 : 20", 20.0},
      {"1 ? 0 ? 5 : 6 : 7", 6.0},
      {"0 ? 1 : 0 ? 2 : 3", 3.0},
      {"1 ? 2 : 3 + 4", 2.0},
      {"t <= 0.7", 1.0},
      {"t >= 0.8", 0.0},
      {"t == 0.7", 1.0},
      {"t != 0.7", 0.0},
      {"1 < 2 < 3", 1.0},
      {"3 > 2 > 1", 0.0},
      {"1 && 0 || 1", 1.0},
      {"0 || 0", 0.0},
      {"2 && -1", 1.0},
      {"1 + 1 < 3", 1.0},
      {"(t > 0) * t", 0.7},
      {"-t < 0 && t < 1", 1.0},
  };
  for (const auto& [src, want] : values) EXPECT_EQ(Expression(src, {"t"}, "test")(0.7), want) << src;
}

// The safety net: where the interval extension and the value disagree at a
// test point, no enclosure. min(1/(t - 0.3), 2) is 2 at t = 0.3 (min(inf, 2))
// and unbounded for the interval extension there.
TEST(ExpressionEnclosure, DisagreementWithTheValueDisablesTheEnclosure) {
  const Expression e("min(1/(t - 0.3), 2)", {"t"}, "test");
  EXPECT_FALSE(e.has_enclosure());
  EXPECT_EQ(e.enclosure_note().rfind("the interval extension disagrees with the value at t = 0.3 (value: 2", 0), 0u)
      << e.enclosure_note();
  Interval r;
  EXPECT_FALSE(e.enclose(Interval(1.0), &r));
  EXPECT_EQ(e(0.3), 2.0);
}

// The parser and the interval evaluation recurse: sources nesting deeper than
// 500 levels are refused (and no stack overflows), 400 levels are fine; a tree
// deeper than 500 (a sum of 5000 terms, read in a loop) evaluates but has no
// enclosure.
TEST(ExpressionEnclosure, DeepNestingIsRefusedNotOverflowed) {
  std::string sum = "t", parens = "t", signs = "t", powers = "1";
  for (int k = 1; k < 400; ++k) sum += "+t";
  for (int k = 0; k < 400; ++k) parens = std::string("(").append(parens).append(")");
  for (int k = 0; k < 400; ++k) signs = std::string("-").append(signs);
  for (int k = 0; k < 400; ++k) powers.append("^1");
  for (const std::string& s : {sum, parens, signs}) {
    const Expression e(s, {"t"}, "test");
    ASSERT_TRUE(e.has_enclosure()) << e.enclosure_note();
    Interval r;
    ASSERT_TRUE(e.enclose(Interval(1.0, 2.0), &r));
    EXPECT_TRUE(r.contains(e(1.5)));
  }
  EXPECT_EQ(Expression(sum, {"t"}, "test")(1.5), 600.0);
  EXPECT_EQ(Expression(parens, {"t"}, "test")(1.5), 1.5);
  EXPECT_EQ(Expression(signs, {"t"}, "test")(1.5), 1.5);  // 400 signs
  EXPECT_EQ(Expression(powers, {"t"}, "test")(1.5), 1.0);
  std::string long_sum = "t";
  for (int k = 1; k < 5000; ++k) long_sum += "+t";
  const Expression e(long_sum, {"t"}, "test");
  EXPECT_FALSE(e.has_enclosure());
  EXPECT_NE(e.enclosure_note().find("nests deeper than the interval extension's 500 levels"), std::string::npos)
      << e.enclosure_note();
  EXPECT_EQ(e(1.0), 5000.0);
  std::string deep = "t", deep_signs = "t", deep_powers = "1", deep_args = "t";
  for (int k = 0; k < 5000; ++k) deep = std::string("(").append(deep).append(")");
  for (int k = 0; k < 5000; ++k) deep_signs = std::string("-").append(deep_signs);
  for (int k = 0; k < 5000; ++k) deep_powers.append("^1");
  for (int k = 0; k < 5000; ++k) deep_args = std::string("abs(").append(deep_args).append(")");
  for (const std::string& s : {deep, deep_signs, deep_powers, deep_args}) {
    try {
      (void)Expression(s, {"t"}, "test");
      ADD_FAILURE() << "accepted a source 5000 levels deep";
    } catch (const Error& err) {
      EXPECT_EQ(err.kind(), ErrorKind::kUsage);
      EXPECT_NE(std::string(err.what()).find("nests deeper than 500 levels"), std::string::npos) << err.what();
    }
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

// --- The values against muParser --------------------------------------------

double nan_min(const double* a, int n) {
  double r = a[0];
  for (int i = 0; i < n; ++i)
    r = std::isnan(a[i]) || std::isnan(r) ? std::numeric_limits<double>::quiet_NaN() : std::min(r, a[i]);
  return r;
}
double nan_max(const double* a, int n) {
  double r = a[0];
  for (int i = 0; i < n; ++i)
    r = std::isnan(a[i]) || std::isnan(r) ? std::numeric_limits<double>::quiet_NaN() : std::max(r, a[i]);
  return r;
}

/// muParser's value of `source` at t, x (pi and e defined as Expression does;
/// with `nan_min_max`, min and max redefined to be NaN when an argument is, as
/// contrail's are); NaN when it refuses.
double mu_value(const std::string& source, double t, double x, bool nan_min_max = true) {
  mu::Parser p;
  if (nan_min_max) {
    p.DefineFun("min", nan_min);
    p.DefineFun("max", nan_max);
  }
  p.DefineConst("pi", std::numbers::pi);
  p.DefineConst("e", std::numbers::e);
  p.DefineVar("t", &t);
  p.DefineVar("x", &x);
  p.SetExpr(source);
  return p.Eval();
}

/// Whether two values agree: both NaN, equal (infinities of one sign), or
/// within 1e-12 relative (libm's pow against muParser's t*t*t for t^3,
/// std::asinh against its log formula: a few ulp).
bool agree(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (a == b) return true;
  return std::abs(a - b) <= 1e-12 * std::max({1.0, std::abs(a), std::abs(b)});
}

TEST(ExpressionValues, FixedCasesMatchMuParser) {
  const std::vector<std::string> sources = {
      "9.8 + sin(t)",
      "-2^2",
      "2^3^2",
      "2^-2^2",
      "t ^ 2 ^ 3",
      "-t^2",
      "2*-t",
      "2^+t",
      "t--1",
      "1 - -1",
      "3 * +2",
      "- (2)",
      "1.",
      ".5",
      "1e+3",
      "2.5E-3*t",
      "1 ? 2 : 3 + 4",
      "3 ? 1 : 2 ? 5 : 6",
      "1 && 0 || 1",
      "1 == 1 == 1",
      "1<2<3",
      "t<=x",
      "t!=x",
      "2>=2",
      "t > 0.5 && x < 0",
      "exp(1)-e",
      "ln(e)",
      "log(100)",
      "log10(1000)",
      "log2(8)",
      "2 ^ 0.5",
      "sqrt(-1)",
      "log(-1)",
      "1/0",
      "-1/0",
      "0/0",
      "avg(1,2)",
      "max(1,2,x)",
      "min(t, x, 3)",
      "sum(1,2,3)",
      "sum(t)",
      "avg(t, x, 1, 2)",
      "atan2(1,2)",
      "atan2(x, t)",
      "rint(2.5)",
      "rint(-0.5)",
      "sign(-0)",
      "sign(x)",
      "abs(x)",
      "abs(-3)",
      "asinh(t)",
      "acosh(1 + t)",
      "atanh(t)",
      "tan(t)",
      "asin(t)",
      "acos(x/2)",
      "atan(x)",
      "sinh(x)",
      "cosh(x)",
      "tanh(x)",
      "_pi*0 + pi",
      "_e - e",
      "t^3",
      "x^3 - t^4",
      "(t + x)^2",
      "t^-1",
      "x^0.5",
      "(-8)^(1/3)",
      "x ? t : 0",
      "(t > x) * t + (t <= x) * x",
      "min(0/0, 1)",
      "max(1, 0/0)",
      "  sin( t ) ^ 2 + cos( t )^2 ",
  };
  for (const std::string& src : sources) {
    const Expression e(src, {"t", "x"}, "test");
    for (const double t : {0.7, -0.3, 2.0}) {
      for (const double x : {-1.3, 0.0, 0.4}) {
        const double vars[2] = {t, x};
        const double mine = e.eval(vars), theirs = mu_value(src, t, x);
        EXPECT_TRUE(agree(mine, theirs)) << src << " at t = " << t << ", x = " << x << ": " << mine << " vs muParser "
                                         << theirs;
      }
    }
  }
}

// Where contrail's values differ from muParser's, on purpose: && and || read
// any nonzero operand as true (as ?: does in both), where muParser truncates
// their operands to integers first; and a sign may follow a sign (--t = t),
// which muParser refuses.
TEST(ExpressionValues, ValuesWhereContrailDiffers) {
  EXPECT_EQ(Expression("0.5 && 1", {}, "test").eval(nullptr), 1.0);
  EXPECT_EQ(mu_value("0.5 && 1", 0.0, 0.0), 0.0);
  EXPECT_EQ(Expression("0.4 || 0", {}, "test").eval(nullptr), 1.0);
  EXPECT_EQ(mu_value("0.4 || 0", 0.0, 0.0), 0.0);
  EXPECT_EQ(Expression("0.5 ? 1 : 2", {}, "test").eval(nullptr), mu_value("0.5 ? 1 : 2", 0.0, 0.0));
  EXPECT_EQ(Expression("--t", {"t"}, "test")(0.25), 0.25);
  EXPECT_THROW(mu_value("--t", 0.25, 0.0), mu::Parser::exception_type);
  // min and max with a NaN argument: NaN (muParser's built-in max(1, NaN) was 1).
  for (const char* src : {"max(1, sqrt(t))", "min(2, sqrt(t))", "max(sqrt(t), 1)", "min(sqrt(t), 2)"})
    EXPECT_TRUE(std::isnan(Expression(src, {"t"}, "test")(-1.0))) << src;
  EXPECT_EQ(mu_value("max(1, sqrt(t))", -1.0, 0.0, false), 1.0);
  EXPECT_EQ(Expression("max(1, sqrt(t), 0.5)", {"t"}, "test")(4.0), 2.0);
}

/// Random expressions over the whole grammar, in t and x: numbers, names,
/// every operator and function, nested up to `depth`.
class RandomSource {
 public:
  explicit RandomSource(std::uint64_t seed) : rng_(seed) {}
  std::string make(int depth) {
    if (depth <= 0 || pick(5) == 0) return leaf();
    static const char* const kUnary[] = {"sin",   "cos",  "tan",   "exp",   "log",   "ln",   "log2",
                                         "log10", "sqrt", "abs",   "tanh",  "sinh",  "cosh", "atan",
                                         "asin",  "acos", "asinh", "acosh", "atanh", "rint", "sign"};
    static const char* const kBinary[] = {"+", "-", "*", "/", "^", "<", ">", "<=", ">=", "==", "!=", "&&", "||"};
    static const char* const kVariadic[] = {"min", "max", "sum", "avg"};
    switch (pick(7)) {
      case 0:
        return std::string(kUnary[pick(std::size(kUnary))]) + "(" + make(depth - 1) + ")";
      case 1:
      case 2: {
        const std::string op = kBinary[pick(std::size(kBinary))];
        if (op == "^") return "(" + make(depth - 1) + ")^" + small_exponent();
        if (op == "&&" || op == "||")  // parenthesised: its operands stay the comparisons
          return "(" + comparison(depth - 1) + " " + op + " " + comparison(depth - 1) + ")";
        return make(depth - 1) + " " + op + " " + make(depth - 1);
      }
      case 3:
        return "(" + make(depth - 1) + ")";
      case 4: {  // muParser refuses a sign right after a sign (--t): parenthesised then
        const std::string operand = make(depth - 1);
        const bool signed_operand = operand[0] == '-' || operand[0] == '+';
        return (pick(2) ? "-" : "+") + (signed_operand ? "(" + operand + ")" : operand);
      }
      case 5: {
        std::string s = std::string(kVariadic[pick(std::size(kVariadic))]) + "(" + make(depth - 1);
        for (int k = 0, n = static_cast<int>(pick(3)); k < n; ++k) s += ", " + make(depth - 1);
        return s + ")";
      }
      default:
        if (pick(2)) return "atan2(" + make(depth - 1) + ", " + make(depth - 1) + ")";
        return make(depth - 1) + " ? " + make(depth - 1) + " : " + make(depth - 1);
    }
  }

 private:
  std::size_t pick(std::size_t n) { return static_cast<std::size_t>(rng_() % n); }
  /// An operand of && and ||: a comparison, 1 or 0 (muParser truncates a
  /// fractional operand of && and || to an integer, 0.5 && 1 = 0, where
  /// contrail reads any nonzero value as true: ValuesWhereContrailDiffers).
  std::string comparison(int depth) {
    static const char* const kCompare[] = {"<", ">", "<=", ">=", "==", "!="};
    return "(" + make(depth) + " " + kCompare[pick(std::size(kCompare))] + " " + make(depth) + ")";
  }
  std::string leaf() {
    static const char* const kLeaves[] = {"t", "x", "pi", "e", "2", "0.5", "3.25", "1e-2", ".75", "10", "0"};
    return kLeaves[pick(std::size(kLeaves))];
  }
  std::string small_exponent() {
    static const char* const kExponents[] = {"2", "3", "-1", "0.5", "t", "-x", "(1/3)", "4"};
    return kExponents[pick(std::size(kExponents))];
  }
  Rng rng_;
};

// 4000 random expressions, each at 9 points: the values agree with muParser's
// (both NaN, or within 1e-12 relative). A comparison of two nearly equal
// values could tip the other way where the two round differently (t^3 is
// t*t*t in muParser, pow here); the fixed seed makes the check
// deterministic, and the count of such flips is bounded, not zero.
TEST(ExpressionValues, RandomExpressionsMatchMuParser) {
  RandomSource gen(20261216);
  int checked = 0, finite = 0;
  std::vector<std::string> mismatches;
  for (int k = 0; k < 4000; ++k) {
    const std::string src = gen.make(4);
    const Expression e(src, {"t", "x"}, "test");
    for (const double t : {0.7, -0.3, 2.0}) {
      for (const double x : {-1.3, 0.25, 0.4}) {
        const double vars[2] = {t, x};
        double theirs = 0.0;
        try {
          theirs = mu_value(src, t, x);
        } catch (const mu::Parser::exception_type& err) {
          ADD_FAILURE() << "muParser refuses " << src << ": " << err.GetMsg();
          return;
        }
        const double mine = e.eval(vars);
        ++checked;
        if (std::isfinite(mine)) ++finite;
        if (!agree(mine, theirs) && mismatches.size() < 20)
          mismatches.push_back(src + " at t = " + std::to_string(t) + ", x = " + std::to_string(x) + ": " +
                               std::to_string(mine) + " vs muParser " + std::to_string(theirs));
      }
    }
  }
  EXPECT_EQ(checked, 36000);
  EXPECT_GT(finite, 18000);  // most are finite: the check is not NaN against NaN
  EXPECT_TRUE(mismatches.empty()) << mismatches.size() << " mismatches, the first: " << mismatches.front();
}

// Every refusal is one line: "where: cannot parse expression '<source>': <why at position N> (expected ...)".
TEST(ExpressionValues, ErrorsSayWhatAndWhere) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "the expression is empty"},
      {"   ", "the expression is empty"},
      {"1 +", "the expression ends where a value was expected"},
      {"2t", "unexpected 't' at position 2"},
      {"sin t", "'sin' at position 1 is a function: write sin(...)"},
      {"foo(1)", "unknown function 'foo' at position 1"},
      {"1 + a", "unknown name 'a' at position 5"},
      {"sin(1, 2)", "'sin' at position 1 takes one argument (got 2)"},
      {"atan2(1)", "'atan2' at position 1 takes two arguments (got 1)"},
      {"min()", "'min' at position 1 needs an argument"},
      {"(1", "the '(' at position 1 is never closed"},
      {"2 * sin(1", "the '(' of 'sin' at position 5 is never closed"},
      {"1)", "unexpected ')' at position 2"},
      {"()", "unexpected ')' at position 2"},
      {"t = 3", "unexpected '=' at position 3 (a comparison is written ==)"},
      {"1, 2", "unexpected ',' at position 2 (a ',' separates the arguments of a function)"},
      {"1 | 2", "unexpected '|' at position 3 (the logical operators are || and &&)"},
      {"1 ? 2", "the '?' at position 3 has no ':'"},
      {"1 : 2", "unexpected ':' at position 3"},
      {"1e400", "the number '1e400' at position 1 is out of the range of doubles"},
      {"1.2.3", "cannot read the number '1.2.3' at position 1"},
      {"t(1)", "'t' at position 1 is not a function"},
      {"pi(1)", "'pi' at position 1 is not a function"},
      {"5 % 2", "unexpected '%' at position 3"},
      {"!t", "unexpected '!' at position 1"},
  };
  for (const auto& [src, why] : cases) {
    try {
      (void)Expression(src, {"t"}, "plant.g");
      ADD_FAILURE() << "accepted '" << src << "'";
    } catch (const Error& err) {
      const std::string msg = err.what();
      EXPECT_EQ(err.kind(), ErrorKind::kUsage) << src;
      EXPECT_EQ(
          msg.rfind("plant.g: cannot parse expression '" + src + "': " + why + " (expected an expression in t,", 0), 0u)
          << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}

// eval is thread-safe on one object and on copies (they share the program), and
// a copy's value is the original's.
TEST(ExpressionValues, EvalIsThreadSafeAndCopiesShareIt) {
  const Expression e("sin(t)*cos(2*t) + exp(-t)/(1+t^2) + (t > 1 ? t^3 : -t)", {"t"}, "test");
  const Expression copy = e;
  std::vector<std::thread> threads;
  std::vector<int> failures(4, 0);
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (int i = 0; i < 20000; ++i) {
        const double t = -2.0 + 1e-4 * i;
        const double want = std::sin(t) * std::cos(2 * t) + std::exp(-t) / (1 + t * t) + (t > 1 ? std::pow(t, 3) : -t);
        if (e(t) != want || copy(t) != want) {
          ++failures[static_cast<std::size_t>(k)];
          if (k == 0) ADD_FAILURE() << "t = " << t << ": " << e(t) << " vs " << want;
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int f : failures) EXPECT_EQ(f, 0);
}

}  // namespace
}  // namespace contrail
