#pragma once
/// @file
/// The plain C++ description every study takes: the nominal model (4), the
/// true plant (5), the declared uncertainty set, the reference, the initial
/// state, the simulation and metric settings and the controllers. No file, no
/// text format: a scenario file (io/scenario.hpp) is read into one, and a
/// program may build one directly.

#include <memory>
#include <string>
#include <vector>

#include "contrail/analysis/metrics.hpp"
#include "contrail/controllers/controller.hpp"
#include "contrail/models/plant.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/models/uncertainty.hpp"
#include "contrail/references/reference.hpp"
#include "contrail/simulation/simulate.hpp"

namespace contrail {

/// One controller of a problem.
struct ControllerSpec {
  std::string name;                              ///< unique within the problem (names results and output folders)
  std::string type;                              ///< registry type, e.g. "cbr_direct"
  std::shared_ptr<const Controller> controller;  ///< immutable; shareable across threads
};

/// A problem. Copyable: the true plant and the reference are prototypes,
/// handed out as fresh copies per run (they may hold callables that are not
/// thread-safe, see core/time_function.hpp).
struct Problem {
  std::string name;

  std::shared_ptr<const Model> model;
  std::shared_ptr<const Plant> nominal;  ///< nominal parameters and R
  /// The declared uncertainty set: only the parameters declared, in declaration order.
  std::vector<ParameterRange> uncertainty;

  Vec q0, dq0;
  SimulationOptions simulation;
  MetricsOptions metrics;
  std::vector<ControllerSpec> controllers;

  std::shared_ptr<const TruePlant> true_plant_prototype;
  std::shared_ptr<const Reference> reference_prototype;

  /// A fresh true plant (5) for one run (deep copy of the prototype).
  TruePlant make_true_plant() const;
  /// A fresh reference for one run (deep copy of the prototype).
  std::unique_ptr<Reference> make_reference() const;
  /// The uncertainty set with one entry per model parameter, in theta order:
  /// undeclared parameters are fixed at their nominal value (lo = hi).
  std::vector<ParameterRange> complete_uncertainty() const;
  /// The declared entries that are ranges lo < hi (ParameterRange::is_range),
  /// with their index in theta: what Monte Carlo draws, in declaration order.
  std::vector<std::pair<int, const ParameterRange*>> ranged_parameters() const;
  /// The controller named `name`, or nullptr.
  const ControllerSpec* find_controller(const std::string& name) const;
};

}  // namespace contrail
