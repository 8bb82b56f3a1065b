#pragma once
/// @file
/// The types that ship with the library, one factory each (defined in the
/// type's own file), and the three lists that fill the registries of
/// contrail/io/registry.hpp on first use (src/io/builtin_types.cpp). Internal
/// to the app layer (not installed). To add a built-in type: write its file
/// with one `XType NAME_KIND_type()` factory, declare it here and add one line
/// to its kind's list.

#include <vector>

#include "contrail/io/registry.hpp"

namespace contrail {

// Controllers (`controllers[].type`).
ControllerType cbr_direct_controller_type();       // io/cbr_config.cpp
ControllerType cbr_dual_controller_type();         // io/cbr_config.cpp
ControllerType cbr_linear_controller_type();       // io/cbr_config.cpp
ControllerType computed_torque_controller_type();  // io/computed_torque_config.cpp
ControllerType lbr_controller_type();              // io/lbr_config.cpp

// References (`reference.type`).
ReferenceType sinusoid_reference_type();        // io/reference_config.cpp
ReferenceType point_to_point_reference_type();  // io/reference_config.cpp
ReferenceType expression_reference_type();      // io/expression_config.cpp

// Disturbances (`plant.disturbance[].type`).
DisturbanceType none_disturbance_type();        // io/disturbance_config.cpp
DisturbanceType constant_disturbance_type();    // io/disturbance_config.cpp
DisturbanceType sinusoid_disturbance_type();    // io/disturbance_config.cpp
DisturbanceType friction_disturbance_type();    // io/disturbance_config.cpp
DisturbanceType expression_disturbance_type();  // io/expression_config.cpp

/// The built-in types of each kind, in the order the registries list them
/// (controllers are then sorted by name; references and disturbances keep it).
std::vector<ControllerType> builtin_controller_types();
std::vector<ReferenceType> builtin_reference_types();
std::vector<DisturbanceType> builtin_disturbance_types();

}  // namespace contrail
