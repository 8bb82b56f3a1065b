#include "contrail/models/plant.hpp"

#include <sstream>

#include "contrail/core/error.hpp"

namespace contrail {

void check_input_matrix(CMatRef R, int n, const std::string& where) {
  if (R.rows() != n || R.cols() != n) {
    std::ostringstream os;
    os << where << ": R must be " << n << " x " << n << " (got " << R.rows() << " x " << R.cols() << ")";
    throw_usage(os.str());
  }
  if (!R.allFinite()) throw_usage(where + ": R has a non-finite entry");
  Eigen::FullPivLU<Mat> lu(R);
  lu.setThreshold(1e-12);
  if (lu.rank() < n) {
    std::ostringstream os;
    os << where << ": R is singular (rank " << lu.rank() << " < " << n
       << "): the system is not fully actuated (expected a full-rank matrix)";
    throw_usage(os.str());
  }
}

Plant::Plant(std::shared_ptr<const Model> model, Vec theta, Mat R)
    : model_(std::move(model)), n_(model_->dof()), theta_(std::move(theta)), R_(std::move(R)) {
  model_->validate_parameters(theta_, "model.parameters");
  check_input_matrix(R_, n_, "model.R");
  R_inv_ = R_.inverse();
  R_identity_ = R_.isIdentity(0.0);
}

Plant::Plant(std::shared_ptr<const Model> model, Vec theta)
    : Plant(model, std::move(theta), Mat::Identity(model->dof(), model->dof())) {}

// The convenience evaluations below allocate (documented in plant.hpp): each
// makes a temporary ModelData; hot paths keep one made once instead.

Mat Plant::N(CVecRef q) const {
  const auto data = model_->make_data();
  Mat Nm(n_, n_);
  Vec hv(n_);
  model_->inertia_bias(*data, theta_, q, Vec::Zero(n_), Nm, hv);
  return Nm;
}

Mat Plant::C(CVecRef q, CVecRef qd) const {
  const auto data = model_->make_data();
  Mat Cm(n_, n_);
  model_->coriolis(*data, theta_, q, qd, Cm);
  return Cm;
}

Vec Plant::G(CVecRef q) const {
  const auto data = model_->make_data();
  Vec g(n_);
  model_->gravity(*data, theta_, q, g);
  return g;
}

Vec Plant::h(CVecRef q, CVecRef qd) const {
  const auto data = model_->make_data();
  Mat Nm(n_, n_);
  Vec hv(n_);
  model_->inertia_bias(*data, theta_, q, qd, Nm, hv);
  return hv;
}

Vec Plant::forward_dynamics(CVecRef q, CVecRef qd, CVecRef u) const {
  const auto data = model_->make_data();
  Mat Nm(n_, n_);
  Vec hv(n_);
  model_->inertia_bias(*data, theta_, q, qd, Nm, hv);
  return Nm.llt().solve(R_ * u - hv);
}

Vec Plant::inverse_dynamics(CVecRef q, CVecRef qd, CVecRef qdd) const {
  const auto data = model_->make_data();
  Mat Nm(n_, n_);
  Vec hv(n_);
  model_->inertia_bias(*data, theta_, q, qd, Nm, hv);
  return R_inv_ * (Nm * qdd + hv);
}

void Plant::forward_dynamics_derivatives(CVecRef q, CVecRef qd, CVecRef u, MatRef dfd_dq, MatRef dfd_dqd) const {
  const auto data = model_->make_data();
  Mat Nm(n_, n_), dN(n_, n_);
  Vec hv(n_), dh(n_), zero = Vec::Zero(n_), ek = Vec::Zero(n_);
  model_->inertia_bias(*data, theta_, q, qd, Nm, hv);
  Eigen::LLT<Mat> llt(Nm);
  const Vec a = llt.solve(R_ * u - hv);
  for (int k = 0; k < n_; ++k) {
    ek.setZero();
    ek[k] = 1.0;
    model_->inertia_bias_jvp(*data, theta_, q, qd, ek, zero, Nm, hv, dN, dh);
    dfd_dq.col(k) = -llt.solve(dN * a + dh);
    model_->inertia_bias_jvp(*data, theta_, q, qd, zero, ek, Nm, hv, dN, dh);
    dfd_dqd.col(k) = -llt.solve(dN * a + dh);
  }
}

double Plant::energy(CVecRef q, CVecRef qd) const {
  const auto data = model_->make_data();
  return 0.5 * qd.dot(N(q) * qd) + model_->potential_energy(*data, theta_, q);
}

}  // namespace contrail
