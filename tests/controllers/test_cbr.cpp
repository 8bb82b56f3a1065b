// Tests of the CBR controllers (docs/method.md §5-§7): Theorem 3's collapse of the
// geodesic integral for constant inertia, the convergence order of the
// geodesic quadrature rules, the closed-form gains against their definitions,
// closed-loop stability of the dual law and the validation of gains.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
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

std::shared_ptr<const Plant> paper_plant() {
  return std::make_shared<Plant>(std::make_shared<CartPendulum>(), vec({10.0, 1.0, 1.0, 9.8}));
}

/// The paper's reference at time t.
struct RefAt {
  Vec qr, qrd, qrdd;
  explicit RefAt(double t) : qr(2), qrd(2), qrdd(2) {
    SinusoidReference(vec({0.0, 1.5}), vec({1.0, 0.0}), vec({0.0, -1.0}), vec({1.0, 1.0})).eval(t, qr, qrd, qrdd);
  }
  ReferenceSample sample() const { return ReferenceSample{qr, qrd, qrdd}; }
};

Vec control(const Controller& c, const Vec& q, const Vec& qd, const RefAt& r) {
  auto ws = c.make_workspace();
  Vec u(c.dof());
  c.compute(0.0, q, qd, r.sample(), *ws, u);
  return u;
}

// --- Theorem 3 (docs/method.md §7) -----------------------------------------------

/// Linear model with k = 0 (so df2/de = 0) and damping d: df2/ded = -N^-1 D is
/// constant, and K of (16) equals (25) with Ph = -N^-1 D.
void check_theorem3(const Mat& R) {
  const int n = 3;
  const Vec m = vec({1.0, 2.5, 0.7}), d = vec({0.3, 1.2, 0.0});
  Vec theta(3 * n);
  theta << m, d, Vec::Zero(n);
  auto plant = std::make_shared<Plant>(std::make_shared<LinearModel>(n), theta, R);
  const Vec ph = -d.cwiseQuotient(m);
  const Mat Ph = ph.asDiagonal();
  Mat J(n, n), P(n, n);
  J << 5, 1, 0, 1, 4, 0.5, 0, 0.5, 3;
  P << 7, 0, 1, 0, 6, 0, 1, 0, 8;
  const double eps = 2.5;
  const CbrLinear lin(plant, J, P, Ph, eps);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-2.0, 2.0);
  auto rnd = [&] {
    Vec v(n);
    for (int i = 0; i < n; ++i) v[i] = U(rng);
    return v;
  };
  for (GeodesicRule rule : {GeodesicRule::kEuler, GeodesicRule::kMidpoint, GeodesicRule::kRk4}) {
    for (int ng : {1, 3, 10}) {
      const CbrDirect dir(plant, J, P, eps, GeodesicOptions{ng, rule});
      auto w1 = dir.make_workspace();
      auto w2 = lin.make_workspace();
      for (int k = 0; k < 20; ++k) {
        const Vec q = rnd(), qd = rnd(), qr = rnd(), qrd = rnd(), qrdd = rnd();
        Vec u1(n), u2(n);
        dir.compute(0.0, q, qd, ReferenceSample{qr, qrd, qrdd}, *w1, u1);
        lin.compute(0.0, q, qd, ReferenceSample{qr, qrd, qrdd}, *w2, u2);
        // K is constant, so every rule integrates du/ds = K x exactly; the
        // only difference is rounding in N_g <= 40 accumulated additions.
        EXPECT_LT((u1 - u2).norm(), 1e-10 * (1.0 + u2.norm()))
            << "rule " << to_string(rule) << ", N_g = " << ng << ": " << u1.transpose() << " vs " << u2.transpose();
      }
    }
  }
}

TEST(CbrTheorem3, IntegratedDirectEqualsLinearForConstantInertia) { check_theorem3(Mat::Identity(3, 3)); }

TEST(CbrTheorem3, IntegratedDirectEqualsLinearWithNonIdentityR) {
  Mat R(3, 3);
  R << 2.0, 0.3, -0.1, 0.2, 1.5, 0.4, -0.3, 0.1, 1.0;
  check_theorem3(R);
}

// --- Geodesic quadrature convergence (docs/method.md §5.1) --------------------------

struct OrderCase {
  GeodesicRule rule;
  double order;
};

class GeodesicConvergence : public ::testing::TestWithParam<OrderCase> {};

TEST_P(GeodesicConvergence, ObservedOrderMatchesRule) {
  const auto plant = paper_plant();
  const Mat J = 400.0 * Mat::Identity(2, 2), P = 400.0 * Mat::Identity(2, 2);
  const RefAt r(0.3);
  // A state far from the reference: the paper's initial state (e = O(1)).
  const Vec q = vec({2.0, 1.0}), qd = vec({0.1, 0.1});
  const Vec u_ref = control(CbrDirect(plant, J, P, 4.0, {4096, GeodesicRule::kRk4}), q, qd, r);
  std::vector<double> err;
  std::vector<int> ngs;
  for (int ng = 1; ng <= 256; ng *= 2) {
    const Vec u = control(CbrDirect(plant, J, P, 4.0, {ng, GetParam().rule}), q, qd, r);
    err.push_back((u - u_ref).norm());
    ngs.push_back(ng);
  }
  // Rounding floor: |u| ~ 2e4 and at most 4 x 4096 node increments, each
  // rounded at ~1e-16 relative: the floor is ~1e-14 |u|. Only ratios whose
  // finer error is well above it (1e-12 |u|) are asymptotic data; the first
  // pairs (N_g < 8) are pre-asymptotic (1/N_g not small compared with the
  // variation of K along the geodesic). Measured: Euler halves its error per
  // doubling, midpoint quarters it, RK4 divides it by ~16 down to ~3e-12 |u|.
  const double floor = 1e-12 * u_ref.norm();
  int checked = 0;
  for (std::size_t k = 0; k + 1 < err.size(); ++k) {
    if (ngs[k] < 8 || err[k + 1] < floor) continue;
    const double p = std::log2(err[k] / err[k + 1]);
    EXPECT_NEAR(p, GetParam().order, 0.3)
        << "N_g = " << ngs[k] << " -> " << ngs[k + 1] << ", errors " << err[k] << " -> " << err[k + 1];
    ++checked;
  }
  EXPECT_GE(checked, 2) << "too few points in the asymptotic range";
  // And the coarse rule is really not exact: N_g = 1 differs from the limit.
  EXPECT_GT(err.front(), 1e-6 * u_ref.norm());
}

INSTANTIATE_TEST_SUITE_P(Rules, GeodesicConvergence,
                         ::testing::Values(OrderCase{GeodesicRule::kEuler, 1.0},
                                           OrderCase{GeodesicRule::kMidpoint, 2.0}, OrderCase{GeodesicRule::kRk4, 4.0}),
                         [](const auto& info) { return to_string(info.param.rule); });

// --- Closed-form gains against the definitions ---------------------------------------

/// K(x, u) of (16) built from Plant::forward_dynamics_derivatives.
Mat gain16(const Plant& p, const Vec& q, const Vec& qd, const Vec& u, const Mat& J, const Mat& P, double eps) {
  const int n = p.dof();
  Mat Ae(n, n), Aed(n, n);
  p.forward_dynamics_derivatives(q, qd, u, Ae, Aed);
  Mat K(n, 2 * n);
  K << -Ae - J, -Aed - P;
  return (1.0 + eps) * p.R().inverse() * p.N(q) * K;
}

TEST(CbrGain, DirectGainTimesXEqualsFirstNodeIncrement) {
  for (bool nonidentity_R : {false, true}) {
    Mat R = Mat::Identity(2, 2);
    if (nonidentity_R) R << 1.5, 0.2, -0.4, 0.8;
    const auto plant = std::make_shared<Plant>(std::make_shared<CartPendulum>(), vec({10.0, 1.0, 1.0, 9.8}), R);
    const Mat J = vec({400.0, 300.0}).asDiagonal(), P = vec({350.0, 420.0}).asDiagonal();
    const double eps = 4.0;
    const CbrDirect c1(plant, J, P, eps, {1, GeodesicRule::kEuler});
    for (double t : {0.0, 0.7, 2.1}) {
      const RefAt r(t);
      const Vec q = r.qr + vec({0.8, -0.4}), qd = r.qrd + vec({0.3, 0.5});
      Vec x(4);
      x << q - r.qr, qd - r.qrd;
      const Vec ustar = plant->inverse_dynamics(r.qr, r.qrd, r.qrdd);
      // With N_g = 1 the Euler rule gives u = u* + K(0, u*) x: the node
      // derivative at the target, evaluated by the fused forward-mode kernel.
      const Vec du = control(c1, q, qd, r) - ustar;
      const Mat K = c1.gain(r.qr, r.qrd, ustar);
      const Mat Kdef = gain16(*plant, r.qr, r.qrd, ustar, J, P, eps);
      // Two algebraically identical evaluations: rounding of O(1e4) entries.
      EXPECT_LT((K - Kdef).norm(), 1e-12 * Kdef.norm());
      EXPECT_LT((K * x - du).norm(), 1e-11 * (K.norm() * x.norm()))
          << "t = " << t << ", R non-identity " << nonidentity_R;
    }
  }
}

TEST(CbrGain, DualGainIsItsReducedForm) {
  const auto plant = paper_plant();
  const DualMetric W{2.0, -0.7, 1.5};
  const double beta = 1.2, eps = 3.0;
  Mat T(2, 2);
  T << 120.0, 10.0, 10.0, 90.0;
  const CbrDual c1(plant, W, beta, T, eps, {1, GeodesicRule::kEuler});
  const Mat Wm = c1.W_matrix();
  Mat Wexp(4, 4);
  Wexp << 2.0, 0.0, -0.7, 0.0, 0.0, 2.0, 0.0, -0.7, -0.7, 0.0, 1.5, 0.0, 0.0, -0.7, 0.0, 1.5;
  EXPECT_EQ((Wm - Wexp).norm(), 0.0);
  for (double t : {0.0, 1.3}) {
    const RefAt r(t);
    const Vec q = r.qr + vec({-0.6, 0.9}), qd = r.qrd + vec({0.4, -0.2});
    Vec x(4);
    x << q - r.qr, qd - r.qrd;
    const Vec ustar = plant->inverse_dynamics(r.qr, r.qrd, r.qrdd);
    const Vec du = control(c1, q, qd, r) - ustar;
    // (21) assembled here from its printed blocks, independently of the library.
    Mat Ae(2, 2), Aed(2, 2);
    plant->forward_dynamics_derivatives(r.qr, r.qrd, ustar, Ae, Aed);
    const Mat I = Mat::Identity(2, 2), Ne = (1.0 + eps) * plant->N(r.qr);
    Mat K12(2, 4);
    K12 << Ne * (-W.w11 * Ae - W.w12 * Aed - (2 * W.w22 + beta * W.w12) * I),
        Ne * (-T - W.w12 * Ae - W.w22 * Aed - 0.5 * beta * W.w22 * I);
    const Mat Kdef = K12 * Wexp.inverse();
    const Mat K = c1.gain(r.qr, r.qrd, ustar);
    EXPECT_LT((K - Kdef).norm(), 1e-12 * Kdef.norm());
    // The controller uses the reduced form Ne (-df2/dx x - v(W^-1 x)).
    EXPECT_LT((K * x - du).norm(), 1e-11 * K.norm() * x.norm()) << "t = " << t;
  }
}

// --- Closed-loop behaviour of the dual law -----------------------------------------

class MaxError final : public Observer {
 public:
  void on_sample(const Sample& s) override {
    const double e = std::sqrt((s.q - s.qr).squaredNorm() + (s.qd - s.qrd).squaredNorm());
    if (first < 0) first = e;
    if (s.t >= 5.0) late = std::max(late, e);
    last = e;
    finite = finite && s.u.allFinite();
  }
  double first = -1, late = 0, last = 0;
  bool finite = true;
};

TEST(CbrDual, ClosedLoopOnNominalPlantIsStable) {
  // Remark 5: 4 w12 + beta w11 = -2 + 1 < 0 and T large. Linearised at the
  // reference the error obeys e'' + (1 + eps) (c_d e' + c_p e) ~ -eps A x with
  // c_p, c_d > 0 of order T: exponentially stable.
  const auto plant = paper_plant();
  const CbrDual c(plant, DualMetric{1.0, -0.5, 1.0}, 1.0, 50.0 * Mat::Identity(2, 2), 1.0, {10, GeodesicRule::kEuler});
  const TruePlant tp(plant->model_ptr(), Mat::Identity(2, 2), ParameterSchedule::constant(plant->theta()));
  const SinusoidReference ref(vec({0.0, 1.5}), vec({1.0, 0.0}), vec({0.0, -1.0}), vec({1.0, 1.0}));
  SimulationOptions o;
  o.horizon = 10.0;
  o.output_dt = 0.01;
  MaxError obs;
  const auto res = simulate(tp, ref, c, vec({2.0, 1.0}), vec({0.1, 0.1}), o, obs);
  ASSERT_TRUE(res.ok()) << res.message;
  EXPECT_TRUE(obs.finite);
  // The slowest linearised mode decays at ~ c_p / c_d ~ 0.5 /s, so after 5 s
  // the error is below exp(-2.5) of the initial one; assert a factor 10 and
  // that the decay continues.
  EXPECT_LT(obs.late, 0.1 * obs.first);
  EXPECT_LT(obs.last, 0.05 * obs.first);
}

// --- Validation -----------------------------------------------------------------------

void expect_usage_naming(const std::function<void()>& f, const std::string& key) {
  try {
    f();
    ADD_FAILURE() << "no error for " << key;
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kUsage) << e.what();
    // Messages are "key: what (expected ...)": the key starts the message.
    EXPECT_EQ(std::string(e.what()).rfind(key + ":", 0), 0u) << e.what();
  }
}

TEST(CbrValidation, RejectsBadGainsNamingTheKey) {
  const auto plant = paper_plant();
  const Mat I = Mat::Identity(2, 2);
  Mat nonsym(2, 2);
  nonsym << 2.0, 1.0, 0.0, 2.0;
  Mat indef(2, 2);
  indef << 1.0, 0.0, 0.0, -1.0;
  for (const Mat& bad : {nonsym, indef, Mat(-I), Mat(Mat::Zero(2, 2)), Mat(Mat::Identity(3, 3))}) {
    expect_usage_naming([&] { CbrDirect(plant, bad, I, 4.0); }, "J");
    expect_usage_naming([&] { CbrDirect(plant, I, bad, 4.0); }, "P");
    expect_usage_naming([&] { CbrLinear(plant, bad, I, Mat::Zero(2, 2), 4.0); }, "J");
    expect_usage_naming([&] { CbrLinear(plant, I, bad, Mat::Zero(2, 2), 4.0); }, "P");
    expect_usage_naming([&] { CbrDual(plant, DualMetric{}, 1.0, bad, 4.0); }, "T");
    expect_usage_naming([&] { ComputedTorque(plant, bad, I); }, "Kp");
    expect_usage_naming([&] { ComputedTorque(plant, I, bad); }, "Kd");
  }
  for (double eps : {0.999, 0.0, -2.0, std::nan("")}) {
    expect_usage_naming([&] { CbrDirect(plant, I, I, eps); }, "eps");
    expect_usage_naming([&] { CbrDual(plant, DualMetric{}, 1.0, I, eps); }, "eps");
    expect_usage_naming([&] { CbrLinear(plant, I, I, Mat::Zero(2, 2), eps); }, "eps");
  }
  EXPECT_NO_THROW(CbrDirect(plant, I, I, 1.0));  // eps = 1 is admissible
  for (int ng : {0, -3, kMaxGeodesicSteps + 1}) {
    expect_usage_naming([&] { CbrDirect(plant, I, I, 4.0, {ng, GeodesicRule::kEuler}); }, "geodesic.steps");
    expect_usage_naming([&] { CbrDual(plant, DualMetric{}, 1.0, I, 4.0, {ng, GeodesicRule::kRk4}); }, "geodesic.steps");
  }
  for (const DualMetric& W :
       {DualMetric{1.0, 1.0, 1.0}, DualMetric{-1.0, 0.0, 1.0}, DualMetric{1.0, 0.0, 0.0}, DualMetric{1.0, 2.0, 1.0}}) {
    expect_usage_naming([&] { CbrDual(plant, W, 1.0, I, 4.0); }, "W");
  }
  for (double beta : {0.0, -1.0, std::nan("")}) {
    expect_usage_naming([&] { CbrDual(plant, DualMetric{}, beta, I, 4.0); }, "beta");
  }
  expect_usage_naming([] { parse_geodesic_rule("trapezoid"); }, "geodesic.rule");
  EXPECT_EQ(parse_geodesic_rule("midpoint"), GeodesicRule::kMidpoint);
}

}  // namespace
}  // namespace contrail
