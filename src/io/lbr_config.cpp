// The `lbr` controller type of scenario files (docs/method.md §8):
//
//   - name: lbr
//     type: lbr
//     lambda: 5          # servo-constraint rate [1/s]
//     kappa: 20
//     P: 1               # scalar, diagonal or full SPD matrix
//     rho_E: -0.3        # > -1
//     eps_h: 0.05        # > 0
//     rho: auto          # or a list of polynomial coefficients [c0, c1, c2] in ||qd||
//     safety_factor: 1.2 # auto only, >= 1
//     rho_disturbance: 0 # auto only, added bound for the disturbance term
#include "contrail/controllers/lbr.hpp"
#include "contrail/io/scenario.hpp"
#include "io/builtin_types.hpp"

namespace contrail {

namespace {

std::shared_ptr<const Controller> build_lbr(const ConfigNode& node, const ControllerBuildContext& c) {
  const int n = c.nominal->dof();
  LbrGains g;
  auto positive = [&](const char* key, double fallback) {
    const double v = node.number_or(key, fallback);
    if (!(v > 0.0)) node.child(key).fail("must be > 0 (got " + std::to_string(v) + ")");
    return v;
  };
  g.lambda = positive("lambda", g.lambda);
  g.kappa = positive("kappa", g.kappa);
  g.eps_h = positive("eps_h", g.eps_h);
  g.rho_E = node.number_or("rho_E", g.rho_E);
  if (!(g.rho_E > -1.0)) node.child("rho_E").fail("must be > -1 (got " + std::to_string(g.rho_E) + ")");
  g.P = node.spd_matrix_or("P", n, 1.0);

  LbrBound b;
  const ConfigNode rho = node.child("rho");
  if (!rho.defined() || (rho.is_scalar() && rho.scalar() == "auto")) {
    b.automatic = true;
  } else if (rho.is_list()) {
    const Vec coeffs = rho.vector(-1);
    if (coeffs.size() == 0) rho.fail("must not be empty (expected auto or [c0, c1, ...])");
    for (Eigen::Index i = 0; i < coeffs.size(); ++i)
      if (coeffs[i] < 0.0) rho.fail("coefficients must be >= 0");
    b.coefficients.assign(coeffs.data(), coeffs.data() + coeffs.size());
  } else {
    rho.fail("expected 'auto' or a list of polynomial coefficients [c0, c1, ...] in ||qd||");
  }
  b.safety_factor = node.number_or("safety_factor", b.safety_factor);
  if (!(b.safety_factor >= 1.0)) node.child("safety_factor").fail("must be >= 1");
  b.disturbance = node.number_or("rho_disturbance", b.disturbance);
  if (!(b.disturbance >= 0.0)) node.child("rho_disturbance").fail("must be >= 0");

  UncertaintySet set;
  if (b.automatic) {
    if (c.uncertainty == nullptr || c.uncertainty->empty())
      node.child_or_self("rho").fail(
          "'auto' needs a declared uncertainty set (add an 'uncertainty' section to the scenario, or give "
          "polynomial coefficients)");
    node.with_path("uncertainty").wrap([&] { set = UncertaintySet(*c.model, c.nominal->theta(), *c.uncertainty); });
  }
  std::shared_ptr<const Controller> out;
  node.wrap([&] { out = std::make_shared<LbrController>(c.nominal, g, b, set); });
  return out;
}

}  // namespace

ControllerType lbr_controller_type() {
  return {"lbr",
          "LBR, the paper's Lyapunov-based baseline; docs/method.md §8",
          {"lambda", "kappa", "P", "rho_E", "eps_h", "rho", "safety_factor", "rho_disturbance"},
          build_lbr,
          // The gains `contrail tune` chooses (docs/tuning.md), log-scaled.
          {{"lambda", false, false, 0.05, 50.0, LbrGains{}.lambda, true},
           {"kappa", false, false, 0.1, 1e4, LbrGains{}.kappa, true},
           {"eps_h", false, false, 1e-5, 1.0, LbrGains{}.eps_h, true}}};
}

}  // namespace contrail
