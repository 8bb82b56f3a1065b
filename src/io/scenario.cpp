/// @file
/// Scenario loading: YAML text -> overrides (--set) -> validated Scenario.
/// Every error is a located one-line usage Error (see config_reader.hpp).

#include "contrail/io/scenario.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/core/format.hpp"
#include "contrail/engines/mujoco.hpp"
#include "contrail/expr/expression.hpp"
#include "contrail/io/registry.hpp"
#include "contrail/io/urdf.hpp"
#include "io/config_reader.hpp"

namespace contrail {

namespace detail {
/// Generated at build time from examples/paper_cart_pendulum.yaml.
extern const char* const kDefaultScenarioYaml;
}  // namespace detail

std::string default_scenario_yaml() { return detail::kDefaultScenarioYaml; }

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorKind::kIo, "cannot open " + path + ": " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(ErrorKind::kIo, "cannot read " + path + ": " + std::strerror(errno));
  return ss.str();
}

std::string Scenario::location(const std::string& path) const {
  for (std::string p = path; !p.empty();) {
    const auto it = locations.find(p);
    if (it != locations.end()) return it->second;
    const auto dot = p.rfind('.');
    p = dot == std::string::npos ? std::string() : p.substr(0, dot);
  }
  return source;
}

namespace {

/// The largest value of the integer keys stored as int.
constexpr long kMaxInt = std::numeric_limits<int>::max();

bool is_index(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

/// "column C" (or "line L, column C" past the first line) of a mark in a --set value.
std::string value_position(const YAML::Mark& m) {
  return (m.line > 0 ? "line " + std::to_string(m.line + 1) + ", " : std::string()) + "column " +
         std::to_string(m.column + 1);
}

/// Applies "a.b.c=value" overrides to `root` in place. Returns the overridden
/// key paths, normalised (list elements named by their `name` when they have one).
std::vector<std::string> apply_overrides(YAML::Node& root, const std::vector<std::string>& overrides) {
  std::vector<std::string> paths;
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw_usage("--set " + o + ": expected KEY.PATH=VALUE (e.g. --set simulation.horizon=5)");
    const std::string key = o.substr(0, eq), value = o.substr(eq + 1);
    std::vector<std::string> segs;
    {
      std::string seg;
      std::istringstream ss(key);
      while (std::getline(ss, seg, '.')) segs.push_back(seg);
      if (key.back() == '.') segs.push_back("");
    }
    for (const auto& s : segs)
      if (s.empty()) throw_usage("--set " + key + ": empty component in key path (expected KEY.PATH=VALUE)");
    YAML::Node parsed;
    try {
      parsed = YAML::Load(value);
    } catch (const YAML::Exception& e) {
      throw_usage("--set " + key + ": cannot parse value '" + value + "' as YAML: " + e.msg);
    }
    if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
    YAML::Node cur = root;
    std::string norm;
    for (std::size_t i = 0; i < segs.size(); ++i) {
      const YAML::Node& view = cur;  // const lookups never insert keys
      std::string s = segs[i];
      if (cur.IsMap()) {
        // A key with dots in it is one step when the map has it (a URDF
        // parameter: `--set uncertainty.payload.mass=...` replaces the
        // file's `payload.mass` entry): the longest such key.
        std::string joined = segs[i];
        std::size_t end = i;
        for (std::size_t k = i + 1; k < segs.size(); ++k) {
          joined += "." + segs[k];
          if (view[joined].IsDefined()) s = joined, end = k;
        }
        i = end;
      }
      const bool last = i + 1 == segs.size();
      std::string here = s;
      if (cur.IsSequence()) {
        std::size_t idx = cur.size();
        if (is_index(s)) {
          // Longer than any list can be: out of range (and beyond what stoul parses).
          idx = s.size() > 9 ? cur.size() : std::stoul(s);
          if (idx >= cur.size())
            throw_usage("--set " + key + ": " + (norm.empty() ? "the file" : norm) + " has " +
                        std::to_string(cur.size()) + " entries (index " + s + " is out of range)");
        } else {
          std::vector<std::string> names;
          for (std::size_t j = 0; j < cur.size(); ++j) {
            if (view[j].IsMap() && view[j]["name"].IsDefined() && view[j]["name"].IsScalar()) {
              names.push_back(view[j]["name"].Scalar());
              if (names.back() == s) idx = j;
            }
          }
          if (idx == cur.size()) {
            std::string what = "--set " + key + ": " + norm + ": no entry named '" + s + "'";
            const std::string near = closest_match(s, names);
            if (!near.empty()) what += " (did you mean '" + near + "'?)";
            throw_usage(what);
          }
        }
        if (view[idx].IsMap() && view[idx]["name"].IsDefined() && view[idx]["name"].IsScalar())
          here = view[idx]["name"].Scalar();
        norm += norm.empty() ? here : "." + here;
        if (last) {
          cur[idx] = parsed;
        } else {
          YAML::Node next = cur[idx];
          cur.reset(next);
        }
        continue;
      }
      if (!cur.IsMap() && !cur.IsNull())
        throw_usage("--set " + key + ": " + norm + " is a value, not a map (cannot set '" + s + "' inside it)");
      norm += norm.empty() ? here : "." + here;
      if (last) {
        cur[s] = parsed;
      } else {
        if (!view[s].IsDefined() || view[s].IsNull()) cur[s] = YAML::Node(YAML::NodeType::Map);
        YAML::Node next = cur[s];
        cur.reset(next);
      }
    }
    if (const auto dup = find_duplicate_key(value, parsed, norm))
      throw_usage("--set " + norm + ": " + dup->path + ": duplicate key at " + value_position(dup->second) +
                  " of the value (first at " + value_position(dup->first) + ")");
    paths.push_back(norm);
  }
  return paths;
}

/// Builds a Scenario from the tree, section by section.
class Loader {
 public:
  Loader(const YAML::Node& root, std::shared_ptr<const ConfigReader> reader, std::string base_dir)
      : root_(root), reader_(std::move(reader)), r_(*reader_), base_dir_(std::move(base_dir)) {}

  Scenario load() {
    r_.check_keys(root_, "",
                  {"name", "description", "model", "plant", "uncertainty", "reference", "initial_state", "simulation",
                   "metrics", "certify", "controllers"});
    s_.name = r_.string_or(root_, "name", "", "scenario");
    if (root_["description"].IsDefined()) r_.string(root_["description"], "description");
    load_model();
    load_simulation();
    load_plant();
    load_uncertainty();
    check_plant_in_declared_set();
    load_reference();
    check_disturbance_expressions();
    load_initial_state();
    load_metrics();
    load_certify();
    load_controllers();
    return std::move(s_);
  }

 private:
  YAML::Node section(const char* key, bool required) const {
    YAML::Node n = root_[key];
    if (required && !n.IsDefined())
      r_.fail(root_, key, std::string("missing section '") + key + "' (see docs/scenario-format.md)");
    return n;
  }

  std::vector<std::string> parameter_names() const {
    std::vector<std::string> names;
    for (const auto& p : s_.model->parameters()) names.push_back(p.name);
    return names;
  }

  void check_parameter_value(const YAML::Node& node, const std::string& path, int i, double v, double t,
                             bool timed) const {
    const auto& info = s_.model->parameters()[i];
    const bool finite = std::isfinite(v);
    const bool sign_ok = info.positive ? v > 0.0 : (!info.nonnegative || v >= 0.0);
    if (finite && sign_ok) return;  // the common case: no message to build (sampled 1001 times per expression)
    std::ostringstream os;
    if (!finite) {
      os << "evaluates to " << v;
      if (timed) os << " at t = " << t;
      os << " (expected a finite value)";
      r_.fail(node, path, os.str());
    }
    if (info.positive && !(v > 0.0)) {
      os << "must be > 0, got " << v;
      if (timed) os << " at t = " << t;
      os << " (" << info.description << " [" << info.unit << "])";
      r_.fail(node, path, os.str());
    }
    if (!info.positive && info.nonnegative && !(v >= 0.0)) {
      os << "must be >= 0, got " << v;
      if (timed) os << " at t = " << t;
      os << " (" << info.description << " [" << info.unit << "])";
      r_.fail(node, path, os.str());
    }
  }

  /// The one reading of the declared set (docs/scenario-format.md, uncertainty):
  /// it says what the true plant may be. A declared range must hold the true
  /// plant's value over the whole horizon, a declared constant or expression
  /// must equal it, and an undeclared parameter is known: the true plant has
  /// its nominal value. Monte Carlo, the certificates and LBR's automatic
  /// bound then describe the plant that is simulated. `uncertainty.allow_outside:
  /// true` accepts a true plant outside the set (a robustness test on
  /// purpose); the studies still read the set as declared.
  void check_plant_in_declared_set() {
    const YAML::Node& u = root_["uncertainty"];
    if (!u.IsDefined() || u.IsNull() || allow_outside_) return;
    const auto& info = s_.model->parameters();
    const ParameterSchedule& truth = s_.true_plant_prototype->schedule();
    const YAML::Node plant = root_["plant"].IsDefined() ? root_["plant"]["parameters"] : YAML::Node();
    const double t0 = s_.simulation.t0, t1 = t0 + s_.simulation.horizon;
    constexpr int kSamples = 1001;
    const auto fmt = [](double v) { return format_double(v); };
    for (std::size_t i = 0; i < info.size(); ++i) {
      const std::string& name = info[i].name;
      const ParameterSource& src = truth.sources()[i];
      const ParameterRange* d = nullptr;
      for (const auto& r : s_.uncertainty)
        if (r.name == name) d = &r;
      // Where to point: the true plant's value when given, else the declaration.
      const bool given = plant.IsDefined() && plant.IsMap() && plant[name].IsDefined();
      const YAML::Node at = given ? plant[name] : (d ? u[name] : (plant.IsDefined() ? plant : root_));
      const std::string path = given || !d ? "plant.parameters." + name : "uncertainty." + name;
      const std::string hint = " (widen uncertainty." + name +
                               ", or set uncertainty.allow_outside: true to test a plant outside the set on purpose)";
      for (int j = 0; j < kSamples; ++j) {
        const double t = t0 + (t1 - t0) * j / (kSamples - 1);
        const double v = src.fn ? src.fn(t) : src.value;
        // (formatted only for a message: this loop runs 1001 times per parameter)
        const auto when = [&] { return src.fn ? " at t = " + fmt(t) : std::string(); };
        if (!d) {
          const double nominal = s_.nominal_parameters[static_cast<Eigen::Index>(i)];
          if (std::abs(v - nominal) > 1e-12 * (1.0 + std::abs(nominal)))
            r_.fail(at, path,
                    "the true plant's " + name + " = " + fmt(v) + when() + " differs from the nominal " + fmt(nominal) +
                        ", but uncertainty does not declare " + name +
                        " (an undeclared parameter is known exactly; declare its range, or set "
                        "uncertainty.allow_outside: true)");
          continue;
        }
        const double want = d->fn ? d->fn(t) : d->lo;
        if (d->fn || !(d->lo < d->hi)) {
          if (std::abs(v - want) > 1e-9 * (1.0 + std::abs(want)))
            r_.fail(at, path,
                    "the true plant's " + name + " = " + fmt(v) + when() + " differs from the declared " +
                        (d->fn ? "uncertainty." + name + " = " + d->expression + " = " + fmt(want)
                               : "uncertainty." + name + " = " + fmt(want)) +
                        hint);
        } else if (v < d->lo || v > d->hi) {
          r_.fail(at, path,
                  "the true plant's " + name + " = " + fmt(v) + when() + " lies outside the declared uncertainty." +
                      name + " = [" + fmt(d->lo) + ", " + fmt(d->hi) + "]" + hint);
        }
        if (!src.fn && !d->fn) break;  // constants: one comparison
      }
    }
  }

  /// Samples an expression in t over the horizon; returns its min and max.
  std::pair<double, double> sample_expression(const Expression& e, const YAML::Node& node, const std::string& path,
                                              int param) const {
    const double t0 = s_.simulation.t0, t1 = t0 + s_.simulation.horizon;
    const int k = 1001;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int j = 0; j < k; ++j) {
      const double t = t0 + (t1 - t0) * j / (k - 1);
      const double v = e(t);
      if (param >= 0) check_parameter_value(node, path, param, v, t, true);
      lo = std::min(lo, v), hi = std::max(hi, v);
    }
    return {lo, hi};
  }

  /// One parameter a scenario names: its value node and key path.
  struct Named {
    YAML::Node value;
    std::string path;
  };

  /// The parameters a map of model.parameters, plant.parameters or
  /// uncertainty names (docs/scenario-format.md, parameters by name), by
  /// index in theta. A key is a parameter's name, or a group of parameters
  /// NAME.x/.y/.z (a URDF link's com, payload.com) or NAME.ixx ... .izz (a
  /// link's inertia) given as a list with one entry per component; nested
  /// maps spell a dotted name (`links: {link7: {mass: 2}}`). `ranges`: the
  /// uncertainty, where a parameter's own entry may be [lo, hi]. In the
  /// order the map declares them; a parameter set twice is an error.
  std::vector<std::pair<int, Named>> named_parameters(const YAML::Node& map, const std::string& where,
                                                      bool ranges) const {
    std::vector<std::pair<int, Named>> out;  // in declaration order
    if (!map.IsDefined() || map.IsNull()) return out;
    if (!map.IsMap()) r_.fail(map, where, "expected a map of parameter values");
    const auto& info = s_.model->parameters();
    std::vector<std::string> names;  // every name a key may take: parameters and groups
    for (const auto& p : info) {
      names.push_back(p.name);
      const auto dot = p.name.rfind('.');
      if (dot != std::string::npos) names.push_back(p.name.substr(0, dot));
    }
    std::sort(names.begin(), names.end());
    names.erase(std::unique(names.begin(), names.end()), names.end());
    auto components = [&](const std::string& group) {
      std::vector<int> idx;
      for (std::size_t i = 0; i < info.size(); ++i) {
        const auto& n = info[i].name;
        if (n.size() > group.size() + 1 && n.compare(0, group.size() + 1, group + ".") == 0 &&
            n.find('.', group.size() + 1) == std::string::npos)
          idx.push_back(static_cast<int>(i));
      }
      return idx;
    };
    auto is_prefix = [&](const std::string& k) {
      return std::any_of(names.begin(), names.end(), [&](const std::string& n) { return n.rfind(k + ".", 0) == 0; });
    };
    auto add = [&](int i, const YAML::Node& v, const std::string& path) {
      for (const auto& [j, g] : out)
        if (j == i)
          r_.fail(v, path,
                  "sets " + info[static_cast<std::size_t>(i)].name + " a second time (first at " + g.path + ")");
      out.emplace_back(i, Named{v, path});
    };
    std::function<void(const YAML::Node&, const std::string&, const std::string&)> walk = [&](const YAML::Node& m,
                                                                                              const std::string& prefix,
                                                                                              const std::string& path) {
      for (auto it = m.begin(); it != m.end(); ++it) {
        const std::string key = prefix + it->first.Scalar();
        const std::string kpath = path + "." + it->first.Scalar();
        const YAML::Node v = it->second;
        if (ranges && prefix.empty() && key == "allow_outside") continue;
        const int index = s_.model->parameter_index(key);
        const auto group = components(key);
        if (v.IsMap() && index < 0 && is_prefix(key)) {
          walk(v, key + ".", kpath);
        } else if (v.IsSequence() && !group.empty() && static_cast<int>(v.size()) == static_cast<int>(group.size()) &&
                   !(index >= 0 && ranges && v.size() == 2)) {
          for (std::size_t c = 0; c < group.size(); ++c) add(group[c], v[c], kpath + "[" + std::to_string(c) + "]");
        } else if (index >= 0) {
          add(index, v, kpath);
        } else if (!group.empty()) {
          std::string list;
          for (int c : group)
            list += (list.empty() ? "" : ", ") + info[static_cast<std::size_t>(c)].name.substr(key.size() + 1);
          r_.fail(v, kpath, "expected a list of " + std::to_string(group.size()) + " values (" + list + ")");
        } else {
          std::string what = "unknown parameter '" + key + "'";
          const std::string near = closest_match(key, names);
          what += near.empty() ? " (the model's parameters: " + join(parameter_names()) + ")"
                               : " (did you mean '" + near + "'?)";
          r_.fail(it->first, kpath, what);
        }
      }
    };
    walk(map, "", where);
    return out;
  }

  /// model: {type: urdf, file, gravity, payload}: the robot of a URDF file.
  void load_urdf_model_section(const YAML::Node& m) {
    if (!m["file"].IsDefined())
      r_.fail(m, "model.file", "missing (the URDF file of the robot, relative to the scenario)");
    const std::string file = r_.string(m["file"], "model.file");
    if (m["gravity"].IsDefined()) {
      const Vec g = r_.vector(m["gravity"], "model.gravity", 3);
      urdf_options_.gravity = Eigen::Vector3d(g[0], g[1], g[2]);
    }
    if (m["payload"].IsDefined()) {
      const YAML::Node pl = m["payload"];
      r_.check_keys(pl, "model.payload", {"link", "mass", "com"});
      if (!pl["link"].IsDefined()) r_.fail(pl, "model.payload.link", "missing (the link that carries the payload)");
      RigidBodyPayload p;
      p.link = r_.string(pl["link"], "model.payload.link");
      p.mass = r_.number_or(pl, "mass", "model.payload", 0.0);
      if (!(p.mass >= 0.0)) r_.fail(pl["mass"], "model.payload.mass", "must be >= 0 (kg)");
      if (pl["com"].IsDefined()) {
        const Vec c = r_.vector(pl["com"], "model.payload.com", 3);
        p.com = Eigen::Vector3d(c[0], c[1], c[2]);
      }
      urdf_options_.payload = p;
    }
    const YAML::Node at = m["payload"].IsDefined() ? m["payload"] : m["file"];
    const std::string at_path = m["payload"].IsDefined() ? "model.payload" : "model.file";
    r_.wrap(at, at_path, [&] { s_.model = load_urdf_model(resolve(file), urdf_options_); });
    s_.model_file = resolve(file);
  }

  /// A path the scenario gives, relative to its folder.
  std::string resolve(const std::string& file) const {
    const std::filesystem::path f(file);
    if (f.is_absolute() || base_dir_.empty()) return file;
    return (std::filesystem::path(base_dir_) / f).string();
  }

  /// plant: {type: urdf, file}: the true plant's inertial values from another
  /// URDF of the same robot (same joints, origins and axes, same massive links).
  void load_plant_urdf(const YAML::Node& m, std::vector<ParameterSource>& sources) {
    const auto* model = dynamic_cast<const RigidBodyModel*>(s_.model.get());
    if (!model)
      r_.fail(m["file"].IsDefined() ? m["file"] : m["type"], "plant.file",
              "a plant file needs a URDF model (model.type: urdf)");
    if (m["type"].IsDefined() && r_.string(m["type"], "plant.type") != "urdf")
      r_.fail(m["type"], "plant.type", "expected urdf (the plant's inertial values from a URDF of the same robot)");
    if (!m["file"].IsDefined()) r_.fail(m, "plant.file", "missing (the URDF file of the true plant)");
    const std::string file = r_.string(m["file"], "plant.file");
    std::shared_ptr<const RigidBodyModel> other;
    r_.wrap(m["file"], "plant.file", [&] { other = load_urdf_model(resolve(file), urdf_options_); });
    const auto& a = model->chain();
    const auto& b = other->chain();
    auto differ = [&](const std::string& what) {
      r_.fail(m["file"], "plant.file",
              what + " (the plant and the model share the robot's kinematics; only inertial values may differ)");
    };
    if (a.joints.size() != b.joints.size())
      differ("has " + std::to_string(b.joints.size()) + " moving joints, the model " + std::to_string(a.joints.size()));
    for (std::size_t j = 0; j < a.joints.size(); ++j) {
      const auto& x = a.joints[j];
      const auto& y = b.joints[j];
      if (x.name != y.name || x.type != y.type || (x.rotation - y.rotation).norm() > 1e-12 ||
          (x.translation - y.translation).norm() > 1e-12 || (x.axis - y.axis).norm() > 1e-12)
        differ("joint " + std::to_string(j + 1) + " ('" + y.name + "') differs from the model's ('" + x.name + "')");
    }
    const auto& pa = model->parameters();
    const auto& pb = other->parameters();
    if (pa.size() != pb.size()) differ("has other massive links than the model");
    for (std::size_t i = 0; i < pa.size(); ++i) {
      if (pa[i].name != pb[i].name) differ("has other massive links than the model ('" + pb[i].name + "')");
      if (pa[i].name.rfind("payload.", 0) != 0) sources[i] = ParameterSource{};
      if (pa[i].name.rfind("payload.", 0) != 0) sources[i].value = pb[i].nominal;
    }
  }

  void load_model() {
    const YAML::Node& m = section("model", true);
    const bool urdf = m["type"].IsDefined() && m["type"].IsScalar() && m["type"].Scalar() == "urdf";
    if (urdf)
      r_.check_keys(m, "model", {"type", "file", "gravity", "payload", "parameters", "R"});
    else
      r_.check_keys(m, "model", {"type", "dof", "parameters", "R"});
    const auto names = builtin_model_names();  // the model registry (models/model.hpp)
    const std::string expected = " (expected " + join_or(names) + ")";
    if (!m["type"].IsDefined()) r_.fail(m, "model.type", "missing" + expected);
    const std::string type = r_.string(m["type"], "model.type");
    ModelType model_type;
    if (urdf) {
      load_urdf_model_section(m);
    } else if (!find_model_type(type, &model_type)) {
      std::string what = "unknown model '" + type + "'";
      const std::string near = closest_match(type, names);
      what += near.empty() ? expected : " (did you mean '" + near + "'?)";
      r_.fail(m["type"], "model.type", what);
    }
    long dof = 0;
    if (urdf) {
      // built above
    } else if (model_type.takes_dof) {
      if (!m["dof"].IsDefined()) r_.fail(m, "model.dof", "missing (the " + type + " model needs dof)");
      // The scenario reader's guard against absurd input (a typo, an overflow),
      // not a limit of the library, which takes any number of degrees of freedom.
      constexpr long kScenarioMaxDof = 10000;
      dof = r_.integer(m["dof"], "model.dof", 1, kScenarioMaxDof);
    } else if (m["dof"].IsDefined()) {
      r_.fail(m["dof"], "model.dof", "only the linear model takes dof (" + type + " has a fixed size)");
    }
    if (!urdf) r_.wrap(m["type"], "model.type", [&] { s_.model = make_model(type, static_cast<int>(dof)); });
    n_ = s_.model->dof();

    const YAML::Node p = m["parameters"];
    const auto& info = s_.model->parameters();
    const auto pnames = parameter_names();
    const bool all_nominal =
        std::all_of(info.begin(), info.end(), [](const auto& i) { return std::isfinite(i.nominal); });
    if (!p.IsDefined() && !all_nominal)
      r_.fail(m, "model.parameters", "missing (expected values for: " + join(pnames) + ")");
    std::map<int, Named> given;
    for (auto& [i, g] : named_parameters(p, "model.parameters", false)) given.emplace(i, std::move(g));
    s_.nominal_parameters.resize(static_cast<int>(info.size()));
    for (std::size_t i = 0; i < info.size(); ++i) {
      const auto at = given.find(static_cast<int>(i));
      const std::string path = at != given.end() ? at->second.path : "model.parameters." + info[i].name;
      const YAML::Node v = at != given.end() ? at->second.value : YAML::Node(YAML::NodeType::Undefined);
      if (!v.IsDefined() && std::isfinite(info[i].nominal)) {
        s_.nominal_parameters[i] = info[i].nominal;  // the model's own value (a URDF's)
        continue;
      }
      if (!v.IsDefined()) {
        // The linear model's damping and stiffness default to zero.
        if (type == "linear" && !info[i].positive) {
          s_.nominal_parameters[i] = 0.0;
          continue;
        }
        r_.fail(p, path, "missing (" + info[i].description + " [" + info[i].unit + "])");
      }
      s_.nominal_parameters[i] = r_.number(v, path);
      check_parameter_value(v, path, static_cast<int>(i), s_.nominal_parameters[i], 0.0, false);
    }

    s_.R = Mat::Identity(n_, n_);
    const YAML::Node R = m["R"];
    if (R.IsDefined() && !(R.IsScalar() && R.Scalar() == "identity")) {
      s_.R = r_.matrix(R, "model.R", n_);
      r_.wrap(R, "model.R", [&] { check_input_matrix(s_.R, n_, "model.R"); });
    }
    r_.wrap(m, "model", [&] { s_.nominal = std::make_shared<Plant>(s_.model, s_.nominal_parameters, s_.R); });
  }

  void load_simulation() {
    const YAML::Node& m = section("simulation", false);
    SimulationOptions& o = s_.simulation;
    if (!m.IsDefined()) return;
    const std::string P = "simulation";
    const std::vector<std::string> keys = {"t0",           "horizon",     "integrator", "dt",
                                           "rtol",         "atol",        "h_max",      "output_dt",
                                           "control_rate", "state_bound", "max_steps",  "max_output_bytes",
                                           "output_input"};
    r_.check_keys(m, P, keys);
    s_.locations[P] = r_.location(key_node(root_, P), P);
    for (const auto& k : keys)
      if (m[k].IsDefined()) s_.locations[P + "." + k] = r_.location(m[k], P + "." + k);
    auto positive = [&](const char* key, double& field) {
      field = r_.number_or(m, key, P, field);
      if (!(field > 0.0)) r_.fail(m[key], P + "." + key, "must be > 0 (got " + m[key].Scalar() + ")");
    };
    auto nonneg = [&](const char* key, double& field, const char* meaning) {
      field = r_.number_or(m, key, P, field);
      if (!(field >= 0.0))
        r_.fail(m[key], P + "." + key, "must be >= 0 (got " + m[key].Scalar() + "; " + meaning + ")");
    };
    o.t0 = r_.number_or(m, "t0", P, o.t0);
    positive("horizon", o.horizon);
    if (m["integrator"].IsDefined()) {
      const std::string name = r_.string(m["integrator"], P + ".integrator");
      // The simulator's parser knows the integrators (and its message lists them).
      r_.wrap(m["integrator"], P + ".integrator", [&] { o.integrator = parse_integrator(name); });
    }
    positive("dt", o.dt);
    positive("rtol", o.rtol);
    positive("atol", o.atol);
    nonneg("h_max", o.h_max, "0: no limit");
    positive("output_dt", o.output_dt);
    nonneg("control_rate", o.control_rate, "in Hz, 0: continuous control");
    if (m["output_input"].IsDefined()) {
      const std::string name = r_.string(m["output_input"], P + ".output_input");
      r_.wrap(m["output_input"], P + ".output_input", [&] { o.output_input = parse_output_input(name); });
    }
    positive("state_bound", o.state_bound);
    o.max_steps = r_.integer_or(m, "max_steps", P, o.max_steps, 1, ConfigReader::kMaxInteger);
    positive("max_output_bytes", s_.max_output_bytes);
    try {
      validate(o);
    } catch (const Error& e) {
      // "simulation.KEY: what": located at KEY when the file gives it, else at the section.
      const std::string msg = e.what();
      const auto colon = msg.find(": ");
      const std::string head = msg.substr(0, colon);
      if (e.kind() != ErrorKind::kUsage || colon == std::string::npos || head.rfind(P + ".", 0) != 0) throw;
      const YAML::Node k = m[head.substr(P.size() + 1)];
      r_.fail(k.IsDefined() ? k : key_node(root_, P), head, msg.substr(colon + 2));
    }
    if (o.control_rate > 0.0) {
      // Every control period is a segment of at least one step, and must be resolvable.
      const double t1 = o.t0 + o.horizon, period = 1.0 / o.control_rate;
      const double res = kStepResolution * std::max({1.0, std::abs(o.t0), std::abs(t1)});
      const double periods = std::ceil(o.horizon * o.control_rate - 1e-9);
      const YAML::Node k = m["control_rate"].IsDefined() ? m["control_rate"] : key_node(root_, P);
      if (!(period >= res))
        r_.fail(k, P + ".control_rate",
                "is " + message_number(o.control_rate) + " Hz: its period " + message_number(period) +
                    " s is below the time resolution (expected a period >= 1e-14 x max(1, |t0|, |t0 + horizon|) = " +
                    message_number(res) + " s)");
      if (periods > static_cast<double>(o.max_steps))
        r_.fail(k, P + ".control_rate",
                "is " + message_number(o.control_rate) + " Hz: the run has " + message_number(periods) +
                    " control periods (horizon x control_rate) of at least one step each, more than "
                    "simulation.max_steps = " +
                    std::to_string(o.max_steps) +
                    " (lower simulation.control_rate, raise simulation.max_steps, or shorten simulation.horizon)");
    }
  }

  /// The key node of `key` in map `map` (for a location at the key itself), or
  /// the map when it lacks the key.
  static YAML::Node key_node(const YAML::Node& map, const std::string& key) {
    if (map.IsMap())
      for (auto it = map.begin(); it != map.end(); ++it)
        if (it->first.IsScalar() && it->first.Scalar() == key) return it->first;
    return map;
  }

  void load_plant() {
    const YAML::Node& m = section("plant", false);
    const auto& info = s_.model->parameters();
    std::vector<ParameterSource> sources(info.size());
    for (std::size_t i = 0; i < info.size(); ++i) sources[i].value = s_.nominal_parameters[i];
    std::vector<std::unique_ptr<Disturbance>> dist;
    if (m.IsDefined()) {
      r_.check_keys(m, "plant",
                    {"type", "file", "parameters", "disturbance", "engine", "timestep", "integrator", "extras",
                     "input_limits", "input_rate_limits"});
      engine_ = m["engine"].IsDefined() ? r_.string(m["engine"], "plant.engine") : "contrail";
      if (engine_ != "contrail" && engine_ != "mujoco")
        r_.fail(m["engine"], "plant.engine",
                "unknown engine '" + engine_ + "' (expected contrail, its own integrators, or mujoco)");
      if (engine_ != "mujoco")
        for (const char* key : {"timestep", "integrator", "extras"})
          if (m[key].IsDefined()) r_.fail(m[key], std::string("plant.") + key, "applies to plant.engine: mujoco only");
      // A URDF plant file gives the true plant's inertial values (with MuJoCo
      // too); an MJCF file is MuJoCo's only.
      const bool urdf_file = m["file"].IsDefined() && m["file"].IsScalar() &&
                             std::filesystem::path(m["file"].Scalar()).extension() == ".urdf";
      if (m["type"].IsDefined() || (m["file"].IsDefined() && (engine_ != "mujoco" || urdf_file)))
        load_plant_urdf(m, sources);
      const YAML::Node p = m["parameters"];
      if (p.IsDefined()) {
        for (const auto& [i, g] : named_parameters(p, "plant.parameters", false))
          sources[static_cast<std::size_t>(i)] = parameter_source(g.value, g.path, i);
      }
      const YAML::Node d = m["disturbance"];
      if (d.IsDefined()) {
        if (d.IsMap()) {
          add_disturbance(d, "plant.disturbance", dist);
        } else if (d.IsSequence()) {
          for (std::size_t k = 0; k < d.size(); ++k)
            add_disturbance(d[k], "plant.disturbance[" + std::to_string(k) + "]", dist);
        } else if (!d.IsNull()) {
          r_.fail(d, "plant.disturbance", "expected a list of disturbance maps {type: ...}");
        }
      }
    }
    std::shared_ptr<const PlantEngine> engine;
    if (engine_ == "mujoco") engine = load_mujoco(m, ParameterSchedule(sources).at(s_.simulation.t0));
    const Vec limits = m.IsDefined() ? input_limits(m["input_limits"], "plant.input_limits") : Vec();
    const Vec rates = m.IsDefined() ? input_limits(m["input_rate_limits"], "plant.input_rate_limits") : Vec();
    if (rates.size() && !(s_.simulation.control_rate > 0.0) && !engine)
      r_.fail(m["input_rate_limits"], "plant.input_rate_limits",
              "needs a sampled-data loop (simulation.control_rate > 0) or plant.engine: mujoco (in continuous time a "
              "rate limiter is a state of its own)");
    r_.wrap(m.IsDefined() ? m : root_, "plant", [&] {
      auto plant =
          std::make_shared<TruePlant>(s_.model, s_.R, ParameterSchedule(std::move(sources)), std::move(dist), engine);
      plant->set_input_limits(limits, rates);
      s_.true_plant_prototype = plant;
    });
  }

  /// plant.input_limits / plant.input_rate_limits: n values > 0 (or one for
  /// all), `.inf` for a coordinate without a limit; absent: empty.
  Vec input_limits(const YAML::Node& v, const std::string& path) const {
    if (!v.IsDefined() || v.IsNull()) return Vec();
    const int n = s_.model->dof();
    std::vector<YAML::Node> items;
    if (v.IsSequence())
      for (std::size_t i = 0; i < v.size(); ++i) items.push_back(v[i]);
    else
      items.assign(static_cast<std::size_t>(n), v);
    if (static_cast<int>(items.size()) != n)
      r_.fail(v, path,
              "has " + std::to_string(items.size()) + " entries (expected " + std::to_string(n) +
                  ", or one number for every coordinate)");
    Vec out(n);
    for (int i = 0; i < n; ++i) {
      const YAML::Node& x = items[static_cast<std::size_t>(i)];
      const std::string at = v.IsSequence() ? path + "[" + std::to_string(i) + "]" : path;
      if (!x.IsScalar()) r_.fail(x, at, "expected a number > 0 or .inf");
      const std::string& text = x.Scalar();
      if (text == ".inf" || text == ".Inf" || text == ".INF" || text == "inf") {
        out[i] = std::numeric_limits<double>::infinity();
        continue;
      }
      out[i] = r_.number(x, at);
      if (!(out[i] > 0.0)) r_.fail(x, at, "must be > 0 (got " + message_number(out[i]) + "; .inf for no limit)");
    }
    return out;
  }

  /// plant: {engine: mujoco, file, timestep, integrator, extras} (engines/mujoco.hpp).
  std::shared_ptr<const PlantEngine> load_mujoco(const YAML::Node& m, const Vec& theta) const {
    auto model = std::dynamic_pointer_cast<const RigidBodyModel>(s_.model);
    if (!model)
      r_.fail(m["engine"], "plant.engine",
              "mujoco needs a robot model (model.type: urdf): the MuJoCo model's bodies take its links' parameters");
    MujocoPlantOptions o;
    o.file = m["file"].IsDefined() ? resolve(r_.string(m["file"], "plant.file")) : s_.model_file;
    o.timestep = r_.number_or(m, "timestep", "plant.timestep", 0.0);
    if (m["timestep"].IsDefined() && !(o.timestep > 0.0)) r_.fail(m["timestep"], "plant.timestep", "must be > 0 (s)");
    o.integrator = r_.string_or(m, "integrator", "plant.integrator", "rk4");
    if (o.integrator != "rk4" && o.integrator != "euler" && o.integrator != "implicit")
      r_.fail(m["integrator"], "plant.integrator",
              "unknown MuJoCo integrator '" + o.integrator + "' (expected " + mujoco_integrators() + ")");
    if (m["extras"].IsDefined()) {
      const std::string v = r_.string(m["extras"], "plant.extras");
      if (v != "true" && v != "false") r_.fail(m["extras"], "plant.extras", "expected true or false");
      o.extras = v == "true";
    }
    const YAML::Node at = m["file"].IsDefined() ? m["file"] : m["engine"];
    const std::string path = m["file"].IsDefined() ? "plant.file" : "plant.engine";
    std::shared_ptr<const PlantEngine> engine;
    r_.wrap(at, path, [&] { engine = make_mujoco_engine(model, theta, o); });
    r_.wrap(m, "plant", [&] { engine->validate(s_.simulation); });
    return engine;
  }

  /// A number, or an expression in t checked over the horizon.
  ParameterSource parameter_source(const YAML::Node& v, const std::string& path, int i) const {
    ParameterSource src;
    if (!v.IsScalar()) r_.fail(v, path, "expected a number or an expression in t");
    if (is_number(v.Scalar())) {
      src.value = r_.number(v, path);
      check_parameter_value(v, path, i, src.value, 0.0, false);
      return src;
    }
    std::optional<Expression> e;
    r_.wrap(v, path, [&] { e.emplace(v.Scalar(), std::vector<std::string>{"t"}, path); });
    sample_expression(*e, v, path, i);
    src.fn = std::move(*e);
    return src;
  }

  static bool is_number(const std::string& s) {
    if (s.empty()) return false;
    char* end = nullptr;
    std::strtod(s.c_str(), &end);
    return end == s.c_str() + s.size();
  }

  /// One disturbance entry, built by its registered type (contrail/io/registry.hpp).
  void add_disturbance(const YAML::Node& d, const std::string& path, std::vector<std::unique_ptr<Disturbance>>& out) {
    DisturbanceBuildContext ctx{s_.model, n_, &s_.simulation, path, [this](const ConfigNode& where, StateFunction f) {
                                  disturbance_checks_.push_back({where, std::move(f)});
                                }};
    if (auto term = build_disturbance(ConfigNodeAccess::make(reader_, d, path), ctx)) out.push_back(std::move(term));
  }

  void load_uncertainty() {
    const YAML::Node& m = section("uncertainty", false);
    if (!m.IsDefined() || m.IsNull()) return;
    if (!m.IsMap()) r_.fail(m, "uncertainty", "expected a map of parameter ranges");
    if (m["allow_outside"].IsDefined()) {
      const std::string v = r_.string(m["allow_outside"], "uncertainty.allow_outside");
      if (v != "true" && v != "false")
        r_.fail(m["allow_outside"], "uncertainty.allow_outside", "expected true or false");
      allow_outside_ = v == "true";
    }
    for (const auto& [index, g] : named_parameters(m, "uncertainty", true)) {
      const std::string name = s_.model->parameters()[static_cast<std::size_t>(index)].name;
      const std::string& path = g.path;
      const YAML::Node v = g.value;
      ParameterRange u;
      u.name = name;
      if (v.IsSequence()) {
        const Vec r = r_.vector(v, path, 2);
        u.lo = r[0], u.hi = r[1];
        if (!(u.lo <= u.hi)) {
          std::ostringstream os;
          os << "lower bound " << u.lo << " exceeds upper bound " << u.hi << " (expected [lo, hi] with lo <= hi)";
          r_.fail(v, path, os.str());
        }
        check_parameter_value(v[0], path, index, u.lo, 0.0, false);
      } else if (v.IsScalar() && is_number(v.Scalar())) {
        u.lo = u.hi = r_.number(v, path);
        check_parameter_value(v, path, index, u.lo, 0.0, false);
      } else if (v.IsScalar()) {
        std::optional<Expression> e;
        r_.wrap(v, path, [&] { e.emplace(v.Scalar(), std::vector<std::string>{"t"}, path); });
        std::tie(u.lo, u.hi) = sample_expression(*e, v, path, index);
        u.fn = std::move(*e);
        u.expression = v.Scalar();
      } else {
        r_.fail(v, path, "expected [lo, hi], a number or an expression in t");
      }
      s_.uncertainty.push_back(u);
    }
  }

  /// The reference, built by its registered type (contrail/io/registry.hpp).
  void load_reference() {
    const YAML::Node& m = section("reference", true);
    const std::string P = "reference";
    const ReferenceBuildContext ctx{s_.model, n_, &s_.simulation, P};
    s_.reference_prototype = build_reference(ConfigNodeAccess::make(reader_, m, P), ctx);
  }

  /// What disturbance builders asked for (DisturbanceBuildContext::check_along_reference),
  /// e.g. an expression disturbance: finite over the horizon, evaluated along
  /// the reference (q = qr(t), qd = qrd(t)) at 401 times.
  void check_disturbance_expressions() {
    if (disturbance_checks_.empty()) return;
    Vec qr(n_), qrd(n_), qrdd(n_);
    const double t0 = s_.simulation.t0, t1 = t0 + s_.simulation.horizon;
    for (int k = 0; k <= 400; ++k) {
      const double t = t0 + (t1 - t0) * k / 400.0;
      s_.reference_prototype->eval(t, qr, qrd, qrdd);
      for (auto& c : disturbance_checks_) {
        const double v = c.f(t, qr, qrd);
        if (!std::isfinite(v)) {
          std::ostringstream os;
          os << "evaluates to " << v << " at t = " << t
             << " along the reference (expected a finite force over the horizon)";
          c.where.fail(os.str());
        }
      }
    }
  }

  void load_initial_state() {
    const YAML::Node& m = section("initial_state", false);
    Vec qr(n_), qrd(n_), qrdd(n_);
    s_.reference_prototype->eval(s_.simulation.t0, qr, qrd, qrdd);
    s_.q0 = qr, s_.dq0 = qrd;  // default: start on the reference
    if (!m.IsDefined()) return;
    r_.check_keys(m, "initial_state", {"q", "dq"});
    if (m["q"].IsDefined()) s_.q0 = r_.vector(m["q"], "initial_state.q", n_);
    if (m["dq"].IsDefined()) s_.dq0 = r_.vector(m["dq"], "initial_state.dq", n_);
  }

  void load_metrics() {
    const YAML::Node& m = section("metrics", false);
    if (!m.IsDefined()) return;
    const std::string P = "metrics";
    r_.check_keys(
        m, P, {"t_a", "settling_tolerance", "contraction_stride", "metric", "synthesize_metric", "synthesis_max_dof"});
    MetricsOptions& o = s_.metrics;
    if (m["t_a"].IsDefined() && !m["t_a"].IsNull()) {
      o.t_a = r_.number(m["t_a"], P + ".t_a");
      const double t0 = s_.simulation.t0, t1 = t0 + s_.simulation.horizon;
      if (o.t_a < t0 || o.t_a > t1) {
        std::ostringstream os;
        os << "is " << o.t_a << " (expected a time in the run, " << t0 << " <= t_a <= " << t1 << ")";
        r_.fail(m["t_a"], P + ".t_a", os.str());
      }
    }
    o.settling_tolerance = r_.number_or(m, "settling_tolerance", P, o.settling_tolerance);
    if (!(o.settling_tolerance > 0.0)) r_.fail(m["settling_tolerance"], P + ".settling_tolerance", "must be > 0");
    // 0: the contraction rate is not computed.
    o.contraction_stride =
        static_cast<int>(r_.integer_or(m, "contraction_stride", P, o.contraction_stride, 0, kMaxInt));
    // The metric of the contraction rate; without one it is synthesised along the run.
    if (m["metric"].IsDefined()) o.metric = r_.spd_matrix_or(m, "metric", P, 2 * s_.model->dof(), 1.0);
    if (m["synthesize_metric"].IsDefined()) {
      const std::string v = r_.string(m["synthesize_metric"], P + ".synthesize_metric");
      if (v != "true" && v != "false")
        r_.fail(m["synthesize_metric"], P + ".synthesize_metric", "expected true or false");
      o.synthesize_metric = v == "true";
    }
    o.synthesis_max_dof = static_cast<int>(r_.integer_or(m, "synthesis_max_dof", P, o.synthesis_max_dof, 1, kMaxInt));
  }

  void load_certify() {
    const YAML::Node& m = section("certify", false);
    if (!m.IsDefined() || m.IsNull()) return;
    const std::string P = "certify";
    r_.check_keys(m, P,
                  {"metric", "paper_metric", "beta", "samples", "seed", "e_box", "de_box", "period", "stride",
                   "disturbance_bound", "xi", "synthesize", "max_condition", "region_scale", "prove", "proof_budget",
                   "proof_rate", "proof_rate_fraction", "proof_threads"});
    s_.locations[P] = r_.location(key_node(root_, P), P);
    if (m["stride"].IsDefined()) s_.locations[P + ".stride"] = r_.location(m["stride"], P + ".stride");
    const int n = s_.model->dof();
    CertifyOptions& o = s_.certify;
    if (m["metric"].IsDefined()) o.metric = r_.spd_matrix_or(m, "metric", P, 2 * n, 1.0);
    if (m["paper_metric"].IsDefined()) o.paper_metric = r_.spd_matrix_or(m, "paper_metric", P, 2 * n, 1.0);
    o.paper_beta = r_.number_or(m, "beta", P, o.paper_beta);
    if (!(o.paper_beta > 0.0)) r_.fail(m["beta"], P + ".beta", "must be > 0");
    o.samples = static_cast<int>(r_.integer_or(m, "samples", P, o.samples, 1, kMaxInt));
    o.seed = static_cast<unsigned long long>(
        r_.integer_or(m, "seed", P, static_cast<long>(o.seed), 0, ConfigReader::kMaxInteger));
    for (const char* key : {"e_box", "de_box"}) {
      if (!m[key].IsDefined()) continue;
      Vec b = r_.vector(m[key], P + "." + key, n, true);
      for (Eigen::Index i = 0; i < b.size(); ++i)
        if (b[i] < 0.0)
          r_.fail(m[key], P + "." + key,
                  "half-widths must be >= 0 (the box is [-w, w]; a negative width is a box "
                  "with lower > upper)");
      (std::string(key) == "e_box" ? o.e_box : o.de_box) = b;
    }
    if (m["period"].IsDefined()) {
      o.period = r_.number(m["period"], P + ".period");
      if (!(o.period > 0.0)) r_.fail(m["period"], P + ".period", "must be > 0");
    }
    o.stride = static_cast<int>(r_.integer_or(m, "stride", P, o.stride, 1, kMaxInt));
    if (m["disturbance_bound"].IsDefined()) {
      o.disturbance_bound = r_.number(m["disturbance_bound"], P + ".disturbance_bound");
      if (!(o.disturbance_bound >= 0.0)) r_.fail(m["disturbance_bound"], P + ".disturbance_bound", "must be >= 0");
    }
    if (m["xi"].IsDefined()) {
      o.xi = r_.number(m["xi"], P + ".xi");
      if (!(o.xi > 0.0)) r_.fail(m["xi"], P + ".xi", "must be > 0");
    }
    if (m["synthesize"].IsDefined()) {
      const std::string v = r_.string(m["synthesize"], P + ".synthesize");
      if (v != "true" && v != "false") r_.fail(m["synthesize"], P + ".synthesize", "expected true or false");
      o.synthesize = v == "true";
    }
    o.synthesis.max_condition = r_.number_or(m, "max_condition", P, o.synthesis.max_condition);
    if (!(o.synthesis.max_condition >= 1.0)) r_.fail(m["max_condition"], P + ".max_condition", "must be >= 1");
    o.region_scale = r_.number_or(m, "region_scale", P, o.region_scale);
    if (!(o.region_scale >= 0.0) || !std::isfinite(o.region_scale))
      r_.fail(m["region_scale"], P + ".region_scale", "must be >= 0");
    if (m["prove"].IsDefined()) {
      const std::string v = r_.string(m["prove"], P + ".prove");
      if (v != "true" && v != "false") r_.fail(m["prove"], P + ".prove", "expected true or false");
      o.proof.enabled = v == "true";
    }
    o.proof.budget_s = r_.number_or(m, "proof_budget", P, o.proof.budget_s);
    if (!(o.proof.budget_s > 0.0) || !std::isfinite(o.proof.budget_s))
      r_.fail(m["proof_budget"], P + ".proof_budget", "must be > 0 seconds");
    if (m["proof_rate"].IsDefined()) {
      o.proof.rate = r_.number(m["proof_rate"], P + ".proof_rate");
      if (!(o.proof.rate >= 0.0)) r_.fail(m["proof_rate"], P + ".proof_rate", "must be >= 0");
    }
    o.proof.rate_fraction = r_.number_or(m, "proof_rate_fraction", P, o.proof.rate_fraction);
    if (!(o.proof.rate_fraction > 0.0) || !(o.proof.rate_fraction <= 1.0))
      r_.fail(m["proof_rate_fraction"], P + ".proof_rate_fraction", "must be in (0, 1]");
    o.proof.threads = static_cast<int>(r_.integer_or(m, "proof_threads", P, o.proof.threads, 0, 1024));
  }

  void load_controllers() {
    const YAML::Node& m = section("controllers", true);
    if (!m.IsSequence() || m.size() == 0)
      r_.fail(m, "controllers", "expected a non-empty list of controllers ({name: ..., type: ..., gains})");
    std::set<std::string> seen;
    for (std::size_t k = 0; k < m.size(); ++k) {
      const YAML::Node c = m[k];
      const std::string at = "controllers[" + std::to_string(k) + "]";
      r_.require_map(c, at);
      if (!c["type"].IsDefined())
        r_.fail(c, at + ".type", "missing (expected one of: " + join(registered_controller_types()) + ")");
      ControllerSpec spec;
      spec.type = r_.string(c["type"], at + ".type");
      spec.name = c["name"].IsDefined() ? r_.string(c["name"], at + ".name") : spec.type;
      const bool safe = !spec.name.empty() && spec.name != "." && spec.name != ".." &&
                        std::all_of(spec.name.begin(), spec.name.end(), [](char ch) {
                          return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
                        });
      if (!safe)
        r_.fail(c["name"], at + ".name",
                "'" + spec.name + "' is not a valid name (expected letters, digits, '_', '-', '.': it names a folder)");
      if (!seen.insert(spec.name).second)
        r_.fail(c["name"].IsDefined() ? c["name"] : c, at + ".name",
                "duplicate controller name '" + spec.name + "' (names must be unique)");
      const ControllerBuildContext ctx{s_.nominal, s_.model, &s_.uncertainty, &s_.simulation,
                                       "controllers." + spec.name};
      spec.controller = build_controller(spec.type, ConfigNodeAccess::make(reader_, c, ctx.path), ctx);
      s_.controllers.push_back(std::move(spec));
    }
  }

  static std::string join(const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
    return out;
  }
  /// "a, b or c".
  static std::string join_or(const std::vector<std::string>& v) {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) out += (i == 0 ? "" : i + 1 == v.size() ? " or " : ", ") + v[i];
    return out;
  }

  const YAML::Node root_;
  const std::shared_ptr<const ConfigReader> reader_;
  const ConfigReader& r_;
  Scenario s_;
  struct DisturbanceCheck {
    ConfigNode where;
    StateFunction f;
  };
  std::vector<DisturbanceCheck> disturbance_checks_;
  bool allow_outside_ = false;       ///< uncertainty.allow_outside
  std::string model_file_;           // model.file, resolved (a URDF model)
  std::string engine_ = "contrail";  // plant.engine
  std::string base_dir_;             ///< the scenario file's folder ("" for a text)
  UrdfOptions urdf_options_;         ///< model.gravity and model.payload of a URDF model
  int n_ = 0;
};

}  // namespace

Scenario load_scenario_string(const std::string& yaml, const std::string& source_name,
                              const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    throw Error(ErrorKind::kUsage, source_name + ":" + std::to_string(e.mark.line + 1) + ":" +
                                       std::to_string(e.mark.column + 1) + ": syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(ErrorKind::kUsage, source_name + ": syntax error: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) {
    if (overrides.empty())
      throw_usage(source_name + ": the scenario is empty (expected a YAML map, see docs/scenario-format.md)");
  }
  // yaml-cpp keeps both entries of a repeated key and finds the first: the
  // second would be ignored without a word.
  if (const auto dup = find_duplicate_key(yaml, root)) {
    const YAML::Mark& a = dup->first;
    const YAML::Mark& b = dup->second;
    throw Error(ErrorKind::kUsage, source_name + ":" + std::to_string(b.line + 1) + ":" + std::to_string(b.column + 1) +
                                       ": " + dup->path + ": duplicate key (first at line " +
                                       std::to_string(a.line + 1) +
                                       (a.line == b.line ? ", column " + std::to_string(a.column + 1) : "") + ")");
  }
  const auto paths = apply_overrides(root, overrides);
  const auto reader = std::make_shared<const ConfigReader>(source_name, paths);
  Scenario s;
  try {
    // Files a scenario names (model.file) are relative to the scenario's folder.
    std::error_code ec;
    const std::filesystem::path src(source_name);
    const std::string base = std::filesystem::is_regular_file(src, ec) ? src.parent_path().string() : std::string();
    s = Loader(root, reader, base).load();
  } catch (const YAML::Exception& e) {
    throw Error(ErrorKind::kUsage, reader->location(YAML::Node(), "") + ": invalid scenario: " + e.msg);
  }
  s.source = source_name;
  s.yaml = overrides.empty() ? yaml : YAML::Dump(root) + "\n";
  return s;
}

Scenario load_scenario_file(const std::string& path, const std::vector<std::string>& overrides) {
  return load_scenario_string(read_text_file(path), path, overrides);
}

}  // namespace contrail
