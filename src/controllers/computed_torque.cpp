#include "contrail/controllers/computed_torque.hpp"

#include <vector>

#include "contrail/controllers/cbr.hpp"

namespace contrail {

ComputedTorque::ComputedTorque(std::shared_ptr<const Plant> nominal, Mat Kp, Mat Kd)
    : plant_(std::move(nominal)), Kp_(std::move(Kp)), Kd_(std::move(Kd)) {
  check_spd(Kp_, dof(), "Kp");
  check_spd(Kd_, dof(), "Kd");
}

ControllerTraits ComputedTorque::traits() const {
  ControllerTraits t;
  t.type = type();
  t.parameters = {{"Kp", Kp_, {}}, {"Kd", Kd_, {}}};
  return t;
}

void ComputedTorque::compute(double, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& wsb,
                             VecRef u) const {
  auto& w = workspace_cast<Workspace>(wsb, "computed_torque");
  const Plant& p = *plant_;
  w.e = q - ref.qr;
  w.ed = qd - ref.qrd;
  p.model().inertia_bias(*w.data, p.theta(), q, qd, w.N, w.h);
  // Plain loops: for small n they beat Eigen's dynamic-size GEMV kernels.
  const Eigen::Index n = w.e.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    double ai = ref.qrdd[i];
    for (Eigen::Index j = 0; j < n; ++j) ai -= Kd_(i, j) * w.ed[j] + Kp_(i, j) * w.e[j];
    w.a[i] = ai;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    double ti = w.h[i];
    for (Eigen::Index j = 0; j < n; ++j) ti += w.N(i, j) * w.a[j];
    w.tmp[i] = ti;
  }
  if (p.R_is_identity()) {
    u = w.tmp;
  } else {
    u.noalias() = p.R_inv() * w.tmp;
  }
}

bool ComputedTorque::input_jacobian_interval(const IVec& qr, const IVec& qrd, const IVec& qrdd, const IVec& e,
                                             const IVec& ed, IVec& u, IMat& du_de, IMat& du_ded) const {
  using DI = DualT<Interval>;
  const Plant& p = *plant_;
  if (!p.model().has_interval_extension()) return false;
  const int n = dof();
  std::vector<Interval> theta(p.theta().data(), p.theta().data() + p.theta().size());
  IVec a(n);  // a = qrdd - Kd ed - Kp e
  for (int i = 0; i < n; ++i) {
    Interval ai = qrdd[i];
    for (int j = 0; j < n; ++j) ai -= Kd_(i, j) * ed[j] + Kp_(i, j) * e[j];
    a[i] = ai;
  }
  std::vector<DI> qv(n), qdv(n), N(n * n), C(n * n), G(n);
  IVec r(n);          // N a + h
  IMat dr(n, 2 * n);  // its derivatives along q_k, then qd_k
  for (int k = 0; k < 2 * n; ++k) {
    for (int i = 0; i < n; ++i) {
      qv[i] = DI(qr[i] + e[i], Interval(i == k ? 1.0 : 0.0));
      qdv[i] = DI(qrd[i] + ed[i], Interval(n + i == k ? 1.0 : 0.0));
    }
    if (!p.model().eval_interval(theta.data(), qv.data(), qdv.data(), N.data(), C.data(), G.data())) return false;
    for (int i = 0; i < n; ++i) {
      DI ri = G[i];
      for (int j = 0; j < n; ++j) ri += C[i + j * n] * qdv[j] + N[i + j * n] * DI(a[j]);
      // a depends on x too: - N Kp (q directions) or - N Kd (qd directions).
      Interval di = ri.d;
      for (int j = 0; j < n; ++j) di -= N[i + j * n].v * (k < n ? Kp_(j, k) : Kd_(j, k - n));
      dr(i, k) = di;
      if (k == 0) r[i] = ri.v;
    }
  }
  u.resize(n);
  du_de.resize(n, n);
  du_ded.resize(n, n);
  for (int i = 0; i < n; ++i) {
    if (p.R_is_identity()) {
      u[i] = r[i];
      for (int k = 0; k < n; ++k) du_de(i, k) = dr(i, k), du_ded(i, k) = dr(i, n + k);
    } else {
      Interval ui(0.0);
      for (int j = 0; j < n; ++j) ui += p.R_inv()(i, j) * r[j];
      u[i] = ui;
      for (int k = 0; k < n; ++k) {
        Interval d1(0.0), d2(0.0);
        for (int j = 0; j < n; ++j) d1 += p.R_inv()(i, j) * dr(j, k), d2 += p.R_inv()(i, j) * dr(j, n + k);
        du_de(i, k) = d1;
        du_ded(i, k) = d2;
      }
    }
  }
  for (int i = 0; i < n; ++i)
    if (!u[i].is_finite()) return false;
  return true;
}

}  // namespace contrail
