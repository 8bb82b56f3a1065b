#pragma once
/// @file
/// Scenarios: everything one `contrail run` needs (nominal model, true plant,
/// uncertainty set, reference, initial state, simulation and metric settings,
/// controllers), loaded from YAML. The format is documented in
/// docs/scenario-format.md; the built-in default is the paper's example
/// (examples/paper_cart_pendulum.yaml, embedded at build time).

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "contrail/analysis/metrics.hpp"
#include "contrail/contraction/certify.hpp"
#include "contrail/controllers/controller.hpp"
#include "contrail/models/plant.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/models/uncertainty.hpp"
#include "contrail/references/reference.hpp"
#include "contrail/simulation/simulate.hpp"

namespace contrail {

/// One entry of the scenario's `uncertainty` map: the admissible values of a
/// model parameter. A number v gives lo = hi = v; an expression in t gives
/// lo/hi = its min/max over the horizon (sampled) and keeps the source in `expr`.
struct UncertainParameter {
  std::string name;  ///< model parameter name, e.g. "M"
  int index = -1;    ///< its index in theta
  double lo = 0.0, hi = 0.0;
  std::optional<std::string> expr;  ///< expression in t, when given as one
};

/// The declared parameters as an UncertaintySet (undeclared ones take their
/// value from `fill`). Throws a usage Error naming `where`.
UncertaintySet make_uncertainty_set(const Model& model, CVecRef fill, const std::vector<UncertainParameter>& declared,
                                    const std::string& where = "uncertainty");

/// One entry of the scenario's `controllers` list.
struct ControllerSpec {
  std::string name;                              ///< unique within the scenario (output folder name)
  std::string type;                              ///< registry type, e.g. "cbr_direct"
  std::string config_yaml;                       ///< the entry as YAML text (after overrides), for reports
  std::shared_ptr<const Controller> controller;  ///< built and validated; shareable across threads
};

/// Default of `simulation.max_output_bytes`: the most one command (run,
/// montecarlo, certify) may write, 2 GiB.
inline constexpr double kDefaultMaxOutputBytes = 2147483648.0;

/// A loaded, validated scenario. Copyable; the true plant and reference are
/// kept as prototypes and handed out as fresh copies per run (they may hold
/// muParser expressions, which are not thread-safe).
struct Scenario {
  std::string name;
  std::string source;  ///< file name, or "<built-in>"
  std::string yaml;    ///< the effective YAML (the file text, or re-emitted after --set overrides)

  std::shared_ptr<const Model> model;
  std::shared_ptr<const Plant> nominal;  ///< nominal parameters and R
  Vec nominal_parameters;
  Mat R;

  /// Declared uncertainty set (only the parameters listed in the file, in file order).
  std::vector<UncertainParameter> uncertainty;

  Vec q0, dq0;
  SimulationOptions simulation;
  MetricsOptions metrics;
  CertifyOptions certify;  ///< the `certify` section (contrail certify)
  std::vector<ControllerSpec> controllers;
  /// `simulation.max_output_bytes`: a command refuses to start when it would write more.
  double max_output_bytes = kDefaultMaxOutputBytes;
  /// Where some keys were given ("FILE:LINE:COL", or "--set PATH"), by key path:
  /// the simulation and certify sections and their keys, for messages that
  /// come after loading (see location()).
  std::map<std::string, std::string> locations;

  /// A fresh true plant (5) for one run (deep copy of the prototype).
  TruePlant make_true_plant() const;
  /// A fresh reference for one run (deep copy of the prototype).
  std::unique_ptr<Reference> make_reference() const;
  /// The uncertainty set with one entry per model parameter, in theta order:
  /// undeclared parameters are fixed at their nominal value (lo = hi).
  std::vector<UncertainParameter> complete_uncertainty() const;
  /// The controller named `name`, or nullptr.
  const ControllerSpec* find_controller(const std::string& name) const;
  /// The location of key `path` for a message: its own when it was given, else
  /// that of its nearest given parent section, else `source`.
  std::string location(const std::string& path) const;

  std::shared_ptr<const TruePlant> true_plant_prototype;
  std::shared_ptr<const Reference> reference_prototype;
};

/// Loads a scenario file. `overrides` are "key.path=value" strings (the
/// command line's --set), applied to the YAML tree before validation.
/// Throws Error(kIo) if the file cannot be read, Error(kUsage) for any
/// invalid content, located "FILE:LINE:COL: key.path: what (expected)".
Scenario load_scenario_file(const std::string& path, const std::vector<std::string>& overrides = {});
/// Same from YAML text; `source_name` is used in error locations.
Scenario load_scenario_string(const std::string& yaml, const std::string& source_name,
                              const std::vector<std::string>& overrides = {});
/// The built-in default scenario (the paper's example), byte for byte the
/// file examples/paper_cart_pendulum.yaml of the source tree.
std::string default_scenario_yaml();
/// Reads a whole file; throws Error(kIo, "cannot open FILE: reason").
std::string read_text_file(const std::string& path);

}  // namespace contrail
