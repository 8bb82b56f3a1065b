#pragma once
/// @file
/// Built-in models (docs/method.md §3) and a linear model used to check
/// the linear special case (Theorem 3) and analytic contraction rates.

#include "contrail/models/lagrangian_model.hpp"

namespace contrail {

/// Model A: vehicle with an inverted pendulum (the paper's Section V).
/// q = [chi, theta] (cart position [m], pendulum angle from the horizontal
/// [rad]); theta = [M, m, l, g]:
///   N = [[M + m, -m l sin th], [-m l sin th, m l^2]]
///   C = [[0, -m l thd cos th], [0, 0]],  G = [0, m g l cos th].
/// Potential energy V = m g l sin th.
class CartPendulum final : public LagrangianModel<CartPendulum, 2> {
 public:
  enum Param { kM = 0, km = 1, kl = 2, kg = 3 };
  std::string name() const override { return "cart_pendulum"; }
  int dof() const override { return 2; }
  const std::vector<ParameterInfo>& parameters() const override;
  std::vector<std::string> coordinate_names() const override { return {"chi", "theta"}; }
  std::vector<std::string> coordinate_units() const override { return {"m", "rad"}; }
  double potential_energy(ModelData& data, CVecRef theta, CVecRef q) const override;

  template <class P, class Vt, class Mt>
  void eval(const P* th, const Vt& q, const Vt& qd, Mt& N, Mt& C, Vt& G) const {
    using S = typename Vt::Scalar;
    using std::cos;
    using std::sin;
    const P M = th[kM], m = th[km], l = th[kl], g = th[kg];
    const S s = sin(q[1]), c = cos(q[1]);
    N(0, 0) = S(M + m);
    N(0, 1) = -m * l * s;
    N(1, 0) = N(0, 1);
    N(1, 1) = S(m * l * l);
    C(0, 0) = S(0.0);
    C(0, 1) = -m * l * qd[1] * c;
    C(1, 0) = S(0.0);
    C(1, 1) = S(0.0);
    G[0] = S(0.0);
    G[1] = m * g * l * c;
  }
};

/// Model B: planar two-link arm (docs/method.md §3.2). q = [q1, q2] (q1 from the
/// horizontal, q2 relative) [rad]; theta = [m1, m2, l1, l2, lc1, lc2, I1, I2, g].
class TwoLinkArm final : public LagrangianModel<TwoLinkArm, 2> {
 public:
  enum Param { km1 = 0, km2, kl1, kl2, klc1, klc2, kI1, kI2, kg };
  std::string name() const override { return "two_link_arm"; }
  int dof() const override { return 2; }
  const std::vector<ParameterInfo>& parameters() const override;
  std::vector<std::string> coordinate_names() const override { return {"q1", "q2"}; }
  std::vector<std::string> coordinate_units() const override { return {"rad", "rad"}; }
  double potential_energy(ModelData& data, CVecRef theta, CVecRef q) const override;

  template <class P, class Vt, class Mt>
  void eval(const P* th, const Vt& q, const Vt& qd, Mt& N, Mt& C, Vt& G) const {
    using S = typename Vt::Scalar;
    using std::cos;
    using std::sin;
    const P m1 = th[km1], m2 = th[km2], l1 = th[kl1], lc1 = th[klc1], lc2 = th[klc2];
    const P I1 = th[kI1], I2 = th[kI2], g = th[kg];
    const S c2 = cos(q[1]), s2 = sin(q[1]);
    const S hh = -m2 * l1 * lc2 * s2;
    N(0, 0) = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + I1 + I2;
    N(0, 1) = m2 * (lc2 * lc2 + l1 * lc2 * c2) + I2;
    N(1, 0) = N(0, 1);
    N(1, 1) = S(m2 * lc2 * lc2 + I2);
    C(0, 0) = hh * qd[1];
    C(0, 1) = hh * (qd[0] + qd[1]);
    C(1, 0) = -hh * qd[0];
    C(1, 1) = S(0.0);
    const S c1 = cos(q[0]), c12 = cos(q[0] + q[1]);
    G[0] = (m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12;
    G[1] = m2 * lc2 * g * c12;
  }
};

/// A linear, decoupled mass-spring-damper chain: N = diag(m_i), C = 0 and
/// G(q) = diag(k_i) q, with viscous damping d_i entering the bias as d_i qd_i:
/// h = D qd + K q. Constant inertia: the setting of Theorem 3 (docs/method.md §7).
/// theta = [m_1..m_n, d_1..d_n, k_1..k_n]; d and k may be zero.
/// (The damping is not a Coriolis term: with d != 0, C here is reported as 0
/// and the damping appears in h only, so energy is conserved only for d = 0.)
class LinearModel final : public LagrangianModel<LinearModel, Eigen::Dynamic> {
 public:
  explicit LinearModel(int n);
  std::string name() const override { return "linear"; }
  int dof() const override { return n_; }
  const std::vector<ParameterInfo>& parameters() const override { return params_; }
  double potential_energy(ModelData& data, CVecRef theta, CVecRef q) const override;

  template <class P, class Vt, class Mt>
  void eval(const P* th, const Vt& q, const Vt& qd, Mt& N, Mt& C, Vt& G) const {
    using S = typename Vt::Scalar;
    for (int i = 0; i < n_; ++i) {
      for (int j = 0; j < n_; ++j) {
        N(i, j) = S(i == j ? th[i] : P(0.0));
        C(i, j) = S(0.0);
      }
      // Damping folded into G so that h = C qd + G = D qd + K q.
      G[i] = th[n_ + i] * qd[i] + th[2 * n_ + i] * q[i];
    }
  }

 private:
  int n_;
  std::vector<ParameterInfo> params_;
};

}  // namespace contrail
