// The proof of contraction over a region (studies/proof.hpp) and the interval
// closed loop it evaluates (simulation/interval_closed_loop.hpp): enclosures
// that hold every point Jacobian of their box, the box test against exact
// rates, a constant closed loop proven in one box, the paper's CBR proven on a
// small region, a rate above the sampled one refuted with a counterexample,
// a small budget leaving boxes open, and the parts without an interval
// extension named.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <random>

#include "contrail/controllers/computed_torque.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/interval_closed_loop.hpp"
#include "contrail/studies/certify.hpp"
#include "contrail/studies/proof.hpp"
#include "problem_fixture.hpp"

namespace contrail {
namespace {

/// Every entry of the point matrix P inside the interval matrix A, up to the
/// point computation's own rounding (relative 1e-9).
::testing::AssertionResult inside(const IMat& A, const Mat& P) {
  for (Eigen::Index i = 0; i < A.rows(); ++i)
    for (Eigen::Index j = 0; j < A.cols(); ++j) {
      const double slack = 1e-9 * (1.0 + std::abs(P(i, j)));
      if (!(A(i, j).lo - slack <= P(i, j) && P(i, j) <= A(i, j).hi + slack))
        return ::testing::AssertionFailure() << "entry (" << i << ", " << j << ") = " << P(i, j) << " outside ["
                                             << A(i, j).lo << ", " << A(i, j).hi << "]";
    }
  return ::testing::AssertionSuccess();
}

TEST(IntervalClosedLoop, EnclosesThePointJacobiansOfRandomBoxes) {
  // The paper's model under direct, dual and linear CBR and computed torque:
  // random small boxes of (t, e, ed, M, l), the true plant's m = 1.1 and
  // g = 9.8 + sin t over the box's time interval; every sampled point's exact
  // Jacobian lies inside.
  Problem pb = testing::paper_problem();
  const Mat I = Mat::Identity(2, 2);
  pb.controllers.push_back(
      {"dual", "cbr_dual", std::make_shared<CbrDual>(pb.nominal, DualMetric{}, 1.0, 400.0 * I, 4.0)});
  pb.controllers.push_back(
      {"linear", "cbr_linear", std::make_shared<CbrLinear>(pb.nominal, 400.0 * I, 400.0 * I, 0.0 * I, 4.0)});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const TruePlant plant = pb.make_true_plant();
  const auto ref = pb.make_reference();
  for (const auto& spec : pb.controllers) {
    const IntervalClosedLoop il(plant, *ref, *spec.controller);
    for (int b = 0; b < 25; ++b) {
      const double w = 0.002 + 0.05 * U(rng);
      const double tc = 6.0 * U(rng);
      const Interval t(tc, tc + w);
      IVec e(2), ed(2), theta(4);
      Vec ec(2), edc(2);
      for (int i = 0; i < 2; ++i) {
        ec[i] = U(rng) - 0.5, edc[i] = U(rng) - 0.5;
        e[i] = Interval(ec[i], ec[i] + w);
        ed[i] = Interval(edc[i], edc[i] + w);
      }
      const double Mc = 10.0 + 2.0 * U(rng), lc = 0.8 + 0.2 * U(rng);
      theta << Interval(Mc, Mc + w), Interval(1.1), Interval(lc, lc + 0.2 * w), 9.8 + sin(t);
      IMat A;
      ASSERT_TRUE(il.jacobian(t, e, ed, theta, A)) << spec.name << " box " << b;
      for (int k = 0; k < 8; ++k) {
        const double tk = t.lo + w * U(rng);
        Vec th(4);
        th << Mc + w * U(rng), 1.1, lc + 0.2 * w * U(rng), 9.8 + std::sin(tk);
        const TruePlant pk(pb.model, Mat::Identity(2, 2), ParameterSchedule::constant(th));
        ClosedLoop loop(pk, *ref, *spec.controller);
        Vec x(4);
        x << ec[0] + w * U(rng), ec[1] + w * U(rng), edc[0] + w * U(rng), edc[1] + w * U(rng);
        Mat P(4, 4);
        ASSERT_TRUE(loop.jacobian(tk, x, P));
        EXPECT_TRUE(inside(A, P)) << spec.name << " box " << b << " point " << k;
      }
    }
  }
}

TEST(IntervalClosedLoop, APointBoxIsTight) {
  // Zero-width box: the enclosure is the point Jacobian up to rounding, so the
  // interval arithmetic adds no spurious width of its own.
  const Problem pb = testing::paper_problem();
  const TruePlant plant = pb.make_true_plant();
  const auto ref = pb.make_reference();
  const double t = 1.3;
  Vec x(4);
  x << 0.2, -0.1, 0.3, 0.05;
  Vec th = pb.make_true_plant().schedule().at(t);
  IVec e(2), ed(2), theta(4);
  for (int i = 0; i < 2; ++i) e[i] = x[i], ed[i] = x[2 + i];
  for (int i = 0; i < 4; ++i) theta[i] = th[i];
  const TruePlant pk(pb.model, Mat::Identity(2, 2), ParameterSchedule::constant(th));
  for (const auto& spec : pb.controllers) {
    const IntervalClosedLoop il(plant, *ref, *spec.controller);
    IMat A;
    ASSERT_TRUE(il.jacobian(Interval(t), e, ed, theta, A));
    ClosedLoop loop(pk, *ref, *spec.controller);
    Mat P(4, 4);
    ASSERT_TRUE(loop.jacobian(t, x, P));
    EXPECT_TRUE(inside(A, P));
    for (Eigen::Index i = 0; i < 4; ++i)
      for (Eigen::Index j = 0; j < 4; ++j) EXPECT_LE(A(i, j).width(), 1e-8 * (1.0 + std::abs(P(i, j))));
  }
}

TEST(IntervalClosedLoop, FailsWhereTheTrueInertiaIsNotCertainlyPositive) {
  // A parameter box reaching m l^2 <= 0 (l through 0): the Cholesky pivot is
  // not certainly positive, so no enclosure is claimed.
  const Problem pb = testing::paper_problem();
  const TruePlant plant = pb.make_true_plant();
  const auto ref = pb.make_reference();
  const IntervalClosedLoop il(plant, *ref, *pb.controllers[0].controller);
  IVec e = IVec::Constant(2, Interval(0.0)), theta(4);
  theta << Interval(11.0), Interval(1.1), Interval(-0.1, 0.9), Interval(9.8);
  IMat A;
  EXPECT_FALSE(il.jacobian(Interval(0.5), e, e, theta, A));
}

/// A controller without an interval extension (the default of Controller).
class OpaqueController final : public Controller {
 public:
  explicit OpaqueController(int n) : n_(n) {}
  std::string type() const override { return "opaque"; }
  int dof() const override { return n_; }
  ControllerTraits traits() const override { return {}; }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override {
    return std::make_unique<ControllerWorkspace>();
  }
  void compute(double, CVecRef q, CVecRef, const ReferenceSample& ref, ControllerWorkspace&, VecRef u) const override {
    u = -(q - ref.qr);
  }

 private:
  int n_;
};

TEST(IntervalClosedLoop, NamesThePartWithoutAnIntervalExtension) {
  const Problem pb = testing::paper_problem();
  const TruePlant plant = pb.make_true_plant();
  const auto ref = pb.make_reference();
  EXPECT_EQ(interval_extension_missing(plant, *ref, *pb.controllers[0].controller, 0.0), "");
  const OpaqueController opaque(2);
  EXPECT_NE(interval_extension_missing(plant, *ref, opaque, 0.0).find("controller type 'opaque'"), std::string::npos);
  // The studies say so instead of guessing.
  Problem p = pb;
  p.controllers = {{"opaque", "opaque", std::make_shared<OpaqueController>(2)}};
  CertifyOptions o;
  const ProofResult r = prove_contraction(p, p.controllers[0], o, Mat::Identity(4, 4), 0.1);
  EXPECT_EQ(r.status, "unsupported");
  EXPECT_NE(r.message.find("opaque"), std::string::npos);
  // A time-varying parameter given as a plain callable has no enclosure.
  Problem q = pb;
  std::vector<ParameterSource> src(4);
  src[0].value = 11, src[1].value = 1.1, src[2].value = 0.9;
  src[3].fn = TimeFunction([](double t) { return 9.8 + std::sin(t); });
  q.true_plant_prototype = std::make_shared<TruePlant>(q.model, Mat::Identity(2, 2), ParameterSchedule(src));
  const ProofResult s = prove_contraction(q, q.controllers[0], o, Mat::Identity(4, 4), 0.1);
  EXPECT_EQ(s.status, "unsupported");
}

TEST(IntervalMetricTest, APointMatrixPassesExactlyBelowItsRate) {
  // Acl = [[0, 1], [-4, -5]] in the metric M = [[3, 1], [1, 1]]: the test on a
  // point interval matrix passes for beta below the exact rate and fails above.
  Mat A(2, 2), M(2, 2);
  A << 0, 1, -4, -5;
  M << 3, 1, 1, 1;
  const double rate = MetricRate(M).continuous(A);
  ASSERT_GT(rate, 0.0);
  IMat Ai(2, 2);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) Ai(i, j) = A(i, j);
  double worst = 0.0;
  EXPECT_TRUE(interval_metric_test(Ai, M, rate * (1.0 - 1e-6), &worst));
  EXPECT_LT(worst, 0.0);
  EXPECT_TRUE(interval_metric_test(Ai, M, rate * (1.0 - 1e-6)));
  EXPECT_FALSE(interval_metric_test(Ai, M, rate * (1.0 + 1e-6), &worst));
  EXPECT_FALSE(interval_metric_test(Ai, M, rate * (1.0 + 1e-6)));
  // Widening one entry enough makes the same beta fail.
  Ai(1, 0) = Interval(-4.0, 4.0);
  EXPECT_FALSE(interval_metric_test(Ai, M, 0.5 * rate, &worst));
}

TEST(IntervalMetricTest, WideEntriesAreDecidedByTheirVertices) {
  // Two wide entries of A: the test must agree with the largest eigenvalue
  // over the four vertices (computed here directly), on both sides of the
  // rate at which that maximum crosses zero.
  Mat M(2, 2);
  M << 3, 1, 1, 1;
  IMat A(2, 2);
  A << Interval(0.0), Interval(1.0), Interval(-4.6, -3.4), Interval(-5.5, -4.5);
  auto vertex_rate = [&] {
    double r = std::numeric_limits<double>::infinity();
    for (double a : {A(1, 0).lo, A(1, 0).hi})
      for (double b : {A(1, 1).lo, A(1, 1).hi}) {
        Mat P(2, 2);
        P << 0, 1, a, b;
        r = std::min(r, MetricRate(M).continuous(P));
      }
    return r;
  }();
  ASSERT_GT(vertex_rate, 0.0);
  EXPECT_TRUE(interval_metric_test(A, M, vertex_rate * (1.0 - 1e-6)));
  EXPECT_FALSE(interval_metric_test(A, M, vertex_rate * (1.0 + 1e-6)));
  // The centre-and-radius bound lambda_max(Qc) + rho(Qr) alone is weaker: it
  // fails at a rate the vertices pass.
  Mat Ac(2, 2), Ar(2, 2);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) Ac(i, j) = A(i, j).mid(), Ar(i, j) = A(i, j).rad();
  const double b = 0.9 * vertex_rate;
  const Mat Qc = Ac.transpose() * M + M * Ac + b * M, Qr = Ar.transpose() * M.cwiseAbs() + M.cwiseAbs() * Ar;
  Eigen::SelfAdjointEigenSolver<Mat> ec(Qc), er(Qr);
  EXPECT_GT(ec.eigenvalues().maxCoeff() + er.eigenvalues().maxCoeff(), 0.0);
  EXPECT_TRUE(interval_metric_test(A, M, b));
}

/// A double integrator pair (constant N, nominal = true plant) under computed
/// torque: Acl = [[0, I], [-Kp, -Kd]] everywhere.
Problem linear_problem() {
  Problem p;
  p.name = "linear_ct";
  p.model = std::make_shared<LinearModel>(2);
  const Vec theta = (Vec(6) << 1, 2, 0, 0, 0, 0).finished();
  p.nominal = std::make_shared<Plant>(p.model, theta);
  p.true_plant_prototype =
      std::make_shared<TruePlant>(p.model, Mat::Identity(2, 2), ParameterSchedule::constant(theta));
  p.reference_prototype =
      std::make_shared<SinusoidReference>(testing::v2(0, 0), testing::v2(1, 0.5), testing::v2(0, 0), testing::v2(1, 2));
  p.q0 = testing::v2(0.2, -0.1);
  p.dq0 = testing::v2(0, 0);
  p.simulation.horizon = 1.0;
  p.simulation.output_dt = 0.01;
  p.controllers.push_back(
      {"ct", "computed_torque",
       std::make_shared<ComputedTorque>(p.nominal, 4.0 * Mat::Identity(2, 2), 5.0 * Mat::Identity(2, 2))});
  return p;
}

TEST(Proof, AConstantClosedLoopIsProvenInOneBox) {
  const Problem p = linear_problem();
  CertifyOptions o;
  o.samples = 200;
  o.proof.enabled = true;
  o.proof.threads = 1;
  const ControllerCertificate cc = certify_controller(p, p.controllers[0], o);
  ASSERT_TRUE(cc.certified());
  ASSERT_TRUE(cc.proof);
  EXPECT_EQ(cc.proof->status, "proven") << cc.proof->message;
  EXPECT_STREQ(cc.status(), "proven");
  EXPECT_EQ(cc.proof->boxes_evaluated, 1);
  EXPECT_DOUBLE_EQ(cc.proof->proven_fraction, 1.0);
  EXPECT_DOUBLE_EQ(cc.proof->beta, o.proof.rate_fraction * cc.region.worst_rate);
  EXPECT_TRUE(cc.proof->open_boxes.empty());
}

TEST(Proof, ARateAboveTheClosedLoopsIsRefutedWithACounterexample) {
  const Problem p = linear_problem();
  CertifyOptions o;
  o.proof.threads = 1;
  Mat M = Mat::Identity(4, 4);
  M(0, 2) = M(2, 0) = M(1, 3) = M(3, 1) = 0.3;
  const ProofResult r = prove_contraction(p, p.controllers[0], o, M, 100.0);
  EXPECT_EQ(r.status, "refuted");
  ASSERT_TRUE(r.counterexample);
  EXPECT_LT(r.counterexample_rate, 100.0);
  EXPECT_LE(std::abs(r.counterexample->e[0]), 0.5);
  EXPECT_FALSE(r.proven());
}

CertifyOptions paper_options(double scale) {
  CertifyOptions o;
  o.samples = 400;
  o.period = 1.0;  // t in [0, 1] s: fewer boxes, so that the sanitizer build stays quick
  o.region_scale = scale;
  o.paper_condition = false;
  o.proof.enabled = true;
  o.proof.threads = 2;
  o.proof.budget_s = 120.0;
  return o;
}

TEST(Proof, ThePaperCbrIsProvenOnASmallRegion) {
  // CBR (J = P = 400, eps = 4) on the paper's model: t in [0, 1] s, the
  // declared M and l boxes, e and ed within 0.01 of the reference. Every box
  // passes (the whole period and larger boxes: docs/method.md §10.8).
  const Problem p = testing::paper_problem();
  const ControllerCertificate cc = certify_controller(p, p.controllers[0], paper_options(0.02));
  ASSERT_TRUE(cc.certified());
  ASSERT_TRUE(cc.proof);
  EXPECT_EQ(cc.proof->status, "proven") << cc.proof->message;
  EXPECT_DOUBLE_EQ(cc.proof->proven_fraction, 1.0);
  EXPECT_GT(cc.proof->boxes_evaluated, 1);
}

TEST(Proof, ASmallBudgetLeavesBoxesOpen) {
  const Problem p = testing::paper_problem();
  CertifyOptions o = paper_options(0.02);
  o.proof.budget_s = 1e-3;
  o.proof.threads = 1;
  const ControllerCertificate cc = certify_controller(p, p.controllers[0], o);
  ASSERT_TRUE(cc.proof);
  EXPECT_EQ(cc.proof->status, "open") << cc.proof->message;
  EXPECT_STREQ(cc.status(), "sampled");
  EXPECT_GT(cc.proof->boxes_open, 0);
  EXPECT_FALSE(cc.proof->open_boxes.empty());
  EXPECT_LT(cc.proof->proven_fraction, 1.0);
  // Every open box lies inside the region.
  for (const ProofBox& b : cc.proof->open_boxes) {
    for (int i = 0; i < 2; ++i) {
      EXPECT_GE(b.e[i].lo, -0.01);
      EXPECT_LE(b.e[i].hi, 0.01);
    }
    EXPECT_GE(b.t.lo, 0.0);
  }
}

}  // namespace
}  // namespace contrail
