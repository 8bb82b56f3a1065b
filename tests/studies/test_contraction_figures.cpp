// The contraction figures of a run (docs/method.md §10.2, §12): the
// metric-free spectral abscissa, the rate in the metric synthesised along the
// run, the one-period map of a sampled-data loop against the sampled
// simulation itself, and Monte Carlo's common metric.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "contrail/simulation/closed_loop.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "contrail/studies/run.hpp"
#include "problem_fixture.hpp"

namespace contrail {
namespace {

/// Records the last sample of a run.
class LastSample final : public Observer {
 public:
  void on_sample(const Sample& s) override {
    t = s.t;
    x.resize(2 * s.q.size());
    x << s.q - s.qr, s.qd - s.qrd;
  }
  double t = 0.0;
  Vec x;
};

TEST(RunContraction, TheRateInTheRunsOwnMetricIsPositiveAndBelowTheSpectralBound) {
  const Problem p = testing::paper_problem(2.0);
  for (const auto& spec : p.controllers) {
    const ControllerRun run = run_controller(p, spec, RunStudyOptions{});
    ASSERT_TRUE(run.ok()) << spec.name;
    const ContractionMetrics& c = run.summary.metrics.contraction;
    EXPECT_FALSE(c.sampled);
    EXPECT_EQ(c.evaluations, 21);  // 201 output samples, every 10th
    EXPECT_EQ(c.failed, 0);
    EXPECT_EQ(c.metric_source, "synthesised") << c.synthesis_message;
    EXPECT_EQ(c.synthesis_status, "ok") << c.synthesis_message;
    ASSERT_EQ(c.metric.rows(), 4);
    // Recomputed in the metric on every kept matrix: positive (both
    // controllers contract along this run) and never above -2 max Re lambda
    // (no constant metric can do better, closed_loop.hpp).
    EXPECT_GT(c.rate, 0.0) << spec.name;
    EXPECT_LE(c.rate, c.spectral_bound() + 1e-9 * std::abs(c.spectral_bound())) << spec.name;
    // The fit works to 1% of the bound (RunStudyOptions::synthesis), the
    // rate is recomputed in M on all 21 points: within a few % of the bound.
    EXPECT_GT(c.rate, 0.9 * c.spectral_bound()) << spec.name;
    EXPECT_GE(c.condition_number, 1.0);
  }
}

TEST(RunContraction, AUserMetricIsUsedAsGivenAndNothingIsSynthesised) {
  Problem p = testing::paper_problem(1.0);
  p.metrics.metric = Mat::Identity(4, 4);
  const ControllerRun run = run_controller(p, p.controllers[1], RunStudyOptions{});
  const ContractionMetrics& c = run.summary.metrics.contraction;
  EXPECT_EQ(c.metric_source, "user");
  EXPECT_TRUE(c.synthesis_status.empty());
  // Identity metric: -lambda_max(A + A') < 0 for any A = [[0, I], [X, Y]]
  // (the zero top-left block), the reason the identity is not the default.
  EXPECT_LT(c.rate, 0.0);
  EXPECT_GT(c.spectral_bound(), 0.0);
}

TEST(RunContraction, TheSampledLoopsSpectralRadiusPredictsDivergence) {
  // CBR's fast modes are near -2400/s: a zero-order hold at 1 kHz (2.4 per
  // period) is unstable, at 2 kHz (1.2 per period) it is not.
  Problem p = testing::paper_problem(0.5);
  p.controllers.resize(1);
  p.simulation.control_rate = 1000.0;
  const ControllerRun slow = run_controller(p, p.controllers[0], RunStudyOptions{});
  const ContractionMetrics& a = slow.summary.metrics.contraction;
  EXPECT_TRUE(a.sampled);
  EXPECT_DOUBLE_EQ(a.period, 1e-3);
  EXPECT_GT(a.max_spectral_radius, 1.0);
  EXPECT_FALSE(slow.ok());
  p.simulation.control_rate = 2000.0;
  const ControllerRun fast = run_controller(p, p.controllers[0], RunStudyOptions{});
  const ContractionMetrics& b = fast.summary.metrics.contraction;
  ASSERT_TRUE(fast.ok()) << fast.summary.result.message;
  EXPECT_LT(b.max_spectral_radius, 1.0);
  EXPECT_NEAR(b.max_spectral_abscissa, std::log(b.max_spectral_radius) / b.period, 1e-12);
  EXPECT_GT(b.rate, 0.0) << b.synthesis_message;
  EXPECT_LE(b.rate, b.spectral_bound() + 1e-9);
}

TEST(RunContraction, TheOnePeriodMapIsTheDerivativeOfTheSampledSimulation) {
  // Phi from ClosedLoop::sampled_transition against central differences of
  // the zero-order-hold simulation itself over one period (CVODE, the held
  // input): two independent paths to the same matrix.
  Problem p = testing::paper_problem(1.0);
  const double h = 0.01;
  const TruePlant plant = p.make_true_plant();
  const auto ref = p.make_reference();
  const Controller& ct = *p.controllers[1].controller;
  ClosedLoop loop(plant, *ref, ct);
  Vec x(4);
  x << 0.1, -0.05, 0.2, 0.1;
  Mat Phi(4, 4);
  ASSERT_TRUE(loop.sampled_transition(0.0, x, h, Phi));
  SimulationOptions sim = p.simulation;
  sim.horizon = h;
  sim.output_dt = h;
  sim.control_rate = 1.0 / h;
  sim.rtol = 1e-11;
  sim.atol = 1e-13;
  const double d = 1e-5;
  Vec qr(2), qrd(2), qrdd(2);
  ref->eval(0.0, qr, qrd, qrdd);
  auto end_state = [&](const Vec& x0) {
    LastSample last;
    const auto r = simulate(plant, *ref, ct, qr + x0.head(2), qrd + x0.tail(2), sim, last);
    EXPECT_TRUE(r.ok());
    EXPECT_NEAR(last.t, h, 1e-12);
    return last.x;
  };
  Mat fd(4, 4);
  for (int k = 0; k < 4; ++k) {
    Vec xp = x, xm = x;
    xp[k] += d;
    xm[k] -= d;
    fd.col(k) = (end_state(xp) - end_state(xm)) / (2.0 * d);
  }
  // Frozen Jacobians over 10 ms (the model varies along the held period):
  // the linearisation error is O(h^2 |dA/dt|) ~ 1e-4 relative here, the
  // difference quotient O(d^2) and the integration 1e-9.
  EXPECT_LT((Phi - fd).norm(), 2e-3 * fd.norm()) << "Phi\n" << Phi << "\nfd\n" << fd;
  EXPECT_LT((Phi - fd).norm(), 0.05 * (fd - Mat::Identity(4, 4)).norm());  // and not just ~ I
}

TEST(RunContraction, MonteCarloSamplesAreRatedInOneMetricPerController) {
  Problem p = testing::paper_problem(0.5);
  MonteCarloStudyOptions o;
  o.samples = 4;
  o.envelope = false;
  struct Keep final : SampleSink {
    void on_sample(const SampleResult& r) override { rows.push_back(r); }
    std::vector<SampleResult> rows;
  } sink;
  const MonteCarloResult res = run_montecarlo_study(p, o, sink);
  ASSERT_EQ(res.metrics.size(), 2u);
  for (const Mat& M : res.metrics) EXPECT_EQ(M.rows(), 4);
  const auto cols = sample_metric_columns(2);
  const auto at = [&](const char* name) {
    return static_cast<std::size_t>(std::find(cols.begin(), cols.end(), name) - cols.begin());
  };
  const std::size_t ia = at("max_spectral_abscissa"), ir = at("contraction_rate");
  ASSERT_LT(ir, cols.size());
  ASSERT_EQ(cols[ia], "max_spectral_abscissa");
  ASSERT_EQ(cols[ir], "contraction_rate");
  ASSERT_EQ(sink.rows.size(), 4u);
  for (const auto& row : sink.rows)
    for (const auto& run : row.runs) {
      ASSERT_TRUE(run.ok());
      // A metric's rate never exceeds -2 max Re lambda at any point.
      EXPECT_LE(run.metrics[ir], -2.0 * run.metrics[ia] + 1e-9);
      EXPECT_TRUE(std::isfinite(run.metrics[ir]));
    }
}

}  // namespace
}  // namespace contrail
