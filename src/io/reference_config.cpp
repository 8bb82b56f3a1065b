/// @file
/// The reference types `sinusoid` and `point_to_point` of scenario files
/// (docs/scenario-format.md, `reference`).

#include "contrail/references/reference.hpp"
#include "io/builtin_types.hpp"

namespace contrail {

namespace {

std::unique_ptr<Reference> build_sinusoid(const ConfigNode& node, const ReferenceBuildContext& c) {
  const int n = c.dof;
  auto vec_or = [&](const char* key, double fallback) {
    return node.has(key) ? node.child(key).vector(n, true) : Vec::Constant(n, fallback);
  };
  const Vec off = vec_or("offset", 0.0), a = vec_or("sin", 0.0), b = vec_or("cos", 0.0), w = vec_or("omega", 1.0);
  std::unique_ptr<Reference> ref;
  node.wrap([&] { ref = std::make_unique<SinusoidReference>(off, a, b, w); });
  return ref;
}

std::unique_ptr<Reference> build_point_to_point(const ConfigNode& node, const ReferenceBuildContext& c) {
  const int n = c.dof;
  const SimulationOptions& sim = *c.simulation;
  const Vec from = node.child("from").vector(n, true);
  const Vec to = node.child("to").vector(n, true);
  const double t0 = node.number_or("t0", sim.t0);
  const double t1 = node.number_or("t1", sim.t0 + 0.5 * sim.horizon);
  if (!(t1 > t0)) node.child_or_self("t1").fail("must be greater than t0");
  std::unique_ptr<Reference> ref;
  node.wrap([&] { ref = std::make_unique<PointToPointReference>(from, to, t0, t1); });
  return ref;
}

}  // namespace

ReferenceType sinusoid_reference_type() {
  return {"sinusoid",
          "qr_i = offset_i + sin_i sin(omega_i t) + cos_i cos(omega_i t) (the paper's reference)",
          {"offset", "sin", "cos", "omega"},
          build_sinusoid};
}

ReferenceType point_to_point_reference_type() {
  return {"point_to_point",
          "minimum-jerk move from `from` (held until t0) to `to` (reached at t1)",
          {"from", "to", "t0", "t1"},
          build_point_to_point};
}

}  // namespace contrail
