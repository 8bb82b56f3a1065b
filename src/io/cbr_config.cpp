/// @file
/// The CBR controller types of scenario files: cbr_direct (Theorem 1),
/// cbr_dual (Theorem 2) and cbr_linear (Theorem 3); docs/scenario-format.md's
/// `controllers` table lists their keys.

#include "contrail/controllers/cbr.hpp"
#include "io/builtin_types.hpp"

namespace contrail {

namespace {

GeodesicOptions read_geodesic(const ConfigNode& node) {
  GeodesicOptions g;
  const ConfigNode n = node.child("geodesic");
  if (!n.defined()) return g;
  n.check_keys({"steps", "rule"});
  g.steps = static_cast<int>(n.integer_or("steps", g.steps, 1, kMaxGeodesicSteps));
  if (n.has("rule")) {
    const ConfigNode r = n.child("rule");
    const std::string rule = r.string();
    r.wrap([&] { g.rule = parse_geodesic_rule(rule); });
  }
  return g;
}

double read_eps(const ConfigNode& node) {
  const double eps = node.number_or("eps", 4.0);
  const ConfigNode at = node.child_or_self("eps");
  at.wrap([&] { check_eps(eps, at.path()); });
  return eps;
}

std::shared_ptr<const Controller> build_cbr_direct(const ConfigNode& node, const ControllerBuildContext& c) {
  const int n = c.nominal->dof();
  Mat J = node.spd_matrix_or("J", n, 400.0);
  Mat P = node.spd_matrix_or("P", n, 400.0);
  const double eps = read_eps(node);
  const GeodesicOptions g = read_geodesic(node);
  std::shared_ptr<const Controller> out;
  node.wrap([&] { out = std::make_shared<CbrDirect>(c.nominal, J, P, eps, g); });
  return out;
}

std::shared_ptr<const Controller> build_cbr_dual(const ConfigNode& node, const ControllerBuildContext& c) {
  const int n = c.nominal->dof();
  DualMetric W;
  const ConfigNode wn = node.child("W");
  if (wn.defined()) {
    wn.check_keys({"w11", "w12", "w22"});
    W.w11 = wn.number_or("w11", W.w11);
    W.w12 = wn.number_or("w12", W.w12);
    W.w22 = wn.number_or("w22", W.w22);
  }
  const double beta = node.number_or("beta", 1.0);
  if (!(beta > 0.0)) node.child("beta").fail("must be > 0");
  Mat T = node.spd_matrix_or("T", n, 400.0);
  const double eps = read_eps(node);
  const GeodesicOptions g = read_geodesic(node);
  std::shared_ptr<const Controller> out;
  node.child_or_self("W").wrap([&] { out = std::make_shared<CbrDual>(c.nominal, W, beta, T, eps, g); });
  return out;
}

std::shared_ptr<const Controller> build_cbr_linear(const ConfigNode& node, const ControllerBuildContext& c) {
  const int n = c.nominal->dof();
  Mat J = node.spd_matrix_or("J", n, 400.0);
  Mat P = node.spd_matrix_or("P", n, 400.0);
  Mat Ph = node.matrix_or("Ph", n, 0.0);
  const double eps = read_eps(node);
  std::shared_ptr<const Controller> out;
  node.child_or_self("Ph").wrap([&] { out = std::make_shared<CbrLinear>(c.nominal, J, P, Ph, eps); });
  return out;
}

}  // namespace

namespace {

// The gains `contrail tune` chooses (docs/tuning.md): the diagonal gain
// matrices over [1, 1e5] (the paper's 400 I in the middle, in log scale), eps
// over [1, 100] (Assumption 2 needs eps >= 1) and N_g (geodesic.steps) over [1, 40].
TunableGain diagonal_gain(const char* key, double fallback) { return {key, true, false, 1.0, 1e5, fallback, true}; }
TunableGain eps_gain() { return {"eps", false, false, 1.0, 100.0, 4.0, true}; }
TunableGain steps_gain() { return {"geodesic.steps", false, true, 1.0, 40.0, 10.0, true}; }

}  // namespace

ControllerType cbr_direct_controller_type() {
  return {"cbr_direct",
          "CBR, direct incremental feedback (Theorem 1, (16)) along the geodesic (24); docs/method.md §5",
          {"J", "P", "eps", "geodesic"},
          build_cbr_direct,
          {diagonal_gain("J", 400.0), diagonal_gain("P", 400.0), eps_gain(), steps_gain()}};
}

ControllerType cbr_dual_controller_type() {
  return {"cbr_dual",
          "CBR, dual incremental feedback (Theorem 2, (21)); docs/method.md §6",
          {"W", "beta", "T", "eps", "geodesic"},
          build_cbr_dual,
          {diagonal_gain("T", 400.0), {"beta", false, false, 0.01, 100.0, 1.0, true}, eps_gain(), steps_gain()}};
}

ControllerType cbr_linear_controller_type() {
  return {"cbr_linear",
          "CBR, the linear special case (Theorem 3, (25)); docs/method.md §7",
          {"J", "P", "Ph", "eps"},
          build_cbr_linear,
          {diagonal_gain("J", 400.0), diagonal_gain("P", 400.0), eps_gain()}};
}

}  // namespace contrail
