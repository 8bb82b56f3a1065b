/// @file
/// The registries of controller, reference and disturbance types
/// (contrail/io/registry.hpp), the loader's lookups into them
/// (io/config_reader.hpp), and the description of all four registries
/// (models included) for `contrail types` and `contrail --help`.

#include "contrail/io/registry.hpp"

#include <algorithm>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "contrail/core/error.hpp"
#include "io/builtin_types.hpp"
#include "io/config_reader.hpp"

namespace contrail {

namespace {

/// One registry: entries with a `name`, kept sorted by name or in
/// registration order; a type registered again replaces the entry in place.
template <class Entry>
class Registry {
 public:
  Registry(std::vector<Entry> builtins, bool sorted) : sorted_(sorted) {
    for (auto& e : builtins) add_locked(std::move(e));
  }

  void add(Entry e) {
    std::lock_guard<std::mutex> lock(mutex_);
    add_locked(std::move(e));
  }
  std::vector<Entry> all() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return entries_;
  }
  std::vector<std::string> names() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> out;
    for (const auto& e : entries_) out.push_back(e.name);
    return out;
  }
  bool find(const std::string& name, Entry* out) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& e) { return e.name == name; });
    if (it == entries_.end()) return false;
    if (out) *out = *it;
    return true;
  }
  std::vector<std::string> keys(const std::string& name) const {
    Entry e;
    return find(name, &e) ? e.keys : std::vector<std::string>{};
  }

 private:
  void add_locked(Entry e) {
    const auto same = std::find_if(entries_.begin(), entries_.end(), [&](const Entry& x) { return x.name == e.name; });
    if (same != entries_.end()) {
      *same = std::move(e);
    } else if (sorted_) {
      const auto at = std::lower_bound(entries_.begin(), entries_.end(), e.name,
                                       [](const Entry& x, const std::string& n) { return x.name < n; });
      entries_.insert(at, std::move(e));
    } else {
      entries_.push_back(std::move(e));
    }
  }

  bool sorted_;
  mutable std::mutex mutex_;
  std::vector<Entry> entries_;
};

// Filled with the built-in types on first use (not by static initialisers in
// other object files, which the linker may drop from a static library).
Registry<ControllerType>& controllers() {
  static Registry<ControllerType> r(builtin_controller_types(), true);
  return r;
}
Registry<ReferenceType>& references() {
  static Registry<ReferenceType> r(builtin_reference_types(), false);
  return r;
}
Registry<DisturbanceType>& disturbances() {
  static Registry<DisturbanceType> r(builtin_disturbance_types(), false);
  return r;
}

/// "a, b or c".
std::string join_or(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i == 0 ? "" : i + 1 == v.size() ? " or " : ", ") + v[i];
  return out;
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

template <class Entry>
void check_named(const Entry& e, const char* kind) {
  // (std::string first, not "literal" + std::string: GCC 12's false -Wrestrict)
  const std::string fn = std::string("register_") + kind + "_type";
  if (e.name.empty()) throw Error(ErrorKind::kInternal, fn + ": empty name");
  if (!e.build) throw Error(ErrorKind::kInternal, fn + "(" + e.name + "): no builder");
}

/// Reads the `type` of a reference or disturbance entry and finds it, failing
/// as the scenario loader always has: "missing (expected a, b or c)" at the
/// entry, "unknown KIND 'x' (did you mean 'y'?)" or "(expected a, b or c)" at `type`.
template <class Entry>
Entry find_entry_type(const Registry<Entry>& reg, const ConfigNode& node, const std::string& kind) {
  node.require_map();
  const auto names = reg.names();
  const ConfigNode type_node = node.child_or_self("type");
  const std::string expected = std::string("expected ") + join_or(names);
  if (!node.has("type")) type_node.fail(std::string("missing (") + expected + ")");
  const std::string type = type_node.string();
  Entry entry;
  if (!reg.find(type, &entry)) {
    const std::string near = closest_match(type, names);
    std::string what = std::string("unknown ") + kind + " '" + type + "' (";
    what += near.empty() ? expected : std::string("did you mean '") + near + "'?";
    type_node.fail(what + ")");
  }
  std::vector<std::string> keys = {"type"};
  keys.insert(keys.end(), entry.keys.begin(), entry.keys.end());
  node.check_keys(keys);
  return entry;
}

}  // namespace

// --- Controllers ---------------------------------------------------------------------

void register_controller_type(ControllerType type) {
  check_named(type, "controller");
  controllers().add(std::move(type));
}
std::vector<ControllerType> controller_types() { return controllers().all(); }
std::vector<std::string> registered_controller_types() { return controllers().names(); }
std::vector<std::string> registered_controller_keys(const std::string& type) { return controllers().keys(type); }
bool find_controller_type(const std::string& name, ControllerType* out) { return controllers().find(name, out); }

std::shared_ptr<const Controller> build_controller(const std::string& type, const ConfigNode& node,
                                                   const ControllerBuildContext& ctx) {
  ControllerType entry;
  if (!controllers().find(type, &entry)) {
    const auto names = controllers().names();
    std::string what = "unknown controller type '" + type + "'";
    const std::string near = closest_match(type, names);
    if (!near.empty())
      what += " (did you mean '" + near + "'?)";
    else
      what += " (expected one of: " + join(names, " ") + ")";
    node.child("type").with_path(ctx.path + ".type").fail(what);
  }
  std::vector<std::string> keys = {"name", "type"};
  keys.insert(keys.end(), entry.keys.begin(), entry.keys.end());
  node.check_keys(keys);
  auto c = entry.build(node, ctx);
  if (!c) throw Error(ErrorKind::kInternal, ctx.path + ": the builder of controller type '" + type + "' returned none");
  return c;
}

// --- References ----------------------------------------------------------------------

void register_reference_type(ReferenceType type) {
  check_named(type, "reference");
  references().add(std::move(type));
}
std::vector<ReferenceType> reference_types() { return references().all(); }
std::vector<std::string> registered_reference_types() { return references().names(); }
std::vector<std::string> registered_reference_keys(const std::string& type) { return references().keys(type); }
bool find_reference_type(const std::string& name, ReferenceType* out) { return references().find(name, out); }

std::unique_ptr<Reference> build_reference(const ConfigNode& node, const ReferenceBuildContext& ctx) {
  const ReferenceType entry = find_entry_type(references(), node, "reference");
  auto ref = entry.build(node, ctx);
  if (!ref || ref->dof() != ctx.dof)
    throw Error(ErrorKind::kInternal, ctx.path + ": the builder of reference type '" + entry.name + "' returned " +
                                          (ref ? "a reference of the wrong size" : "none"));
  return ref;
}

// --- Disturbances --------------------------------------------------------------------

void register_disturbance_type(DisturbanceType type) {
  check_named(type, "disturbance");
  disturbances().add(std::move(type));
}
std::vector<DisturbanceType> disturbance_types() { return disturbances().all(); }
std::vector<std::string> registered_disturbance_types() { return disturbances().names(); }
std::vector<std::string> registered_disturbance_keys(const std::string& type) { return disturbances().keys(type); }
bool find_disturbance_type(const std::string& name, DisturbanceType* out) { return disturbances().find(name, out); }

std::unique_ptr<Disturbance> build_disturbance(const ConfigNode& node, const DisturbanceBuildContext& ctx) {
  const DisturbanceType entry = find_entry_type(disturbances(), node, "disturbance");
  return entry.build(node, ctx);
}

// --- Descriptions --------------------------------------------------------------------

namespace {

template <class Entry>
std::vector<TypeDescription> describe(const std::vector<Entry>& entries) {
  std::vector<TypeDescription> out;
  for (const auto& e : entries) {
    out.push_back({e.name, e.description, e.keys});
    if constexpr (std::is_same_v<Entry, ControllerType>) out.back().tunable = e.tunable;
  }
  return out;
}

/// "J (diagonal, 1..1e+05)", "geodesic.steps (integer, 1..40)".
std::string tunable_text(const TunableGain& g) {
  std::ostringstream os;
  os << g.key << " (" << (g.diagonal ? "diagonal, " : g.integer ? "integer, " : "") << g.lo << ".." << g.hi << ")";
  return os.str();
}

}  // namespace

std::vector<TypeRegistryDescription> registered_types() {
  std::vector<TypeRegistryDescription> out;
  TypeRegistryDescription models{"model", "model.type", {}};
  for (const auto& m : registered_model_types()) {
    std::vector<std::string> keys;
    if (m.takes_dof) keys.push_back("dof");
    keys.insert(keys.end(), m.keys.begin(), m.keys.end());
    keys.push_back("parameters");
    keys.push_back("R");
    models.types.push_back({m.name, m.description, keys});
  }
  out.push_back(std::move(models));
  out.push_back({"reference", "reference.type", describe(reference_types())});
  out.push_back({"disturbance", "plant.disturbance[].type", describe(disturbance_types())});
  out.push_back({"controller", "controllers[].type", describe(controller_types())});
  return out;
}

std::string registered_types_text() {
  std::ostringstream os;
  bool first = true;
  for (const auto& reg : registered_types()) {
    os << (first ? "" : "\n") << reg.kind << " types (" << reg.key << "):\n";
    first = false;
    for (const auto& t : reg.types) {
      os << "  " << t.name << ": " << t.description << "\n";
      os << "    keys: " << (t.keys.empty() ? std::string("(none)") : join(t.keys, ", ")) << "\n";
      if (!t.tunable.empty()) {
        std::vector<std::string> g;
        for (const auto& x : t.tunable) g.push_back(tunable_text(x));
        os << "    tunable (contrail tune): " << join(g, ", ") << "\n";
      }
    }
  }
  return os.str();
}

std::string registered_types_json() {
  nlohmann::ordered_json root = nlohmann::ordered_json::object();
  for (const auto& reg : registered_types()) {
    nlohmann::ordered_json types = nlohmann::ordered_json::array();
    for (const auto& t : reg.types) {
      types.push_back({{"name", t.name}, {"description", t.description}, {"keys", t.keys}});
      if (reg.kind != "controller") continue;
      nlohmann::ordered_json gains = nlohmann::ordered_json::array();
      for (const auto& g : t.tunable)
        gains.push_back({{"key", g.key},
                         {"diagonal", g.diagonal},
                         {"integer", g.integer},
                         {"lo", g.lo},
                         {"hi", g.hi},
                         {"default", g.fallback},
                         {"log_scale", g.log_scale}});
      types.back()["tunable"] = gains;
    }
    root[reg.kind + "s"] = {{"key", reg.key}, {"types", types}};
  }
  return root.dump(2) + "\n";
}

std::string registered_types_summary() {
  std::string out;
  for (const auto& reg : registered_types()) {
    std::vector<std::string> names;
    for (const auto& t : reg.types) names.push_back(t.name);
    out += "  " + reg.key + ": " + join(names, ", ") + "\n";
  }
  return out;
}

}  // namespace contrail
