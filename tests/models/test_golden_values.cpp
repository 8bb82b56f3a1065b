// Golden values of N, C and G for models A and B at three states each,
// computed by hand from each machine's Lagrangian (not from the code under
// test), so that a wrong constant or sign in a model's equations fails here
// even where the structural properties (symmetry, skew-symmetry of Ndot - 2C,
// energy) still hold.
//
// Model A (cart with inverted pendulum, docs/method.md §3.1): the bob at
// (chi + l cos theta, l sin theta) gives T = 1/2 (M + m) chid^2 - m l sin(theta)
// chid thetad + 1/2 m l^2 thetad^2 and V = m g l sin(theta), hence
//   N = [[M + m, -m l s], [-m l s, m l^2]], C = [[0, -m l thetad c], [0, 0]],
//   G = [0, m g l c]   (s, c of theta).
// Model B (two-link arm, docs/method.md §3.2): the textbook planar arm with
// centres of mass at lc1, lc2 and h = -m2 l1 lc2 sin(q2):
//   N11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2,
//   N12 = m2 (lc2^2 + l1 lc2 cos q2) + I2, N22 = m2 lc2^2 + I2,
//   C = [[h q2d, h (q1d + q2d)], [-h q1d, 0]],
//   G = [(m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2), m2 lc2 g cos(q1 + q2)].
// The first state of each is checkable mentally; the others were evaluated
// from the formulas above in double precision.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "contrail/models/builtin.hpp"
#include "contrail/models/plant.hpp"

namespace contrail {
namespace {

struct Golden {
  Vec theta, q, qd;
  double N[4], C[4], G[2];  // row-major
};

Vec v(std::initializer_list<double> x) {
  Vec r(static_cast<Eigen::Index>(x.size()));
  Eigen::Index i = 0;
  for (double e : x) r[i++] = e;
  return r;
}

void expect_golden(const std::shared_ptr<const Model>& model, const Golden& g) {
  const Plant plant(model, g.theta);
  const Mat N = plant.N(g.q), C = plant.C(g.q, g.qd);
  const Vec G = plant.G(g.q);
  const auto near = [](double got, double want) {
    EXPECT_NEAR(got, want, 1e-12 * (1.0 + std::abs(want))) << "want " << want;
  };
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      near(N(i, j), g.N[2 * i + j]);
      near(C(i, j), g.C[2 * i + j]);
    }
    near(G[i], g.G[i]);
  }
  // And h = C qd + G, the bias every controller uses.
  const Vec h = plant.h(g.q, g.qd);
  for (int i = 0; i < 2; ++i) near(h[i], g.C[2 * i] * g.qd[0] + g.C[2 * i + 1] * g.qd[1] + g.G[i]);
}

TEST(GoldenValues, CartPendulum) {
  const auto model = std::make_shared<CartPendulum>();
  // theta = [M, m, l, g]. Upright-free state theta = 0: N = diag(M + m, m l^2), G = [0, m g l].
  expect_golden(model, {v({10, 1, 1, 9.8}), v({0, 0}), v({0, 0}), {11, 0, 0, 1}, {0, 0, 0, 0}, {0, 9.8}});
  expect_golden(model, {v({11, 1.1, 0.9, 9.8}),
                        v({0.3, 0.7}),
                        v({0.2, -1.5}),
                        {12.1, -0.6377755103653142, -0.6377755103653142, 0.8910000000000001},
                        {0, 1.1357906481174656, 0, 0},
                        {0, 7.420498901034109}});
  expect_golden(model, {v({10, 2, 0.5, 9.81}),
                        v({-1, 2.5}),
                        v({1, 3}),
                        {12, -0.5984721441039565, -0.5984721441039565, 0.5},
                        {0, 2.403430846640801, 0, 0},
                        {0, -7.85921886851542}});
}

TEST(GoldenValues, TwoLinkArm) {
  const auto model = std::make_shared<TwoLinkArm>();
  // theta = [m1, m2, l1, l2, lc1, lc2, I1, I2, g]. Stretched out horizontally (q = 0), slender
  // unit links: N11 = 1/4 + 9/4 + 1/6, N12 = 1/4 + 1/2 + 1/12, N22 = 1/4 + 1/12, G = [2 g, g / 2].
  expect_golden(model, {v({1, 1, 1, 1, 0.5, 0.5, 1.0 / 12, 1.0 / 12, 9.81}),
                        v({0, 0}),
                        v({0, 0}),
                        {2.666666666666667, 0.8333333333333334, 0.8333333333333334, 0.3333333333333333},
                        {0, 0, 0, 0},
                        {19.62, 4.905}});
  expect_golden(model, {v({2, 1.5, 0.8, 0.6, 0.4, 0.3, 0.1, 0.05, 9.81}),
                        v({0.5, -0.8}),
                        v({1.2, -0.7}),
                        {2.0666288307299587, 0.4358144153649795, 0.4358144153649795, 0.185},
                        {-0.18077373490667978, 0.12912409636191413, -0.3098978312685939, 0},
                        {21.4355027955341, 4.217332931244987}});
  // First link up, second folded back horizontal (q1 = q2 = pi/2): cos q2 = 0, cos(q1 + q2) = -1,
  // h = -m2 l1 lc2 = -1/2.
  expect_golden(model, {v({1, 1, 1, 1, 0.5, 0.5, 0.1, 0.1, 9.8}),
                        v({M_PI / 2, M_PI / 2}),
                        v({2, 1}),
                        {1.7, 0.35, 0.35, 0.35},
                        {-0.5, -1.5, 1.0, 0},
                        {-4.9, -4.9}});
}

}  // namespace
}  // namespace contrail
