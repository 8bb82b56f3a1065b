#include "contrail/controllers/computed_torque.hpp"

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

}  // namespace contrail
