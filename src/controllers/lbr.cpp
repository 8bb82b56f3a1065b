#include "contrail/controllers/lbr.hpp"

#include <cmath>
#include <sstream>

#include "contrail/controllers/cbr.hpp"
#include "contrail/core/error.hpp"

namespace contrail {

LbrController::Workspace::Workspace(const Plant& plant, const UncertaintySet& s)
    : data(plant.model().make_data()),
      e(plant.dof()),
      ed(plant.dof()),
      beta(plant.dof()),
      b(plant.dof()),
      p1(plant.dof()),
      h(plant.dof()),
      Pib(plant.dof()),
      mu(plant.dof()),
      tmp(plant.dof()),
      theta(plant.theta().size()),
      hv(plant.dof()),
      phi(plant.dof()),
      N(plant.dof(), plant.dof()),
      Nv(plant.dof(), plant.dof()),
      llt(plant.dof()),
      set(s) {}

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

double LbrController::rho_of(double t, CVecRef qd, Workspace& w) const {
  if (!bound_.automatic) {
    const double s = qd.norm();
    double r = 0.0, pw = 1.0;
    for (double c : bound_.coefficients) {
      r += c * pw;
      pw *= s;
    }
    return r;
  }
  // max over the vertices of ||P (N_v^-1 (p1 - h_v) - b)||, with q = w.tmp.
  const Model& m = plant_->model();
  double worst = 0.0;
  const long nv = w.set.vertex_count();
  w.set.vertex(0, t, w.theta);  // the parameters given as functions of t: evaluated once per call
  for (long k = 0; k < nv; ++k) {
    w.set.set_vertex(k, w.theta);
    m.inertia_bias(*w.data, w.theta, w.tmp, qd, w.Nv, w.hv);
    w.llt.compute(w.Nv);
    w.phi = w.p1 - w.hv;
    w.llt.solveInPlace(w.phi);
    w.phi -= w.b;
    w.hv.noalias() = g_.P * w.phi;
    worst = std::max(worst, w.hv.norm());
  }
  return bound_.safety_factor * worst + bound_.disturbance;
}

double LbrController::rho(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, Workspace& w) const {
  const Plant& p = *plant_;
  w.e = q - ref.qr;
  w.ed = qd - ref.qrd;
  w.b = ref.qrdd - g_.lambda * w.ed;
  p.model().inertia_bias(*w.data, p.theta(), q, qd, w.N, w.h);
  w.p1 = w.h;
  w.p1.noalias() += w.N * w.b;
  w.tmp = q;
  return rho_of(t, qd, w);
}

void LbrController::compute(double t, CVecRef q, CVecRef qd, const ReferenceSample& ref, ControllerWorkspace& wsb,
                            VecRef u) const {
  auto& w = workspace_cast<Workspace>(wsb, "lbr");
  const double r = rho(t, q, qd, ref, w);  // sets e, ed, b, N, h, p1
  w.beta = w.ed + g_.lambda * w.e;
  w.mu = r * w.beta;
  const double mun = w.mu.norm();
  const double gamma = 1.0 / ((1.0 + g_.rho_E) * std::max(mun, g_.eps_h));
  // p1 + p2 + p3 = p1 - N P^-1 (kappa beta + gamma rho mu)
  w.tmp = g_.kappa * w.beta + (gamma * r) * w.mu;
  w.Pib.noalias() = Pinv_ * w.tmp;
  w.p1.noalias() -= w.N * w.Pib;
  if (plant_->R_is_identity()) {
    u = w.p1;
  } else {
    u.noalias() = plant_->R_inv() * w.p1;
  }
}

}  // namespace contrail
