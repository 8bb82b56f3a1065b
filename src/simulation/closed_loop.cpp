#include "contrail/simulation/closed_loop.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "contrail/core/error.hpp"

namespace contrail {

double contraction_rate(CMatRef A, CMatRef M) {
  const Eigen::Index m = A.rows();
  if (M.size() == 0) {
    const Mat S = A + A.transpose();
    Eigen::SelfAdjointEigenSolver<Mat> es(S, Eigen::EigenvaluesOnly);
    return -es.eigenvalues().maxCoeff();
  }
  if (M.rows() != m || M.cols() != m) throw_usage("metric: must be " + std::to_string(m) + " x " + std::to_string(m));
  Eigen::SelfAdjointEigenSolver<Mat> em(M);
  const Mat Mih = em.operatorInverseSqrt();
  const Mat S = Mih * (A.transpose() * M + M * A) * Mih;
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly);
  return -es.eigenvalues().maxCoeff();
}

ClosedLoop::ClosedLoop(const TruePlant& plant, const Reference& ref, const Controller& controller)
    : plant_(plant), ref_(ref), ctrl_(controller), n_(plant.dof()), pws_(plant.make_workspace()),
      cws_(controller.make_workspace()), qr_(n_), qrd_(n_), qrdd_(n_), q_(n_), qd_(n_), u_(n_), qdd_(n_),
      xp_(2 * n_), xm_(2 * n_), fp_(2 * n_), fm_(2 * n_) {}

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
