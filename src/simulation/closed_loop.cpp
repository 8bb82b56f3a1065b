#include "contrail/simulation/closed_loop.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>
#include <unsupported/Eigen/MatrixFunctions>

#include "contrail/core/error.hpp"
#include "core/real4_eigen.hpp"
#include "core/small_spd.hpp"
#include "core/sym4_eigen.hpp"

namespace contrail {

namespace {
void check_metric_size(CMatRef M, Eigen::Index m) {
  if (M.rows() != m || M.cols() != m) throw_usage("metric: must be " + std::to_string(m) + " x " + std::to_string(m));
}
}  // namespace

namespace {
// The closed-loop matrices are 2n x 2n, 4 x 4 for the built-in models: the
// fixed-size Eigen type there (no heap allocation, unrolled 4 x 4), dynamic
// ones beyond. (A bounded-size type for up to 8 x 8 as well cost a third of
// this file's compile time, 88 s at -O3, for robots of 3 and 4 degrees of
// freedom, whose eigenvalue problems dwarf an allocation: bench/RESULTS.md,
// session 21.)
// The largest f(lambda) over the eigenvalues lambda of A. The 4 x 4
// eigenvalues come from core/real4_eigen.hpp (about half of Eigen's cost);
// Eigen's solver takes the cases it declines (NaN, inf).
template <class M, class F>
double max_over_eigenvalues(CMatRef A, F f) {
  const M Am = A;
  double r = -std::numeric_limits<double>::infinity();
  if constexpr (std::is_same_v<M, Eigen::Matrix4d>) {
    Eigen::Vector4d re, im;
    if (detail::real4_eigenvalues(Am, re, im)) {
      for (int i = 0; i < 4; ++i) r = std::max(r, f(re[i], im[i]));
      return r;
    }
  }
  Eigen::EigenSolver<M> es(Am, false);
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i)
    r = std::max(r, f(es.eigenvalues()[i].real(), es.eigenvalues()[i].imag()));
  return r;
}
template <class M>
double max_real_eigenvalue(CMatRef A) {
  return max_over_eigenvalues<M>(A, [](double re, double) { return re; });
}
template <class M>
double max_abs_eigenvalue(CMatRef A) {
  return max_over_eigenvalues<M>(A, [](double re, double im) { return std::hypot(re, im); });
}
/// Largest eigenvalue of the symmetric part of S.
template <class M>
double max_symmetric_eigenvalue(const M& S) {
  const M Ssym = 0.5 * (S + S.transpose());
  if constexpr (std::is_same_v<M, Eigen::Matrix4d>) {
    return detail::sym4_max_eigenvalue(Ssym);  // Jacobi rotations (core/sym4_eigen.hpp)
  } else {
    Eigen::SelfAdjointEigenSolver<M> es(Ssym, Eigen::EigenvaluesOnly);
    return es.eigenvalues().maxCoeff();
  }
}
template <class M>
double metric_continuous(CMatRef Mm, CMatRef Mih, CMatRef A) {
  const M MA = Mm * A;
  const M Mi = Mih;
  const M S = Mi * (MA.transpose() + MA) * Mi;
  return -max_symmetric_eigenvalue<M>(S);
}
template <class M>
double metric_discrete(CMatRef Mm, CMatRef Mih, CMatRef Phi) {
  const M Mi = Mih;
  const M P = Phi;
  const M MP = Mm * P;
  const M S = Mi * P.transpose() * MP * Mi;
  return max_symmetric_eigenvalue<M>(S);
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
  if (A.rows() == 4 && M_.rows() == 4) return metric_continuous<Eigen::Matrix4d>(M_, Mih_, A);
  return metric_continuous<Mat>(M_, Mih_, A);
}

double MetricRate::discrete(CMatRef Phi, double h) const {
  if (!(h > 0.0)) throw_usage("discrete_contraction_rate: the period must be > 0");
  double l;
  if (Phi.rows() == 4 && M_.rows() == 4) {
    l = metric_discrete<Eigen::Matrix4d>(M_, Mih_, Phi);
  } else {
    l = metric_discrete<Mat>(M_, Mih_, Phi);
  }
  return -std::log(l) / h;
}

double spectral_abscissa(CMatRef A) {
  if (A.rows() == 4 && A.cols() == 4) return max_real_eigenvalue<Eigen::Matrix4d>(A);
  return max_real_eigenvalue<Mat>(A);
}

double spectral_radius(CMatRef Phi) {
  if (Phi.rows() == 4 && Phi.cols() == 4) return max_abs_eigenvalue<Eigen::Matrix4d>(Phi);
  return max_abs_eigenvalue<Mat>(Phi);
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
      B_(n_, n_),
      pj_N_(n_, n_),
      pj_L_(n_, n_),
      pj_dN_(n_, n_),
      pj_h_(n_),
      pj_dh_(n_),
      pj_ek_(n_),
      pj_zero_(Vec::Zero(n_)),
      pj_ua_(n_),
      pj_a_(n_),
      pj_col_(n_),
      pj_llt_(n_) {}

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
  // dFD^/dx at fixed u: N^ a = R sat(u) - h^ - F^, so N^ da = -(dN^ a + dh^ + dF^)
  // along each coordinate direction (exact dN^, dh^ by inertia_bias_jvp).
  // Up to detail::kSmallDof the factor and solves are plain loops
  // (core/small_spd.hpp), beyond it Eigen's LLT.
  const int n = n_;
  const bool small = n <= detail::kSmallDof;
  const Model& m = plant_.model();
  plant_.schedule().eval(t, pws_.theta);
  const bool disturbed = !plant_.disturbances().empty();
  m.inertia_bias(*pws_.data, pws_.theta, q, qd, pj_N_, pj_h_);
  if (small) {
    pj_L_ = pj_N_;
    if (!detail::small_cholesky(pj_L_)) return false;
  } else {
    pj_llt_.compute(pj_N_);
    if (pj_llt_.info() != Eigen::Success) return false;
  }
  const auto solve = [&](VecRef x) {
    if (small)
      detail::small_cholesky_solve(pj_L_, x);
    else
      pj_llt_.solveInPlace(x);
  };
  plant_.saturate(u, pj_ua_);  // the input the plant applies (input limits)
  const Mat& R = plant_.R();
  for (int i = 0; i < n; ++i) {
    double r = 0.0;
    for (int j = 0; j < n; ++j) r += R(i, j) * pj_ua_[j];
    pj_a_[i] = r - pj_h_[i];
  }
  if (disturbed) pj_a_ -= plant_.disturbance(t, q, qd);
  solve(pj_a_);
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
    pj_ek_.setZero();
    pj_ek_[k] = 1.0;
    for (int which = 0; which < 2; ++which) {
      if (which == 0) {
        m.inertia_bias_jvp(*pws_.data, pws_.theta, q, qd, pj_ek_, pj_zero_, pj_N_, pj_h_, pj_dN_, pj_dh_);
      } else {
        m.inertia_bias_jvp(*pws_.data, pws_.theta, q, qd, pj_zero_, pj_ek_, pj_N_, pj_h_, pj_dN_, pj_dh_);
      }
      for (int i = 0; i < n; ++i) {
        double c = 0.0;
        for (int j = 0; j < n; ++j) c += pj_dN_(i, j) * pj_a_[j];
        pj_col_[i] = c + pj_dh_[i];
      }
      if (disturbed) pj_col_ += dist_diff(which, k);
      solve(pj_col_);
      (which == 0 ? dFdq : dFdqd).col(k) = -pj_col_;
    }
  }
  B = R;  // dFD^/du = N^^-1 R, column by column
  for (int j = 0; j < n; ++j) {
    pj_col_ = B.col(j);
    solve(pj_col_);
    B.col(j) = pj_col_;
  }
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
