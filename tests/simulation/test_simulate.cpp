// Tests of the closed-loop simulator: decay rates predicted by the gains,
// exact computed-torque error dynamics, integrator orders and tolerances,
// dense output, the output grid, sampled-data control, failure statuses, run
// statistics and the paper's scenario (docs/method.md §11).

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/computed_torque.hpp"
#include "contrail/core/error.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/simulation/simulate.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

using testing::vec;

/// Stores every output sample.
class Recorder final : public Observer {
 public:
  void on_sample(const Sample& s) override {
    t.push_back(s.t);
    q.emplace_back(s.q);
    qd.emplace_back(s.qd);
    qr.emplace_back(s.qr);
    qrd.emplace_back(s.qrd);
    u.emplace_back(s.u);
    all_finite = all_finite && s.q.allFinite() && s.qd.allFinite() && s.u.allFinite();
  }
  Vec state(std::size_t k) const {
    Vec y(2 * q[k].size());
    y << q[k], qd[k];
    return y;
  }
  double error_norm(std::size_t k) const { return (q[k] - qr[k]).norm(); }
  std::size_t index_of(double time) const {
    std::size_t best = 0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (std::abs(t[k] - time) < std::abs(t[best] - time)) best = k;
    return best;
  }
  std::vector<double> t;
  std::vector<Vec> q, qd, qr, qrd, u;
  bool all_finite = true;
};

std::shared_ptr<const Model> cart() { return std::make_shared<CartPendulum>(); }
const Vec kPaperTheta = vec({10.0, 1.0, 1.0, 9.8});

std::shared_ptr<const Plant> paper_plant() { return std::make_shared<Plant>(cart(), kPaperTheta); }

TruePlant nominal_true_plant(const Plant& p) {
  return TruePlant(p.model_ptr(), p.R(), ParameterSchedule::constant(p.theta()));
}

SinusoidReference paper_reference() {
  return SinusoidReference(vec({0.0, 1.5}), vec({1.0, 0.0}), vec({0.0, -1.0}), vec({1.0, 1.0}));
}

/// u = 0 always (free motion of the plant).
class ZeroController final : public Controller {
 public:
  explicit ZeroController(int n) : n_(n) {}
  std::string type() const override { return "zero"; }
  ControllerTraits traits() const override {
    ControllerTraits t;
    t.type = type();
    return t;
  }
  int dof() const override { return n_; }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override {
    return std::make_unique<ControllerWorkspace>();
  }
  void compute(double, CVecRef, CVecRef, const ReferenceSample&, ControllerWorkspace&, VecRef u) const override {
    u.setZero();
  }

 private:
  int n_;
};

/// A PD law with the sign of the feedback flipped: u = +kp e (unstable).
class SignErrorController final : public Controller {
 public:
  SignErrorController(int n, double kp) : n_(n), kp_(kp) {}
  std::string type() const override { return "sign_error"; }
  ControllerTraits traits() const override {
    ControllerTraits t;
    t.type = type();
    t.parameters = {{"kp", Mat::Constant(1, 1, kp_), {}}};
    return t;
  }
  int dof() const override { return n_; }
  std::unique_ptr<ControllerWorkspace> make_workspace() const override {
    return std::make_unique<ControllerWorkspace>();
  }
  void compute(double, CVecRef q, CVecRef, const ReferenceSample& r, ControllerWorkspace&, VecRef u) const override {
    u = kp_ * (q - r.qr);
  }

 private:
  int n_;
  double kp_;
};

// --- Decay rates predicted by the gains -------------------------------------------
//
// Nominal plant, no uncertainty. With u = u* + integral of K x along the
// geodesic and K = (1 + eps) R^-1 N [-A_e - J, -A_ed - P], linearising at the
// reference (A = [A_e, A_ed] = df2/dx at (qr, qrd, u*)):
//   ed' = f2(x, u) ~ A x + N^-1 R (u - u*) ~ A x + (1 + eps)(-A x - J e - P ed)
//       = -eps A x - (1 + eps)(J e + P ed),
// i.e. x' = L x with L = [[0, I], [-eps A_e - (1 + eps) J, -eps A_ed - (1 + eps) P]].
// The -eps A term is what distinguishes this from the naive e'' + P e' + J e = 0.

Mat linearised_error_dynamics(const Plant& p, const Vec& qr, const Vec& qrd, const Vec& qrdd, const Mat& J,
                              const Mat& P, double eps) {
  const int n = p.dof();
  const Vec ustar = p.inverse_dynamics(qr, qrd, qrdd);
  Mat Ae(n, n), Aed(n, n);
  p.forward_dynamics_derivatives(qr, qrd, ustar, Ae, Aed);
  Mat L = Mat::Zero(2 * n, 2 * n);
  L.topRightCorner(n, n).setIdentity();
  L.bottomLeftCorner(n, n) = -eps * Ae - (1.0 + eps) * J;
  L.bottomRightCorner(n, n) = -eps * Aed - (1.0 + eps) * P;
  return L;
}

/// Mean real part of the n slowest eigenvalues of L.
double slow_rate(const Mat& L) {
  Eigen::EigenSolver<Mat> es(L, false);
  std::vector<double> re;
  for (Eigen::Index i = 0; i < L.rows(); ++i) re.push_back(es.eigenvalues()[i].real());
  std::sort(re.begin(), re.end());  // ascending: the slow ones (closest to 0) last
  const std::size_t n = re.size() / 2;
  double s = 0.0;
  for (std::size_t i = n; i < re.size(); ++i) s += re[i];
  return s / static_cast<double>(n);
}

double measured_rate(const Recorder& r, double t1, double t2) {
  return std::log(r.error_norm(r.index_of(t2)) / r.error_norm(r.index_of(t1))) / (t2 - t1);
}

TEST(DecayRate, CbrDirectOnLinearPlantMatchesSlowEigenvalue) {
  // Linear plant: the linearisation above is exact and L is constant. Both
  // coordinates have the same d/m and k/m, hence the same eigenvalues.
  const auto plant = std::make_shared<Plant>(std::make_shared<LinearModel>(2), vec({1.0, 2.0, 0.5, 1.0, 2.0, 4.0}));
  const Mat J = 10.0 * Mat::Identity(2, 2), P = 10.0 * Mat::Identity(2, 2);
  const double eps = 4.0;
  const CbrDirect c(plant, J, P, eps);
  const TruePlant tp = nominal_true_plant(*plant);
  const SinusoidReference ref(vec({0.0, 0.5}), vec({1.0, 0.3}), vec({0.0, -1.0}), vec({1.0, 2.0}));
  Vec qr(2), qrd(2), qrdd(2);
  ref.eval(0.0, qr, qrd, qrdd);
  // lambda^2 + (50 - 2) lambda + (50 - 8) = 0: slow -0.891, fast -47.1
  // (the naive J/P would predict -1, 12% off).
  const double predicted = slow_rate(linearised_error_dynamics(*plant, qr, qrd, qrdd, J, P, eps));
  EXPECT_NEAR(predicted, (-48.0 + std::sqrt(48.0 * 48.0 - 4.0 * 42.0)) / 2.0, 1e-9);
  SimulationOptions o;
  o.horizon = 6.0;
  o.output_dt = 0.01;
  o.rtol = 1e-11;
  o.atol = 1e-14;
  Recorder rec;
  const auto res = simulate(tp, ref, c, qr + vec({0.01, -0.02}), qrd + vec({0.0, 0.01}), o, rec);
  ASSERT_TRUE(res.ok()) << res.message;
  // After t = 2 the fast mode (exp(-47 t)) is gone: the decay is exactly the
  // slow eigenvalue up to integration error (rtol 1e-11 on |e| ~ 1e-4).
  EXPECT_NEAR(measured_rate(rec, 2.0, 6.0), predicted, 0.01 * std::abs(predicted));
}

TEST(DecayRate, CbrDirectOnPaperModelMatchesFrozenSlowEigenvalue) {
  // Model A with the paper's gains. L(t) varies along the reference; the
  // -eps A terms are ~2% of (1 + eps) J here, so the frozen-time slow
  // eigenvalues, averaged over [2, 6], predict the decay of ||e|| to within
  // the 5% asked (time variation and nonlinearity are second order for
  // |e| ~ 1e-3).
  const auto plant = paper_plant();
  const Mat J = 400.0 * Mat::Identity(2, 2), P = 400.0 * Mat::Identity(2, 2);
  const double eps = 4.0;
  const CbrDirect c(plant, J, P, eps);
  const TruePlant tp = nominal_true_plant(*plant);
  const auto ref = paper_reference();
  Vec qr(2), qrd(2), qrdd(2);
  double predicted = 0.0;
  const int m = 41;
  for (int k = 0; k < m; ++k) {
    ref.eval(2.0 + 4.0 * k / (m - 1), qr, qrd, qrdd);
    predicted += slow_rate(linearised_error_dynamics(*plant, qr, qrd, qrdd, J, P, eps)) / m;
  }
  ref.eval(0.0, qr, qrd, qrdd);
  SimulationOptions o;
  o.horizon = 6.0;
  o.output_dt = 0.01;
  o.rtol = 1e-10;
  o.atol = 1e-13;
  Recorder rec;
  const auto res = simulate(tp, ref, c, qr + vec({0.01, 0.01}), qrd, o, rec);
  ASSERT_TRUE(res.ok()) << res.message;
  const double measured = measured_rate(rec, 2.0, 6.0);
  EXPECT_NEAR(measured, predicted, 0.05 * std::abs(predicted))
      << "measured " << measured << ", predicted " << predicted;
}

TEST(DecayRate, ComputedTorqueErrorIsExactlyCriticallyDamped) {
  // On the nominal plant FD(q, qd, u_ct) = qrdd - Kd ed - Kp e exactly, so
  // e_i'' + 2 w_i e_i' + w_i^2 e_i = 0 with Kp = w^2, Kd = 2 w: e_i(t) =
  // (e0 + (ed0 + w e0) t) exp(-w t). Integrated at rtol 1e-11 the global
  // error is ~1e-9, so 1e-6 is a safe bound that a wrong term would break.
  const auto plant = paper_plant();
  const Vec w = vec({2.0, 3.0});
  const Mat Kp = w.cwiseProduct(w).asDiagonal(), Kd = (2.0 * w).asDiagonal();
  const ComputedTorque c(plant, Kp, Kd);
  const TruePlant tp = nominal_true_plant(*plant);
  const auto ref = paper_reference();
  Vec qr(2), qrd(2), qrdd(2);
  ref.eval(0.0, qr, qrd, qrdd);
  const Vec e0 = vec({0.5, -0.3}), ed0 = vec({0.2, 0.1});
  SimulationOptions o;
  o.horizon = 5.0;
  o.output_dt = 0.01;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  Recorder rec;
  const auto res = simulate(tp, ref, c, qr + e0, qrd + ed0, o, rec);
  ASSERT_TRUE(res.ok()) << res.message;
  double worst = 0.0;
  for (std::size_t k = 0; k < rec.t.size(); ++k) {
    for (int i = 0; i < 2; ++i) {
      const double t = rec.t[k];
      const double e = (e0[i] + (ed0[i] + w[i] * e0[i]) * t) * std::exp(-w[i] * t);
      worst = std::max(worst, std::abs(rec.q[k][i] - rec.qr[k][i] - e));
    }
  }
  EXPECT_LT(worst, 1e-6);
}

// --- Integrators ---------------------------------------------------------------------

/// A smooth closed loop: model A, CBR direct with moderate gains, 2 s.
struct SmoothRun {
  std::shared_ptr<const Plant> plant = paper_plant();
  CbrDirect ctrl{plant, 4.0 * Mat::Identity(2, 2), 4.0 * Mat::Identity(2, 2), 1.0};
  TruePlant tp = nominal_true_plant(*plant);
  SinusoidReference ref = paper_reference();
  Vec q0 = vec({0.5, 1.0}), qd0 = vec({0.1, 0.1});

  Recorder run(SimulationOptions o) const {
    o.horizon = 2.0;
    Recorder r;
    const auto res = simulate(tp, ref, ctrl, q0, qd0, o, r);
    EXPECT_TRUE(res.ok()) << res.message;
    return r;
  }
  static SimulationOptions rk4(double dt, double output_dt) {
    SimulationOptions o;
    o.integrator = IntegratorKind::kRk4;
    o.dt = dt;
    o.output_dt = output_dt;
    return o;
  }
  static SimulationOptions dopri(double rtol, double output_dt) {
    SimulationOptions o;
    o.integrator = IntegratorKind::kDopri5;
    o.rtol = rtol;
    o.atol = 1e-2 * rtol;
    o.output_dt = output_dt;
    return o;
  }
};

TEST(Integrators, Rk4ConvergesAtFourthOrder) {
  const SmoothRun s;
  const Vec yref = s.run(SmoothRun::rk4(1e-4, 0.04)).state(50);
  std::vector<double> err;
  for (double dt : {0.04, 0.02, 0.01, 0.005}) {
    const Recorder r = s.run(SmoothRun::rk4(dt, 0.04));
    ASSERT_EQ(r.t.size(), 51u);
    err.push_back((r.state(50) - yref).norm());
  }
  // The reference's own error is (1e-4 / 5e-3)^4 = 1.6e-7 of the finest one's.
  for (std::size_t k = 0; k + 1 < err.size(); ++k) {
    const double p = std::log2(err[k] / err[k + 1]);
    EXPECT_NEAR(p, 4.0, 0.3) << "dt halving " << k << ": " << err[k] << " -> " << err[k + 1];
  }
}

TEST(Integrators, DormandPrinceMeetsItsTolerance) {
  const SmoothRun s;
  const Recorder ref = s.run(SmoothRun::rk4(1e-4, 0.002));  // global error ~1e-13
  const Vec yref = ref.state(ref.t.size() - 1);
  const double scale = std::max(1.0, yref.norm());
  double prev = std::numeric_limits<double>::infinity();
  for (double rtol : {1e-4, 1e-6, 1e-8}) {
    const Recorder r = s.run(SmoothRun::dopri(rtol, 0.002));
    ASSERT_EQ(r.t.size(), ref.t.size());
    const double err = (r.state(r.t.size() - 1) - yref).norm();
    // Local error control at rtol gives a global error of a small multiple
    // of rtol over this contracting 2 s run; 100 rtol is the bound asked.
    EXPECT_LT(err, 100.0 * rtol * scale) << "rtol " << rtol;
    EXPECT_LT(err, prev) << "rtol " << rtol;
    prev = err;
    // Dense output: every grid point (most of them inside steps, since the
    // steps are much longer than 2 ms at these tolerances) to the same bound.
    double worst = 0.0;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
      EXPECT_EQ(r.t[k], ref.t[k]);
      worst = std::max(worst, (r.state(k) - ref.state(k)).norm());
    }
    EXPECT_LT(worst, 100.0 * rtol * scale) << "dense output, rtol " << rtol;
  }
}

TEST(Integrators, DenseOutputIsUsedBetweenSteps) {
  // The check above is only meaningful if steps span several grid points.
  const SmoothRun s;
  Recorder r;
  auto o = SmoothRun::dopri(1e-8, 0.002);
  o.horizon = 2.0;
  const auto res = simulate(s.tp, s.ref, s.ctrl, s.q0, s.qd0, o, r);
  ASSERT_TRUE(res.ok());
  EXPECT_LT(res.stats.steps * 3, static_cast<long>(r.t.size()));
}

TEST(OutputGrid, UniformAndEndsAtTheHorizon) {
  const SmoothRun s;
  for (auto o : {SmoothRun::rk4(1e-3, 0.01), SmoothRun::dopri(1e-6, 0.01)}) {
    o.horizon = 1.0;
    Recorder r;
    ASSERT_TRUE(simulate(s.tp, s.ref, s.ctrl, s.q0, s.qd0, o, r).ok());
    ASSERT_EQ(r.t.size(), 101u);  // horizon / output_dt + 1
    EXPECT_EQ(r.t.front(), 0.0);
    EXPECT_EQ(r.t.back(), 1.0);  // exactly
    for (std::size_t k = 1; k < r.t.size(); ++k) EXPECT_NEAR(r.t[k] - r.t[k - 1], 0.01, 1e-12);
    // The first sample is the initial state itself.
    EXPECT_EQ((r.q.front() - s.q0).norm(), 0.0);
  }
  // A horizon that is not a multiple of output_dt still ends at the horizon.
  auto o = SmoothRun::rk4(1e-3, 0.3);
  o.horizon = 1.0;
  Recorder r;
  ASSERT_TRUE(simulate(s.tp, s.ref, s.ctrl, s.q0, s.qd0, o, r).ok());
  EXPECT_EQ(r.t.back(), 1.0);
  for (std::size_t k = 1; k + 1 < r.t.size(); ++k) EXPECT_NEAR(r.t[k] - r.t[k - 1], 0.3, 1e-12);
}

TEST(OutputGrid, RowCountIsWhatTheRunEmits) {
  const SmoothRun s;
  for (double output_dt : {0.01, 0.3, 1.0}) {
    auto o = SmoothRun::rk4(1e-3, output_dt);
    o.horizon = 1.0;
    Recorder r;
    ASSERT_TRUE(simulate(s.tp, s.ref, s.ctrl, s.q0, s.qd0, o, r).ok());
    EXPECT_EQ(output_rows(o), static_cast<double>(r.t.size())) << output_dt;
  }
  SimulationOptions o;
  EXPECT_EQ(output_rows(o), 10001.0);
  EXPECT_EQ(output_grid_key(o), "simulation.horizon");
  o.output_dt = 1e-6;
  EXPECT_EQ(output_grid_key(o), "simulation.output_dt");
}

/// The message of the usage Error validate(o) throws ("" if none).
std::string validate_message(const SimulationOptions& o) {
  try {
    validate(o);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUsage);
    return e.what();
  }
  return "";
}

TEST(OutputGrid, ValidateRefusesWhatTheIntegratorsCannotRepresent) {
  EXPECT_EQ(validate_message(SimulationOptions{}), "");
  SimulationOptions o;
  o.horizon = 1e300;  // once step_underflow at t = 0
  EXPECT_EQ(validate_message(o).rfind("simulation.horizon: is 1e300: the output grid would have about 1e303 rows", 0),
            0u);
  o = {};
  o.t0 = 1e300;
  EXPECT_EQ(validate_message(o).rfind("simulation.horizon: is 10, too short to resolve at t0 = 1e300", 0), 0u);
  o = {};
  o.t0 = -1e300;
  o.horizon = 1e300;  // t0 + horizon = 0, representable; the grid is not
  EXPECT_EQ(validate_message(o).rfind("simulation.horizon: is 1e300: the output grid", 0), 0u);
  o = {};
  o.output_dt = 1e-16;
  EXPECT_EQ(validate_message(o).rfind("simulation.output_dt: is 1e-16: the output grid would have about 1e17 rows", 0),
            0u);
  o = {};
  o.integrator = IntegratorKind::kRk4;
  o.dt = 1e-8;
  EXPECT_EQ(validate_message(o),
            "simulation.dt: rk4 needs about 1e9 steps (horizon / dt) to cover the horizon, more than "
            "simulation.max_steps = 100000000 (raise simulation.dt or simulation.max_steps, or shorten "
            "simulation.horizon)");
  o.dt = 1e-7;
  EXPECT_EQ(validate_message(o), "");  // 10^8 steps: exactly max_steps
  o.max_steps = 1000;
  EXPECT_NE(validate_message(o).find("more than simulation.max_steps = 1000"), std::string::npos);
  o = {};
  o.h_max = 1e-9;
  EXPECT_EQ(validate_message(o).rfind("simulation.h_max: steps of at most h_max need at least 1e10 steps", 0), 0u);
  o.integrator = IntegratorKind::kRk4;  // h_max is not RK4's
  EXPECT_EQ(validate_message(o), "");
}

// --- Sampled-data control ---------------------------------------------------------

Recorder sampled_run(double rate) {
  const auto plant = paper_plant();
  const ComputedTorque c(plant, 4.0 * Mat::Identity(2, 2), 4.0 * Mat::Identity(2, 2));
  const TruePlant tp = nominal_true_plant(*plant);
  SimulationOptions o;
  o.integrator = IntegratorKind::kRk4;
  o.dt = 1e-4;
  o.horizon = 1.0;
  o.output_dt = 1e-3;
  o.control_rate = rate;
  Recorder r;
  const auto res = simulate(tp, paper_reference(), c, vec({0.5, 1.0}), vec({0.1, 0.1}), o, r);
  EXPECT_TRUE(res.ok()) << res.message;
  return r;
}

TEST(SampledData, InputIsHeldBetweenSamples) {
  const double rate = 100.0, Ts = 1.0 / rate;
  const Recorder r = sampled_run(rate);
  auto on_sample_instant = [&](double t) { return std::abs(t / Ts - std::round(t / Ts)) < 1e-6; };
  int changes = 0;
  for (std::size_t k = 1; k < r.t.size(); ++k) {
    if ((r.u[k] - r.u[k - 1]).norm() == 0.0) continue;
    ++changes;
    // u may only change across a sampling instant (held value on either side).
    EXPECT_TRUE(on_sample_instant(r.t[k - 1]) || on_sample_instant(r.t[k]))
        << "u changed between t = " << r.t[k - 1] << " and " << r.t[k];
  }
  // ... and it does change at (nearly) every sampling instant: 100 in 1 s.
  EXPECT_GE(changes, 95);
  EXPECT_LE(changes, 101);
}

TEST(SampledData, HighRateApproachesContinuousControl) {
  const Recorder cont = sampled_run(0.0);
  const Vec yc = cont.state(cont.t.size() - 1);
  std::vector<double> diff;
  for (double rate : {1e2, 1e3, 1e4}) {
    const Recorder r = sampled_run(rate);
    diff.push_back((r.state(r.t.size() - 1) - yc).norm());
  }
  // Zero-order hold is a first-order perturbation in Ts: the difference
  // shrinks ~10x per decade of rate; 0.2 allows for the pre-asymptotic range.
  EXPECT_LT(diff[1], 0.2 * diff[0]);
  EXPECT_LT(diff[2], 0.2 * diff[1]);
  EXPECT_LT(diff[2], 1e-3 * std::max(1.0, yc.norm()));
  EXPECT_GT(diff[0], 0.0);
}

// --- Failure statuses ----------------------------------------------------------------

TEST(Failures, SignErrorControllerDiverges) {
  // Linear plant, m = 1, no spring: e'' = +100 e from e0 = 0.01, so
  // e = 0.01 cosh(10 t) and ed = 0.1 sinh(10 t) ~ 0.05 exp(10 t): the velocity
  // passes the state bound 1e6 first, at t = ln(2e7) / 10 = 1.682 s.
  const auto model = std::make_shared<LinearModel>(1);
  const TruePlant tp(model, Mat::Identity(1, 1), ParameterSchedule::constant(vec({1.0, 0.0, 0.0})));
  const SignErrorController c(1, 100.0);
  const SinusoidReference ref(vec({0.0}), vec({0.0}), vec({0.0}), vec({1.0}));
  for (auto kind : {IntegratorKind::kDopri5, IntegratorKind::kRk4}) {
    SimulationOptions o;
    o.integrator = kind;
    o.dt = 1e-3;
    o.horizon = 10.0;
    o.output_dt = 0.01;
    Recorder r;
    const auto res = simulate(tp, ref, c, vec({0.01}), vec({0.0}), o, r);
    EXPECT_EQ(res.status, RunStatus::kDiverged) << to_string(kind);
    EXPECT_LT(res.t_end, o.horizon);
    EXPECT_NEAR(res.t_end, std::log(2e7) / 10.0, 0.01) << to_string(kind);  // within a few steps
    EXPECT_FALSE(res.message.empty());
    EXPECT_TRUE(r.all_finite);
    ASSERT_FALSE(r.t.empty());
    EXPECT_LE(r.t.back(), res.t_end + 1e-12);
  }
}

/// A free particle from q = 0 with qd0 = 50 under no input, bound 100: q = 50 t
/// leaves the bound at t = 2. Output every 10 ms over 10 s.
SimulationResult free_particle(SimulationOptions o, Recorder& r) {
  const auto model = std::make_shared<LinearModel>(1);
  const TruePlant tp(model, Mat::Identity(1, 1), ParameterSchedule::constant(vec({1.0, 0.0, 0.0})));
  const ZeroController c(1);
  const SinusoidReference ref(vec({0.0}), vec({0.0}), vec({0.0}), vec({1.0}));
  o.horizon = 10.0;
  o.output_dt = 0.01;
  o.state_bound = 100.0;
  return simulate(tp, ref, c, vec({0.0}), vec({50.0}), o, r);
}

TEST(Failures, LargeVelocityLeavesSmallStateBound) {
  SimulationOptions o;
  o.integrator = IntegratorKind::kRk4;
  o.dt = 1e-3;
  Recorder r;
  const auto res = free_particle(o, r);
  EXPECT_EQ(res.status, RunStatus::kDiverged);
  EXPECT_NEAR(res.t_end, 2.0, 2e-3);  // within two steps
  EXPECT_TRUE(r.all_finite);
  for (const Vec& q : r.q) EXPECT_LE(std::abs(q[0]), 100.0);
}

TEST(Failures, InertiaLosingPositiveDefinitenessIsReported) {
  // True mass m1(t) = 1 - t: N^ stops being positive definite at t = 1.
  const auto model = std::make_shared<LinearModel>(2);
  std::vector<ParameterSource> src(6);
  src[0].fn = Expression("1 - t", {"t"}, "true_plant.m1");
  src[1].value = 1.0;
  const TruePlant tp(model, Mat::Identity(2, 2), ParameterSchedule(src));
  const auto nominal = std::make_shared<Plant>(model, vec({1.0, 1.0, 0.0, 0.0, 0.0, 0.0}));
  const ComputedTorque c(nominal, 4.0 * Mat::Identity(2, 2), 4.0 * Mat::Identity(2, 2));
  const SinusoidReference ref(vec({0.0, 0.0}), vec({1.0, 0.5}), vec({0.0, 0.0}), vec({1.0, 1.0}));
  for (auto kind : {IntegratorKind::kRk4, IntegratorKind::kDopri5}) {
    SimulationOptions o;
    o.integrator = kind;
    o.dt = 1e-3;
    o.horizon = 3.0;
    o.output_dt = 0.01;
    Recorder r;
    const auto res = simulate(tp, ref, c, vec({0.0, 0.0}), vec({0.0, 0.0}), o, r);
    EXPECT_EQ(res.status, RunStatus::kInertiaNotSpd) << to_string(kind) << ": " << res.message;
    // RK4 evaluates t = 1 exactly as a stage; the adaptive method shrinks its
    // steps towards the singular time. 1e-2 covers both.
    EXPECT_NEAR(res.t_end, 1.0, 1e-2) << to_string(kind);
    EXPECT_TRUE(r.all_finite);
  }
}

// --- Statistics ------------------------------------------------------------------------

TEST(Stats, CountStepsAndEvaluations) {
  const SmoothRun s;
  {
    auto o = SmoothRun::dopri(1e-8, 0.01);
    o.horizon = 2.0;
    Recorder r;
    const auto res = simulate(s.tp, s.ref, s.ctrl, s.q0, s.qd0, o, r);
    ASSERT_TRUE(res.ok());
    const auto& st = res.stats;
    EXPECT_GT(st.steps, 0);
    EXPECT_EQ(st.output_samples, static_cast<long>(r.t.size()));
    // FSAL: 6 new stages per attempted step, plus the first stage and the
    // initial-step probe.
    const long attempts = st.steps + st.rejected_steps;
    EXPECT_GE(st.rhs_evaluations, 6 * attempts);
    EXPECT_LE(st.rhs_evaluations, 6 * attempts + 4);
    // Continuous control: one controller call per stage, plus per output sample.
    EXPECT_GE(st.controller_evaluations, st.rhs_evaluations);
    EXPECT_LE(st.controller_evaluations, st.rhs_evaluations + st.output_samples);
    EXPECT_GE(st.wall_time_s, 0.0);
  }
  {
    auto o = SmoothRun::rk4(1e-3, 0.01);
    o.horizon = 2.0;
    Recorder r;
    const auto res = simulate(s.tp, s.ref, s.ctrl, s.q0, s.qd0, o, r);
    ASSERT_TRUE(res.ok());
    EXPECT_EQ(res.stats.steps, 2000);
    EXPECT_GE(res.stats.rhs_evaluations, 4 * res.stats.steps);
    EXPECT_LE(res.stats.rhs_evaluations, 4 * res.stats.steps + 2);
    EXPECT_EQ(res.stats.rejected_steps, 0);
  }
}

// --- The paper's scenario (docs/method.md §11) -------------------------------------

TEST(PaperScenario, CbrDirectTracksTheUncertainPlant) {
  const auto plant = paper_plant();
  std::vector<ParameterSource> src(4);
  src[0].value = 11.0;
  src[1].value = 1.1;
  src[2].value = 0.9;
  src[3].fn = Expression("9.8 + sin(t)", {"t"}, "true_plant.g");
  const TruePlant tp(cart(), Mat::Identity(2, 2), ParameterSchedule(src));
  const CbrDirect c(plant, 400.0 * Mat::Identity(2, 2), 400.0 * Mat::Identity(2, 2), 4.0,
                    GeodesicOptions{10, GeodesicRule::kEuler});
  SimulationOptions o;
  o.horizon = 10.0;
  o.rtol = 1e-8;
  o.atol = 1e-10;
  Recorder r;
  const auto res = simulate(tp, paper_reference(), c, vec({2.0, 1.0}), vec({0.1, 0.1}), o, r);
  ASSERT_EQ(res.status, RunStatus::kOk) << res.message;
  EXPECT_EQ(res.t_end, 10.0);
  EXPECT_TRUE(r.all_finite);
  EXPECT_EQ(r.t.back(), 10.0);
  EXPECT_LT(r.error_norm(r.t.size() - 1), 0.01 * r.error_norm(0));
}

// --- The input at output samples (SimulationOptions::output_input) ---------------

TEST(OutputInput, TruePlantInputInvertsItsAcceleration) {
  // A non-identity input matrix, a disturbance and a time-varying parameter.
  std::vector<ParameterSource> src(4);
  src[0].value = 11.0;
  src[1].value = 1.1;
  src[2].value = 0.9;
  src[3].fn = Expression("9.8 + sin(t)", {"t"}, "g");
  Mat R(2, 2);
  R << 1.0, 0.3, -0.2, 2.0;
  std::vector<std::unique_ptr<Disturbance>> d;
  d.push_back(std::make_unique<SinusoidDisturbance>(vec({0.5, -0.2}), vec({3.0, 1.0}), vec({0.1, 0.0})));
  const TruePlant tp(cart(), R, ParameterSchedule(src), std::move(d));
  auto ws = tp.make_workspace();
  Vec qdd(2), back(2);
  for (int k = 0; k < 20; ++k) {
    const double t = 0.37 * k;
    const Vec q = vec({std::sin(1.3 * k), 0.9 * std::cos(0.7 * k)}), qd = vec({0.5 * k - 4.0, std::sin(k)});
    const Vec u = vec({30.0 * std::cos(k), -12.0 + k});
    ASSERT_TRUE(tp.acceleration(t, q, qd, u, ws, qdd));
    tp.input(t, q, qd, qdd, ws, back);
    EXPECT_LT((back - u).norm(), 1e-12 * (1.0 + u.norm())) << "k = " << k;
  }
}

/// The paper's CBR run on one integrator with either source of u.
struct OutputInputRun {
  OutputInputRun(IntegratorKind kind, double rtol, OutputInput source, bool state_only = false) {
    const testing::PaperExample ex;
    const CbrDirect c(ex.plant, 400.0 * Mat::Identity(2, 2), 400.0 * Mat::Identity(2, 2), 4.0,
                      GeodesicOptions{10, GeodesicRule::kEuler});
    SimulationOptions o;
    o.horizon = 3.0;
    o.integrator = kind;
    o.rtol = rtol;
    o.atol = rtol * 1e-2;
    o.output_input = source;
    o.state_only = state_only;
    result = simulate(ex.true_plant(), ex.ref, c, ex.q0, ex.dq0, o, rec);
  }
  Recorder rec;
  SimulationResult result;
};

double max_input_difference(const Recorder& a, const Recorder& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.u.size(); ++k) d = std::max(d, (a.u[k] - b.u[k]).cwiseAbs().maxCoeff());
  return d;
}

TEST(OutputInput, DynamicsAgreesWithTheControllerAndCallsItOnlyInTheRightHandSide) {
  for (IntegratorKind kind : {IntegratorKind::kCvodeBdf, IntegratorKind::kDopri5, IntegratorKind::kRk4}) {
    SCOPED_TRACE(to_string(kind));
    const OutputInputRun ctl(kind, 1e-8, OutputInput::kController), dyn(kind, 1e-8, OutputInput::kDynamics);
    ASSERT_TRUE(ctl.result.ok() && dyn.result.ok());
    // The source of u does not touch the integration: the states are identical.
    ASSERT_EQ(ctl.rec.t.size(), dyn.rec.t.size());
    for (std::size_t k = 0; k < ctl.rec.t.size(); ++k) {
      ASSERT_EQ(ctl.rec.q[k], dyn.rec.q[k]);
      ASSERT_EQ(ctl.rec.qd[k], dyn.rec.qd[k]);
    }
    // Only the initial sample calls the controller outside the right-hand side.
    EXPECT_EQ(dyn.result.stats.controller_evaluations, dyn.result.stats.rhs_evaluations + 1);
    EXPECT_EQ(ctl.result.stats.controller_evaluations,
              ctl.result.stats.rhs_evaluations + ctl.result.stats.output_samples);
    // The initial sample is the controller's in both.
    EXPECT_EQ(ctl.rec.u[0], dyn.rec.u[0]);
    // |u| reaches 2.3e4 at t = 0. RK4's output times are its step ends, where u
    // is the one its right-hand side used (to rounding); the adaptive methods
    // interpolate, and agree to about the integration's accuracy (|du| ~ gain
    // x state error ~ 1e3 x 1e-8 ... 1e-7).
    const double tol = kind == IntegratorKind::kRk4 ? 1e-8 : (kind == IntegratorKind::kDopri5 ? 5e-3 : 1e-3);
    EXPECT_LT(max_input_difference(ctl.rec, dyn.rec), tol);
  }
}

TEST(OutputInput, TheDifferenceShrinksWithTheTolerance) {
  // Both sources converge to the exact input: their gap falls with rtol.
  const double loose =
      max_input_difference(OutputInputRun(IntegratorKind::kCvodeBdf, 1e-7, OutputInput::kController).rec,
                           OutputInputRun(IntegratorKind::kCvodeBdf, 1e-7, OutputInput::kDynamics).rec);
  const double tight =
      max_input_difference(OutputInputRun(IntegratorKind::kCvodeBdf, 1e-10, OutputInput::kController).rec,
                           OutputInputRun(IntegratorKind::kCvodeBdf, 1e-10, OutputInput::kDynamics).rec);
  EXPECT_GT(loose, 0.0);
  EXPECT_LT(tight, 0.1 * loose) << "rtol 1e-7: " << loose << ", rtol 1e-10: " << tight;
}

TEST(StateOnly, SameStatesWithoutTheReferenceOrTheInput) {
  for (IntegratorKind kind : {IntegratorKind::kCvodeBdf, IntegratorKind::kDopri5, IntegratorKind::kRk4}) {
    SCOPED_TRACE(to_string(kind));
    const OutputInputRun full(kind, 1e-8, OutputInput::kDynamics), bare(kind, 1e-8, OutputInput::kDynamics, true);
    ASSERT_TRUE(full.result.ok() && bare.result.ok());
    // The integration is the same: the same grid and bitwise the same states.
    ASSERT_EQ(full.rec.t.size(), bare.rec.t.size());
    EXPECT_EQ(bare.result.stats.output_samples, full.result.stats.output_samples);
    EXPECT_EQ(bare.result.stats.steps, full.result.stats.steps);
    EXPECT_EQ(bare.result.stats.rhs_evaluations, full.result.stats.rhs_evaluations);
    for (std::size_t k = 0; k < full.rec.t.size(); ++k) {
      ASSERT_EQ(full.rec.t[k], bare.rec.t[k]);
      ASSERT_EQ(full.rec.q[k], bare.rec.q[k]);
      ASSERT_EQ(full.rec.qd[k], bare.rec.qd[k]);
      // Neither the reference nor the input is evaluated at a sample.
      ASSERT_EQ(bare.rec.qr[k].size(), 0);
      ASSERT_EQ(bare.rec.qrd[k].size(), 0);
      ASSERT_EQ(bare.rec.u[k].size(), 0);
    }
    // The controller runs inside the right-hand sides only (not even at t0).
    EXPECT_EQ(bare.result.stats.controller_evaluations, bare.result.stats.rhs_evaluations);
  }
}

TEST(StateOnly, AnInterpolatedStateBeyondTheBoundStillEndsTheRun) {
  // CVODE's steps grow long on this exact polynomial, so the grid points
  // between two step ends are what detects it.
  SimulationOptions o;
  o.state_only = true;
  Recorder r;
  const auto res = free_particle(o, r);
  EXPECT_EQ(res.status, RunStatus::kDiverged);
  EXPECT_NEAR(res.t_end, 2.0, 0.0101);  // the first grid point past t = 2
  ASSERT_FALSE(r.q.empty());
  for (const Vec& q : r.q) EXPECT_LE(std::abs(q[0]), 100.0);
  EXPECT_GT(r.q.back()[0], 99.0);  // recorded up to the last grid point inside
}

TEST(OutputInput, ParsesItsNames) {
  EXPECT_EQ(parse_output_input("dynamics"), OutputInput::kDynamics);
  EXPECT_EQ(parse_output_input("controller"), OutputInput::kController);
  EXPECT_EQ(to_string(OutputInput::kDynamics), "dynamics");
  try {
    parse_output_input("spline");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUsage);
    EXPECT_NE(std::string(e.what()).find("simulation.output_input: unknown source 'spline'"), std::string::npos);
  }
}

}  // namespace
}  // namespace contrail
