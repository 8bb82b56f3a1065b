// Reference::enclose (references/reference.hpp): the ranges of qr, qrd and
// qrdd over random time intervals hold eval() at random times inside, for the
// sinusoid, the point-to-point motion (intervals straddling its start and end)
// and expression references; an expression without an interval extension
// gives false.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "contrail/expr/expression_reference.hpp"
#include "contrail/references/reference.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

using Rng = std::mt19937_64;
using testing::vec;

double uniform(Rng& rng, double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

/// eval() at `points` times in t (its ends included) lies in the enclosure over t.
void expect_encloses(const Reference& r, Interval t, Rng& rng, int points = 40) {
  const int n = r.dof();
  IVec qr(n), qrd(n), qrdd(n);
  ASSERT_TRUE(r.enclose(t, qr, qrd, qrdd)) << r.kind();
  Vec q(n), qd(n), qdd(n);
  for (int k = 0; k < points; ++k) {
    const double s = k == 0   ? t.lo
                     : k == 1 ? t.hi
                              : std::clamp(t.lo + uniform(rng, 0.0, 1.0) * (t.hi - t.lo), t.lo, t.hi);
    r.eval(s, q, qd, qdd);
    for (int i = 0; i < n; ++i) {
      EXPECT_TRUE(qr[i].contains(q[i])) << r.kind() << " qr[" << i << "] on [" << t.lo << ", " << t.hi << "] at " << s
                                        << ": " << q[i] << " not in [" << qr[i].lo << ", " << qr[i].hi << "]";
      EXPECT_TRUE(qrd[i].contains(qd[i])) << r.kind() << " qrd[" << i << "] on [" << t.lo << ", " << t.hi << "] at "
                                          << s << ": " << qd[i] << " not in [" << qrd[i].lo << ", " << qrd[i].hi << "]";
      EXPECT_TRUE(qrdd[i].contains(qdd[i]))
          << r.kind() << " qrdd[" << i << "] on [" << t.lo << ", " << t.hi << "] at " << s << ": " << qdd[i]
          << " not in [" << qrdd[i].lo << ", " << qrdd[i].hi << "]";
    }
  }
}

TEST(ReferenceEnclosure, DefaultHasNone) {
  struct Still final : Reference {
    int dof() const override { return 1; }
    void eval(double, VecRef qr, VecRef qrd, VecRef qrdd) const override { qr[0] = qrd[0] = qrdd[0] = 0.0; }
    std::unique_ptr<Reference> clone() const override { return std::make_unique<Still>(*this); }
    std::string kind() const override { return "still"; }
  };
  IVec a(1), b(1), c(1);
  EXPECT_FALSE(Still().enclose(Interval(0.0, 1.0), a, b, c));
}

TEST(ReferenceEnclosure, SinusoidHoldsEvalOverRandomIntervals) {
  Rng rng(31);
  for (int ref = 0; ref < 40; ++ref) {
    const int n = 1 + static_cast<int>(rng() % 3);
    Vec off(n), a(n), b(n), w(n);
    for (int i = 0; i < n; ++i) {
      off[i] = uniform(rng, -2.0, 2.0);
      a[i] = uniform(rng, -3.0, 3.0);
      b[i] = uniform(rng, -3.0, 3.0);
      w[i] = i == 2 ? 0.0 : uniform(rng, -4.0, 4.0);  // a constant coordinate too
    }
    const SinusoidReference r(off, a, b, w);
    for (int k = 0; k < 50; ++k) {
      const double lo = uniform(rng, -20.0, 20.0);
      const double width = k % 5 == 0 ? 0.0 : std::pow(10.0, uniform(rng, -10.0, 1.0));
      expect_encloses(r, Interval(lo, lo + width), rng);
    }
  }
  // The paper's reference over one period: bounded by offset +- (|a| + |b|).
  const testing::PaperExample paper;
  IVec qr(2), qrd(2), qrdd(2);
  ASSERT_TRUE(paper.ref.enclose(Interval(0.0, 2.0 * M_PI), qr, qrd, qrdd));
  EXPECT_LE(qr[0].lo, -1.0);  // sin t reaches -1
  EXPECT_GE(qr[0].lo, -1.0 - 1e-12);
  EXPECT_LE(qr[0].hi, 1.0 + 1e-12);
  EXPECT_GE(qr[1].lo, 0.5 - 1e-12);
  EXPECT_LE(qr[1].hi, 2.5 + 1e-12);
}

TEST(ReferenceEnclosure, PointToPointHoldsEvalAcrossItsPieces) {
  Rng rng(32);
  for (int ref = 0; ref < 30; ++ref) {
    const int n = 1 + static_cast<int>(rng() % 3);
    Vec q0(n), q1(n);
    for (int i = 0; i < n; ++i) q0[i] = uniform(rng, -3.0, 3.0), q1[i] = uniform(rng, -3.0, 3.0);
    const double t0 = uniform(rng, -1.0, 2.0), t1 = t0 + std::pow(10.0, uniform(rng, -2.0, 1.0));
    const PointToPointReference r(q0, q1, t0, t1);
    const double T = t1 - t0;
    const std::vector<Interval> special = {
        {t0 - 1.0, t0},
        {t0, t0},
        {t1, t1},
        {t1, t1 + 1.0},
        {t0 - 0.5, t0 + 0.1 * T},
        {t1 - 0.1 * T, t1 + 0.5},
        {t0 - 1.0, t1 + 1.0},
        {t0, t1},
        {t0 + 0.2 * T, t0 + 0.25 * T},
        {t0 + 0.7 * T, t0 + 0.8 * T},
        {t0 + 0.5 * T, t0 + 0.5 * T},
    };
    for (const Interval& t : special) expect_encloses(r, t, rng);
    for (int k = 0; k < 60; ++k) {
      const double lo = uniform(rng, t0 - 0.5 * T, t1 + 0.5 * T);
      const double width = k % 6 == 0 ? 0.0 : std::pow(10.0, uniform(rng, -12.0, 0.5)) * T;
      expect_encloses(r, Interval(lo, lo + width), rng);
    }
    // Tight where it matters: over the whole motion, |qrd| <= 1.875 |d| / T and
    // |qrdd| <= 10/sqrt(3) |d| / T^2 (the profile's extrema), up to rounding.
    IVec qr(n), qrd(n), qrdd(n);
    ASSERT_TRUE(r.enclose(Interval(t0 - 1.0, t1 + 1.0), qr, qrd, qrdd));
    for (int i = 0; i < n; ++i) {
      const double d = std::abs(q1[i] - q0[i]);
      EXPECT_LE(qrd[i].mag(), 1.875 * d / T * (1.0 + 1e-9) + 1e-12) << i;
      EXPECT_LE(qrdd[i].mag(), 5.7735026919 * d / (T * T) * (1.0 + 1e-9) + 1e-12) << i;
      EXPECT_GE(qr[i].lo, std::min(q0[i], q1[i]) - 1e-12 * (1.0 + d));
      EXPECT_LE(qr[i].hi, std::max(q0[i], q1[i]) + 1e-12 * (1.0 + d));
    }
    // Before the start: held at q0, at rest.
    ASSERT_TRUE(r.enclose(Interval(t0 - 2.0, t0 - 1.0), qr, qrd, qrdd));
    for (int i = 0; i < n; ++i) {
      EXPECT_TRUE(qr[i].contains(q0[i]));
      EXPECT_LT(qr[i].width(), 1e-12);
      EXPECT_LT(qrd[i].mag(), 1e-300);
      EXPECT_LT(qrdd[i].mag(), 1e-300);
    }
  }
}

std::vector<Expression> exprs(std::initializer_list<const char*> src) {
  std::vector<Expression> v;
  for (const char* s : src) v.emplace_back(s, std::vector<std::string>{"t"}, "reference");
  return v;
}

TEST(ReferenceEnclosure, ExpressionReferenceByItsExpressions) {
  const ExpressionReference r(exprs({"sin(t)", "t^2 - 1"}), exprs({"cos(t)", "2*t"}), exprs({"-sin(t)", "2"}));
  Rng rng(33);
  for (int k = 0; k < 200; ++k) {
    const double lo = uniform(rng, -10.0, 10.0);
    expect_encloses(r, Interval(lo, lo + (k % 4 == 0 ? 0.0 : uniform(rng, 0.0, 3.0))), rng);
  }
  IVec qr(2), qrd(2), qrdd(2);
  ASSERT_TRUE(r.enclose(Interval(-1.0, 2.0), qr, qrd, qrdd));
  EXPECT_LE(qr[1].lo, -1.0);  // t^2 over [-1, 2] is [0, 4]: not [-2, 4]
  EXPECT_GT(qr[1].lo, -1.0 - 1e-12);
  // One expression without an interval extension: none for the reference.
  const ExpressionReference u(exprs({"sin(t)", "rint(t)"}), exprs({"cos(t)", "0"}), exprs({"-sin(t)", "0"}));
  EXPECT_FALSE(u.enclose(Interval(0.0, 1.0), qr, qrd, qrdd));
  const ExpressionReference v(exprs({"sin(t)"}), exprs({"cos(t)"}), exprs({"t > 1 ? 0 : -sin(t)"}));
  IVec a(1), b(1), c(1);
  EXPECT_FALSE(v.enclose(Interval(0.0, 1.0), a, b, c));
  // Clones keep it.
  ASSERT_TRUE(r.clone()->enclose(Interval(0.5), qr, qrd, qrdd));
  EXPECT_TRUE(qr[0].contains(std::sin(0.5)));
}

}  // namespace
}  // namespace contrail
