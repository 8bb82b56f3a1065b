#include "contrail/controllers/cbr.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "contrail/core/error.hpp"

namespace contrail {

GeodesicRule parse_geodesic_rule(const std::string& name) {
  if (name == "euler") return GeodesicRule::kEuler;
  if (name == "midpoint") return GeodesicRule::kMidpoint;
  if (name == "rk4") return GeodesicRule::kRk4;
  throw_usage("geodesic.rule: unknown rule '" + name + "' (expected euler, midpoint or rk4)");
}

std::string to_string(GeodesicRule rule) {
  switch (rule) {
    case GeodesicRule::kEuler: return "euler";
    case GeodesicRule::kMidpoint: return "midpoint";
    case GeodesicRule::kRk4: return "rk4";
  }
  return "?";
}

void check_spd(CMatRef A, int n, const std::string& where) {
  std::ostringstream os;
  if (A.rows() != n || A.cols() != n) {
    os << where << ": must be " << n << " x " << n << " (got " << A.rows() << " x " << A.cols()
       << "; expected a symmetric positive definite " << n << " x " << n << " matrix)";
    throw_usage(os.str());
  }
  if (!A.allFinite()) throw_usage(where + ": has a non-finite entry (expected a symmetric positive definite matrix)");
  const double scale = std::max(1.0, A.cwiseAbs().maxCoeff());
  if (!(A - A.transpose()).isZero(1e-12 * scale))
    throw_usage(where + ": is not symmetric (expected a symmetric positive definite matrix)");
  Eigen::SelfAdjointEigenSolver<Mat> es(A);
  if (!(es.eigenvalues().minCoeff() > 0.0)) {
    os << where << ": is not positive definite (smallest eigenvalue " << es.eigenvalues().minCoeff()
       << "; expected a symmetric positive definite matrix)";
    throw_usage(os.str());
  }
}

void check_eps(double eps, const std::string& where) {
  if (!std::isfinite(eps) || !(eps >= 1.0)) {
    std::ostringstream os;
    os << where << ": must be >= 1 (got " << eps << "; Assumption 2 bounds the inertia ratio by eps >= 1)";
    throw_usage(os.str());
  }
}

// --- IncrementalController ----------------------------------------------------

IncrementalController::Workspace::Workspace(int n)
    : e(n), ed(n), v(n), q(n), qd(n), N(n), h(n), dN(n), dh(n), a(n), w(n), ustar(n), uj(n), k1(n), k2(n), k3(n),
      k4(n), tmp(n), Nm(n, n), dNm(n, n), llt(n) {}

IncrementalController::IncrementalController(std::shared_ptr<const Plant> nominal, double eps,
                                             GeodesicOptions geodesic)
    : plant_(std::move(nominal)), eps_(eps), geodesic_(geodesic) {
  check_eps(eps_, "eps");
  if (geodesic_.steps < 1)
    throw_usage("geodesic.steps: must be >= 1 (got " + std::to_string(geodesic_.steps) + ")");
  if (plant_->dof() > kMaxDof) throw_usage("model: at most " + std::to_string(kMaxDof) + " degrees of freedom");
}

std::unique_ptr<ControllerWorkspace> IncrementalController::make_workspace() const {
  return std::make_unique<Workspace>(dof());
}

void IncrementalController::node(double s, CVecRef qr, CVecRef qrd, CVecRef u, Workspace& w, VecRef du) const {
  const Plant& p = *plant_;
  const Eigen::Index n = w.e.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    w.q[i] = qr[i] + s * w.e[i];
    w.qd[i] = qrd[i] + s * w.ed[i];
  }
  const double* Ru = u.data();
  if (!p.R_is_identity()) {
    w.a.noalias() = p.R() * u;
    Ru = w.a.data();
  }
  // w = dN[e] a + dh[x] - N v  (= -N (df2/dx x + v)); NaN if N is not SPD.
  if (!p.model().incremental_kernel(p.theta().data(), w.q.data(), w.qd.data(), w.e.data(), w.ed.data(), Ru,
                                    w.v.data(), w.w.data()))
    w.w.setConstant(std::numeric_limits<double>::quiet_NaN());
  const double c = 1.0 + eps_;
  if (p.R_is_identity()) {
    for (Eigen::Index i = 0; i < n; ++i) du[i] = c * w.w[i];
  } else {
    du.noalias() = c * p.R_inv() * w.w;
  }
}

void IncrementalController::compute(double, CVecRef q, CVecRef qd, const ReferenceSample& ref,
                                    ControllerWorkspace& wsb, VecRef u) const {
  auto& w = static_cast<Workspace&>(wsb);
  const Plant& p = *plant_;
  w.e = q - ref.qr;
  w.ed = qd - ref.qrd;
  gain_term(w.e, w.ed, w.v);
  // Target input u* = ID(qr, qrd, qrdd): the start of the geodesic.
  p.model().inertia_bias(p.theta(), ref.qr, ref.qrd, w.Nm, w.h);
  const Eigen::Index n = w.e.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    double ti = w.h[i];
    for (Eigen::Index j = 0; j < n; ++j) ti += w.Nm(i, j) * ref.qrdd[j];
    w.tmp[i] = ti;
  }
  if (p.R_is_identity()) {
    w.uj = w.tmp;
  } else {
    w.uj.noalias() = p.R_inv() * w.tmp;
  }
  const int ng = geodesic_.steps;
  const double hs = 1.0 / ng;
  for (int j = 0; j < ng; ++j) {
    const double s = j * hs;
    switch (geodesic_.rule) {
      case GeodesicRule::kEuler:
        node(s, ref.qr, ref.qrd, w.uj, w, w.k1);
        w.uj += hs * w.k1;
        break;
      case GeodesicRule::kMidpoint:
        node(s, ref.qr, ref.qrd, w.uj, w, w.k1);
        w.tmp = w.uj + 0.5 * hs * w.k1;
        node(s + 0.5 * hs, ref.qr, ref.qrd, w.tmp, w, w.k2);
        w.uj += hs * w.k2;
        break;
      case GeodesicRule::kRk4:
        node(s, ref.qr, ref.qrd, w.uj, w, w.k1);
        w.tmp = w.uj + 0.5 * hs * w.k1;
        node(s + 0.5 * hs, ref.qr, ref.qrd, w.tmp, w, w.k2);
        w.tmp = w.uj + 0.5 * hs * w.k2;
        node(s + 0.5 * hs, ref.qr, ref.qrd, w.tmp, w, w.k3);
        w.tmp = w.uj + hs * w.k3;
        node(s + hs, ref.qr, ref.qrd, w.tmp, w, w.k4);
        w.uj += (hs / 6.0) * (w.k1 + 2.0 * w.k2 + 2.0 * w.k3 + w.k4);
        break;
    }
  }
  u = w.uj;
}

Mat IncrementalController::gain_from_blocks(CVecRef q, CVecRef qd, CVecRef u, CMatRef Ge, CMatRef Ged) const {
  const int n = dof();
  Mat Ae(n, n), Aed(n, n);
  plant_->forward_dynamics_derivatives(q, qd, u, Ae, Aed);
  Mat K(n, 2 * n);
  K.leftCols(n) = -Ae - Ge;
  K.rightCols(n) = -Aed - Ged;
  return (1.0 + eps_) * plant_->R_inv() * plant_->N(q) * K;
}

// --- CbrDirect ------------------------------------------------------------------

CbrDirect::CbrDirect(std::shared_ptr<const Plant> nominal, Mat J, Mat P, double eps, GeodesicOptions geodesic)
    : IncrementalController(std::move(nominal), eps, geodesic), J_(std::move(J)), P_(std::move(P)) {
  check_spd(J_, dof(), "J");
  check_spd(P_, dof(), "P");
}

void CbrDirect::gain_term(CVecRef e, CVecRef ed, VecRef v) const {
  // Small n: plain loops beat Eigen's dynamic-size GEMV kernels.
  const Eigen::Index n = e.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    double vi = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) vi += J_(i, j) * e[j] + P_(i, j) * ed[j];
    v[i] = vi;
  }
}

Mat CbrDirect::gain(CVecRef q, CVecRef qd, CVecRef u) const { return gain_from_blocks(q, qd, u, J_, P_); }

// --- CbrDual --------------------------------------------------------------------

CbrDual::CbrDual(std::shared_ptr<const Plant> nominal, DualMetric W, double beta, Mat T, double eps,
                 GeodesicOptions geodesic)
    : IncrementalController(std::move(nominal), eps, geodesic), W_(W), beta_(beta), T_(std::move(T)) {
  if (!(W_.w11 > 0.0) || !(W_.w22 > 0.0) || !(W_.w11 * W_.w22 - W_.w12 * W_.w12 > 0.0) || !std::isfinite(W_.w12)) {
    std::ostringstream os;
    os << "W: [[w11, w12], [w12, w22]] = [[" << W_.w11 << ", " << W_.w12 << "], [" << W_.w12 << ", " << W_.w22
       << "]] is not positive definite (expected w11 > 0, w22 > 0, w11 w22 > w12^2)";
    throw_usage(os.str());
  }
  if (!std::isfinite(beta_) || !(beta_ > 0.0)) throw_usage("beta: must be > 0 (got " + std::to_string(beta_) + ")");
  check_spd(T_, dof(), "T");
}

void CbrDual::gain_term(CVecRef e, CVecRef ed, VecRef v) const {
  const double det = W_.w11 * W_.w22 - W_.w12 * W_.w12;
  const double c1 = 2.0 * W_.w22 + beta_ * W_.w12;
  const double c2 = 0.5 * beta_ * W_.w22;
  // z = W^-1 x with W^-1 = [[w22, -w12], [-w12, w11]] / det (scalar blocks).
  const double a1 = c1 * W_.w22 / det, b1 = -c1 * W_.w12 / det;  // c1 z1 = a1 e + b1 ed
  const double s2 = 1.0 / det;                                   // z2 = s2 (-w12 e + w11 ed)
  v = a1 * e + b1 * ed;
  v += c2 * s2 * (-W_.w12 * e + W_.w11 * ed);
  v.noalias() += T_ * (s2 * (-W_.w12 * e + W_.w11 * ed));
}

Mat CbrDual::W_matrix() const {
  const int n = dof();
  Mat W(2 * n, 2 * n);
  const Mat I = Mat::Identity(n, n);
  W << W_.w11 * I, W_.w12 * I, W_.w12 * I, W_.w22 * I;
  return W;
}

Mat CbrDual::gain(CVecRef q, CVecRef qd, CVecRef u) const {
  const int n = dof();
  Mat Ae(n, n), Aed(n, n);
  nominal().forward_dynamics_derivatives(q, qd, u, Ae, Aed);
  const Mat I = Mat::Identity(n, n);
  const Mat Ne = (1.0 + eps()) * nominal().R_inv() * nominal().N(q);
  Mat K12(n, 2 * n);
  K12.leftCols(n) = Ne * (-W_.w11 * Ae - W_.w12 * Aed - (2.0 * W_.w22 + beta_ * W_.w12) * I);
  K12.rightCols(n) = Ne * (-T_ - W_.w12 * Ae - W_.w22 * Aed - 0.5 * beta_ * W_.w22 * I);
  return K12 * W_matrix().inverse();
}

// --- CbrLinear ------------------------------------------------------------------

CbrLinear::Workspace::Workspace(int n) : e(n), ed(n), v(n), ustar(n), h(n), tmp(n), N(n, n) {}

CbrLinear::CbrLinear(std::shared_ptr<const Plant> nominal, Mat J, Mat P, Mat Ph, double eps)
    : plant_(std::move(nominal)), J_(std::move(J)), P_(std::move(P)), Ph_(std::move(Ph)), eps_(eps) {
  const int n = plant_->dof();
  check_spd(J_, n, "J");
  check_spd(P_, n, "P");
  if (Ph_.rows() != n || Ph_.cols() != n || !Ph_.allFinite())
    throw_usage("Ph: must be a finite " + std::to_string(n) + " x " + std::to_string(n) + " matrix");
  check_eps(eps_, "eps");
}

std::unique_ptr<ControllerWorkspace> CbrLinear::make_workspace() const { return std::make_unique<Workspace>(dof()); }

void CbrLinear::compute(double, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& wsb,
                        VecRef u) const {
  auto& w = static_cast<Workspace&>(wsb);
  const Plant& p = *plant_;
  w.e = q - ref.qr;
  w.ed = qd - ref.qrd;
  p.model().inertia_bias(p.theta(), ref.qr, ref.qrd, w.N, w.h);
  // u* + K x = R^-1 (N qrdd + h + (1 + eps) N (-J e - (Ph + P) ed))
  w.v.noalias() = J_ * w.e;
  w.v.noalias() += P_ * w.ed;
  w.v.noalias() += Ph_ * w.ed;
  w.tmp = ref.qrdd - (1.0 + eps_) * w.v;
  w.ustar = w.h;
  w.ustar.noalias() += w.N * w.tmp;
  if (p.R_is_identity()) {
    u = w.ustar;
  } else {
    u.noalias() = p.R_inv() * w.ustar;
  }
}

Mat CbrLinear::gain(CVecRef qr) const {
  const int n = dof();
  Mat K(n, 2 * n);
  K.leftCols(n) = -J_;
  K.rightCols(n) = -Ph_ - P_;
  return (1.0 + eps_) * plant_->R_inv() * plant_->N(qr) * K;
}

}  // namespace contrail
