// LBR (docs/method.md §8): tracking on the nominal plant, the ultimate bound on the
// constraint-following error under the `auto` uncertainty bound, the jitter
// as eps_h shrinks under sampled-data control, and input validation.
#include <gtest/gtest.h>

#include <cmath>

#include "contrail/analysis/metrics.hpp"
#include "contrail/controllers/lbr.hpp"
#include "contrail/core/error.hpp"
#include "contrail/models/builtin.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

using Paper = testing::PaperExample;

/// Records ||beta_s|| = ||ed + lambda e|| and the smallest eigenvalue of
/// sym(N^^-1 N) along the run (the premise behind rho_E when P = I).
class BetaRecorder final : public Observer {
 public:
  BetaRecorder(double lambda, const TruePlant& plant, const Plant& nominal)
      : lambda_(lambda), plant_(plant), nominal_(nominal) {}
  void on_sample(const Sample& s) override {
    t.push_back(s.t);
    beta.push_back(((s.qd - s.qrd) + lambda_ * (s.q - s.qr)).norm());
    const Mat Nt = plant_.inertia(s.t, s.q), N = nominal_.N(s.q);
    const Mat W = Nt.llt().solve(N);
    Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (W + W.transpose()));
    min_mismatch = std::min(min_mismatch, es.eigenvalues().minCoeff());
    finite = finite && s.u.allFinite();
  }
  std::vector<double> t, beta;
  double min_mismatch = 1e300;
  bool finite = true;

 private:
  double lambda_;
  const TruePlant& plant_;
  const Plant& nominal_;
};

TEST(Lbr, TracksOnTheNominalPlant) {
  Paper p;
  // True plant = nominal model: no uncertainty, so rho = 0 is a valid bound.
  TruePlant exact(p.model, Mat::Identity(2, 2), ParameterSchedule::constant(p.nominal));
  LbrGains g;
  LbrController lbr(p.plant, g, LbrBound{});
  SimulationOptions o;
  o.horizon = 6.0;
  BetaRecorder rec(g.lambda, exact, *p.plant);
  const auto r = simulate(exact, p.ref, lbr, p.q0, p.dq0, o, rec);
  ASSERT_TRUE(r.ok()) << r.message;
  // With rho = 0 the loop is beta_s' = -kappa beta_s (N^ = N, P = I), then
  // e' = -lambda e + beta_s: the error dies out like exp(-min(lambda, kappa) t).
  // At t = 6 s with lambda = 5, the initial error (~2) is below 1e-8.
  EXPECT_LT(rec.beta.back(), 1e-8);
  EXPECT_TRUE(rec.finite);
}

TEST(Lbr, AutoBoundKeepsBetaWithinTheUltimateBound) {
  Paper p;
  const TruePlant plant = p.true_plant();
  LbrGains g;
  g.lambda = 5.0;
  g.kappa = 20.0;
  g.eps_h = 0.05;
  g.rho_E = -0.3;
  LbrBound bound;
  bound.automatic = true;
  LbrController lbr(p.plant, g, bound, p.set());
  SimulationOptions o;
  BetaRecorder rec(g.lambda, plant, *p.plant);
  const auto r = simulate(plant, p.ref, lbr, p.q0, p.dq0, o, rec);
  ASSERT_TRUE(r.ok()) << r.message;
  // Premise of the bound (P = I): lambda_min(sym(N^^-1 N)) >= 1 + rho_E along the run.
  ASSERT_GE(rec.min_mismatch, 1.0 + g.rho_E);
  const double bound_value = lbr.ultimate_bound();
  EXPECT_NEAR(bound_value, std::sqrt(g.eps_h / (4.0 * g.kappa * (1.0 + g.rho_E))), 1e-12);
  // beta_s starts outside (||beta(0)|| ~ 5) and must enter, then never leave.
  ASSERT_GT(rec.beta.front(), bound_value);
  std::size_t enter = rec.beta.size();
  for (std::size_t k = 0; k < rec.beta.size(); ++k) {
    if (rec.beta[k] <= bound_value) {
      enter = k;
      break;
    }
  }
  ASSERT_LT(enter, rec.beta.size()) << "beta_s never entered the ultimate bound";
  for (std::size_t k = enter; k < rec.beta.size(); ++k)
    ASSERT_LE(rec.beta[k], bound_value) << "beta_s left the bound at t = " << rec.t[k];
  // Entry is fast: Vdot <= -2 kappa (1 + rho_E) ||beta||^2 outside the ball.
  EXPECT_LT(rec.t[enter], 2.0);
}

TEST(Lbr, JitterGrowsAsEpsHShrinksUnderSampledControl) {
  // The boundary layer ||mu|| <= eps_h is a high gain rho^2 / ((1 + rho_E) eps_h):
  // smooth in continuous time but chattering once the loop is sampled (1 kHz).
  Paper p;
  double previous = 0.0;
  for (double eps_h : {0.05, 0.005, 0.0005}) {
    const TruePlant plant = p.true_plant();
    LbrGains g;
    g.eps_h = eps_h;
    LbrBound bound;
    bound.automatic = true;
    LbrController lbr(p.plant, g, bound, p.set());
    SimulationOptions o;
    o.control_rate = 1000.0;
    MetricsOptions mo;
    mo.contraction_stride = 0;
    MetricsAccumulator acc(2, 0.0, o.horizon, mo);
    const auto r = simulate(plant, p.ref, lbr, p.q0, p.dq0, o, acc);
    ASSERT_TRUE(r.ok()) << r.message;
    const double tv = acc.result().total_variation_input.sum();
    EXPECT_GT(tv, previous * 1.5) << "eps_h = " << eps_h;
    previous = tv;
  }
}

TEST(Lbr, RejectsBadGains) {
  Paper p;
  auto expect_usage = [&](LbrGains g, LbrBound b, bool with_set, const std::string& key) {
    try {
      LbrController c(p.plant, g, b, with_set ? p.set() : UncertaintySet{});
      FAIL() << "expected an error naming " << key;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kUsage);
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  LbrGains g;
  g.eps_h = 0.0;
  expect_usage(g, {}, false, "eps_h");
  g = {};
  g.rho_E = -1.0;
  expect_usage(g, {}, false, "rho_E");
  g = {};
  g.kappa = -1.0;
  expect_usage(g, {}, false, "kappa");
  g = {};
  g.lambda = 0.0;
  expect_usage(g, {}, false, "lambda");
  g = {};
  g.P = -Mat::Identity(2, 2);
  expect_usage(g, {}, false, "P");
  LbrBound automatic;
  automatic.automatic = true;
  expect_usage({}, automatic, false, "uncertainty");
}

TEST(UncertaintySet, RejectsBadRanges) {
  Paper p;
  EXPECT_THROW(UncertaintySet(*p.model, p.nominal, {{"M", 12, 10, {}}}), Error);
  EXPECT_THROW(UncertaintySet(*p.model, p.nominal, {{"X", 1, 2, {}}}), Error);
  EXPECT_THROW(UncertaintySet(*p.model, p.nominal, {{"m", -1, 2, {}}}), Error);
  try {
    UncertaintySet(*p.model, p.nominal, {{"M", 12, 10, {}}});
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("uncertainty.M"), std::string::npos) << e.what();
  }
  const UncertaintySet s = p.set();
  EXPECT_EQ(s.vertex_count(), 4);
  Vec th(4);
  s.vertex(3, 0.5, th);
  EXPECT_DOUBLE_EQ(th[CartPendulum::kM], 12.0);
  EXPECT_DOUBLE_EQ(th[CartPendulum::kl], 1.0);
  EXPECT_DOUBLE_EQ(th[CartPendulum::km], 1.1);
  EXPECT_DOUBLE_EQ(th[CartPendulum::kg], 9.8 + std::sin(0.5));
}

}  // namespace
}  // namespace contrail
