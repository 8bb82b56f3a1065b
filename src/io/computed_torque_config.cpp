/// @file
/// The `computed_torque` controller type of scenario files (docs/method.md §9):
///
///   - name: ct
///     type: computed_torque
///     Kp: 100   # SPD: scalar, diagonal or full
///     Kd: 20

#include "contrail/controllers/computed_torque.hpp"
#include "io/builtin_types.hpp"

namespace contrail {

namespace {

std::shared_ptr<const Controller> build_computed_torque(const ConfigNode& node, const ControllerBuildContext& c) {
  const int n = c.nominal->dof();
  Mat Kp = node.spd_matrix_or("Kp", n, 100.0);
  Mat Kd = node.spd_matrix_or("Kd", n, 20.0);
  std::shared_ptr<const Controller> out;
  node.wrap([&] { out = std::make_shared<ComputedTorque>(c.nominal, Kp, Kd); });
  return out;
}

}  // namespace

ControllerType computed_torque_controller_type() {
  return {"computed_torque",
          "computed torque with PD gains (ours, not the paper's); docs/method.md §9",
          {"Kp", "Kd"},
          build_computed_torque,
          // The gains `contrail tune` chooses (docs/tuning.md): the diagonals, log-scaled.
          {{"Kp", true, false, 0.1, 1e5, 100.0, true}, {"Kd", true, false, 0.1, 1e3, 20.0, true}}};
}

}  // namespace contrail
