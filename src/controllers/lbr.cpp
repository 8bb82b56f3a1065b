#include "contrail/controllers/lbr.hpp"

#include <cmath>
#include <sstream>
#include <type_traits>

#include "contrail/controllers/cbr.hpp"
#include "contrail/core/error.hpp"

namespace contrail {

template <class T>
LbrController::Scratch<T>::Scratch(int n) {
  for (auto* x : {&q, &qd, &e, &ed, &beta, &b, &p1, &h, &hv, &phi, &mu, &tv, &Pt, &u}) x->resize(n);
  N.resize(n, n);
  Nv.resize(n, n);
}

LbrController::Workspace::Workspace(const Plant& plant, const UncertaintySet& s)
    : data(plant.model().make_data()),
      theta(plant.theta().size()),
      qv(plant.dof()),
      qdv(plant.dof()),
      dq(plant.dof()),
      dqd(plant.dof()),
      hval(plant.dof()),
      dh(plant.dof()),
      Nval(plant.dof(), plant.dof()),
      dN(plant.dof(), plant.dof()),
      plain(plant.dof()),
      dual(plant.dof()),
      dual4(plant.dof()),
      set(s) {
  // Vector mode when the model evaluates over DualN<4> (a probe at q = qd = 0).
  if (plant.dof() == 2) {
    const DualN<4> zero[2] = {};
    DualN<4> N[4], h[2];
    vector_mode = plant.model().inertia_bias_dual4(*data, plant.theta(), zero, zero, N, h);
  }
}

LbrController::LbrController(std::shared_ptr<const Plant> nominal, LbrGains gains, LbrBound bound, UncertaintySet set)
    : plant_(std::move(nominal)), g_(std::move(gains)), bound_(std::move(bound)), set_(std::move(set)) {
  const int n = plant_->dof();
  auto positive = [](double v, const char* key) {
    if (!std::isfinite(v) || !(v > 0.0)) {
      std::ostringstream os;
      os << key << ": must be > 0 (got " << v << ")";
      throw_usage(os.str());
    }
  };
  positive(g_.lambda, "lambda");
  positive(g_.kappa, "kappa");
  positive(g_.eps_h, "eps_h");
  if (!std::isfinite(g_.rho_E) || !(g_.rho_E > -1.0)) {
    std::ostringstream os;
    os << "rho_E: must be > -1 (got " << g_.rho_E << ")";
    throw_usage(os.str());
  }
  if (g_.P.size() == 0) g_.P = Mat::Identity(n, n);
  check_spd(g_.P, n, "P");
  Pinv_ = g_.P.inverse();
  if (bound_.automatic) {
    if (set_.empty())
      throw_usage("rho: 'auto' needs a declared uncertainty set (add an 'uncertainty' section to the scenario)");
    if (!std::isfinite(bound_.safety_factor) || !(bound_.safety_factor >= 1.0))
      throw_usage("rho.safety_factor: must be >= 1 (got " + std::to_string(bound_.safety_factor) + ")");
    if (!std::isfinite(bound_.disturbance) || bound_.disturbance < 0.0) throw_usage("rho.disturbance: must be >= 0");
  } else {
    if (bound_.coefficients.empty()) throw_usage("rho.coefficients: must not be empty");
    for (double c : bound_.coefficients)
      if (!std::isfinite(c) || c < 0.0) throw_usage("rho.coefficients: must be finite and >= 0");
  }
}

std::unique_ptr<ControllerWorkspace> LbrController::make_workspace() const {
  return std::make_unique<Workspace>(*plant_, set_);
}

ControllerTraits LbrController::traits() const {
  ControllerTraits t;
  t.type = type();
  t.ultimate_bound = ultimate_bound();
  const auto scalar = [](double v) { return Mat::Constant(1, 1, v); };
  t.parameters = {{"lambda", scalar(g_.lambda), {}},
                  {"kappa", scalar(g_.kappa), {}},
                  {"P", g_.P, {}},
                  {"rho_E", scalar(g_.rho_E), {}},
                  {"eps_h", scalar(g_.eps_h), {}}};
  if (bound_.automatic) {
    t.parameters.push_back({"rho", Mat(), "auto"});
    t.parameters.push_back({"rho_safety_factor", scalar(bound_.safety_factor), {}});
    t.parameters.push_back({"rho_disturbance", scalar(bound_.disturbance), {}});
  } else {
    t.parameters.push_back(
        {"rho", Eigen::Map<const Mat>(bound_.coefficients.data(), 1, Eigen::Index(bound_.coefficients.size())), {}});
  }
  return t;
}

double LbrController::ultimate_bound() const {
  Eigen::SelfAdjointEigenSolver<Mat> es(g_.P, Eigen::EigenvaluesOnly);
  const double r2 = g_.eps_h / (4.0 * g_.kappa * (1.0 + g_.rho_E));
  return std::sqrt(es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff() * r2);
}

namespace {

template <class T>
using VecT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <class T>
using MatT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

/// ||x||, with derivative 0 at x = 0 (where the norm has none).
template <class T>
T norm_of(const VecT<T>& x) {
  using std::sqrt;
  T ss(0.0);
  for (Eigen::Index i = 0; i < x.size(); ++i) ss += x[i] * x[i];
  return value(ss) > 0.0 ? sqrt(ss) : T(0.0);
}

/// Solves N y = r in place (N overwritten by its Cholesky factor); false if N
/// is not positive definite. Plain loops: small n, no allocation.
template <class T>
bool spd_solve(MatT<T>& N, VecT<T>& r) {
  using std::sqrt;
  const Eigen::Index n = r.size();
  for (Eigen::Index j = 0; j < n; ++j) {
    T d = N(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= N(j, k) * N(j, k);
    if (!(value(d) > 0.0)) return false;
    N(j, j) = sqrt(d);
    for (Eigen::Index i = j + 1; i < n; ++i) {
      T sij = N(i, j);
      for (Eigen::Index k = 0; k < j; ++k) sij -= N(i, k) * N(j, k);
      N(i, j) = sij / N(j, j);
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index k = 0; k < i; ++k) r[i] -= N(i, k) * r[k];
    r[i] = r[i] / N(i, i);
  }
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    for (Eigen::Index k = i + 1; k < n; ++k) r[i] -= N(k, i) * r[k];
    r[i] = r[i] / N(i, i);
  }
  return true;
}

}  // namespace

template <class T>
void LbrController::model_eval(CVecRef theta, Workspace& w, Scratch<T>& s, MatT<T>& N, VecT<T>& h) const {
  const Model& m = plant_->model();
  if constexpr (std::is_same_v<T, double>) {
    m.inertia_bias(*w.data, theta, s.q, s.qd, N, h);
  } else if constexpr (std::is_same_v<T, DualN<4>>) {
    m.inertia_bias_dual4(*w.data, theta, s.q.data(), s.qd.data(), N.data(), h.data());  // w.vector_mode: n = 2
  } else {
    // N, h and their exact derivatives along the direction (w.dq, w.dqd) at (w.qv, w.qdv).
    m.inertia_bias_jvp(*w.data, theta, w.qv, w.qdv, w.dq, w.dqd, w.Nval, w.hval, w.dN, w.dh);
    const Eigen::Index n = h.size();
    for (Eigen::Index j = 0; j < n; ++j) {
      h[j] = Dual(w.hval[j], w.dh[j]);
      for (Eigen::Index i = 0; i < n; ++i) N(i, j) = Dual(w.Nval(i, j), w.dN(i, j));
    }
  }
}

template <class T>
T LbrController::evaluate(double t, const ReferenceSample& ref, Workspace& w, Scratch<T>& s, T* u,
                          bool rho_only) const {
  // docs/method.md §8, the file comment of lbr.hpp: beta_s, b, p1, rho, mu,
  // gamma, u = R^-1 (p1 + p2 + p3). Plain loops (small n, no allocation).
  const Eigen::Index n = s.q.size();
  const double lambda = g_.lambda;
  for (Eigen::Index i = 0; i < n; ++i) {
    s.e[i] = s.q[i] - ref.qr[i];
    s.ed[i] = s.qd[i] - ref.qrd[i];
    s.b[i] = ref.qrdd[i] - lambda * s.ed[i];
  }
  model_eval<T>(plant_->theta(), w, s, s.N, s.h);
  for (Eigen::Index i = 0; i < n; ++i) {
    T pi = s.h[i];
    for (Eigen::Index j = 0; j < n; ++j) pi += s.N(i, j) * s.b[j];
    s.p1[i] = pi;
  }
  // rho: a polynomial in ||qd||, or the maximum over the vertices of
  // ||P (N_v^-1 (p1 - h_v) - b)|| (a vertex where N_v is not positive
  // definite does not count).
  T r(0.0);
  if (!bound_.automatic) {
    const T sn = norm_of<T>(s.qd);
    T pw(1.0);
    for (double c : bound_.coefficients) {
      r += c * pw;
      pw *= sn;
    }
  } else {
    T worst(0.0);
    const long nv = w.set.vertex_count();
    w.set.vertex(0, t, w.theta);  // the parameters given as functions of t: evaluated once per call
    for (long k = 0; k < nv; ++k) {
      w.set.set_vertex(k, w.theta);
      model_eval<T>(w.theta, w, s, s.Nv, s.hv);
      for (Eigen::Index i = 0; i < n; ++i) s.phi[i] = s.p1[i] - s.hv[i];
      if (!spd_solve<T>(s.Nv, s.phi)) continue;
      for (Eigen::Index i = 0; i < n; ++i) s.phi[i] -= s.b[i];
      for (Eigen::Index i = 0; i < n; ++i) {
        T pi(0.0);
        for (Eigen::Index j = 0; j < n; ++j) pi += g_.P(i, j) * s.phi[j];
        s.Pt[i] = pi;
      }
      const T nk = norm_of<T>(s.Pt);
      if (value(worst) < value(nk)) worst = nk;
    }
    r = bound_.safety_factor * worst + bound_.disturbance;
  }
  if (rho_only) return r;
  for (Eigen::Index i = 0; i < n; ++i) {
    s.beta[i] = s.ed[i] + lambda * s.e[i];
    s.mu[i] = r * s.beta[i];
  }
  const T mun = norm_of<T>(s.mu);
  const T den = value(mun) < g_.eps_h ? T(g_.eps_h) : mun;  // max(||mu||, eps_h)
  const T gamma = 1.0 / ((1.0 + g_.rho_E) * den);
  // p1 + p2 + p3 = p1 - N P^-1 (kappa beta + gamma rho mu)
  const T gr = gamma * r;
  for (Eigen::Index i = 0; i < n; ++i) s.tv[i] = g_.kappa * s.beta[i] + gr * s.mu[i];
  for (Eigen::Index i = 0; i < n; ++i) {
    T pi(0.0);
    for (Eigen::Index j = 0; j < n; ++j) pi += Pinv_(i, j) * s.tv[j];
    s.Pt[i] = pi;
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    T pi = s.p1[i];
    for (Eigen::Index j = 0; j < n; ++j) pi -= s.N(i, j) * s.Pt[j];
    s.phi[i] = pi;
  }
  if (plant_->R_is_identity()) {
    for (Eigen::Index i = 0; i < n; ++i) u[i] = s.phi[i];
  } else {
    const Mat& Ri = plant_->R_inv();
    for (Eigen::Index i = 0; i < n; ++i) {
      T ui(0.0);
      for (Eigen::Index j = 0; j < n; ++j) ui += Ri(i, j) * s.phi[j];
      u[i] = ui;
    }
  }
  return r;
}

double LbrController::rho(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, Workspace& w) const {
  w.plain.q = q;
  w.plain.qd = qd;
  return evaluate<double>(t, ref, w, w.plain, nullptr, true);
}

void LbrController::compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& wsb,
                            VecRef u) const {
  auto& w = workspace_cast<Workspace>(wsb, "lbr");
  w.plain.q = q;
  w.plain.qd = qd;
  evaluate<double>(t, ref, w, w.plain, u.data());
}

bool LbrController::input_jacobian(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref,
                                   ControllerWorkspace& wsb, VecRef u, MatRef du_dq, MatRef du_dqd) const {
  auto& w = workspace_cast<Workspace>(wsb, "lbr");
  const Eigen::Index n = q.size();
  if (w.vector_mode) {
    // One pass over DualN<4>: direction k seeds q_k (k < 2) or qd_(k-2).
    using D4 = DualN<4>;
    Scratch<D4>& s = w.dual4;
    for (int i = 0; i < 2; ++i) {
      Tangent<4> tq, tqd;
      tq.c[i] = 1.0;
      tqd.c[2 + i] = 1.0;
      s.q[i] = D4(q[i], tq);
      s.qd[i] = D4(qd[i], tqd);
    }
    evaluate<D4>(t, ref, w, s, s.u.data());
    for (int i = 0; i < 2; ++i) {
      u[i] = s.u[i].v;
      for (int k = 0; k < 2; ++k) {
        du_dq(i, k) = s.u[i].d.c[k];
        du_dqd(i, k) = s.u[i].d.c[2 + k];
      }
    }
    return u.allFinite() && du_dq.allFinite() && du_dqd.allFinite();
  }
  w.qv = q;
  w.qdv = qd;
  Scratch<Dual>& s = w.dual;
  for (Eigen::Index k = 0; k < 2 * n; ++k) {
    w.dq.setZero();
    w.dqd.setZero();
    (k < n ? w.dq[k] : w.dqd[k - n]) = 1.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      s.q[i] = Dual(q[i], w.dq[i]);
      s.qd[i] = Dual(qd[i], w.dqd[i]);
    }
    evaluate<Dual>(t, ref, w, s, s.u.data());
    for (Eigen::Index i = 0; i < n; ++i) (k < n ? du_dq(i, k) : du_dqd(i, k - n)) = s.u[i].d;
    if (k == 0)
      for (Eigen::Index i = 0; i < n; ++i) u[i] = s.u[i].v;
  }
  return u.allFinite() && du_dq.allFinite() && du_dqd.allFinite();
}

}  // namespace contrail
