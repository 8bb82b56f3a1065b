#include "contrail/io/tune.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <thread>

#include "contrail/core/error.hpp"
#include "contrail/core/format.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/registry.hpp"
#include "contrail/plot/figures.hpp"

namespace contrail {

namespace {

using json = nlohmann::ordered_json;

/// The `controllers` entry named `name` of the scenario's YAML.
YAML::Node controller_entry(const YAML::Node& root, const std::string& name) {
  const YAML::Node list = root["controllers"];
  for (std::size_t k = 0; list.IsSequence() && k < list.size(); ++k) {
    const YAML::Node c = list[k];
    const std::string n = c["name"].IsDefined()   ? c["name"].as<std::string>()
                          : c["type"].IsDefined() ? c["type"].as<std::string>()
                                                  : std::string();
    if (n == name) return c;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

/// The node at a dotted key path ("geodesic.steps") of a map; undefined when absent.
YAML::Node at_path(const YAML::Node& map, const std::string& key) {
  YAML::Node node;
  node.reset(map);  // rebinds (assignment would overwrite the referenced node)
  std::stringstream ss(key);
  std::string part;
  while (std::getline(ss, part, '.')) {
    if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& view = node;  // const lookups never insert keys
    const YAML::Node next = view[part];
    if (!next.IsDefined()) return next;
    node.reset(next);
  }
  return node;
}

double number(const YAML::Node& n, const std::string& where) {
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw_usage("tune: " + where + ": expected a number to start the search from (got '" + n.Scalar() + "')");
  }
}

/// A gain's current values: one number, or the diagonal of a matrix key (a
/// scalar s: s I; a list: the diagonal; a list of lists: its diagonal).
std::vector<double> current_values(const YAML::Node& entry, const TunableGain& g, int n, const std::string& where,
                                   bool* full_matrix) {
  const YAML::Node v = at_path(entry, g.key);
  if (!g.diagonal) return {v.IsDefined() && !v.IsNull() ? number(v, where) : g.fallback};
  std::vector<double> out(static_cast<std::size_t>(n), g.fallback);
  if (!v.IsDefined() || v.IsNull()) return out;
  if (v.IsScalar()) {
    const double s = v.Scalar() == "identity" ? 1.0 : number(v, where);
    std::fill(out.begin(), out.end(), s);
  } else if (v.IsSequence() && v.size() == static_cast<std::size_t>(n)) {
    for (int i = 0; i < n; ++i) {
      const YAML::Node row = v[static_cast<std::size_t>(i)];
      if (row.IsSequence()) {
        out[static_cast<std::size_t>(i)] = number(row[static_cast<std::size_t>(i)], where);
        for (int j = 0; j < n; ++j)
          if (j != i && number(row[static_cast<std::size_t>(j)], where) != 0.0) *full_matrix = true;
      } else {
        out[static_cast<std::size_t>(i)] = number(row, where);
      }
    }
  }
  return out;
}

struct Bound {
  double lo, hi;
};

Bound parse_bound(const std::string& text, const std::string& what) {
  const auto colon = text.find(':');
  double lo = 0, hi = 0;
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    std::size_t a = 0, b = 0;
    lo = std::stod(text.substr(0, colon), &a);
    hi = std::stod(text.substr(colon + 1), &b);
    if (a != colon || b != text.size() - colon - 1) throw std::invalid_argument("trailing");
  } catch (const std::exception&) {
    throw_usage("tune: --bound " + what + ": expected KEY=LO:HI, e.g. J=10:1e4 (got '" + text + "')");
  }
  if (!(lo <= hi)) throw_usage("tune: --bound " + what + ": LO must be <= HI");
  return {lo, hi};
}

/// A value as --set reads it back exactly (an integer without a point).
std::string yaml_number(double v, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(std::llround(v)));
  return format_double(v);
}

struct Layout {
  const ControllerSpec* spec = nullptr;
  std::vector<TunableGain> gains;  ///< the selected ones, in the registry's order
  bool full_matrix = false;        ///< a diagonal gain was given as a full matrix
};

Layout layout_of(const Scenario& s, const TuneOptions& o) {
  Layout l;
  std::string name = o.controller;
  if (name.empty()) {
    if (s.controllers.size() != 1) {
      std::string names;
      for (const auto& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
      throw_usage("tune: --controller is required: the scenario has " + std::to_string(s.controllers.size()) +
                  " controllers (" + names + ")");
    }
    name = s.controllers.front().name;
  }
  l.spec = s.find_controller(name);
  if (!l.spec) {
    std::string names;
    for (const auto& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
    throw_usage("tune: --controller " + name + ": no such controller (the scenario has: " + names + ")");
  }
  ControllerType type;
  if (!find_controller_type(l.spec->type, &type) || type.tunable.empty())
    throw_usage("tune: --controller " + name + ": type " + l.spec->type +
                " declares no tunable gains (ControllerType::tunable)");
  std::vector<std::string> known;
  for (const auto& g : type.tunable) known.push_back(g.key);
  for (const auto& k : o.gains)
    if (std::find(known.begin(), known.end(), k) == known.end()) {
      std::string list;
      for (const auto& x : known) list += (list.empty() ? "" : ", ") + x;
      throw_usage("tune: --gains: " + l.spec->type + " has no tunable gain '" + k + "' (expected: " + list + ")");
    }
  for (const auto& g : type.tunable)
    if (o.gains.empty() || std::find(o.gains.begin(), o.gains.end(), g.key) != o.gains.end()) l.gains.push_back(g);
  return l;
}

std::string controller_name(const Scenario& s, const TuneOptions& o) { return layout_of(s, o).spec->name; }

TuneStudyOptions study_options(const Scenario& s, const TuneOptions& o) {
  const int n = s.model->dof();
  TuneStudyOptions so;
  so.controller = controller_name(s, o);
  so.samples = o.samples;
  so.seed = o.seed;
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  so.threads = o.threads > 0 ? o.threads : static_cast<int>(std::min<long>(cores, std::max<long>(1, o.samples)));
  if (o.input_limit.size() == 1) {
    so.input_limit = Vec::Constant(n, o.input_limit[0]);
  } else if (!o.input_limit.empty()) {
    so.input_limit = Eigen::Map<const Vec>(o.input_limit.data(), static_cast<Eigen::Index>(o.input_limit.size()));
  } else if (s.true_plant_prototype->input_limits().size() > 0) {
    so.input_limit = s.true_plant_prototype->input_limits();
  }
  if (!o.weights.empty())
    so.weights = Eigen::Map<const Vec>(o.weights.data(), static_cast<Eigen::Index>(o.weights.size()));
  so.max_evaluations = o.evaluations;
  so.budget_s = o.budget_s;
  so.starts = o.starts;
  so.global_fraction = o.global_fraction;
  return so;
}

std::string status_word(const TuneEvaluation& e) {
  if (e.feasible) return "feasible";
  return e.failed > 0 ? "a run failed" : "over the input limit";
}

json eval_json(const TuneEvaluation& e, const std::vector<TuneParameter>& params) {
  json g = json::object();
  for (std::size_t i = 0; i < params.size() && i < e.values.size(); ++i) g[params[i].name] = e.values[i];
  json j = {{"index", e.index},
            {"stage", e.stage},
            {"gains", g},
            {"objective", std::isfinite(e.objective) ? json(e.objective) : json(nullptr)},
            {"worst_plant", e.worst_plant},
            {"input_ratio", e.input_ratio},
            {"failed_runs", e.failed},
            {"feasible", e.feasible},
            {"elapsed_s", e.elapsed_s},
            {"cached", e.cached}};
  if (!e.failure.empty()) j["failure"] = e.failure;
  return j;
}

json vec_json(const Vec& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(std::isfinite(v[i]) ? json(v[i]) : json(nullptr));
  return a;
}

json runs_json(const std::vector<TunePlantRun>& runs, const Vec& limit) {
  json a = json::array();
  for (const auto& r : runs) {
    json m = vec_json(Vec());
    if (limit.size() > 0 && r.peak_abs_input.size() == limit.size()) {
      Vec margin = limit - r.peak_abs_input;
      m = vec_json(margin);
    }
    a.push_back({{"plant", r.index},
                 {"status", to_string(r.status)},
                 {"t_end", r.t_end},
                 {"error", std::isfinite(r.error) ? json(r.error) : json(nullptr)},
                 {"rms_error", vec_json(r.rms_error)},
                 {"peak_abs_input", vec_json(r.peak_abs_input)},
                 {"input_margin", m},
                 {"saturated_time", vec_json(r.saturated_time)}});
  }
  return a;
}

/// Per input: min over the plants of U_i - peak |u_i| (negative: over the limit).
Vec input_margins(const std::vector<TunePlantRun>& runs, const Vec& limit) {
  Vec m = Vec::Constant(limit.size(), std::numeric_limits<double>::infinity());
  for (const auto& r : runs)
    if (r.peak_abs_input.size() == limit.size()) m = m.cwiseMin(limit - r.peak_abs_input);
  return m;
}

void write_convergence_figure(const std::string& dir, const TuneResult& r, std::vector<std::string>& notes) {
  std::filesystem::create_directories(dir + "/figures");
  std::ostringstream dat;
  dat << "# evaluation objective feasible best_feasible_so_far\n";
  double best = std::numeric_limits<double>::infinity();
  for (const auto& e : r.history) {
    if (e.feasible) best = std::min(best, e.objective);
    dat << e.index << " " << (std::isfinite(e.objective) ? format_double(e.objective) : std::string("NaN")) << " "
        << (e.feasible ? 1 : 0) << " " << (std::isfinite(best) ? format_double(best) : std::string("NaN")) << "\n";
  }
  write_text_file(dir + "/figures/tune_convergence.dat", dat.str());
  std::ostringstream gp;
  gp << gnuplot_script_opening("Tuning convergence (generated by contrail tune)", 1100, 600, "tune_convergence")
     << "  set title \"contrail tune: worst-case steady-state RMS error per evaluation\"\n"
     << "  set xlabel \"evaluation\"\n  set ylabel \"F (worst case over the plants)\"\n  set logscale y\n"
     << "  set grid\n  set key top right\n"
     << "  plot \"tune_convergence.dat\" using 1:($3 > 0 ? $2 : 1/0) with points pt 7 ps 0.6 lc rgb \"#1f77b4\" "
        "title \"feasible\", \\\n"
     << "       \"\" using 1:($3 > 0 ? 1/0 : $2) with points pt 6 ps 0.6 lc rgb \"#d62728\" title \"infeasible\", "
        "\\\n"
     << "       \"\" using 1:4 with steps lw 2 lc rgb \"black\" title \"best feasible so far\"\n"
     << "  unset output\n}\n";
  write_text_file(dir + "/figures/tune_convergence.gp", gp.str());
  FigureReport rep;
  const std::string note = render_gnuplot_script(dir + "/figures", "tune_convergence.gp", "tune_convergence", rep);
  if (!note.empty()) notes.push_back(note);
}

StudyControl tune_progress(const TuneOptions& o) {
  StudyControl c;
  if (o.cancel) c.cancel = [cancel = o.cancel] { return cancel->load(std::memory_order_relaxed); };
  if (!o.log) return c;
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  const bool live = o.live;
  std::ostream* log = o.log;
  c.progress = [log, live, last](const StudyProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const bool end = p.done >= p.total;
    if (!end && now - *last < std::chrono::milliseconds(live ? 200 : 5000)) return;
    *last = now;
    char buf[64];
    std::snprintf(buf, sizeof buf, "tune %.*s: %ld/%ld, %.0f s: ", static_cast<int>(p.item.size()), p.item.data(),
                  p.done, p.total, p.elapsed_s);
    *log << (live ? "\r" : "") << buf << p.message << (live ? "\x1b[K" : "\n") << std::flush;
  };
  return c;
}

}  // namespace

int TuneReport::exit_code() const {
  return result.best.feasible && result.stopped != "interrupted" ? 0 : static_cast<int>(ErrorKind::kNumerical);
}

std::vector<TuneParameter> tune_parameters(const Scenario& s, const TuneOptions& o) {
  Layout l = layout_of(s, o);
  const int n = s.model->dof();
  const YAML::Node root = YAML::Load(s.yaml);
  const YAML::Node entry = controller_entry(root, l.spec->name);
  std::vector<TuneParameter> params;
  for (const auto& g : l.gains) {
    const std::string where = "controllers." + l.spec->name + "." + g.key;
    const std::vector<double> v = current_values(entry, g, n, where, &l.full_matrix);
    for (std::size_t i = 0; i < v.size(); ++i) {
      TuneParameter q;
      q.name = g.diagonal ? g.key + "[" + std::to_string(i + 1) + "]" : g.key;
      q.lo = g.lo;
      q.hi = g.hi;
      q.initial = v[i];
      q.log_scale = g.log_scale;
      q.integer = g.integer;
      params.push_back(q);
    }
  }
  for (const auto& b : o.bounds) {
    const auto eq = b.find('=');
    if (eq == std::string::npos) throw_usage("tune: --bound: expected KEY=LO:HI, e.g. J=10:1e4 (got '" + b + "')");
    const std::string key = b.substr(0, eq);
    const Bound r = parse_bound(b.substr(eq + 1), key);
    bool hit = false;
    for (auto& q : params)
      if (q.name == key || q.name.rfind(key + "[", 0) == 0) {
        q.lo = r.lo;
        q.hi = r.hi;
        hit = true;
      }
    if (!hit) {
      std::string list;
      for (const auto& q : params) list += (list.empty() ? "" : ", ") + q.name;
      throw_usage("tune: --bound " + key + ": not a gain being tuned (tuned: " + list + ")");
    }
  }
  // A starting value outside the range widens it (the scenario's own gains
  // are always a candidate).
  for (auto& q : params) {
    q.lo = std::min(q.lo, q.initial);
    q.hi = std::max(q.hi, q.initial);
  }
  if (l.full_matrix && o.log)
    *o.log << "tune: note: a full gain matrix is tuned as its diagonal (the tuned scenario has no off-diagonal "
              "entries)\n";
  return params;
}

std::vector<std::string> tune_overrides(const Scenario& s, const TuneOptions& o,
                                        const std::vector<TuneParameter>& params, const std::vector<double>& values) {
  const Layout l = layout_of(s, o);
  // --set finds a list entry by its `name`, else by its index.
  std::string address = "controllers." + l.spec->name;
  const YAML::Node list = YAML::Load(s.yaml)["controllers"];
  for (std::size_t i = 0; list.IsSequence() && i < list.size(); ++i)
    if (!list[i]["name"].IsDefined() && list[i]["type"].IsDefined() && list[i]["type"].Scalar() == l.spec->name)
      address = "controllers." + std::to_string(i);
  std::vector<std::string> out;
  std::size_t k = 0;
  for (const auto& g : l.gains) {
    std::string v;
    if (g.diagonal) {
      v = "[";
      for (int i = 0; i < s.model->dof(); ++i, ++k) v += (i ? ", " : "") + yaml_number(values.at(k), g.integer);
      v += "]";
    } else {
      v = yaml_number(values.at(k++), g.integer);
    }
    out.push_back(address + "." + g.key + "=" + v);
  }
  if (k != params.size()) throw Error(ErrorKind::kInternal, "tune: parameter layout mismatch");
  return out;
}

TuneReport tune_scenario_in_memory(const Scenario& s, const TuneOptions& o) {
  const std::vector<TuneParameter> params = tune_parameters(s, o);
  TuneStudyOptions so = study_options(s, o);
  const std::string name = so.controller;
  TuneControllerFactory factory = [&](const std::vector<double>& values) {
    const Scenario v = load_scenario_string(s.yaml, s.source, tune_overrides(s, o, params, values));
    return v.find_controller(name)->controller;
  };
  validate(so, s, params);  // refuse bad options before saying anything
  TuneReport rep;
  rep.input_limit = so.input_limit;
  if (o.log)
    *o.log << "tune " << name << ": " << params.size() << " values, " << so.samples << " plants, up to "
           << so.max_evaluations << " evaluations on " << so.threads << " thread" << (so.threads == 1 ? "" : "s")
           << "\n";
  rep.result = run_tune_study(s, params, factory, so, o.control ? *o.control : tune_progress(o));
  if (o.log && o.live) *o.log << "\n";
  if (rep.result.history.empty())
    throw Error(ErrorKind::kNumerical, "tune: interrupted before the first evaluation finished (nothing written)");
  rep.overrides = tune_overrides(s, o, params, rep.result.best.values);
  // Files the scenario names relative to its folder stay found from anywhere.
  std::vector<std::string> sets = rep.overrides;
  const YAML::Node root = YAML::Load(s.yaml);
  const std::filesystem::path src(s.source);
  std::error_code ec;
  if (std::filesystem::is_regular_file(src, ec)) {
    for (const char* key : {"model.file", "plant.file"}) {
      const YAML::Node f = at_path(root, key);
      if (f.IsDefined() && f.IsScalar() && !std::filesystem::path(f.Scalar()).is_absolute())
        sets.push_back(std::string(key) + "=" +
                       std::filesystem::absolute(src.parent_path() / f.Scalar()).lexically_normal().string());
    }
  }
  rep.tuned_yaml = load_scenario_string(s.yaml, s.source, sets).yaml;
  return rep;
}

std::string tune_json(const Scenario& s, const TuneOptions& o, const TuneReport& rep) {
  const TuneResult& r = rep.result;
  const TuneStudyOptions so = study_options(s, o);
  json params = json::array();
  for (const auto& q : r.parameters)
    params.push_back({{"name", q.name},
                      {"lo", q.lo},
                      {"hi", q.hi},
                      {"initial", q.initial},
                      {"log_scale", q.log_scale},
                      {"integer", q.integer}});
  json history = json::array();
  for (const auto& e : r.history) history.push_back(eval_json(e, r.parameters));
  json margins = json(nullptr);
  if (rep.input_limit.size() > 0) margins = vec_json(input_margins(r.best_runs, rep.input_limit));
  json j = {
      {"scenario", s.name},
      {"source", s.source},
      {"controller", so.controller},
      {"type", s.find_controller(so.controller)->type},
      {"objective", "max over the plants of sqrt(sum_i w_i rms_error_i^2), rms_error over [t_a, T] (metrics.t_a)"},
      {"samples", so.samples},
      {"seed", so.seed},
      {"threads", so.threads},
      {"weights", so.weights.size() ? vec_json(so.weights) : json(nullptr)},
      {"input_limit", rep.input_limit.size() ? vec_json(rep.input_limit) : json(nullptr)},
      {"max_evaluations", so.max_evaluations},
      {"budget_s", std::isfinite(so.budget_s) ? json(so.budget_s) : json(nullptr)},
      {"parameters", params},
      {"gains", eval_json(r.best, r.parameters)["gains"]},
      {"overrides", rep.overrides},
      {"best", eval_json(r.best, r.parameters)},
      {"feasible", r.best.feasible},
      {"input_margin", margins},
      {"initial", eval_json(r.initial, r.parameters)},
      {"improvement", std::isfinite(r.initial.objective) && std::isfinite(r.best.objective) && r.best.objective > 0
                          ? json(r.initial.objective / r.best.objective)
                          : json(nullptr)},
      {"plants", runs_json(r.best_runs, rep.input_limit)},
      {"initial_plants", runs_json(r.initial_runs, rep.input_limit)},
      {"evaluations", r.evaluations},
      {"closed_loop_runs", r.closed_loop_runs},
      {"stopped", r.stopped},
      {"deterministic", r.deterministic},
      {"wall_time_s", r.wall_time_s},
      {"history", history},
  };
  return j.dump(2) + "\n";
}

TuneReport tune_scenario(const Scenario& s, const TuneOptions& o, const std::string& out_dir) {
  TuneReport rep = tune_scenario_in_memory(s, o);
  AtomicDirectory dir(out_dir);  // staged after the search: a killed tuning leaves no half-written folder
  rep.out_dir = out_dir;
  const TuneResult& r = rep.result;
  const TuneStudyOptions so = study_options(s, o);

  std::ostringstream head;
  head << "# Tuned by contrail tune: controller " << so.controller << ", " << so.samples << " plants (seed " << so.seed
       << "), worst-case steady-state RMS error "
       << (std::isfinite(r.best.objective) ? format_double(r.best.objective) : std::string("inf"))
       << (r.best.feasible ? "" : " (NOT feasible)") << ".\n# See tune.json beside this file.\n";
  write_text_file(dir.path() + "/tuned.yaml", head.str() + rep.tuned_yaml);

  write_text_file(dir.path() + "/tune.json", tune_json(s, o, rep));

  std::ostringstream csv;
  csv << "evaluation,stage";
  for (const auto& q : r.parameters) csv << "," << q.name;
  csv << ",objective,input_ratio,failed_runs,feasible,cached,elapsed_s\n";
  for (const auto& e : r.history) {
    csv << e.index << "," << e.stage;
    for (double v : e.values) csv << "," << format_double(v);
    csv << "," << (std::isfinite(e.objective) ? format_double(e.objective) : std::string()) << ","
        << format_double(e.input_ratio) << "," << e.failed << "," << (e.feasible ? 1 : 0) << "," << (e.cached ? 1 : 0)
        << "," << format_double(e.elapsed_s) << "\n";
  }
  write_text_file(dir.path() + "/history.csv", csv.str());

  std::vector<std::string> notes;
  if (o.figures) write_convergence_figure(dir.path(), r, notes);
  dir.commit();
  if (o.log) {
    for (const auto& n : notes) *o.log << "figures: " << n << "\n";
    *o.log << "tune " << so.controller << ": " << r.evaluations << " evaluations, " << r.closed_loop_runs
           << " closed-loop runs in " << message_number(r.wall_time_s) << " s (stopped: " << r.stopped << ")\n";
    *o.log << "  initial F = "
           << (std::isfinite(r.initial.objective) ? message_number(r.initial.objective) : std::string("inf")) << " ("
           << status_word(r.initial) << "), tuned F = "
           << (std::isfinite(r.best.objective) ? message_number(r.best.objective) : std::string("inf")) << " ("
           << status_word(r.best) << ")\n";
    for (const auto& ov : rep.overrides) *o.log << "  --set " << ov << "\n";
    if (!r.best.feasible) *o.log << "tune: no feasible gains found; tuned.yaml holds the least infeasible ones\n";
  }
  return rep;
}

}  // namespace contrail
