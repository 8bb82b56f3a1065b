// Model::incremental_geodesic (LagrangianModel: u* from the first node, the
// coordinates' sines and cosines by a rotation recurrence) against the plain
// loop over the node kernel (incremental_kernel, incremental_kernel_dual)
// with u* from inertia_bias: the geodesic integral (24) of docs/method.md §5.1-§5.2.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "contrail/models/builtin.hpp"

namespace contrail {
namespace {

struct Case {
  std::shared_ptr<const Model> model;
  Vec theta;
};

std::vector<Case> cases() {
  Vec a(4), b(9);
  a << 10.0, 1.0, 1.0, 9.8;
  b << 1.0, 0.8, 1.0, 0.9, 0.5, 0.45, 0.1, 0.08, 9.81;
  return {{std::make_shared<CartPendulum>(), a}, {std::make_shared<TwoLinkArm>(), b}};
}

/// The geodesic by the node kernel: u0 = R^-1 (N(qr) qrdd + h(qr, qrd)), then
/// `steps` steps of `rule` on du/ds = gain R^-1 w(s, u).
template <class T>
std::vector<T> reference(const Model& m, ModelData& data, const GeodesicIntegral<T>& g) {
  const int n = m.dof();
  Mat N(n, n);
  Vec h(n);
  const Eigen::Map<const Vec> qr(g.qr, n), qrd(g.qrd, n), qrdd(g.qrdd, n);
  const Eigen::Map<const Vec> theta(g.theta, static_cast<Eigen::Index>(m.parameters().size()));
  m.inertia_bias(data, theta, qr, qrd, N, h);
  const Vec r = N * qrdd + h;
  const auto apply = [&](const double* A, const std::vector<T>& x) {
    std::vector<T> y(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      if (!A) {
        y[i] = x[i];
        continue;
      }
      T yi(0.0);
      for (int j = 0; j < n; ++j) yi += A[i + j * n] * x[j];
      y[i] = yi;
    }
    return y;
  };
  std::vector<T> u(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) u[i] = T(r[i]);
  u = apply(g.R_inv, u);
  const auto node = [&](double s, const std::vector<T>& uin) {
    std::vector<T> q(n), qd(n), w(n);
    for (int i = 0; i < n; ++i) {
      q[i] = g.qr[i] + s * g.e[i];
      qd[i] = g.qrd[i] + s * g.ed[i];
    }
    const std::vector<T> Ru = apply(g.R, uin);
    bool ok;
    if constexpr (std::is_same_v<T, double>) {
      ok = m.incremental_kernel(data, g.theta, q.data(), qd.data(), g.e, g.ed, Ru.data(), g.v, w.data());
    } else {
      ok = m.incremental_kernel_dual(data, g.theta, q.data(), qd.data(), g.e, g.ed, Ru.data(), g.v, w.data());
    }
    EXPECT_TRUE(ok);
    std::vector<T> du = apply(g.R_inv, w);
    for (auto& x : du) x = g.gain * x;
    return du;
  };
  const double hs = 1.0 / g.steps;
  for (int j = 0; j < g.steps; ++j) {
    const double s = j * hs;
    std::vector<T> tmp(n);
    if (g.rule == GeodesicRule::kEuler) {
      const auto k1 = node(s, u);
      for (int i = 0; i < n; ++i) u[i] += hs * k1[i];
    } else if (g.rule == GeodesicRule::kMidpoint) {
      const auto k1 = node(s, u);
      for (int i = 0; i < n; ++i) tmp[i] = u[i] + (0.5 * hs) * k1[i];
      const auto k2 = node(s + 0.5 * hs, tmp);
      for (int i = 0; i < n; ++i) u[i] += hs * k2[i];
    } else {
      const auto k1 = node(s, u);
      for (int i = 0; i < n; ++i) tmp[i] = u[i] + (0.5 * hs) * k1[i];
      const auto k2 = node(s + 0.5 * hs, tmp);
      for (int i = 0; i < n; ++i) tmp[i] = u[i] + (0.5 * hs) * k2[i];
      const auto k3 = node(s + 0.5 * hs, tmp);
      for (int i = 0; i < n; ++i) tmp[i] = u[i] + hs * k3[i];
      const auto k4 = node(s + hs, tmp);
      for (int i = 0; i < n; ++i) u[i] += (hs / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
  }
  return u;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

/// The geodesic integral of the tests: the reference sample (qr, qrd, qrdd), x
/// and v, R (nullptr: the identity), gain 5.
template <class T>
GeodesicIntegral<T> integral(const Vec& theta, const double* qr, const double* qrd, const double* qrdd, const T* e,
                             const T* ed, const T* v, const Mat* R, const Mat* R_inv, int steps, GeodesicRule rule) {
  GeodesicIntegral<T> g;
  g.theta = theta.data();
  g.qr = qr;
  g.qrd = qrd;
  g.qrdd = qrdd;
  g.e = e;
  g.ed = ed;
  g.v = v;
  if (R) {
    g.R = R->data();
    g.R_inv = R_inv->data();
  }
  g.gain = 5.0;
  g.steps = steps;
  g.rule = rule;
  return g;
}

/// Calls f(case, data, rule, N_g, R or nullptr, where) for every model, every
/// rule, N_g 10 and 200 (the rotation reseeds every 64 grid points), and R = I
/// or the full `R`.
template <class F>
void for_each_setting(const Mat& R, F&& f) {
  for (const Case& c : cases()) {
    auto data = c.model->make_data();
    for (const GeodesicRule rule : {GeodesicRule::kEuler, GeodesicRule::kMidpoint, GeodesicRule::kRk4}) {
      for (const int steps : {10, 200}) {
        for (const bool full_R : {false, true}) {
          const std::string where = c.model->name() + ", rule " + std::to_string(static_cast<int>(rule)) + ", N_g " +
                                    std::to_string(steps) + (full_R ? ", full R" : ", R = I");
          f(c, *data, rule, steps, full_R ? &R : nullptr, where);
        }
      }
    }
  }
}

TEST(IncrementalGeodesic, MatchesTheLoopOverTheNodeKernel) {
  // Every rule, N_g = 10 and 200 (the rotation reseeds every 64 grid points),
  // R = I and a full R, over double and Dual: equal to rounding.
  const double qr[2] = {0.3, 0.5}, qrd[2] = {1.0, -0.4}, qrdd[2] = {-0.2, 1.0};
  const double e[2] = {2.0, 1.5}, ed[2] = {0.1, -0.9}, v[2] = {800.0, 600.0};
  Mat R(2, 2);
  R << 2.0, 0.3, 0.1, 1.5;
  const Mat R_inv = R.inverse();
  for_each_setting(
      R, [&](const Case& c, ModelData& data, GeodesicRule rule, int steps, const Mat* Rp, const std::string& where) {
        const GeodesicIntegral<double> g = integral(c.theta, qr, qrd, qrdd, e, ed, v, Rp, &R_inv, steps, rule);
        double u[2];
        ASSERT_TRUE(c.model->incremental_geodesic(data, g, u)) << where;
        const std::vector<double> ref = reference<double>(*c.model, data, g);
        for (int i = 0; i < 2; ++i) EXPECT_LT(rel(u[i], ref[i]), 1e-12) << where << ": " << u[i] << " vs " << ref[i];

        // Dual: a direction through e, ed and v.
        const Dual ex[2] = {Dual(e[0], 1.0), Dual(e[1], -0.5)}, edx[2] = {Dual(ed[0], 0.3), Dual(ed[1], 2.0)};
        const Dual vx[2] = {Dual(v[0], 400.0), Dual(v[1], -250.0)};
        const GeodesicIntegral<Dual> gd = integral(c.theta, qr, qrd, qrdd, ex, edx, vx, Rp, &R_inv, steps, rule);
        Dual ud[2];
        ASSERT_TRUE(c.model->incremental_geodesic_dual(data, gd, ud)) << where;
        const std::vector<Dual> refd = reference<Dual>(*c.model, data, gd);
        for (int i = 0; i < 2; ++i) {
          EXPECT_LT(rel(ud[i].v, refd[i].v), 1e-12) << where << " (dual value)";
          EXPECT_LT(rel(ud[i].d, refd[i].d), 1e-11) << where << " (dual derivative)";
          EXPECT_EQ(ud[i].v, u[i]) << where << ": the value part is the double integral";
        }
      });
}

TEST(IncrementalGeodesic, VectorModeEqualsFourDualPassesBitForBit) {
  // incremental_geodesic_dual4 carries four directions of (e, ed, v) at once
  // (DualN<4>, core/dual.hpp); each derivative must be exactly the one
  // incremental_geodesic_dual gives along that direction alone, and the value
  // exactly the double integral: every rule, N_g 10 and 200, R = I and a full R.
  const double qr[2] = {0.3, 0.5}, qrd[2] = {1.0, -0.4}, qrdd[2] = {-0.2, 1.0};
  const double e[2] = {2.0, 1.5}, ed[2] = {0.1, -0.9}, v[2] = {800.0, 600.0};
  // Four directions, not unit vectors (v's tangent is any linear image of x's).
  const double de[4][2] = {{1.0, 0.0}, {0.0, 1.0}, {0.3, -0.7}, {-2.0, 0.5}};
  const double ded[4][2] = {{0.0, 0.2}, {1.0, 0.0}, {0.0, 1.0}, {0.6, 0.6}};
  const double dv[4][2] = {{400.0, 0.0}, {0.0, -300.0}, {120.0, 80.0}, {-50.0, 700.0}};
  Mat R(2, 2);
  R << 2.0, 0.3, 0.1, 1.5;
  const Mat R_inv = R.inverse();
  for_each_setting(
      R, [&](const Case& c, ModelData& data, GeodesicRule rule, int steps, const Mat* Rp, const std::string& where) {
        DualN<4> e4[2], ed4[2], v4[2], u4[2];
        for (int i = 0; i < 2; ++i) {
          e4[i] = DualN<4>(e[i]);
          ed4[i] = DualN<4>(ed[i]);
          v4[i] = DualN<4>(v[i]);
          for (int k = 0; k < 4; ++k) {
            e4[i].d.c[k] = de[k][i];
            ed4[i].d.c[k] = ded[k][i];
            v4[i].d.c[k] = dv[k][i];
          }
        }
        const GeodesicIntegral<DualN<4>> g4 = integral(c.theta, qr, qrd, qrdd, e4, ed4, v4, Rp, &R_inv, steps, rule);
        ASSERT_TRUE(c.model->incremental_geodesic_dual4(data, g4, u4)) << where;
        const GeodesicIntegral<double> g = integral(c.theta, qr, qrd, qrdd, e, ed, v, Rp, &R_inv, steps, rule);
        double u[2];
        ASSERT_TRUE(c.model->incremental_geodesic(data, g, u)) << where;
        for (int k = 0; k < 4; ++k) {
          const Dual ex[2] = {Dual(e[0], de[k][0]), Dual(e[1], de[k][1])};
          const Dual edx[2] = {Dual(ed[0], ded[k][0]), Dual(ed[1], ded[k][1])};
          const Dual vx[2] = {Dual(v[0], dv[k][0]), Dual(v[1], dv[k][1])};
          const GeodesicIntegral<Dual> gd = integral(c.theta, qr, qrd, qrdd, ex, edx, vx, Rp, &R_inv, steps, rule);
          Dual ud[2];
          ASSERT_TRUE(c.model->incremental_geodesic_dual(data, gd, ud)) << where;
          for (int i = 0; i < 2; ++i) {
            EXPECT_EQ(u4[i].d.c[k], ud[i].d) << where << ", direction " << k << ", u_" << i;
            EXPECT_EQ(u4[i].v, ud[i].v) << where;
          }
        }
        for (int i = 0; i < 2; ++i) EXPECT_EQ(u4[i].v, u[i]) << where << ": the value part is the double integral";
      });
  // A model of another size has none (the controller then makes one pass per direction).
  const auto m3 = std::make_shared<LinearModel>(3);
  auto d3 = m3->make_data();
  GeodesicIntegral<DualN<4>> g4;
  DualN<4> u4[3];
  EXPECT_FALSE(m3->incremental_geodesic_dual4(*d3, g4, u4));
}

TEST(IncrementalGeodesic, NotPositiveDefiniteGivesNaN) {
  // A cart-pendulum with a negative cart mass: N(qr) is not positive definite
  // already at the first node (where no solve is needed), so u is NaN.
  const auto m = std::make_shared<CartPendulum>();
  Vec theta(4);
  theta << -5.0, 1.0, 1.0, 9.8;
  auto data = m->make_data();
  const double qr[2] = {0.0, 0.5}, qrd[2] = {1.0, 0.0}, qrdd[2] = {0.0, 1.0}, e[2] = {0.1, 0.1}, ed[2] = {0.0, 0.0},
               v[2] = {1.0, 1.0};
  const GeodesicIntegral<double> g =
      integral(theta, qr, qrd, qrdd, e, ed, v, nullptr, nullptr, 10, GeodesicRule::kEuler);
  double u[2];
  ASSERT_TRUE(m->incremental_geodesic(*data, g, u));
  EXPECT_TRUE(std::isnan(u[0]) && std::isnan(u[1]));
}

TEST(IncrementalGeodesic, DynamicSizeModelsUseTheControllersLoop) {
  const auto m = std::make_shared<LinearModel>(3);
  auto data = m->make_data();
  GeodesicIntegral<double> g;
  double u[3];
  EXPECT_FALSE(m->incremental_geodesic(*data, g, u));
}

}  // namespace
}  // namespace contrail
