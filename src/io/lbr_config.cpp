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
#include "io/config_reader.hpp"

namespace contrail {

std::shared_ptr<const Controller> build_lbr(const YAML::Node& node, const ControllerBuildContext& c) {
  const int n = c.nominal->dof();
  const ConfigReader& r = *c.reader;
  LbrGains g;
  auto positive = [&](const char* key, double fallback) {
    const double v = r.number_or(node, key, c.path, fallback);
    if (!(v > 0.0)) r.fail(node[key], c.path + "." + key, "must be > 0 (got " + std::to_string(v) + ")");
    return v;
  };
  g.lambda = positive("lambda", g.lambda);
  g.kappa = positive("kappa", g.kappa);
  g.eps_h = positive("eps_h", g.eps_h);
  g.rho_E = r.number_or(node, "rho_E", c.path, g.rho_E);
  if (!(g.rho_E > -1.0)) r.fail(node["rho_E"], c.path + ".rho_E", "must be > -1 (got " + std::to_string(g.rho_E) + ")");
  g.P = r.spd_matrix_or(node, "P", c.path, n, 1.0);

  LbrBound b;
  const YAML::Node rho = node["rho"];
  if (!rho.IsDefined() || (rho.IsScalar() && rho.as<std::string>() == "auto")) {
    b.automatic = true;
  } else if (rho.IsSequence()) {
    const Vec coeffs = r.vector(rho, c.path + ".rho", -1);
    if (coeffs.size() == 0) r.fail(rho, c.path + ".rho", "must not be empty (expected auto or [c0, c1, ...])");
    for (Eigen::Index i = 0; i < coeffs.size(); ++i)
      if (coeffs[i] < 0.0) r.fail(rho, c.path + ".rho", "coefficients must be >= 0");
    b.coefficients.assign(coeffs.data(), coeffs.data() + coeffs.size());
  } else {
    r.fail(rho, c.path + ".rho", "expected 'auto' or a list of polynomial coefficients [c0, c1, ...] in ||qd||");
  }
  b.safety_factor = r.number_or(node, "safety_factor", c.path, b.safety_factor);
  if (!(b.safety_factor >= 1.0)) r.fail(node["safety_factor"], c.path + ".safety_factor", "must be >= 1");
  b.disturbance = r.number_or(node, "rho_disturbance", c.path, b.disturbance);
  if (!(b.disturbance >= 0.0)) r.fail(node["rho_disturbance"], c.path + ".rho_disturbance", "must be >= 0");

  UncertaintySet set;
  if (b.automatic) {
    if (c.uncertainty == nullptr || c.uncertainty->empty())
      r.fail(rho.IsDefined() ? rho : node, c.path + ".rho",
             "'auto' needs a declared uncertainty set (add an 'uncertainty' section to the scenario, or give "
             "polynomial coefficients)");
    r.wrap(node, "uncertainty", [&] { set = UncertaintySet(*c.model, c.nominal->theta(), *c.uncertainty); });
  }
  std::shared_ptr<const Controller> out;
  r.wrap(node, c.path, [&] { out = std::make_shared<LbrController>(c.nominal, g, b, set); });
  return out;
}

}  // namespace contrail
