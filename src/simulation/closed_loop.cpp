#include "contrail/simulation/closed_loop.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "contrail/core/error.hpp"

namespace contrail {

namespace {
void check_metric_size(CMatRef M, Eigen::Index m) {
  if (M.rows() != m || M.cols() != m) throw_usage("metric: must be " + std::to_string(m) + " x " + std::to_string(m));
}
}  // namespace

double contraction_rate(CMatRef A, CMatRef M) {
  if (M.size() == 0) {
    Eigen::SelfAdjointEigenSolver<Mat> es(A + A.transpose(), Eigen::EigenvaluesOnly);
    return -es.eigenvalues().maxCoeff();
  }
  check_metric_size(M, A.rows());
  return MetricRate(M).continuous(A);
}

MetricRate::MetricRate(CMatRef M) : M_(M) {
  Eigen::SelfAdjointEigenSolver<Mat> em(M_);
  Mih_ = em.operatorInverseSqrt();
}

double MetricRate::continuous(CMatRef A) const {
  const Mat MA = M_ * A;
  const Mat S = Mih_ * (MA.transpose() + MA) * Mih_;
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly);
  return -es.eigenvalues().maxCoeff();
}

double MetricRate::discrete(CMatRef Phi, double h) const {
  if (!(h > 0.0)) throw_usage("discrete_contraction_rate: the period must be > 0");
  const Mat S = Mih_ * Phi.transpose() * M_ * Phi * Mih_;
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly);
  return -std::log(es.eigenvalues().maxCoeff()) / h;
}

double spectral_abscissa(CMatRef A) {
  Eigen::EigenSolver<Mat> es(A, false);
  return es.eigenvalues().real().maxCoeff();
}

double spectral_radius(CMatRef Phi) {
  Eigen::EigenSolver<Mat> es(Phi, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

double discrete_contraction_rate(CMatRef Phi, CMatRef M, double h) {
  if (M.size() == 0) return MetricRate(Mat::Identity(Phi.rows(), Phi.rows())).discrete(Phi, h);
  check_metric_size(M, Phi.rows());
  return MetricRate(M).discrete(Phi, h);
}

ClosedLoop::ClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller)
    : ClosedLoop(plant, ref, controller, controller.make_workspace(), nullptr) {}

ClosedLoop::ClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller,
                       ControllerWorkspace& controller_ws)
    : ClosedLoop(plant, ref, controller, nullptr, &controller_ws) {}

ClosedLoop::ClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller,
                       std::unique_ptr<ControllerWorkspace> own, ControllerWorkspace* borrowed)
    : plant_(plant),
      ref_(ref),
      ctrl_(controller),
      n_(plant.dof()),
      pws_(plant.make_workspace()),
      own_cws_(std::move(own)),
      cws_(borrowed ? borrowed : own_cws_.get()),
      qr_(n_),
      qrd_(n_),
      qrdd_(n_),
      q_(n_),
      qd_(n_),
      u_(n_),
      qdd_(n_),
      xp_(2 * n_),
      xm_(2 * n_),
      fp_(2 * n_),
      fm_(2 * n_),
      du_dq_(n_, n_),
      du_dqd_(n_, n_),
      dFdq_(n_, n_),
      dFdqd_(n_, n_),
      B_(n_, n_) {}

bool ClosedLoop::error_rhs(double t, CVecRef x, VecRef xdot) {
  ref_.eval(t, qr_, qrd_, qrdd_);
  q_ = qr_ + x.head(n_);
  qd_ = qrd_ + x.tail(n_);
  ctrl_.compute(t, q_, qd_, ReferenceSample{qr_, qrd_, qrdd_}, *cws_, u_);
  ++controller_evals_;
  const bool ok = plant_.acceleration(t, q_, qd_, u_, pws_, qdd_);
  xdot.head(n_) = x.tail(n_);
  xdot.tail(n_) = qdd_ - qrdd_;
  return ok;
}

bool ClosedLoop::linearise(double t, CVecRef x) {
  ref_.eval(t, qr_, qrd_, qrdd_);
  q_ = qr_ + x.head(n_);
  qd_ = qrd_ + x.tail(n_);
  const bool ok_u = ctrl_.input_jacobian(t, q_, qd_, ReferenceSample{qr_, qrd_, qrdd_}, *cws_, u_, du_dq_, du_dqd_);
  controller_evals_ += 2 * n_ + 1;
  // A clipped input (plant.input_limits) does not move with the state: d sat(u)/du = 0 there.
  if (plant_.has_input_limits()) {
    const Vec& L = plant_.input_limits();
    for (int i = 0; i < n_; ++i)
      if (std::abs(u_[i]) > L[i]) {
        du_dq_.row(i).setZero();
        du_dqd_.row(i).setZero();
      }
  }
  return plant_jacobian(t, q_, qd_, u_, dFdq_, dFdqd_, B_) && ok_u;
}

bool ClosedLoop::jacobian(double t, CVecRef x, MatRef A) {
  const int n = n_;
  if (!linearise(t, x)) return false;
  A.setZero();
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = dFdq_ + B_ * du_dq_;
  A.bottomRightCorner(n, n) = dFdqd_ + B_ * du_dqd_;
  return A.allFinite();
}

bool ClosedLoop::sampled_transition(double t, CVecRef x, double h, MatRef Phi) {
  const int n = n_;
  if (!linearise(t, x)) return false;
  // Augmented generator [[Ap, Bp K], [0, 0]] (4n x 4n); its exponential holds
  // exp(Ap h) top left and (integral exp(Ap s) ds) Bp K top right.
  Mat G = Mat::Zero(4 * n, 4 * n);
  G.block(0, n, n, n).setIdentity();
  G.block(n, 0, n, n) = dFdq_;
  G.block(n, n, n, n) = dFdqd_;
  G.block(n, 2 * n, n, n) = B_ * du_dq_;
  G.block(n, 3 * n, n, n) = B_ * du_dqd_;
  const Mat E = (G * h).exp();
  Phi = E.topLeftCorner(2 * n, 2 * n) + E.topRightCorner(2 * n, 2 * n);
  return Phi.allFinite();
}

bool ClosedLoop::plant_jacobian(double t, CVecRef q, CVecRef qd, CVecRef u, MatRef dFdq, MatRef dFdqd, MatRef B) {
  const int n = n_;
  const Model& m = plant_.model();
  plant_.schedule().eval(t, pws_.theta);
  Mat N(n, n), dN(n, n);
  Vec h(n), dh(n), ek = Vec::Zero(n), zero = Vec::Zero(n), F = plant_.disturbance(t, q, qd);
  m.inertia_bias(*pws_.data, pws_.theta, q, qd, N, h);
  Eigen::LLT<Mat> llt(N);
  if (llt.info() != Eigen::Success) return false;
  Vec ua(n);
  plant_.saturate(u, ua);  // the input the plant applies (input limits)
  const Vec a = llt.solve(plant_.R() * ua - h - F);
  const bool disturbed = !plant_.disturbances().empty();
  // Central difference of the disturbance along coordinate k of q (which = 0) or qd (1).
  auto dist_diff = [&](int which, int k) {
    const Vec& base = which == 0 ? q : qd;
    const double hk = 1e-6 * std::max(1.0, std::abs(base[k]));
    Vec p = base, mm = base;
    p[k] += hk;
    mm[k] -= hk;
    const Vec Fp = which == 0 ? plant_.disturbance(t, p, qd) : plant_.disturbance(t, q, p);
    const Vec Fm = which == 0 ? plant_.disturbance(t, mm, qd) : plant_.disturbance(t, q, mm);
    return Vec((Fp - Fm) / (2.0 * hk));
  };
  for (int k = 0; k < n; ++k) {
    ek.setZero();
    ek[k] = 1.0;
    m.inertia_bias_jvp(*pws_.data, pws_.theta, q, qd, ek, zero, N, h, dN, dh);
    Vec col = dN * a + dh;
    if (disturbed) col += dist_diff(0, k);
    dFdq.col(k) = -llt.solve(col);
    m.inertia_bias_jvp(*pws_.data, pws_.theta, q, qd, zero, ek, N, h, dN, dh);
    col = dN * a + dh;
    if (disturbed) col += dist_diff(1, k);
    dFdqd.col(k) = -llt.solve(col);
  }
  B = llt.solve(plant_.R());  // dFD^/du = N^^-1 R
  return dFdq.allFinite() && dFdqd.allFinite();
}

bool ClosedLoop::jacobian_fd(double t, CVecRef x, MatRef A, double rel_step) {
  bool ok = true;
  for (int k = 0; k < 2 * n_; ++k) {
    const double h = rel_step * std::max(1.0, std::abs(x[k]));
    xp_ = x;
    xm_ = x;
    xp_[k] += h;
    xm_[k] -= h;
    ok = error_rhs(t, xp_, fp_) && ok;
    ok = error_rhs(t, xm_, fm_) && ok;
    A.col(k) = (fp_ - fm_) / (2.0 * h);
  }
  return ok;
}

}  // namespace contrail
