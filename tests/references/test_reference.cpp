// Tests of the reference trajectories: derivative consistency, the quintic's
// endpoint conditions, period(), and check_reference_consistency.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "contrail/core/error.hpp"
#include "contrail/expr/expression_reference.hpp"
#include "contrail/references/reference.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

using testing::vec;

/// Central differences of qr and qrd against qrd and qrdd at time t. With
/// h = 1e-5 the truncation error is h^2/6 |q'''| ~ 1e-10 |q'''| and rounding
/// ~1e-16 |q| / h ~ 1e-11 |q|: 1e-7 (1 + |.|) leaves a wide margin.
void expect_consistent(const Reference& r, double t) {
  const int n = r.dof();
  const double h = 1e-5;
  Vec q(n), qd(n), qdd(n), qp(n), qdp(n), qddp(n), qm(n), qdm(n), qddm(n);
  r.eval(t, q, qd, qdd);
  r.eval(t + h, qp, qdp, qddp);
  r.eval(t - h, qm, qdm, qddm);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(qd[i], (qp[i] - qm[i]) / (2 * h), 1e-7 * (1.0 + std::abs(qd[i]))) << "qrd[" << i << "] at " << t;
    EXPECT_NEAR(qdd[i], (qdp[i] - qdm[i]) / (2 * h), 1e-7 * (1.0 + std::abs(qdd[i]))) << "qrdd[" << i << "] at " << t;
  }
}

TEST(SinusoidReference, PaperReferenceValuesAndDerivatives) {
  const SinusoidReference r(vec({0.0, 1.5}), vec({1.0, 0.0}), vec({0.0, -1.0}), vec({1.0, 1.0}));
  Vec q(2), qd(2), qdd(2);
  for (double t : {0.0, 0.4, 1.7, 3.3, 9.9}) {
    r.eval(t, q, qd, qdd);
    // qr = [sin t, 1.5 - cos t], qrd = [cos t, sin t], qrdd = [-sin t, cos t] (docs/method.md §4).
    EXPECT_NEAR(q[0], std::sin(t), 1e-15);
    EXPECT_NEAR(q[1], 1.5 - std::cos(t), 1e-15);
    EXPECT_NEAR(qd[0], std::cos(t), 1e-15);
    EXPECT_NEAR(qd[1], std::sin(t), 1e-15);
    EXPECT_NEAR(qdd[0], -std::sin(t), 1e-15);
    EXPECT_NEAR(qdd[1], std::cos(t), 1e-15);
    expect_consistent(r, t);
  }
  // Other frequencies and both amplitudes at once.
  const SinusoidReference r2(vec({0.2}), vec({0.7}), vec({-0.4}), vec({3.0}));
  for (double t : {0.1, 1.0, 2.5}) expect_consistent(r2, t);
}

TEST(PointToPointReference, QuinticEndpointsAndDerivatives) {
  const Vec q0 = vec({1.0, -2.0}), q1 = vec({3.0, 0.5});
  const double t0 = 0.5, t1 = 2.5;
  const PointToPointReference r(q0, q1, t0, t1);
  Vec q(2), qd(2), qdd(2);
  for (double t : {0.0, t0, t1, 4.0}) {
    r.eval(t, q, qd, qdd);
    const Vec& expect = t <= t0 ? q0 : q1;
    EXPECT_LT((q - expect).norm(), 1e-15) << "t = " << t;
    EXPECT_EQ(qd.norm(), 0.0) << "t = " << t;
    EXPECT_EQ(qdd.norm(), 0.0) << "t = " << t;
  }
  // Near the ends velocity and acceleration vanish continuously:
  // s' ~ 30 tau^2 / T and s'' ~ 60 tau / T^2 for small tau.
  r.eval(t0 + 1e-4, q, qd, qdd);
  EXPECT_LT(qd.norm(), 1e-6);
  EXPECT_LT(qdd.norm(), 1e-2);
  r.eval(t1 - 1e-4, q, qd, qdd);
  EXPECT_LT(qd.norm(), 1e-6);
  EXPECT_LT(qdd.norm(), 1e-2);
  // Symmetry of the minimum-jerk profile: halfway at the middle time, with
  // peak velocity 15/8 (q1 - q0) / T and zero acceleration there.
  r.eval(0.5 * (t0 + t1), q, qd, qdd);
  EXPECT_LT((q - 0.5 * (q0 + q1)).norm(), 1e-14);
  EXPECT_LT((qd - 15.0 / 8.0 * (q1 - q0) / (t1 - t0)).norm(), 1e-14);
  EXPECT_LT(qdd.norm(), 1e-13);
  for (double t : {0.7, 1.2, 1.9, 2.3}) expect_consistent(r, t);
}

std::vector<Expression> exprs(std::initializer_list<const char*> src, const std::string& where) {
  std::vector<Expression> v;
  for (const char* s : src) v.emplace_back(s, std::vector<std::string>{"t"}, where);
  return v;
}

// period(): 2 pi over the smallest nonzero |omega_i| (the slowest coordinate
// sets it; constant coordinates do not count), NaN when nothing moves or the
// reference is not periodic.
TEST(SinusoidReference, PeriodIsTwoPiOverTheSmallestNonzeroOmega) {
  const Vec z = vec({0.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(SinusoidReference(z, z, z, vec({1.0, 1.0, 1.0})).period(), 2.0 * M_PI);
  EXPECT_DOUBLE_EQ(SinusoidReference(z, z, z, vec({4.0, 0.0, 2.0})).period(), M_PI);
  EXPECT_DOUBLE_EQ(SinusoidReference(z, z, z, vec({-0.5, 3.0, 0.0})).period(), 4.0 * M_PI);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(SinusoidReference(z, z, z, vec({0.0, 0.0, 0.0})).period()));
  EXPECT_TRUE(std::isnan(SinusoidReference(z, z, z, vec({0.0, nan, inf})).period()));
  EXPECT_DOUBLE_EQ(SinusoidReference(z, z, z, vec({inf, 2.0, nan})).period(), M_PI);
  // The paper's reference: period 2 pi.
  EXPECT_DOUBLE_EQ(testing::PaperExample{}.ref.period(), 2.0 * M_PI);
  // The reference repeats after one period.
  const SinusoidReference r(vec({0.2, 1.0}), vec({0.7, 0.0}), vec({-0.4, 2.0}), vec({3.0, 1.5}));
  Vec q(2), qd(2), qdd(2), qp(2), qdp(2), qddp(2);
  r.eval(0.3, q, qd, qdd);
  r.eval(0.3 + r.period(), qp, qdp, qddp);
  EXPECT_LT((q - qp).norm(), 1e-12);
  EXPECT_LT((qd - qdp).norm(), 1e-12);
}

TEST(Reference, PeriodIsNanWhenNotPeriodic) {
  EXPECT_TRUE(std::isnan(PointToPointReference(vec({0.0}), vec({1.0}), 0.0, 1.0).period()));
  const ExpressionReference e(exprs({"sin(t)"}, "q"), exprs({"cos(t)"}, "dq"), exprs({"-sin(t)"}, "ddq"));
  EXPECT_TRUE(std::isnan(e.period()));
}

TEST(CheckReferenceConsistency, AcceptsCorrectExpressions) {
  const ExpressionReference r(exprs({"sin(t)", "t^2"}, "reference.q"), exprs({"cos(t)", "2*t"}, "reference.dq"),
                              exprs({"-sin(t)", "2"}, "reference.ddq"));
  EXPECT_NO_THROW(check_reference_consistency(r, 0.0, 10.0, 101, 1e-6, "reference"));
  expect_consistent(r, 1.3);
}

TEST(CheckReferenceConsistency, RejectsWrongVelocityNamingComponentAndTime) {
  // Component 2's dq is wrong (3t instead of 2t) for t > 0; at t = 0 it is
  // right. ddq = 3 is consistent with the wrong dq, so only dq is flagged.
  const ExpressionReference r(exprs({"sin(t)", "t^2"}, "reference.q"), exprs({"cos(t)", "3*t"}, "reference.dq"),
                              exprs({"-sin(t)", "3"}, "reference.ddq"));
  try {
    check_reference_consistency(r, 0.0, 10.0, 101, 1e-6, "reference");
    FAIL() << "accepted a wrong dq";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUsage);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("reference.dq[1]"), std::string::npos) << msg;
    // The first sample after t = 0 is t = 0.1.
    EXPECT_NE(msg.find("t = 0.1"), std::string::npos) << msg;
  }
  // A wrong acceleration is caught too.
  const ExpressionReference r2(exprs({"sin(t)"}, "q"), exprs({"cos(t)"}, "dq"), exprs({"sin(t)"}, "ddq"));
  EXPECT_THROW(check_reference_consistency(r2, 0.0, 5.0, 11, 1e-6, "reference"), Error);
}

}  // namespace
}  // namespace contrail
