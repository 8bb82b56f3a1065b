// Enclosures of the parameters over time intervals and boxes:
// ParameterSchedule::enclose (models/true_plant.hpp) and UncertaintySet::enclose
// (models/uncertainty.hpp) hold eval() and point() at random times and unit-box
// points inside; a function of t without an enclosure gives false.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "contrail/expr/expression.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/models/uncertainty.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

using Rng = std::mt19937_64;
using testing::vec;

double uniform(Rng& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

/// A random sub-interval of [lo, hi] (a point one time in five).
Interval sub_interval(Rng& rng, double lo, double hi, int k) {
  double a = uniform(rng, lo, hi), b = k % 5 == 0 ? a : uniform(rng, lo, hi);
  if (b < a) std::swap(a, b);
  return {a, b};
}

double inside(Rng& rng, const Interval& a, int k) {
  if (k == 0) return a.lo;
  if (k == 1) return a.hi;
  return std::clamp(a.lo + uniform(rng, 0.0, 1.0) * (a.hi - a.lo), a.lo, a.hi);
}

TEST(ParameterEnclosure, ScheduleHoldsEvalOverRandomTimeIntervals) {
  std::vector<ParameterSource> src(4);
  src[0].value = 11.0;
  src[1].fn = Expression("1.1 * (1 + 0.05 * sin(3 * t))", {"t"}, "m");
  src[2].value = 0.9;
  src[3].fn = TimeFunction([](double t) { return 9.8 + t * t; },
                           [](Interval t, Interval* out) {
                             *out = 9.8 + sqr(t);
                             return true;
                           });
  const ParameterSchedule schedule(src);
  Rng rng(41);
  IVec theta(4);
  Vec th(4);
  for (int k = 0; k < 500; ++k) {
    const Interval t = sub_interval(rng, -10.0, 10.0, k);
    ASSERT_TRUE(schedule.enclose(t, theta));
    EXPECT_EQ(theta[0], Interval(11.0));  // constants: points
    EXPECT_EQ(theta[2], Interval(0.9));
    for (int j = 0; j < 30; ++j) {
      const double s = inside(rng, t, j);
      schedule.eval(s, th);
      for (int i = 0; i < 4; ++i) EXPECT_TRUE(theta[i].contains(th[i])) << i << " at t = " << s;
    }
  }
  // The paper's true plant: g = 9.8 + sin t over [0, pi] is [9.8, 10.8].
  const testing::PaperExample paper;
  ASSERT_TRUE(paper.true_plant().schedule().enclose(Interval(0.0, M_PI), theta));
  EXPECT_LE(theta[3].lo, 9.8);
  EXPECT_GE(theta[3].hi, 10.8);
  EXPECT_LT(theta[3].width(), 1.0 + 1e-9);
  // A function of t without an enclosure: false.
  std::vector<ParameterSource> plain(1);
  plain[0].fn = [](double t) { return t; };
  IVec one(1);
  EXPECT_FALSE(ParameterSchedule(plain).enclose(Interval(0.0, 1.0), one));
  plain[0].fn = Expression("rint(t)", {"t"}, "p");
  EXPECT_FALSE(ParameterSchedule(plain).enclose(Interval(0.0, 1.0), one));
  // A constant schedule always has one.
  IVec two(2);
  ASSERT_TRUE(ParameterSchedule::constant(vec({1.0, 2.0})).enclose(Interval(0.0, 5.0), two));
  EXPECT_EQ(two[1], Interval(2.0));
}

TEST(ParameterEnclosure, UncertaintySetHoldsPointOverRandomSubBoxes) {
  const testing::PaperExample paper;
  const UncertaintySet set = paper.set();  // M in [10, 12], l in [0.8, 1.0], m = 1.1, g = 9.8 + sin t
  ASSERT_EQ(set.uncertain_count(), 2);
  Rng rng(42);
  IVec theta(set.size());
  Vec th(set.size());
  for (int k = 0; k < 500; ++k) {
    const Interval unit[2] = {sub_interval(rng, 0.0, 1.0, k), sub_interval(rng, 0.0, 1.0, k + 1)};
    const Interval t = sub_interval(rng, -5.0, 5.0, k + 2);
    ASSERT_TRUE(set.enclose(unit, t, theta));
    for (int j = 0; j < 30; ++j) {
      const double s[2] = {inside(rng, unit[0], j), inside(rng, unit[1], j)};
      const double time = inside(rng, t, j);
      set.point(s, time, th);
      for (int i = 0; i < set.size(); ++i)
        EXPECT_TRUE(theta[i].contains(th[i])) << i << " at s = " << s[0] << ", " << s[1] << ", t = " << time;
    }
    // The ranged parameters: lo + unit (hi - lo), exactly up to the rounding.
    for (int j = 0; j < 2; ++j) {
      const Interval& p = theta[set.box_index(j)];
      const double want_lo = set.lo(j) + unit[j].lo * (set.hi(j) - set.lo(j));
      const double want_hi = set.lo(j) + unit[j].hi * (set.hi(j) - set.lo(j));
      EXPECT_LE(p.lo, want_lo);
      EXPECT_GE(p.hi, want_hi);
      EXPECT_LT(p.width(), want_hi - want_lo + 1e-13);
    }
  }
  // The whole unit box: the declared ranges; the declared constant a point.
  const Interval whole[2] = {Interval(0.0, 1.0), Interval(0.0, 1.0)};
  ASSERT_TRUE(set.enclose(whole, Interval(0.0), theta));
  EXPECT_TRUE(theta[0].contains(Interval(10.0, 12.0)));
  EXPECT_LT(theta[0].width(), 2.0 + 1e-12);
  EXPECT_EQ(theta[1], Interval(1.1));
  EXPECT_TRUE(theta[3].contains(9.8));
}

TEST(ParameterEnclosure, UncertaintySetWithoutAFunctionEnclosureGivesFalse) {
  const testing::PaperExample paper;
  const UncertaintySet set(*paper.model, paper.nominal,
                           {{"M", 10, 12, {}}, {"g", 0, 0, [](double t) { return 9.8 + std::sin(t); }}});
  IVec theta(set.size());
  const Interval unit[1] = {Interval(0.0, 1.0)};
  EXPECT_FALSE(set.enclose(unit, Interval(0.0, 1.0), theta));
  // Undeclared parameters: the nominal points.
  const UncertaintySet ranged(*paper.model, paper.nominal, {{"M", 10, 12, {}}});
  ASSERT_TRUE(ranged.enclose(unit, Interval(0.0, 1.0), theta));
  for (int i = 1; i < ranged.size(); ++i) EXPECT_EQ(theta[i], Interval(paper.nominal[i]));
}

}  // namespace
}  // namespace contrail
