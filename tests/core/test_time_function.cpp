// TimeFunction (core/time_function.hpp): a std::function-like function of time
// (empty, callable, copied by value) with an optional enclosure over time
// intervals, captured from a callable's enclose() member or given explicitly.

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

#include "contrail/core/time_function.hpp"

namespace contrail {
namespace {

/// f(t) = a t + b with an exact-arithmetic enclosure (outward rounded).
struct Affine {
  double a = 0.0, b = 0.0;
  double operator()(double t) const { return a * t + b; }
  bool enclose(Interval t, Interval* out) const {
    *out = Interval(a) * t + Interval(b);
    return true;
  }
};

/// Has an enclose() member but reports it unavailable (as an Expression of rint does).
struct Unavailable {
  double operator()(double t) const { return t; }
  bool enclose(Interval, Interval*) const { return false; }
  bool has_enclosure() const { return false; }
};

double twice(double t) { return 2.0 * t; }

TEST(TimeFunction, EmptyByDefault) {
  const TimeFunction f;
  EXPECT_FALSE(static_cast<bool>(f));
  EXPECT_TRUE(!f);
  EXPECT_THROW((void)f(1.0), std::bad_function_call);
  Interval r(3.0);
  EXPECT_FALSE(f.enclose(Interval(0.0, 1.0), &r));
  EXPECT_EQ(r, Interval(3.0));
  EXPECT_FALSE(f.has_enclosure());
  const TimeFunction braces = {};
  EXPECT_FALSE(static_cast<bool>(braces));
  // An empty std::function and a null function pointer give the empty function too.
  EXPECT_FALSE(static_cast<bool>(TimeFunction(std::function<double(double)>())));
  double (*null)(double) = nullptr;
  EXPECT_FALSE(static_cast<bool>(TimeFunction(null)));
  EXPECT_FALSE(static_cast<bool>(TimeFunction(std::function<double(double)>(), nullptr)));
}

TEST(TimeFunction, CallablesWithoutAnEnclosure) {
  TimeFunction f = [](double t) { return 9.8 + std::sin(t); };
  ASSERT_TRUE(static_cast<bool>(f));
  EXPECT_DOUBLE_EQ(f(0.5), 9.8 + std::sin(0.5));
  EXPECT_FALSE(f.has_enclosure());
  Interval r;
  EXPECT_FALSE(f.enclose(Interval(0.0, 1.0), &r));
  const double v = f ? f(1.0) : -1.0;
  EXPECT_DOUBLE_EQ(v, 9.8 + std::sin(1.0));
  f = nullptr;
  EXPECT_FALSE(static_cast<bool>(f));
  f = twice;  // a function
  EXPECT_EQ(f(3.0), 6.0);
  f = &twice;
  EXPECT_EQ(f(4.0), 8.0);
  const std::function<double(double)> sf = [](double t) { return -t; };
  f = sf;
  EXPECT_EQ(f(4.0), -4.0);
  EXPECT_FALSE(f.has_enclosure());
}

// Copies copy the callable: a stateful one evolves independently in each copy.
TEST(TimeFunction, CopiesAreIndependent) {
  TimeFunction counter = [n = 0](double) mutable { return static_cast<double>(++n); };
  EXPECT_EQ(counter(0.0), 1.0);
  EXPECT_EQ(counter(0.0), 2.0);
  TimeFunction copy = counter;
  EXPECT_EQ(copy(0.0), 3.0);
  EXPECT_EQ(copy(0.0), 4.0);
  EXPECT_EQ(counter(0.0), 3.0);
  TimeFunction assigned;
  assigned = counter;
  EXPECT_EQ(assigned(0.0), 4.0);
  EXPECT_EQ(counter(0.0), 4.0);
  TimeFunction moved = std::move(assigned);
  EXPECT_EQ(moved(0.0), 5.0);
}

TEST(TimeFunction, CapturesAnEncloseMember) {
  const TimeFunction f = Affine{-1.5, 0.25};
  ASSERT_TRUE(f.has_enclosure());
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-10.0, 10.0), w(0.0, 3.0), s(0.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    const double lo = u(rng);
    const Interval t(lo, lo + (k % 5 == 0 ? 0.0 : w(rng)));
    Interval r;
    ASSERT_TRUE(f.enclose(t, &r));
    for (int j = 0; j < 20; ++j) {
      const double x = std::min(t.hi, t.lo + s(rng) * (t.hi - t.lo));
      EXPECT_TRUE(r.contains(f(x))) << x;
    }
    EXPECT_TRUE(r.contains(f(t.lo)) && r.contains(f(t.hi)));
  }
  // Copies keep the enclosure.
  const TimeFunction copy = f;
  EXPECT_TRUE(copy.has_enclosure());
  Interval r;
  ASSERT_TRUE(copy.enclose(Interval(0.0, 1.0), &r));
  EXPECT_TRUE(r.contains(Interval(-1.25, 0.25)));
  // A callable reporting its enclosure unavailable.
  const TimeFunction none = Unavailable{};
  EXPECT_FALSE(none.has_enclosure());
  EXPECT_FALSE(none.enclose(Interval(0.0, 1.0), &r));
}

TEST(TimeFunction, ExplicitFunctionAndEnclosure) {
  const TimeFunction f([](double t) { return t * t; },
                       [](Interval t, Interval* out) {
                         *out = sqr(t);
                         return true;
                       });
  ASSERT_TRUE(f.has_enclosure());
  Interval r;
  ASSERT_TRUE(f.enclose(Interval(-1.0, 2.0), &r));
  EXPECT_EQ(r.lo, 0.0);
  EXPECT_GE(r.hi, 4.0);
  EXPECT_EQ(f(3.0), 9.0);
  // Without an enclosure function: none.
  const TimeFunction g([](double t) { return t; }, nullptr);
  EXPECT_TRUE(static_cast<bool>(g));
  EXPECT_FALSE(g.has_enclosure());
  EXPECT_FALSE(g.enclose(Interval(0.0), &r));
}

}  // namespace
}  // namespace contrail
