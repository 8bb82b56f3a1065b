/// @file
/// The disturbance types `none`, `constant`, `sinusoid` and `friction` of
/// scenario files (docs/scenario-format.md, `plant.disturbance`).

#include "contrail/models/true_plant.hpp"
#include "io/builtin_types.hpp"

namespace contrail {

namespace {

/// node.child(key) as a broadcast vector, or zeros when absent.
Vec vector_or_zero(const ConfigNode& node, const char* key, int n) {
  return node.has(key) ? node.child(key).vector(n, true) : Vec::Zero(n);
}

std::unique_ptr<Disturbance> build_none(const ConfigNode&, const DisturbanceBuildContext&) { return nullptr; }

std::unique_ptr<Disturbance> build_constant(const ConfigNode& node, const DisturbanceBuildContext& c) {
  return std::make_unique<ConstantDisturbance>(node.child("value").vector(c.dof, true));
}

std::unique_ptr<Disturbance> build_sinusoid(const ConfigNode& node, const DisturbanceBuildContext& c) {
  const Vec a = node.child("amplitude").vector(c.dof, true);
  const Vec w = node.child("omega").vector(c.dof, true);
  const Vec ph = vector_or_zero(node, "phase", c.dof);
  return std::make_unique<SinusoidDisturbance>(a, w, ph);
}

std::unique_ptr<Disturbance> build_friction(const ConfigNode& node, const DisturbanceBuildContext& c) {
  const Vec b = vector_or_zero(node, "viscous", c.dof);
  const Vec fc = vector_or_zero(node, "coulomb", c.dof);
  const double vs = node.number_or("smoothing_velocity", 0.01);
  if (!(vs > 0.0)) node.child("smoothing_velocity").fail("must be > 0");
  return std::make_unique<FrictionDisturbance>(b, fc, vs);
}

}  // namespace

DisturbanceType none_disturbance_type() { return {"none", "no force", {}, build_none}; }

DisturbanceType constant_disturbance_type() {
  return {"constant", "F = value (a constant generalised force)", {"value"}, build_constant};
}

DisturbanceType sinusoid_disturbance_type() {
  return {"sinusoid", "F_i = amplitude_i sin(omega_i t + phase_i)", {"amplitude", "omega", "phase"}, build_sinusoid};
}

DisturbanceType friction_disturbance_type() {
  return {"friction",
          "F_i = viscous_i dq_i + coulomb_i tanh(dq_i / smoothing_velocity)",
          {"viscous", "coulomb", "smoothing_velocity"},
          build_friction};
}

}  // namespace contrail
