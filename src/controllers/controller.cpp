#include "contrail/controllers/controller.hpp"

#include <algorithm>
#include <cmath>

namespace contrail {

const char* to_string(PaperCondition c) {
  switch (c) {
    case PaperCondition::kDirect:
      return "theorem1_17";
    case PaperCondition::kDual:
      return "theorem2_22";
    case PaperCondition::kLinear:
      return "theorem3_25";
    case PaperCondition::kNone:
      break;
  }
  return "none";
}

const ControllerParameter* ControllerTraits::parameter(const std::string& name) const {
  for (const auto& p : parameters)
    if (p.name == name) return &p;
  return nullptr;
}

double ControllerTraits::scalar(const std::string& name) const {
  const ControllerParameter* p = parameter(name);
  return p && p->value.size() == 1 ? p->value(0, 0) : std::numeric_limits<double>::quiet_NaN();
}

bool Controller::incremental_gain(CVecRef, CVecRef, CVecRef, Mat&) const { return false; }

bool Controller::input_jacobian(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& ws,
                                VecRef u, MatRef du_dq, MatRef du_dqd) const {
  const int n = dof();
  Vec qp = q, qdp = qd, up(n), um(n);
  compute(t, q, qd, ref, ws, u);
  for (int k = 0; k < 2 * n; ++k) {
    Vec& x = k < n ? qp : qdp;
    const int i = k < n ? k : k - n;
    const double x0 = x[i];
    // Central differences, step scaled to the coordinate (truncation ~h^2,
    // rounding ~eps/h: h ~ 1e-6 balances them for O(1) second derivatives).
    const double h = 1e-6 * std::max(1.0, std::abs(x0));
    x[i] = x0 + h;
    compute(t, qp, qdp, ref, ws, up);
    x[i] = x0 - h;
    compute(t, qp, qdp, ref, ws, um);
    x[i] = x0;
    (k < n ? du_dq.col(i) : du_dqd.col(i)) = (up - um) / (2.0 * h);
  }
  compute(t, q, qd, ref, ws, u);  // leave the workspace as for (q, qd)
  return u.allFinite();
}

bool Controller::input_jacobian_interval(const IVec&, const IVec&, const IVec&, const IVec&, const IVec&, IVec&, IMat&,
                                         IMat&) const {
  return false;
}

}  // namespace contrail
