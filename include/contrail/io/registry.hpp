#pragma once
/// @file
/// The registries of the types a scenario file names: one each for
/// controllers (`controllers[].type`), references (`reference.type`) and
/// disturbances (`plant.disturbance[].type`). Models have theirs in the core
/// (register_model_type(), models/model.hpp); registered_types() lists all four.
///
/// An entry is a name, a one-line description, the keys an entry of the type
/// may have besides `type` (and, for controllers, `name`), and a builder that
/// reads the entry through a ConfigNode (io/config.hpp) and a build context.
/// The loader checks the keys before it calls the builder, and reports an
/// unknown or missing type with the registered names.
///
/// The built-in types are registered on first use of a registry, from one
/// list per kind (src/io/builtin_types.cpp). Code outside the library calls
/// register_*_type() before loading scenarios: registering is thread-safe, and
/// a type registered under an existing name replaces it (in its place).

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "contrail/controllers/controller.hpp"
#include "contrail/core/types.hpp"
#include "contrail/io/config.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/models/model.hpp"
#include "contrail/models/plant.hpp"
#include "contrail/models/true_plant.hpp"
#include "contrail/references/reference.hpp"
#include "contrail/simulation/simulate.hpp"

namespace contrail {

// --- Controllers (`controllers` entries) -------------------------------------------------

/// What a controller builder may use besides its entry.
struct ControllerBuildContext {
  std::shared_ptr<const Plant> nominal;  ///< the nominal model (4) with R
  std::shared_ptr<const Model> model;    ///< its structure
  /// Declared uncertainty set (may be empty). The pointers are valid during the builder call only.
  const std::vector<ParameterRange>* uncertainty = nullptr;
  const SimulationOptions* simulation = nullptr;  ///< the scenario's simulation settings
  std::string path;                               ///< key path of the entry, "controllers.NAME"
};

/// Builds a controller from its `controllers` entry (`node`, whose path is
/// ctx.path; keys already checked). Throws located usage Errors through `node`.
using ControllerBuilder =
    std::function<std::shared_ptr<const Controller>(const ConfigNode& node, const ControllerBuildContext& ctx)>;

/// A gain of a controller type that `contrail tune` may choose
/// (docs/tuning.md): one number, or the diagonal of an SPD matrix key.
struct TunableGain {
  std::string key;        ///< the entry's key; a nested one with dots ("geodesic.steps")
  bool diagonal = false;  ///< an SPD matrix key tuned as its diagonal (one value per coordinate)
  bool integer = false;   ///< an integer key (searched continuously, rounded)
  /// The default search range of each value (`contrail tune --bound KEY=LO:HI` replaces it).
  double lo = 0.0, hi = 0.0;
  double fallback = 0.0;  ///< the builder's default when the entry omits the key
  bool log_scale = true;  ///< searched in log(value) (lo > 0)
};

struct ControllerType {
  std::string name;               ///< the `type` of scenario entries, e.g. "cbr_direct"
  std::string description;        ///< one line, for `contrail types` and help texts
  std::vector<std::string> keys;  ///< allowed keys besides `name` and `type`
  ControllerBuilder build;
  /// The gains `contrail tune` chooses by default (empty: the type cannot be tuned).
  std::vector<TunableGain> tunable = {};
};

/// Registers (or replaces) a controller type. Thread-safe; call it before loading scenarios.
void register_controller_type(ControllerType type);
/// The registered controller types, sorted by name.
std::vector<ControllerType> controller_types();
/// Their names, sorted.
std::vector<std::string> registered_controller_types();
/// The keys an entry of controller type `type` may have besides `name` and
/// `type` (empty for an unknown type).
std::vector<std::string> registered_controller_keys(const std::string& type);
/// Copies the controller type `name` into *out; false when there is none.
bool find_controller_type(const std::string& name, ControllerType* out);

// --- References (the `reference` section) ------------------------------------------------

/// What a reference builder may use besides its section.
struct ReferenceBuildContext {
  std::shared_ptr<const Model> model;             ///< the nominal model's structure
  int dof = 0;                                    ///< its degrees of freedom: the reference's size
  const SimulationOptions* simulation = nullptr;  ///< t0 and horizon (valid during the call only)
  std::string path;                               ///< key path of the section, "reference"
};

/// Builds the reference of the `reference` section (`node`; keys already checked).
using ReferenceBuilder =
    std::function<std::unique_ptr<Reference>(const ConfigNode& node, const ReferenceBuildContext& ctx)>;

struct ReferenceType {
  std::string name;               ///< `reference.type`, e.g. "sinusoid"
  std::string description;        ///< one line
  std::vector<std::string> keys;  ///< allowed keys besides `type`
  ReferenceBuilder build;
};

/// Registers (or replaces) a reference type. Thread-safe; call it before loading scenarios.
void register_reference_type(ReferenceType type);
/// The registered reference types, in registration order (built-ins first).
std::vector<ReferenceType> reference_types();
/// Their names, in registration order.
std::vector<std::string> registered_reference_types();
/// The keys of reference type `type` besides `type` (empty for an unknown type).
std::vector<std::string> registered_reference_keys(const std::string& type);
/// Copies the reference type `name` into *out; false when there is none.
bool find_reference_type(const std::string& name, ReferenceType* out);

// --- Disturbances (`plant.disturbance`, one map or a list) -------------------------------

/// A function of the time and the state, checked along the reference (see
/// DisturbanceBuildContext::check_along_reference).
using StateFunction = std::function<double(double t, CVecRef q, CVecRef qd)>;

/// What a disturbance builder may use besides its entry.
struct DisturbanceBuildContext {
  std::shared_ptr<const Model> model;             ///< the nominal model's structure
  int dof = 0;                                    ///< its degrees of freedom: the force's size
  const SimulationOptions* simulation = nullptr;  ///< t0 and horizon (valid during the call only)
  /// Key path of the entry: "plant.disturbance", or "plant.disturbance[K]" in a list.
  std::string path;
  /// Asks the loader to check, once the reference is loaded, that f is finite
  /// along it (q = qr(t), qd = qrd(t)) at 401 times over the horizon; the
  /// first non-finite value (earliest time, then order of the requests) fails
  /// at `where`: "evaluates to V at t = T along the reference (expected a
  /// finite force over the horizon)". Valid during the builder call only.
  std::function<void(const ConfigNode& where, StateFunction f)> check_along_reference;
};

/// Builds one disturbance term (`node`; keys already checked); nullptr adds no term.
using DisturbanceBuilder =
    std::function<std::unique_ptr<Disturbance>(const ConfigNode& node, const DisturbanceBuildContext& ctx)>;

struct DisturbanceType {
  std::string name;               ///< the entry's `type`, e.g. "friction"
  std::string description;        ///< one line
  std::vector<std::string> keys;  ///< allowed keys besides `type`
  DisturbanceBuilder build;
};

/// Registers (or replaces) a disturbance type. Thread-safe; call it before loading scenarios.
void register_disturbance_type(DisturbanceType type);
/// The registered disturbance types, in registration order (built-ins first).
std::vector<DisturbanceType> disturbance_types();
/// Their names, in registration order.
std::vector<std::string> registered_disturbance_types();
/// The keys of disturbance type `type` besides `type` (empty for an unknown type).
std::vector<std::string> registered_disturbance_keys(const std::string& type);
/// Copies the disturbance type `name` into *out; false when there is none.
bool find_disturbance_type(const std::string& name, DisturbanceType* out);

// --- All four registries, described -------------------------------------------------------

/// One registered type, without its builder.
struct TypeDescription {
  std::string name;
  std::string description;
  std::vector<std::string> keys;          ///< allowed keys besides `type` (and a controller's `name`)
  std::vector<TunableGain> tunable = {};  ///< a controller's gains for `contrail tune` (else empty)
};

/// One registry: which kind, the key that names the type in a scenario, its types.
struct TypeRegistryDescription {
  std::string kind;  ///< "model", "reference", "disturbance" or "controller"
  std::string key;   ///< "model.type", "reference.type", "plant.disturbance[].type", "controllers[].type"
  std::vector<TypeDescription> types;  ///< in each registry's own order
};

/// The four registries (models, references, disturbances, controllers), read now.
/// A model's keys are `dof` (for a model that takes it), `parameters` and `R`.
std::vector<TypeRegistryDescription> registered_types();
/// registered_types() as text (`contrail types`): per registry a heading
/// "KIND types (KEY):", then per type its name, description and keys.
std::string registered_types_text();
/// registered_types() as JSON (`contrail types --json`): an object with one
/// member per kind ("models", "references", "disturbances", "controllers"),
/// each {"key": KEY, "types": [{"name", "description", "keys": [...]}, ...]}.
std::string registered_types_json();
/// One line per registry, "  KEY: name, name, ..." (for `contrail --help`).
std::string registered_types_summary();

}  // namespace contrail
