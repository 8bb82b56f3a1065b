#include "contrail/models/plant.hpp"

#include <sstream>
#include <vector>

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

bool Plant::enclose_inertia_bias(const IVec& q, const IVec& qd, IMat& N, IVec& h) const {
  using DI = DualT<Interval>;
  const int n = n_;
  std::vector<Interval> theta(theta_.data(), theta_.data() + theta_.size());
  std::vector<DI> qv(n), qdv(n), Nv(n * n), Cv(n * n), Gv(n);
  for (int i = 0; i < n; ++i) qv[i] = DI(q[i]), qdv[i] = DI(qd[i]);
  if (!model_->eval_interval(theta.data(), qv.data(), qdv.data(), Nv.data(), Cv.data(), Gv.data())) return false;
  N.resize(n, n);
  h.resize(n);
  for (int i = 0; i < n; ++i) {
    Interval hi = Gv[i].v;
    for (int j = 0; j < n; ++j) {
      hi += Cv[i + j * n].v * qd[j];
      N(i, j) = Nv[i + j * n].v;
    }
    h[i] = hi;
  }
  return true;
}

bool Plant::enclose_inverse_dynamics(const IVec& q, const IVec& qd, const IVec& qdd, IVec& u) const {
  IMat N;
  IVec h;
  if (!enclose_inertia_bias(q, qd, N, h)) return false;
  const int n = n_;
  IVec r(n);
  for (int i = 0; i < n; ++i) {
    Interval ri = h[i];
    for (int j = 0; j < n; ++j) ri += N(i, j) * qdd[j];
    r[i] = ri;
  }
  u.resize(n);
  for (int i = 0; i < n; ++i) {
    if (R_identity_) {
      u[i] = r[i];
    } else {
      Interval ui(0.0);
      for (int j = 0; j < n; ++j) ui += R_inv_(i, j) * r[j];
      u[i] = ui;
    }
  }
  return true;
}

}  // namespace contrail
