// The dual law of Theorem 2 (cbr_dual, docs/method.md §6) on the paper's PERTURBED
// true plant with eps = 2: it tracks, and the certify study's condition (22)
// with the controller's own W agrees with an independent evaluation of (22)
// at the run's points (Abar, Bbar of (13) assembled here from the model's
// derivatives, the rate taken in the dual form W^-1/2 (A W + W A') W^-1/2).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "contrail/controllers/cbr.hpp"
#include "contrail/simulation/simulate.hpp"
#include "contrail/studies/certify.hpp"
#include "problem_fixture.hpp"

namespace contrail {
namespace {

constexpr double kEps = 2.0;
constexpr double kHorizon = 10.0;

/// The paper problem (true plant M = 11, m = 1.1, l = 0.9, g = 9.8 + sin t:
/// masses 10% above the nominal M = 10, m = 1) with the dual law alone:
/// the default W = (w11, w12, w22) = (1, -0.5, 1) (Remark 5: 4 w12 + beta w11
/// = -1 < 0), beta = 1, T = 400 I, eps = 2, geodesic N_g = 10 (Euler).
Problem dual_problem() {
  Problem p = testing::paper_problem(kHorizon);
  p.simulation.output_dt = 0.01;
  p.controllers.clear();
  p.controllers.push_back(
      {"dual", "cbr_dual", std::make_shared<CbrDual>(p.nominal, DualMetric{}, 1.0, 400.0 * Mat::Identity(2, 2), kEps)});
  return p;
}

/// Every output sample of a run.
class Recorder final : public Observer {
 public:
  void on_sample(const Sample& s) override {
    t.push_back(s.t);
    q.push_back(s.q);
    qd.push_back(s.qd);
    u.push_back(s.u);
    Vec x(s.q.size() + s.qd.size());
    x << s.q - s.qr, s.qd - s.qrd;
    error.push_back(x.norm());
  }
  std::vector<double> t, error;
  std::vector<Vec> q, qd, u;
};

Recorder run(const Problem& p) {
  const TruePlant plant = p.make_true_plant();
  const auto ref = p.make_reference();
  Recorder rec;
  const auto r = simulate(plant, *ref, *p.controllers[0].controller, p.q0, p.dq0, p.simulation, rec);
  EXPECT_TRUE(r.ok()) << r.message;
  return rec;
}

/// The true parameters at t (the fixture's schedule: g = 9.8 + sin t).
Vec true_theta(double t) { return (Vec(4) << 11.0, 1.1, 0.9, 9.8 + std::sin(t)).finished(); }

double lambda_max_sym(const Mat& S) {
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

TEST(CbrDualTheorem2, TracksThePerturbedPlantWithEps2) {
  const Problem p = dual_problem();
  const Recorder rec = run(p);
  ASSERT_FALSE(rec.t.empty());
  ASSERT_NEAR(rec.t.back(), kHorizon, 1e-9);
  // Assumption 2 holds along the run: 1/eps <= ||N^|| / ||N|| <= eps.
  const TruePlant plant = p.make_true_plant();
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    Eigen::SelfAdjointEigenSolver<Mat> et(plant.inertia(rec.t[k], rec.q[k]), Eigen::EigenvaluesOnly);
    Eigen::SelfAdjointEigenSolver<Mat> en(p.nominal->N(rec.q[k]), Eigen::EigenvaluesOnly);
    const double ratio = et.eigenvalues().maxCoeff() / en.eigenvalues().maxCoeff();
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
  }
  // Measured: 1.0980 ... 1.0995 (the 10% heavier masses), well inside [1/2, 2].
  EXPECT_GE(lo, 1.0 / kEps);
  EXPECT_LE(hi, kEps);
  // Tracking. After the fast mode (~ms) the error decays along the slow mode at
  // ~0.5 /s (measured: |x| = 2.25 at t = 0, 0.186 at 5 s, 0.0151 at 10 s, so
  // ln(0.186 / 0.0151) / 5 = 0.50 /s). The thresholds leave a factor ~2 on the
  // measured values: a slow rate down to ln(5) / 5 = 0.32 /s or a final error of 2x passes,
  // a loop that stalls (a constant offset from the mismatch) or diverges does not.
  const auto at = [&](double tt) {
    return rec.error[static_cast<std::size_t>(std::lround(tt / p.simulation.output_dt))];
  };
  EXPECT_LT(at(5.0), 0.15 * rec.error.front());  // measured 0.083
  EXPECT_LT(at(10.0), 0.2 * at(5.0));            // measured 0.081
  EXPECT_LT(rec.error.back(), 0.03);             // measured 0.0151
}

TEST(CbrDualTheorem2, Condition22WithOwnMetricMatchesAnIndependentEvaluation) {
  const Problem p = dual_problem();
  const auto& ctrl = dynamic_cast<const CbrDual&>(*p.controllers[0].controller);
  CertifyOptions o;
  o.samples = 1;  // the region is not what this test checks (at least 1 is required)
  o.synthesize = false;
  o.stride = 10;
  const ControllerCertificate cc = certify_controller(p, p.controllers[0], o);
  ASSERT_EQ(cc.run_status, RunStatus::kOk);
  ASSERT_TRUE(cc.paper_condition);
  const PaperConditionResult& pc = *cc.paper_condition;
  EXPECT_EQ(pc.theorem, 2);
  EXPECT_EQ(pc.used.source, "controller");
  const Mat W = ctrl.traits().dual_metric;
  ASSERT_EQ(W.rows(), 4);
  EXPECT_EQ((pc.used.metric - W).norm(), 0.0);
  EXPECT_EQ(pc.beta, ctrl.traits().dual_beta);

  // The same run, every 10th output sample (index 0, 10, 20, ...).
  const Recorder rec = run(p);
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < rec.t.size(); k += static_cast<std::size_t>(o.stride)) idx.push_back(k);
  ASSERT_EQ(cc.t.size(), idx.size());

  Eigen::SelfAdjointEigenSolver<Mat> ew(W);
  const Mat W_mhalf =
      ew.eigenvectors() * ew.eigenvalues().cwiseInverse().cwiseSqrt().asDiagonal() * ew.eigenvectors().transpose();
  const Mat I2 = Mat::Identity(2, 2);
  const double beta = ctrl.beta();
  double best = std::numeric_limits<double>::infinity(), max_lambda = -std::numeric_limits<double>::infinity();
  double t_best = -1.0, best_later = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < idx.size(); ++j) {
    const std::size_t k = idx[j];
    EXPECT_DOUBLE_EQ(cc.t[j], rec.t[k]);
    const Vec &q = rec.q[k], &qd = rec.qd[k], &u = rec.u[k];
    // (13): Abar = [[0, 2I], [df2/dx + df^2/dx]], Bbar = [0; (N^-1 + N^^-1) R], R = I.
    const Plant truth(p.model, true_theta(rec.t[k]));
    Mat an_q(2, 2), an_qd(2, 2), at_q(2, 2), at_qd(2, 2);
    p.nominal->forward_dynamics_derivatives(q, qd, u, an_q, an_qd);
    truth.forward_dynamics_derivatives(q, qd, u, at_q, at_qd);
    Mat Abar = Mat::Zero(4, 4), Bbar = Mat::Zero(4, 2);
    Abar.block(0, 2, 2, 2) = 2.0 * I2;
    Abar.block(2, 0, 2, 2) = an_q + at_q;
    Abar.block(2, 2, 2, 2) = an_qd + at_qd;
    Bbar.block(2, 0, 2, 2) = p.nominal->N(q).inverse() + truth.N(q).inverse();
    Mat K;
    ASSERT_TRUE(ctrl.incremental_gain(q, qd, u, K));
    ASSERT_EQ(K.rows(), 2);
    ASSERT_EQ(K.cols(), 4);
    const Mat A = Abar + Bbar * K;
    // (22) holds at rate b iff A W + W A' + b W < 0 iff b < -lambda_max(W^-1/2 (A W + W A') W^-1/2).
    const double b = -lambda_max_sym(W_mhalf * (A * W + W * A.transpose()) * W_mhalf);
    if (b < best) best = b, t_best = rec.t[k];
    if (j > 0) best_later = std::min(best_later, b);
    const double lm = lambda_max_sym(A * W + W * A.transpose() + beta * W);
    max_lambda = std::max(max_lambda, lm);
    EXPECT_NEAR(cc.condition[j], lm, 1e-9 * std::max(1.0, std::abs(lm))) << "t = " << rec.t[k];
  }
  // The certificate's series is (22) evaluated as written.
  EXPECT_NEAR(pc.used.best_beta_along_run, best, 1e-9 * std::abs(best));
  EXPECT_NEAR(pc.max_lambda, max_lambda, 1e-9 * std::max(1.0, std::abs(max_lambda)));
  // What (22) says with the controller's own W (measured): it FAILS along the
  // run, at the first sample only. At t = 0 the initial velocity error lies off
  // the slow manifold and the applied input is |u| ~ 1.3e3 (|a| ~ 5e2, against
  // |u| ~ 7, |a| ~ 1 from t = 0.1 s on); Abar's df2/dx carries dN[.] a, and the
  // best rate there is -37.05 (lambda_max(S) = 35.1 at beta = 1). At every later
  // sample (t = 0.1 ... 10 s) the best rate is >= 1.392 > beta = 1, i.e. (22)
  // holds at the controller's own rate. Asserted: the sign at t = 0 and a
  // 20% margin on the later minimum over beta.
  EXPECT_LT(best, 0.0);
  EXPECT_EQ(t_best, 0.0);
  EXPECT_FALSE(pc.used.holds_along_run());
  EXPECT_EQ(pc.first_nonnegative_time, 0.0);
  EXPECT_GT(best_later, 1.2 * beta);  // measured 1.392
  EXPECT_GT(pc.max_lambda, 0.0);      // measured 35.1, from t = 0
}

}  // namespace
}  // namespace contrail
