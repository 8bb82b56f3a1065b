/// @file
/// The built-in types of scenario files, one line each (declared in
/// io/builtin_types.hpp, defined in each type's own file). Listed here rather
/// than registered by static initialisers, which the linker may drop from a
/// static library.

#include "io/builtin_types.hpp"

namespace contrail {

std::vector<ControllerType> builtin_controller_types() {
  std::vector<ControllerType> t;
  t.push_back(cbr_direct_controller_type());
  t.push_back(cbr_dual_controller_type());
  t.push_back(cbr_linear_controller_type());
  t.push_back(computed_torque_controller_type());
  t.push_back(lbr_controller_type());
  return t;
}

std::vector<ReferenceType> builtin_reference_types() {
  std::vector<ReferenceType> t;
  t.push_back(sinusoid_reference_type());
  t.push_back(point_to_point_reference_type());
  t.push_back(expression_reference_type());
  return t;
}

std::vector<DisturbanceType> builtin_disturbance_types() {
  std::vector<DisturbanceType> t;
  t.push_back(none_disturbance_type());
  t.push_back(constant_disturbance_type());
  t.push_back(sinusoid_disturbance_type());
  t.push_back(friction_disturbance_type());
  t.push_back(expression_disturbance_type());
  return t;
}

}  // namespace contrail
