#include "contrail/controllers/cbr.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <type_traits>
#include <vector>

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
    case GeodesicRule::kEuler:
      return "euler";
    case GeodesicRule::kMidpoint:
      return "midpoint";
    case GeodesicRule::kRk4:
      return "rk4";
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

IncrementalController::Workspace::Workspace(const Plant& plant)
    : data(plant.model().make_data()),
      e(plant.dof()),
      ed(plant.dof()),
      v(plant.dof()),
      ustar(plant.dof()),
      uj(plant.dof()),
      h(plant.dof()),
      tmp(plant.dof()),
      Nm(plant.dof(), plant.dof()),
      geodesic(plant.dof()),
      geodesic_dual(plant.dof()),
      e_dual(plant.dof()),
      ed_dual(plant.dof()),
      v_dual(plant.dof()),
      u_dual(plant.dof()),
      de(plant.dof()),
      ded(plant.dof()),
      dv(plant.dof()) {}

IncrementalController::IncrementalController(std::shared_ptr<const Plant> nominal, double eps, GeodesicOptions geodesic)
    : plant_(std::move(nominal)), eps_(eps), geodesic_(geodesic) {
  check_eps(eps_, "eps");
  if (geodesic_.steps < 1 || geodesic_.steps > kMaxGeodesicSteps)
    throw_usage("geodesic.steps: is " + std::to_string(geodesic_.steps) + " (expected an integer in [1, " +
                std::to_string(kMaxGeodesicSteps) + "])");
}

std::unique_ptr<ControllerWorkspace> IncrementalController::make_workspace() const {
  return std::make_unique<Workspace>(*plant_);
}

template <class T, class Rs, int N>
void IncrementalController::integrate_n(Workspace& ws, const Rs* qr, const Rs* qrd, const T* e, const T* ed, const T* v,
                                        const Rs* ustar, T* u) const {
  // The geodesic ODE du/ds = (1 + eps) R^-1 w(s, u), w = dN[e] a + dh[x] - N v
  // (= -N (df2/dx x + v)), from u(0) = u* along q = qr + s e, qd = qrd + s ed:
  // the integral (24) of the gains (16) and (21), docs/method.md §5.1-§5.3.
  // N: the number of degrees of freedom when known at compile time (loops
  // unroll, the scratch is local), else Eigen::Dynamic (the workspace's).
  const Plant& p = *plant_;
  const int n = N == Eigen::Dynamic ? p.dof() : N;
  const double c = 1.0 + eps_;
  const Model& model = p.model();
  ModelData& data = *ws.data;
  const double* theta = p.theta().data();
  const bool R_identity = p.R_is_identity();
  const Mat& R = p.R();
  const Mat& R_inv = p.R_inv();
  const int ng = geodesic_.steps;
  const GeodesicRule rule = geodesic_.rule;
  const auto run = [&](auto& g) {
    auto &q = g.q, &qd = g.qd, &Ru = g.Ru, &w = g.w, &uj = g.u, &tmp = g.tmp;
    auto &k1 = g.k1, &k2 = g.k2, &k3 = g.k3, &k4 = g.k4;
    using Vn = std::remove_reference_t<decltype(q)>;
    for (int i = 0; i < n; ++i) uj[i] = T(ustar[i]);
    const auto node = [&](double s, const Vn& uin, Vn& du) {
      for (int i = 0; i < n; ++i) {
        q[i] = qr[i] + s * e[i];
        qd[i] = qrd[i] + s * ed[i];
      }
      if (R_identity) {
        Ru = uin;
      } else {
        for (int i = 0; i < n; ++i) {
          T r(0.0);
          for (int j = 0; j < n; ++j) r += R(i, j) * uin[j];
          Ru[i] = r;
        }
      }
      bool ok;
      if constexpr (std::is_same_v<T, double>) {
        ok = model.incremental_kernel(data, theta, q.data(), qd.data(), e, ed, Ru.data(), v, w.data());
      } else if constexpr (std::is_same_v<T, Dual>) {
        ok = model.incremental_kernel_dual(data, theta, q.data(), qd.data(), e, ed, Ru.data(), v, w.data());
      } else {
        ok = model.incremental_kernel_interval(theta, q.data(), qd.data(), e, ed, Ru.data(), v, w.data());
      }
      if (!ok) w.setConstant(T(std::numeric_limits<double>::quiet_NaN()));
      if (R_identity) {
        for (int i = 0; i < n; ++i) du[i] = c * w[i];
      } else {
        for (int i = 0; i < n; ++i) {
          T r(0.0);
          for (int j = 0; j < n; ++j) r += R_inv(i, j) * w[j];
          du[i] = c * r;
        }
      }
    };
    const double hs = 1.0 / ng;
    for (int j = 0; j < ng; ++j) {
      const double s = j * hs;
      switch (rule) {
        case GeodesicRule::kEuler:
          node(s, uj, k1);
          for (int i = 0; i < n; ++i) uj[i] += hs * k1[i];
          break;
        case GeodesicRule::kMidpoint:
          node(s, uj, k1);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + (0.5 * hs) * k1[i];
          node(s + 0.5 * hs, tmp, k2);
          for (int i = 0; i < n; ++i) uj[i] += hs * k2[i];
          break;
        case GeodesicRule::kRk4:
          node(s, uj, k1);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + (0.5 * hs) * k1[i];
          node(s + 0.5 * hs, tmp, k2);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + (0.5 * hs) * k2[i];
          node(s + 0.5 * hs, tmp, k3);
          for (int i = 0; i < n; ++i) tmp[i] = uj[i] + hs * k3[i];
          node(s + hs, tmp, k4);
          for (int i = 0; i < n; ++i) uj[i] += (hs / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
          break;
      }
    }
    for (int i = 0; i < n; ++i) u[i] = uj[i];
  };
  if constexpr (N != Eigen::Dynamic) {
    GeodesicScratch<T, N> local(N);
    run(local);
  } else if constexpr (std::is_same_v<T, double>) {
    run(ws.geodesic);
  } else if constexpr (std::is_same_v<T, Dual>) {
    run(ws.geodesic_dual);
  } else {
    GeodesicScratch<T> local(n);  // intervals: a proof's path, which may allocate
    run(local);
  }
}

template <class T, class Rs>
void IncrementalController::integrate(Workspace& ws, const Rs* qr, const Rs* qrd, const T* e, const T* ed, const T* v,
                                      const Rs* ustar, T* u) const {
  switch (plant_->dof()) {
    case 1:
      return integrate_n<T, Rs, 1>(ws, qr, qrd, e, ed, v, ustar, u);
    case 2:
      return integrate_n<T, Rs, 2>(ws, qr, qrd, e, ed, v, ustar, u);
    case 3:
      return integrate_n<T, Rs, 3>(ws, qr, qrd, e, ed, v, ustar, u);
    default:
      return integrate_n<T, Rs, Eigen::Dynamic>(ws, qr, qrd, e, ed, v, ustar, u);
  }
}

void IncrementalController::target_input(const ReferenceSample& ref, Workspace& w) const {
  // u* = ID(qr, qrd, qrdd): the start of the geodesic (the target solution).
  const Plant& p = *plant_;
  p.model().inertia_bias(*w.data, p.theta(), ref.qr, ref.qrd, w.Nm, w.h);
  const Eigen::Index n = w.h.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    double ti = w.h[i];
    for (Eigen::Index j = 0; j < n; ++j) ti += w.Nm(i, j) * ref.qrdd[j];
    w.tmp[i] = ti;
  }
  if (p.R_is_identity()) {
    w.ustar = w.tmp;
  } else {
    w.ustar.noalias() = p.R_inv() * w.tmp;
  }
}

ControllerTraits IncrementalController::incremental_traits(PaperCondition condition) const {
  ControllerTraits t;
  t.type = type();
  t.eps = eps_;
  t.condition = condition;
  t.geodesic = true;
  t.geodesic_steps = geodesic_.steps;
  t.geodesic_rule = to_string(geodesic_.rule);
  t.parameters = {{"eps", Mat::Constant(1, 1, eps_), {}},
                  {"geodesic.steps", Mat::Constant(1, 1, geodesic_.steps), {}},
                  {"geodesic.rule", Mat(), t.geodesic_rule}};
  return t;
}

bool IncrementalController::incremental_gain(CVecRef q, CVecRef qd, CVecRef u, Mat& K) const {
  K = gain(q, qd, u);
  return true;
}

template <class T>
bool IncrementalController::model_geodesic(Workspace& w, const ReferenceSample& ref, const T* e, const T* ed,
                                           const T* v, T* u) const {
  const Plant& p = *plant_;
  GeodesicIntegral<T> g;
  g.theta = p.theta().data();
  g.qr = ref.qr.data();
  g.qrd = ref.qrd.data();
  g.qrdd = ref.qrdd.data();
  g.e = e;
  g.ed = ed;
  g.v = v;
  if (!p.R_is_identity()) {
    g.R = p.R().data();
    g.R_inv = p.R_inv().data();
  }
  g.gain = 1.0 + eps_;
  g.steps = geodesic_.steps;
  g.rule = geodesic_.rule;
  if constexpr (std::is_same_v<T, double>) {
    return p.model().incremental_geodesic(*w.data, g, u);
  } else if constexpr (std::is_same_v<T, DualN<4>>) {
    return p.model().incremental_geodesic_dual4(*w.data, g, u);
  } else {
    return p.model().incremental_geodesic_dual(*w.data, g, u);
  }
}

void IncrementalController::compute(double, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& wsb,
                                    VecRef u) const {
  auto& w = workspace_cast<Workspace>(wsb, "cbr_direct/cbr_dual");
  const Eigen::Index n = w.e.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    w.e[i] = q[i] - ref.qr[i];
    w.ed[i] = qd[i] - ref.qrd[i];
  }
  gain_term(w.e, w.ed, w.v);
  // The model's own geodesic (u* from its first node, shared sines and
  // cosines), else the loop over its node kernel.
  if (!model_geodesic<double>(w, ref, w.e.data(), w.ed.data(), w.v.data(), w.uj.data())) {
    target_input(ref, w);
    integrate<double>(w, ref.qr.data(), ref.qrd.data(), w.e.data(), w.ed.data(), w.v.data(), w.ustar.data(),
                      w.uj.data());
  }
  for (Eigen::Index i = 0; i < n; ++i) u[i] = w.uj[i];
}

bool IncrementalController::input_jacobian(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref,
                                           ControllerWorkspace& wsb, VecRef u, MatRef du_dq, MatRef du_dqd) const {
  if (!plant_->model().has_dual_kernel()) return Controller::input_jacobian(t, q, qd, ref, wsb, u, du_dq, du_dqd);
  auto& w = workspace_cast<Workspace>(wsb, "cbr_direct/cbr_dual");
  const int n = dof();
  w.e = q - ref.qr;
  w.ed = qd - ref.qrd;
  gain_term(w.e, w.ed, w.v);
  if (n == 2) {
    // All four directions of x in one pass (vector mode, DualN<4>): the same
    // numbers as the four passes below, each value computed once.
    using D4 = DualN<4>;
    D4 e4[2], ed4[2], v4[2], u4[2];
    for (int i = 0; i < 2; ++i) {
      e4[i] = D4(w.e[i]);
      ed4[i] = D4(w.ed[i]);
      v4[i] = D4(w.v[i]);
    }
    for (int k = 0; k < 4; ++k) {
      w.de.setZero();
      w.ded.setZero();
      (k < 2 ? w.de[k] : w.ded[k - 2]) = 1.0;
      gain_term(w.de, w.ded, w.dv);
      for (int i = 0; i < 2; ++i) {
        e4[i].d.c[k] = w.de[i];
        ed4[i].d.c[k] = w.ded[i];
        v4[i].d.c[k] = w.dv[i];
      }
    }
    if (model_geodesic<D4>(w, ref, e4, ed4, v4, u4)) {
      for (int i = 0; i < 2; ++i) {
        u[i] = u4[i].v;
        for (int k = 0; k < 2; ++k) {
          du_dq(i, k) = u4[i].d.c[k];
          du_dqd(i, k) = u4[i].d.c[k + 2];
        }
      }
      return true;
    }
  }
  bool in_model = true;  // the model's own geodesic (model_geodesic), else the loop over its kernel
  // One forward-mode pass per direction of x = [e; ed]: v is linear in x, so
  // its derivative along a unit direction is v(direction) itself.
  for (int k = 0; k < 2 * n; ++k) {
    w.de.setZero();
    w.ded.setZero();
    (k < n ? w.de[k] : w.ded[k - n]) = 1.0;
    gain_term(w.de, w.ded, w.dv);
    for (int i = 0; i < n; ++i) {
      w.e_dual[i] = Dual(w.e[i], w.de[i]);
      w.ed_dual[i] = Dual(w.ed[i], w.ded[i]);
      w.v_dual[i] = Dual(w.v[i], w.dv[i]);
    }
    if (in_model)
      in_model = model_geodesic<Dual>(w, ref, w.e_dual.data(), w.ed_dual.data(), w.v_dual.data(), w.u_dual.data());
    if (!in_model) {
      if (k == 0) target_input(ref, w);
      integrate<Dual>(w, ref.qr.data(), ref.qrd.data(), w.e_dual.data(), w.ed_dual.data(), w.v_dual.data(),
                      w.ustar.data(), w.u_dual.data());
    }
    for (int i = 0; i < n; ++i) (k < n ? du_dq(i, k) : du_dqd(i, k - n)) = w.u_dual[i].d;
    if (k == 0)
      for (int i = 0; i < n; ++i) u[i] = w.u_dual[i].v;
  }
  return true;
}

bool IncrementalController::input_jacobian_interval(const IVec& qr, const IVec& qrd, const IVec& qrdd, const IVec& e,
                                                    const IVec& ed, IVec& u, IMat& du_de, IMat& du_ded) const {
  using DI = DualT<Interval>;
  const Plant& p = *plant_;
  if (!p.model().has_interval_extension()) return false;
  const int n = dof();
  // v = Gx [e; ed]: gain_term is linear in (e, ed), so its matrix is its value
  // at the unit directions, applied to the box with interval arithmetic.
  Mat Gx(n, 2 * n);
  Vec unit = Vec::Zero(2 * n), col(n);
  for (int k = 0; k < 2 * n; ++k) {
    unit.setZero();
    unit[k] = 1.0;
    gain_term(unit.head(n), unit.tail(n), col);
    Gx.col(k) = col;
  }
  IVec v(n);
  for (int i = 0; i < n; ++i) {
    Interval vi(0.0);
    for (int k = 0; k < n; ++k) vi += Gx(i, k) * e[k] + Gx(i, n + k) * ed[k];
    v[i] = vi;
  }
  // u* = ID(qr, qrd, qrdd) over the reference box.
  IVec ustar;
  if (!p.enclose_inverse_dynamics(qr, qrd, qrdd, ustar)) return false;
  Workspace ws(p);
  Eigen::Matrix<DI, Eigen::Dynamic, 1> ex(n), edx(n), vx(n), ux(n);
  u.resize(n);
  du_de.resize(n, n);
  du_ded.resize(n, n);
  for (int k = 0; k < 2 * n; ++k) {
    for (int i = 0; i < n; ++i) {
      ex[i] = DI(e[i], Interval(k == i ? 1.0 : 0.0));
      edx[i] = DI(ed[i], Interval(k == n + i ? 1.0 : 0.0));
      vx[i] = DI(v[i], Interval(Gx(i, k)));
    }
    integrate<DI, Interval>(ws, qr.data(), qrd.data(), ex.data(), edx.data(), vx.data(), ustar.data(), ux.data());
    for (int i = 0; i < n; ++i) {
      if (!ux[i].v.is_finite() || !ux[i].d.is_finite()) return false;
      (k < n ? du_de(i, k) : du_ded(i, k - n)) = ux[i].d;
      if (k == 0) u[i] = ux[i].v;
    }
  }
  return true;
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

ControllerTraits CbrDirect::traits() const {
  ControllerTraits t = incremental_traits(PaperCondition::kDirect);
  t.parameters.insert(t.parameters.begin(), {{"J", J_, {}}, {"P", P_, {}}});
  return t;
}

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
  // v = c1 z1 + (T + c2 I) z2 with z = W^-1 x, W^-1 = [[w22, -w12], [-w12, w11]] / det
  // (scalar blocks), c1 = 2 w22 + beta w12, c2 = beta w22 / 2. Plain loops: no
  // temporaries (the control step must not allocate).
  const double det = W_.w11 * W_.w22 - W_.w12 * W_.w12;
  const double c1 = 2.0 * W_.w22 + beta_ * W_.w12;
  const double c2 = 0.5 * beta_ * W_.w22;
  const Eigen::Index n = e.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double z1 = (W_.w22 * e[i] - W_.w12 * ed[i]) / det;
    const double z2 = (-W_.w12 * e[i] + W_.w11 * ed[i]) / det;
    v[i] = c1 * z1 + c2 * z2;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    double ti = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) ti += T_(i, j) * (-W_.w12 * e[j] + W_.w11 * ed[j]) / det;
    v[i] += ti;
  }
}

Mat CbrDual::W_matrix() const {
  const int n = dof();
  Mat W(2 * n, 2 * n);
  const Mat I = Mat::Identity(n, n);
  W << W_.w11 * I, W_.w12 * I, W_.w12 * I, W_.w22 * I;
  return W;
}

ControllerTraits CbrDual::traits() const {
  ControllerTraits t = incremental_traits(PaperCondition::kDual);
  t.dual_metric = W_matrix();
  t.dual_beta = beta_;
  t.parameters.insert(
      t.parameters.begin(),
      {{"W", Mat{{W_.w11, W_.w12}, {W_.w12, W_.w22}}, {}}, {"beta", Mat::Constant(1, 1, beta_), {}}, {"T", T_, {}}});
  return t;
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

CbrLinear::Workspace::Workspace(const Plant& plant)
    : data(plant.model().make_data()),
      e(plant.dof()),
      ed(plant.dof()),
      ustar(plant.dof()),
      h(plant.dof()),
      tmp(plant.dof()),
      N(plant.dof(), plant.dof()) {}

CbrLinear::CbrLinear(std::shared_ptr<const Plant> nominal, Mat J, Mat P, Mat Ph, double eps)
    : plant_(std::move(nominal)), J_(std::move(J)), P_(std::move(P)), Ph_(std::move(Ph)), eps_(eps) {
  const int n = plant_->dof();
  check_spd(J_, n, "J");
  check_spd(P_, n, "P");
  if (Ph_.rows() != n || Ph_.cols() != n || !Ph_.allFinite())
    throw_usage("Ph: must be a finite " + std::to_string(n) + " x " + std::to_string(n) + " matrix");
  check_eps(eps_, "eps");
}

std::unique_ptr<ControllerWorkspace> CbrLinear::make_workspace() const { return std::make_unique<Workspace>(*plant_); }

void CbrLinear::compute(double, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& wsb,
                        VecRef u) const {
  auto& w = workspace_cast<Workspace>(wsb, "cbr_linear");
  const Plant& p = *plant_;
  w.e = q - ref.qr;
  w.ed = qd - ref.qrd;
  p.model().inertia_bias(*w.data, p.theta(), ref.qr, ref.qrd, w.N, w.h);
  // u* + K x = R^-1 (N qrdd + h + (1 + eps) N (-J e - (Ph + P) ed)). Plain
  // loops: for small n they beat Eigen's dynamic-size GEMV kernels (as in
  // CbrDirect::gain_term).
  const Eigen::Index n = w.e.size();
  const double c = 1.0 + eps_;
  for (Eigen::Index i = 0; i < n; ++i) {
    double vi = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) vi += J_(i, j) * w.e[j] + (P_(i, j) + Ph_(i, j)) * w.ed[j];
    w.tmp[i] = ref.qrdd[i] - c * vi;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    double ui = w.h[i];
    for (Eigen::Index j = 0; j < n; ++j) ui += w.N(i, j) * w.tmp[j];
    w.ustar[i] = ui;
  }
  if (p.R_is_identity()) {
    u = w.ustar;
  } else {
    u.noalias() = p.R_inv() * w.ustar;
  }
}

ControllerTraits CbrLinear::traits() const {
  ControllerTraits t;
  t.type = type();
  t.eps = eps_;
  t.condition = PaperCondition::kLinear;
  t.parameters = {{"J", J_, {}}, {"P", P_, {}}, {"Ph", Ph_, {}}, {"eps", Mat::Constant(1, 1, eps_), {}}};
  return t;
}

bool CbrLinear::incremental_gain(CVecRef q, CVecRef, CVecRef, Mat& K) const {
  K = gain(q);
  return true;
}

bool CbrLinear::input_jacobian_interval(const IVec& qr, const IVec& qrd, const IVec& qrdd, const IVec& e,
                                        const IVec& ed, IVec& u, IMat& du_de, IMat& du_ded) const {
  const Plant& p = *plant_;
  const int n = dof();
  IMat N;
  IVec h;
  if (!p.enclose_inertia_bias(qr, qrd, N, h)) return false;
  const double c = 1.0 + eps_;
  const Mat PPh = P_ + Ph_;
  IVec a(n), r(n);  // a = qrdd - c (J e + (P + Ph) ed); r = N a + h
  for (int i = 0; i < n; ++i) {
    Interval vi(0.0);
    for (int j = 0; j < n; ++j) vi += J_(i, j) * e[j] + PPh(i, j) * ed[j];
    a[i] = qrdd[i] - c * vi;
  }
  IMat NJ(n, n), NP(n, n);  // N J, N (P + Ph)
  for (int i = 0; i < n; ++i) {
    Interval ri = h[i];
    for (int j = 0; j < n; ++j) ri += N(i, j) * a[j];
    r[i] = ri;
    for (int k = 0; k < n; ++k) {
      Interval s1(0.0), s2(0.0);
      for (int j = 0; j < n; ++j) s1 += N(i, j) * J_(j, k), s2 += N(i, j) * PPh(j, k);
      NJ(i, k) = s1;
      NP(i, k) = s2;
    }
  }
  u.resize(n);
  du_de.resize(n, n);
  du_ded.resize(n, n);
  const Mat& Ri = p.R_inv();
  for (int i = 0; i < n; ++i) {
    Interval ui(0.0);
    for (int j = 0; j < n; ++j) ui += Ri(i, j) * r[j];
    u[i] = ui;
    for (int k = 0; k < n; ++k) {
      Interval d1(0.0), d2(0.0);
      for (int j = 0; j < n; ++j) d1 += Ri(i, j) * NJ(j, k), d2 += Ri(i, j) * NP(j, k);
      du_de(i, k) = -c * d1;
      du_ded(i, k) = -c * d2;
    }
  }
  for (int i = 0; i < n; ++i)
    if (!u[i].is_finite()) return false;
  return true;
}

Mat CbrLinear::gain(CVecRef qr) const {
  const int n = dof();
  Mat K(n, 2 * n);
  K.leftCols(n) = -J_;
  K.rightCols(n) = -Ph_ - P_;
  return (1.0 + eps_) * plant_->R_inv() * plant_->N(qr) * K;
}

}  // namespace contrail
