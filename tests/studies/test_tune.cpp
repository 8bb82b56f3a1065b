// The tuning study (studies/tune.hpp) on problems whose answer is known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "contrail/controllers/computed_torque.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "contrail/studies/tune.hpp"
#include "studies/problem_fixture.hpp"

namespace contrail {
namespace {

constexpr double kE0 = 1.0;    // initial error [m]
constexpr double kMhat = 1.0;  // nominal mass [kg]

/// A unit mass m qdd = u (the linear model with d = k = 0), nominal m^ = 1,
/// true masses m in [1, 2], reference q = 0 from q0 = e0, dq0 = 0, and the
/// error window the whole run (metrics.t_a = 0), under computed torque
/// u = m^ (-Kd ed - Kp e). On a plant of mass m the error obeys
///
///     e'' + a Kd e' + a Kp e = 0,   a = m^ / m,
///
/// whose integral of e^2 over [0, inf) is e0^2 (1 / (2 a Kd) + Kd / (2 Kp))
/// (the Lyapunov equation of the companion matrix). The peak input is
/// |u(0)| = m^ Kp e0 (for damping ratios >= 1/2 the later peaks of |e''| are
/// smaller), so under |u| <= U the best gains are Kp* = U / (m^ e0) and, for
/// the worst drawn plant a_min, Kd* = sqrt(Kp* / a_min).
Problem unit_mass_problem() {
  Problem p;
  p.name = "unit_mass";
  p.model = std::make_shared<LinearModel>(1);
  const Vec nominal = (Vec(3) << kMhat, 0, 0).finished();
  p.nominal = std::make_shared<Plant>(p.model, nominal);
  std::vector<ParameterSource> src(3);
  src[0].value = 1.5;
  src[1].value = 0.0;
  src[2].value = 0.0;
  p.true_plant_prototype = std::make_shared<TruePlant>(p.model, Mat::Identity(1, 1), ParameterSchedule(src));
  p.uncertainty = {{"m1", 1.0, 2.0}};
  const Vec z = Vec::Zero(1);
  p.reference_prototype = std::make_shared<SinusoidReference>(z, z, z, Vec::Ones(1));
  p.q0 = Vec::Constant(1, kE0);
  p.dq0 = Vec::Zero(1);
  p.simulation.horizon = 10.0;
  p.simulation.output_dt = 1e-3;
  p.metrics.t_a = 0.0;
  p.controllers.push_back(
      {"ct", "computed_torque",
       std::make_shared<ComputedTorque>(p.nominal, 10.0 * Mat::Identity(1, 1), 5.0 * Mat::Identity(1, 1))});
  return p;
}

TuneControllerFactory computed_torque_factory(const Problem& p) {
  return [nominal = p.nominal](const std::vector<double>& v) {
    return std::make_shared<ComputedTorque>(nominal, v[0] * Mat::Identity(1, 1), v[1] * Mat::Identity(1, 1));
  };
}

std::vector<TuneParameter> kp_kd(double kp0, double kd0) {
  return {{"Kp[1]", 1.0, 1e4, kp0, true, false}, {"Kd[1]", 0.1, 1e3, kd0, true, false}};
}

TEST(Tune, FindsTheClosedFormOptimumOfComputedTorqueOnAMassUnderAnInputLimit) {
  const Problem p = unit_mass_problem();
  TuneStudyOptions o;
  o.controller = "ct";
  o.samples = 8;
  o.seed = 3;
  o.threads = 2;
  o.input_limit = Vec::Constant(1, 100.0);
  o.max_evaluations = 150;
  const TuneResult r = run_tune_study(p, kp_kd(10.0, 5.0), computed_torque_factory(p), o);

  // The worst drawn plant: the largest mass of the K draws.
  MonteCarloStudyOptions mc;
  mc.samples = o.samples;
  mc.seed = o.seed;
  double m_max = 0.0;
  for (long k = 0; k < o.samples; ++k) m_max = std::max(m_max, draw_sample(p, mc, k).theta[0]);
  const double a_min = kMhat / m_max;
  const double kp = 100.0 / (kMhat * kE0), kd = std::sqrt(kp / a_min);
  const double ise = kE0 * kE0 * (1.0 / (2.0 * a_min * kd) + kd / (2.0 * kp));
  const double f_star = std::sqrt(ise / p.simulation.horizon);

  ASSERT_TRUE(r.best.feasible);
  EXPECT_EQ(r.best.failed, 0);
  EXPECT_LE(r.best.input_ratio, 1.0);
  // The limit binds: Kp within 1% below U / (m^ e0) (above it is infeasible).
  EXPECT_NEAR(r.best.values[0], kp, 0.01 * kp);
  EXPECT_LE(r.best.values[0], kp * (1.0 + 1e-9));
  // Kd: the objective is flat in it near the optimum (a 5% error costs 0.1%).
  EXPECT_NEAR(r.best.values[1], kd, 0.05 * kd) << "a_min = " << a_min;
  // The value: the discrete RMS over the 1 ms grid differs from the integral
  // by the endpoint terms, dt e0^2 / 2 over an ISE of about 0.14 (0.2%).
  EXPECT_NEAR(r.best.objective, f_star, 0.005 * f_star);
  // The worst plant is the heaviest one.
  EXPECT_DOUBLE_EQ(draw_sample(p, mc, r.best.worst_plant).theta[0], m_max);
  // Far better than the starting gains, and the bookkeeping adds up.
  EXPECT_GT(r.initial.objective, 1.5 * r.best.objective);
  EXPECT_EQ(r.evaluations, static_cast<long>(r.history.size()));
  EXPECT_LE(r.evaluations, o.max_evaluations);
  EXPECT_LE(r.closed_loop_runs, r.evaluations * o.samples);
  EXPECT_EQ(r.best_runs.size(), static_cast<std::size_t>(o.samples));
  EXPECT_TRUE(r.deterministic);
  EXPECT_EQ(r.history.front().stage, "initial");
}

TEST(Tune, WithoutALimitTheErrorFallsToTheEdgeOfTheBox) {
  // Without an input limit F decreases in Kp: the search ends at Kp's upper bound.
  const Problem p = unit_mass_problem();
  TuneStudyOptions o;
  o.controller = "ct";
  o.samples = 4;
  o.max_evaluations = 60;
  std::vector<TuneParameter> params = kp_kd(10.0, 5.0);
  params[0].hi = 400.0;
  const TuneResult r = run_tune_study(p, params, computed_torque_factory(p), o);
  ASSERT_TRUE(r.best.feasible);
  EXPECT_GT(r.best.values[0], 0.97 * 400.0);
  EXPECT_EQ(r.best.input_ratio, 0.0);  // no limit, no ratio
}

TEST(Tune, TheResultDoesNotDependOnTheThreadCount) {
  const Problem p = unit_mass_problem();
  TuneStudyOptions o;
  o.controller = "ct";
  o.samples = 6;
  o.input_limit = Vec::Constant(1, 50.0);
  o.max_evaluations = 40;
  o.threads = 1;
  const TuneResult a = run_tune_study(p, kp_kd(10.0, 5.0), computed_torque_factory(p), o);
  o.threads = 3;
  const TuneResult b = run_tune_study(p, kp_kd(10.0, 5.0), computed_torque_factory(p), o);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t k = 0; k < a.history.size(); ++k) {
    EXPECT_EQ(a.history[k].values, b.history[k].values) << k;
    EXPECT_EQ(a.history[k].objective, b.history[k].objective) << k;  // bit for bit
    EXPECT_EQ(a.history[k].stage, b.history[k].stage);
  }
  EXPECT_EQ(a.best.values, b.best.values);
}

TEST(Tune, AnUnreachableLimitGivesTheLeastInfeasiblePoint) {
  // |u(0)| = m^ Kp e0 >= 1 for Kp >= 1: a limit of 0.5 cannot be met.
  const Problem p = unit_mass_problem();
  TuneStudyOptions o;
  o.controller = "ct";
  o.samples = 3;
  o.input_limit = Vec::Constant(1, 0.5);
  o.max_evaluations = 30;
  const TuneResult r = run_tune_study(p, kp_kd(10.0, 5.0), computed_torque_factory(p), o);
  EXPECT_FALSE(r.best.feasible);
  EXPECT_GT(r.best.input_ratio, 1.0);
  for (const auto& e : r.history) EXPECT_FALSE(e.feasible);
  // The least infeasible point has a smaller peak than the start's.
  EXPECT_LT(r.best.input_ratio, r.initial.input_ratio);
}

TEST(Tune, AControllerThatCannotBeBuiltMakesThePointInfeasible) {
  const Problem p = unit_mass_problem();
  TuneStudyOptions o;
  o.controller = "ct";
  o.samples = 2;
  o.max_evaluations = 12;
  // The factory refuses Kd > 10 the way a registry builder refuses a value.
  const TuneControllerFactory base = computed_torque_factory(p);
  const TuneControllerFactory picky = [&](const std::vector<double>& v) -> std::shared_ptr<const Controller> {
    if (v[1] > 10.0) throw_usage("Kd: must be <= 10");
    return base(v);
  };
  const TuneResult r = run_tune_study(p, kp_kd(10.0, 5.0), picky, o);
  bool saw_refusal = false;
  for (const auto& e : r.history)
    if (e.values[1] > 10.0) {
      saw_refusal = true;
      EXPECT_FALSE(e.feasible);
      EXPECT_EQ(e.failed, o.samples);
      EXPECT_NE(e.failure.find("Kd: must be <= 10"), std::string::npos);
    }
  EXPECT_TRUE(saw_refusal);
  EXPECT_TRUE(r.best.feasible);
  EXPECT_LE(r.best.values[1], 10.0);
}

TEST(Tune, ValidatesItsOptions) {
  const Problem p = unit_mass_problem();
  const auto f = computed_torque_factory(p);
  TuneStudyOptions o;
  o.controller = "nope";
  EXPECT_THROW(run_tune_study(p, kp_kd(10, 5), f, o), Error);
  o.controller = "ct";
  o.input_limit = Vec::Constant(2, 1.0);  // the plant has one input
  EXPECT_THROW(run_tune_study(p, kp_kd(10, 5), f, o), Error);
  o.input_limit = Vec::Constant(1, -1.0);
  EXPECT_THROW(run_tune_study(p, kp_kd(10, 5), f, o), Error);
  o.input_limit.resize(0);
  std::vector<TuneParameter> bad = kp_kd(10, 5);
  bad[0].lo = 0.0;  // log scale needs lo > 0
  EXPECT_THROW(run_tune_study(p, bad, f, o), Error);
  bad = kp_kd(1e5, 5);  // start outside the box
  EXPECT_THROW(run_tune_study(p, bad, f, o), Error);
  o.max_evaluations = 0;
  EXPECT_THROW(run_tune_study(p, kp_kd(10, 5), f, o), Error);
  Problem fixed = p;
  fixed.uncertainty.clear();  // nothing to draw the plants from
  o.max_evaluations = 5;
  EXPECT_THROW(run_tune_study(fixed, kp_kd(10, 5), f, o), Error);
}

}  // namespace
}  // namespace contrail
