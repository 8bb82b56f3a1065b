// The closed loop's Jacobian Acl (docs/method.md §10.2): the exact one (forward mode through
// the geodesic integral of the CBR controllers, exact model derivatives)
// against central differences, for every controller type and model.
#include <gtest/gtest.h>

#include <random>

#include "contrail/controllers/cbr.hpp"
#include "contrail/controllers/computed_torque.hpp"
#include "contrail/controllers/lbr.hpp"
#include "contrail/models/builtin.hpp"
#include "contrail/simulation/closed_loop.hpp"
#include "support/paper.hpp"

namespace contrail {
namespace {

struct Setup {
  std::shared_ptr<const Model> model;
  Vec nominal, truth;
  Mat R;  ///< input matrix of the nominal and the true plant; empty: identity
};

/// theta of LinearModel(n): masses 1..2, damping 0.1..0.3, stiffnesses 1..2,
/// each scaled by `scale` (the true plant's mismatch).
Vec linear_theta(int n, double scale) {
  Vec th(3 * n);
  for (int i = 0; i < n; ++i) {
    const double f = static_cast<double>(i) / (n - 1);
    th[i] = scale * (1.0 + f);
    th[n + i] = scale * (0.1 + 0.2 * f);
    th[2 * n + i] = scale * (1.0 + f);
  }
  return th;
}

std::vector<Setup> setups() {
  // 20 degrees of freedom (beyond the former fixed capacity of 12), with an R
  // that couples each input to the next coordinate.
  Mat R20 = 2.0 * Mat::Identity(20, 20);
  for (int i = 0; i + 1 < 20; ++i) R20(i, i + 1) = 0.3;
  return {
      {std::make_shared<CartPendulum>(), (Vec(4) << 10, 1, 1, 9.8).finished(),
       (Vec(4) << 11, 1.1, 0.9, 10.3).finished(), Mat()},
      {std::make_shared<TwoLinkArm>(), (Vec(9) << 1, 0.8, 1, 0.8, 0.5, 0.4, 0.08, 0.05, 9.81).finished(),
       (Vec(9) << 1.2, 0.7, 1, 0.8, 0.55, 0.35, 0.09, 0.04, 9.81).finished(), Mat()},
      {std::make_shared<LinearModel>(3), (Vec(9) << 1, 2, 3, 0.1, 0.2, 0, 1, 0, 2).finished(),
       (Vec(9) << 1.1, 1.9, 3.2, 0.1, 0.3, 0.05, 1.2, 0, 2.1).finished(), Mat()},
      {std::make_shared<LinearModel>(20), linear_theta(20, 1.0), linear_theta(20, 1.15), R20},
  };
}

std::vector<std::shared_ptr<const Controller>> controllers(const std::shared_ptr<const Plant>& p) {
  const int n = p->dof();
  const Mat I = Mat::Identity(n, n);
  std::vector<std::shared_ptr<const Controller>> c;
  for (auto rule : {GeodesicRule::kEuler, GeodesicRule::kMidpoint, GeodesicRule::kRk4})
    c.push_back(std::make_shared<CbrDirect>(p, 40 * I, 30 * I, 2.0, GeodesicOptions{7, rule}));
  c.push_back(std::make_shared<CbrDual>(p, DualMetric{}, 1.0, 50 * I, 2.0, GeodesicOptions{5, GeodesicRule::kEuler}));
  c.push_back(std::make_shared<CbrLinear>(p, 40 * I, 30 * I, Mat::Zero(n, n), 2.0));
  c.push_back(std::make_shared<ComputedTorque>(p, 25 * I, 10 * I));
  // LBR with a polynomial bound rho = 2 + 0.5 ||qd|| (no uncertainty set needed,
  // so it runs on every model here). Its du/dx is the controller's own central
  // difference (Controller::input_jacobian), the plant's part exact.
  LbrBound bound;
  bound.coefficients = {2.0, 0.5};
  c.push_back(std::make_shared<LbrController>(p, LbrGains{}, bound));
  return c;
}

TEST(ClosedLoop, ExactJacobianMatchesCentralDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (const auto& s : setups()) {
    const int n = s.model->dof();
    const Mat R = s.R.size() > 0 ? s.R : Mat::Identity(n, n);
    auto nominal = std::make_shared<Plant>(s.model, s.nominal, R);
    std::vector<std::unique_ptr<Disturbance>> dist;
    dist.push_back(std::make_unique<FrictionDisturbance>(Vec::Constant(n, 0.3), Vec::Constant(n, 0.2), 0.05));
    TruePlant plant(s.model, R, ParameterSchedule::constant(s.truth), std::move(dist));
    SinusoidReference ref(Vec::Constant(n, 0.3), Vec::Constant(n, 0.5), Vec::Constant(n, -0.2), Vec::Constant(n, 1.3));
    for (const auto& c : controllers(nominal)) {
      ClosedLoop loop(plant, ref, *c);
      for (int trial = 0; trial < 5; ++trial) {
        Vec x(2 * n);
        for (int i = 0; i < 2 * n; ++i) x[i] = 0.5 * U(rng);
        const double t = 2.0 * (U(rng) + 1.0);
        Mat A(2 * n, 2 * n), Afd(2 * n, 2 * n);
        ASSERT_TRUE(loop.jacobian(t, x, A));
        ASSERT_TRUE(loop.jacobian_fd(t, x, Afd));
        // Central differences with h ~ 1e-6 are accurate to ~1e-8 relative
        // to the entries' scale (gains ~1e2 times inertia ratios ~1e1).
        const double scale = std::max(1.0, Afd.cwiseAbs().maxCoeff());
        EXPECT_LT((A - Afd).cwiseAbs().maxCoeff(), 1e-6 * scale) << s.model->name() << " / " << c->type() << "\nexact\n"
                                                                 << A << "\nfd\n"
                                                                 << Afd;
      }
    }
  }
}

TEST(ClosedLoop, LbrJacobianMatchesCentralDifferencesOnThePaperExample) {
  // The paper's LBR (examples/paper_cart_pendulum.yaml: lambda = 1, kappa = 20,
  // P = 1, rho_E = -0.3, eps_h = 0.05, rho auto from the uncertainty set with
  // a safety factor 1.2) on the paper's perturbed true plant (M = 11, m = 1.1,
  // l = 0.9, g = 9.8 + sin t), at states on both sides of the boundary layer
  // ||mu|| = eps_h (p3 is a unit-vector map outside, linear in mu inside).
  testing::PaperExample p;
  const TruePlant plant = p.true_plant();
  LbrGains g;
  g.lambda = 1.0;
  g.kappa = 20.0;
  g.P = Mat::Identity(2, 2);
  g.rho_E = -0.3;
  g.eps_h = 0.05;
  LbrBound bound;
  bound.automatic = true;
  bound.safety_factor = 1.2;
  const LbrController lbr(p.plant, g, bound, p.set());
  auto ws = lbr.make_workspace();
  auto& w = dynamic_cast<LbrController::Workspace&>(*ws);
  ClosedLoop loop(plant, p.ref, lbr);
  struct Point {
    double t;
    Vec x;
  };
  const std::vector<Point> points = {
      {0.0, testing::vec({2.0, 1.0 - 0.5, 0.1 - 1.0, 0.1})},  // the initial state (qr(0) = [0, 0.5], qrd(0) = [1, 0])
      {0.7, testing::vec({0.3, -0.2, 0.5, 0.4})},
      {2.9, testing::vec({-0.8, 0.6, -0.3, 1.1})},
      {4.4, testing::vec({0.05, 0.02, -0.1, 0.07})},
      {1.3, testing::vec({2e-4, -1e-4, 3e-4, 1e-4})},   // inside the boundary layer
      {5.8, testing::vec({-3e-4, 2e-4, 1e-4, -2e-4})},  // inside the boundary layer
  };
  int inside = 0, outside = 0;
  for (const auto& pt : points) {
    Vec qr(2), qrd(2), qrdd(2);
    p.ref.eval(pt.t, qr, qrd, qrdd);
    const Vec q = qr + pt.x.head(2), qd = qrd + pt.x.tail(2);
    const double rho = lbr.rho(pt.t, q, qd, ReferenceSample{qr, qrd, qrdd}, w);
    const double mu = rho * (pt.x.tail(2) + g.lambda * pt.x.head(2)).norm();
    // Keep clear of the kink ||mu|| = eps_h (FD across it would not converge).
    ASSERT_GT(std::abs(mu - g.eps_h), 0.2 * g.eps_h) << "t = " << pt.t;
    (mu < g.eps_h ? inside : outside) += 1;
    Mat A(4, 4), Afd(4, 4);
    ASSERT_TRUE(loop.jacobian(pt.t, pt.x, A));
    ASSERT_TRUE(loop.jacobian_fd(pt.t, pt.x, Afd));
    // Both sides difference the controller centrally (Controller::input_jacobian
    // with h = 1e-6 max(1, |q_i|) inside jacobian(), the whole F with
    // h = 1e-6 max(1, |x_k|) in jacobian_fd()), at different steps, so they agree
    // only to the FD error: rounding ~eps_mach |F| / h ~ 2e-16 * 1e2 / 1e-6 ~ 2e-8
    // and truncation ~h^2 times F's third derivative, small while ||mu|| keeps 20%
    // away from the kink. Against the entries' scale (~25-250 here) that is
    // <= ~1e-9; measured 3e-11 to 2e-10 relative. 1e-8 leaves a factor ~50.
    const double scale = std::max(1.0, Afd.cwiseAbs().maxCoeff());
    const double err = (A - Afd).cwiseAbs().maxCoeff();
    EXPECT_LT(err, 1e-8 * scale) << "t = " << pt.t << ", ||mu|| = " << mu << "\nexact\n" << A << "\nfd\n" << Afd;
  }
  EXPECT_GE(inside, 1);
  EXPECT_GE(outside, 1);
}

TEST(ClosedLoop, LbrVectorModeJacobianEqualsFourDualPassesBitForBit) {
  // A two-degree-of-freedom LagrangianModel gives the LBR its N and h over
  // DualN<4> (inertia_bias_dual4), so input_jacobian takes all four directions
  // in one pass; each column must be exactly the one pass per direction over
  // Dual (inertia_bias_jvp) gives, and u exactly the control step's: fixed and
  // automatic rho, a full P, a non-identity R, both sides of the boundary layer.
  testing::PaperExample p;
  Mat R(2, 2);
  R << 2.0, 0.3, 0.1, 1.5;
  const auto plant_R = std::make_shared<Plant>(p.model, p.nominal, R);
  LbrGains g;
  g.lambda = 1.0;
  g.P = (Mat(2, 2) << 2.0, 0.4, 0.4, 1.0).finished();
  LbrBound fixed;
  fixed.coefficients = {0.5, 2.0, 0.3};
  LbrBound automatic;
  automatic.automatic = true;
  int cases = 0;
  for (const auto& plant : {p.plant, plant_R}) {
    for (const LbrBound& bound : {fixed, automatic}) {
      const LbrController lbr(plant, g, bound, p.set());
      auto ws_vector = lbr.make_workspace(), ws_scalar = lbr.make_workspace();
      auto& scalar = dynamic_cast<LbrController::Workspace&>(*ws_scalar);
      ASSERT_TRUE(dynamic_cast<LbrController::Workspace&>(*ws_vector).vector_mode);
      scalar.vector_mode = false;  // the four passes over Dual
      for (const double t : {0.0, 1.3, 4.4}) {
        for (const double size : {1.0, 1e-4}) {  // outside and inside the boundary layer
          Vec qr(2), qrd(2), qrdd(2);
          p.ref.eval(t, qr, qrd, qrdd);
          const Vec q = qr + size * testing::vec({0.3, -0.2}), qd = qrd + size * testing::vec({0.5, 0.4});
          const ReferenceSample ref{qr, qrd, qrdd};
          Vec u4(2), u1(2), u(2);
          Mat Jq4(2, 2), Jqd4(2, 2), Jq1(2, 2), Jqd1(2, 2);
          ASSERT_TRUE(lbr.input_jacobian(t, q, qd, ref, *ws_vector, u4, Jq4, Jqd4));
          ASSERT_TRUE(lbr.input_jacobian(t, q, qd, ref, *ws_scalar, u1, Jq1, Jqd1));
          lbr.compute(t, q, qd, ref, *ws_scalar, u);
          for (int i = 0; i < 2; ++i) {
            EXPECT_EQ(u4[i], u[i]) << "t = " << t;
            EXPECT_EQ(u1[i], u[i]) << "t = " << t;
            for (int k = 0; k < 2; ++k) {
              EXPECT_EQ(Jq4(i, k), Jq1(i, k)) << "t = " << t << ", size " << size << ", du_" << i << "/dq_" << k;
              EXPECT_EQ(Jqd4(i, k), Jqd1(i, k)) << "t = " << t << ", size " << size << ", du_" << i << "/dqd_" << k;
            }
          }
          EXPECT_GT(Jq4.cwiseAbs().maxCoeff(), 0.0);
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 24);
  // A model of another size has none: the controller makes one pass per direction.
  const auto m3 = std::make_shared<LinearModel>(3);
  auto d3 = m3->make_data();
  DualN<4> x[3], N[9], h[3];
  EXPECT_FALSE(m3->inertia_bias_dual4(*d3, linear_theta(3, 1.0), x, x, N, h));
}

TEST(ClosedLoop, ControllerInputJacobianIsExactForCbr) {
  // The forward-mode derivative of the integrated controller is exact to
  // rounding: compare it with a Richardson-extrapolated central difference.
  auto model = std::make_shared<CartPendulum>();
  auto nominal = std::make_shared<Plant>(model, (Vec(4) << 10, 1, 1, 9.8).finished());
  CbrDirect cbr(nominal, 400 * Mat::Identity(2, 2), 400 * Mat::Identity(2, 2), 4.0);
  auto ws = cbr.make_workspace();
  const Vec q = (Vec(2) << 2, 1).finished(), qd = (Vec(2) << 0.1, 0.1).finished();
  const Vec qr = (Vec(2) << 0, 0.5).finished(), qrd = (Vec(2) << 1, 0).finished(), qrdd = (Vec(2) << 0, 1).finished();
  const ReferenceSample ref{qr, qrd, qrdd};
  Vec u(2);
  Mat Jq(2, 2), Jqd(2, 2);
  ASSERT_TRUE(cbr.input_jacobian(0.0, q, qd, ref, *ws, u, Jq, Jqd));
  const Vec u0 = cbr(0.0, q, qd, qr, qrd, qrdd);
  EXPECT_LT((u - u0).norm(), 1e-12 * u0.norm());
  for (int k = 0; k < 2; ++k) {
    auto diff = [&](double h) {
      Vec qp = q, qm = q;
      qp[k] += h;
      qm[k] -= h;
      return Vec((cbr(0.0, qp, qd, qr, qrd, qrdd) - cbr(0.0, qm, qd, qr, qrd, qrdd)) / (2 * h));
    };
    const Vec richardson = (4.0 * diff(1e-4) - diff(2e-4)) / 3.0;
    EXPECT_LT((Jq.col(k) - richardson).norm(), 1e-7 * richardson.norm()) << "column " << k;
  }
}

}  // namespace
}  // namespace contrail
