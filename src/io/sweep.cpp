#include "contrail/io/sweep.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <thread>

#include "contrail/core/error.hpp"
#include "contrail/core/format.hpp"
#include "contrail/io/output.hpp"
#include "contrail/plot/figures.hpp"
#include "contrail/studies/montecarlo.hpp"
#include "io/journal.hpp"
#include "io/json_values.hpp"

namespace contrail {

namespace {

using json = nlohmann::ordered_json;

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

/// The whole text as a double, or false.
bool parse_double(const std::string& text, double* out) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size()) return false;
    *out = v;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string flow_yaml(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string number_or_empty(double v) { return std::isfinite(v) ? format_double(v) : std::string(); }

bool numeric_axis(const SweepAxis& a, std::vector<double>* values) {
  values->clear();
  for (const auto& v : a.values) {
    double x = 0;
    if (!parse_double(v, &x)) return false;
    values->push_back(x);
  }
  return true;
}

StudyControl sweep_progress(const SweepOptions& o) {
  StudyControl c;
  if (o.cancel) c.cancel = [cancel = o.cancel] { return cancel->load(std::memory_order_relaxed); };
  if (!o.log) return c;
  auto last = std::make_shared<std::chrono::steady_clock::time_point>();
  std::ostream* log = o.log;
  const bool live = o.live;
  c.progress = [log, live, last](const StudyProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const bool end = p.done >= p.total;
    if (!end && now - *last < std::chrono::milliseconds(live ? 200 : 5000)) return;
    *last = now;
    const double rate = p.elapsed_s > 0 ? static_cast<double>(p.done) / p.elapsed_s : 0.0;
    const int bar = static_cast<int>(30.0 * p.fraction);
    *log << (live ? "\r" : "") << "[" << std::string(static_cast<std::size_t>(bar), '=')
         << std::string(static_cast<std::size_t>(30 - bar), ' ') << "] " << p.done << "/" << p.total
         << " runs of the grid, ETA " << std::fixed << std::setprecision(0)
         << (rate > 0 ? static_cast<double>(p.total - p.done) / rate : 0.0) << " s" << std::defaultfloat
         << (live ? (end ? "\n" : "   ") : "\n") << std::flush;
  };
  return c;
}

/// The headline numbers of a cell: the steady-state RMS of ||e|| (from the
/// per-coordinate RMS values) and the largest peak |u_i|.
std::pair<double, double> headline(const SweepCell& cell, int n) {
  if (cell.values.empty()) return {std::nan(""), std::nan("")};
  double s = 0.0, peak = 0.0;
  for (int i = 0; i < n; ++i) s += cell.values[static_cast<std::size_t>(i)] * cell.values[static_cast<std::size_t>(i)];
  for (int i = 0; i < n; ++i) peak = std::max(peak, cell.values[static_cast<std::size_t>(2 * n + i)]);
  return {std::sqrt(s), peak};
}

void write_heat_maps(const std::string& dir, const Scenario& s, const std::vector<SweepAxis>& axes,
                     const SweepResult& r, long samples, std::vector<std::string>& notes) {
  std::vector<double> xv, yv;
  if (axes.size() != 2 || !numeric_axis(axes[0], &yv) || !numeric_axis(axes[1], &xv)) return;
  std::filesystem::create_directories(dir + "/figures");
  const int n = s.model->dof();
  const std::size_t nx = xv.size(), ny = yv.size();
  for (std::size_t c = 0; c < s.controllers.size(); ++c) {
    const std::string name = s.controllers[c].name;
    std::ostringstream dat;
    dat << "# x_index y_index " << axes[1].key << " " << axes[0].key << " rms_error_norm peak_abs_input ok_fraction\n";
    // pm3d corners: each cell drawn as a square around its grid index.
    for (std::size_t iy = 0; iy <= ny; ++iy) {
      for (std::size_t ix = 0; ix <= nx; ++ix) {
        const std::size_t cy = std::min(iy, ny - 1), cx = std::min(ix, nx - 1);
        const SweepPoint& pt = r.points[cy * nx + cx];
        double e = std::nan(""), u = std::nan(""), ok = std::nan("");
        if (!pt.cells.empty()) {
          std::tie(e, u) = headline(pt.cells[c], n);
          ok = static_cast<double>(pt.cells[c].ok) / static_cast<double>(std::max<long>(1, pt.cells[c].runs));
        }
        dat << static_cast<double>(ix) - 0.5 << " " << static_cast<double>(iy) - 0.5 << " " << format_double(xv[cx])
            << " " << format_double(yv[cy]) << " " << (std::isfinite(e) ? format_double(e) : "NaN") << " "
            << (std::isfinite(u) ? format_double(u) : "NaN") << " " << format_double(ok) << "\n";
      }
      dat << "\n";
    }
    const std::string stem = "sweep_" + name;
    write_text_file(dir + "/figures/" + stem + ".dat", dat.str());
    auto tics = [](const std::vector<double>& v) {
      std::string t = "(";
      for (std::size_t i = 0; i < v.size(); ++i)
        t += (i ? ", " : "") + std::string("\"") + message_number(v[i]) + "\" " + std::to_string(i);
      return t + ")";
    };
    std::ostringstream gp;
    const int panels = samples > 0 ? 3 : 2;
    gp << gnuplot_script_opening("Sweep heat maps of " + name + " (generated by contrail sweep)", 560 * panels, 520,
                                 stem)
       << "  set multiplot layout 1," << panels << " title \"contrail sweep: " << name
       << (samples > 0 ? " (mean over " + std::to_string(samples) + " plants)" : std::string()) << "\"\n"
       << "  set view map\n  set pm3d corners2color c1\n  set datafile missing \"NaN\"\n  unset key\n"
       << "  set xlabel \"" << axes[1].key << "\"\n  set ylabel \"" << axes[0].key << "\"\n"
       << "  set xtics " << tics(xv) << "\n  set ytics " << tics(yv) << "\n"
       << "  set xrange [-0.5:" << static_cast<double>(nx) - 0.5
       << "]\n  set yrange [-0.5:" << static_cast<double>(ny) - 0.5
       << "]\n  set format cb \"%.3g\"\n  set ylabel offset -1\n"
       << "  set title \"steady-state RMS of ||e||\"\n  splot \"" << stem << ".dat\" using 1:2:5 with pm3d\n"
       << "  set title \"peak |u_i|\"\n  splot \"" << stem << ".dat\" using 1:2:6 with pm3d\n";
    if (samples > 0)
      gp << "  set cbrange [0:1]\n  set title \"runs finished (fraction)\"\n  splot \"" << stem
         << ".dat\" using 1:2:7 with pm3d\n";
    gp << "  unset multiplot\n  unset output\n}\n";
    write_text_file(dir + "/figures/" + stem + ".gp", gp.str());
    FigureReport rep;
    const std::string note = render_gnuplot_script(dir + "/figures", stem + ".gp", stem, rep);
    if (!note.empty()) notes.push_back(note);
  }
}

/// What identifies a sweep for a resume: the effective scenario, the grid, samples and seed.
json study_identity(const Scenario& s, const std::vector<SweepAxis>& axes, const SweepOptions& o) {
  json a = json::array();
  for (const auto& x : axes) a.push_back({{"key", x.key}, {"values", x.values}});
  return {{"scenario_yaml", s.yaml}, {"source", s.source}, {"axes", a}, {"samples", o.samples}, {"seed", o.seed}};
}

/// One journal line: index, then per controller its status (an integer) and metrics.
std::string journal_line(const SweepItem& it) {
  std::string line = std::to_string(it.index);
  for (std::size_t c = 0; c < it.status.size(); ++c) {
    line += ',';  // appended apart: GCC 12 warns falsely on "," + std::string (bug 105329)
    line += std::to_string(static_cast<int>(it.status[c]));
    for (double v : it.metrics[c]) {
      line += ',';
      append_double(line, v);
    }
  }
  return line;
}

/// The journal's items (lines of journal_line); a malformed line is left
/// out, so its item runs again.
std::vector<SweepItem> read_journal(const std::vector<std::string>& lines, std::size_t controllers,
                                    std::size_t metrics) {
  std::vector<SweepItem> out;
  const std::size_t fields = 1 + controllers * (1 + metrics);
  for (const std::string& line : lines) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (f.size() != fields) continue;
    SweepItem it;
    char* end = nullptr;
    it.index = std::strtol(f[0].c_str(), &end, 10);
    bool good = *end == '\0';
    std::size_t k = 1;
    for (std::size_t c = 0; c < controllers && good; ++c) {
      const long st = std::strtol(f[k++].c_str(), &end, 10);
      good = *end == '\0' && st >= 0 && st <= static_cast<long>(RunStatus::kInterrupted);
      it.status.push_back(static_cast<RunStatus>(st));
      std::vector<double> m;
      for (std::size_t j = 0; j < metrics && good; ++j) {
        m.push_back(std::strtod(f[k++].c_str(), &end));
        good = *end == '\0';
      }
      it.metrics.push_back(std::move(m));
    }
    if (good) out.push_back(std::move(it));
  }
  return out;
}

}  // namespace

int SweepReport::exit_code() const { return result.partial ? static_cast<int>(ErrorKind::kNumerical) : 0; }

SweepAxis parse_sweep_axis(const std::string& spec) {
  const auto eq = spec.find('=');
  const std::string what = "sweep: --grid " + spec + ": ";
  if (eq == std::string::npos || eq == 0)
    throw_usage(what + "expected KEY=v1,v2,... or KEY=lo:hi:count (e.g. --grid controllers.cbr.eps=2,4,8)");
  SweepAxis a;
  a.key = trim(spec.substr(0, eq));
  const std::string rest = trim(spec.substr(eq + 1));
  if (rest.empty()) throw_usage(what + "no values");
  if (rest.front() == '[') {
    YAML::Node list;
    try {
      list = YAML::Load(rest);
    } catch (const YAML::Exception& e) {
      throw_usage(what + "cannot parse the list as YAML: " + e.msg);
    }
    if (!list.IsSequence() || list.size() == 0) throw_usage(what + "expected a non-empty YAML list of values");
    for (const auto& v : list) a.values.push_back(flow_yaml(v));
    return a;
  }
  std::vector<std::string> parts;
  std::stringstream ss(rest);
  std::string part;
  while (std::getline(ss, part, ':')) parts.push_back(trim(part));
  double lo = 0, hi = 0, count = 0;
  if ((parts.size() == 3 || parts.size() == 4) && parse_double(parts[0], &lo) && parse_double(parts[1], &hi) &&
      parse_double(parts[2], &count)) {
    const bool log = parts.size() == 4;
    if (log && parts[3] != "log") throw_usage(what + "the fourth field must be 'log' (got '" + parts[3] + "')");
    if (!(count >= 2) || count != std::floor(count) || count > 100000)
      throw_usage(what + "count must be an integer in [2, 100000]");
    if (log && !(lo > 0 && hi > 0)) throw_usage(what + "a logarithmic range needs lo > 0 and hi > 0");
    const long m = static_cast<long>(count);
    for (long i = 0; i < m; ++i) {
      const double f = static_cast<double>(i) / static_cast<double>(m - 1);
      const double v = log ? lo * std::pow(hi / lo, f) : lo + (hi - lo) * f;
      a.values.push_back(format_double(i == m - 1 ? hi : v));
    }
    return a;
  }
  std::stringstream cs(rest);
  while (std::getline(cs, part, ',')) {
    part = trim(part);
    if (part.empty()) throw_usage(what + "an empty value (expected v1,v2,...)");
    a.values.push_back(part);
  }
  return a;
}

std::vector<std::vector<std::string>> sweep_points(const std::vector<SweepAxis>& axes) {
  std::vector<std::vector<std::string>> points{{}};
  for (const auto& a : axes) {
    std::vector<std::vector<std::string>> next;
    for (const auto& p : points)
      for (const auto& v : a.values) {
        auto q = p;
        q.push_back(a.key + "=" + v);
        next.push_back(std::move(q));
      }
    points = std::move(next);
  }
  return points;
}

SweepReport sweep_scenario(const Scenario& s, const SweepOptions& o, const std::string& out_dir) {
  SweepReport rep;
  rep.out_dir = out_dir;
  if (o.grid.empty()) throw_usage("sweep: no grid (give --grid KEY=v1,v2,... at least once)");
  for (const auto& g : o.grid) {
    rep.axes.push_back(parse_sweep_axis(g));
    for (std::size_t k = 0; k + 1 < rep.axes.size(); ++k)
      if (rep.axes[k].key == rep.axes.back().key) throw_usage("sweep: --grid " + rep.axes.back().key + " given twice");
  }
  const auto overrides = sweep_points(rep.axes);
  // Every point loaded (and validated) before anything runs.
  std::vector<Problem> points;
  for (const auto& sets : overrides) {
    try {
      points.push_back(load_scenario_string(s.yaml, s.source, sets));
    } catch (const Error& e) {
      std::string at;
      for (const auto& x : sets) at += (at.empty() ? "" : ", ") + x;
      throw Error(e.kind(), "sweep: point " + at + ": " + e.what());
    }
  }
  SweepStudyOptions so;
  so.samples = o.samples;
  so.seed = o.seed;
  so.comm = o.comm && o.comm->size() > 1 ? o.comm : nullptr;
  const bool coordinator = !so.comm || so.comm->rank() == 0;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // The machine's cores, shared among the ranks on it.
  so.threads = o.threads > 0 ? o.threads : std::max(1, cores / (so.comm ? so.comm->ranks_on_this_node() : 1));
  const std::string identity = study_identity(s, rep.axes, o).dump(2) + "\n";
  validate(so, points);
  // The journal of a resumable sweep (rank 0 keeps it).
  std::unique_ptr<detail::StudyJournal> journal;
  if (coordinator) {
    journal = std::make_unique<detail::StudyJournal>(out_dir, identity, o.resume, "sweep",
                                                     "scenario, grid, --samples or --seed");
    if (o.resume) {
      so.completed =
          read_journal(journal->take_lines(), s.controllers.size(), sample_metric_columns(s.model->dof()).size());
      rep.resumed = static_cast<long>(so.completed.size());
    }
    validate(so, points);
    so.on_item = [&](const SweepItem& it) { journal->append(journal_line(it)); };
  }
  try {
    start_shared_study(so.comm, fingerprint_of(identity));
  } catch (...) {
    if (journal) journal->discard();
    throw;
  }
  if (o.log && journal)
    *o.log << "sweep: journaled in " << journal->dir() << " (stopped, it continues with --resume " << out_dir << ")\n";
  if (o.log && rep.resumed > 0) *o.log << "sweep: resuming: " << rep.resumed << " runs of the grid done before\n";
  if (o.log)
    *o.log << "sweep: " << points.size() << " points x " << s.controllers.size() << " controllers"
           << (o.samples > 0 ? " x " + std::to_string(o.samples) + " plants" : std::string()) << " on "
           << (so.comm ? std::to_string(so.comm->size()) + " ranks x " : std::string()) << so.threads << " thread"
           << (so.threads == 1 ? "" : "s") << "\n";
  const auto start = std::chrono::steady_clock::now();
  rep.result = run_sweep_study(points, so, sweep_progress(o));
  const SweepResult& r = rep.result;
  if (!r.coordinator) return rep;  // rank 0 writes the files
  const int n = s.model->dof();
  const auto metric_names = sample_metric_columns(n);
  // The staging folder only now: a sweep killed while it ran leaves its
  // journal, not a half-written folder. One left by a writer that was killed
  // (its process gone) is removed.
  detail::remove_stale_staging(out_dir);
  AtomicDirectory dir(out_dir);

  std::ostringstream csv;
  csv << "point";
  for (const auto& a : rep.axes) csv << "," << csv_field(a.key);
  csv << ",controller,type,status,runs,ok";
  for (const auto& m : metric_names) {
    if (o.samples == 0)
      csv << "," << m;
    else
      for (const char* st : {"_mean", "_median", "_p95", "_max"}) csv << "," << m << st;
  }
  csv << "\n";
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const SweepPoint& pt = r.points[i];
    for (std::size_t c = 0; c < s.controllers.size(); ++c) {
      csv << pt.index;
      for (const auto& set : overrides[i]) csv << "," << csv_field(set.substr(set.find('=') + 1));
      csv << "," << s.controllers[c].name << "," << s.controllers[c].type << ",";
      if (pt.cells.empty()) {
        csv << "interrupted,0,0";
        for (std::size_t m = 0; m < metric_names.size() * (o.samples == 0 ? 1 : 4); ++m) csv << ",";
        csv << "\n";
        continue;
      }
      const SweepCell& cell = pt.cells[c];
      csv << cell.status << "," << cell.runs << "," << cell.ok;
      for (std::size_t m = 0; m < metric_names.size(); ++m) {
        if (o.samples == 0) {
          csv << "," << number_or_empty(cell.values[m]);
        } else {
          const SweepStats& st = cell.stats[m];
          csv << "," << number_or_empty(st.mean) << "," << number_or_empty(st.median) << "," << number_or_empty(st.p95)
              << "," << number_or_empty(st.max);
        }
      }
      csv << "\n";
    }
  }
  write_text_file(dir.path() + "/sweep.csv", csv.str());

  json axes = json::array();
  for (const auto& a : rep.axes) axes.push_back({{"key", a.key}, {"values", a.values}});
  json ctrl = json::array();
  for (const auto& c : s.controllers) ctrl.push_back({{"name", c.name}, {"type", c.type}});
  json j = {{"scenario", s.name},         {"source", s.source},   {"axes", axes},   {"points", r.points.size()},
            {"controllers", ctrl},        {"samples", o.samples}, {"seed", o.seed}, {"items", r.items},
            {"items_done", r.items_done}, {"partial", r.partial}};
  std::vector<std::string> notes;
  if (o.figures) write_heat_maps(dir.path(), s, rep.axes, r, o.samples, notes);
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  j["timing"] = json_values::study_timing(r.wall_time_s, total_s, r.effort);
  write_text_file(dir.path() + "/sweep.json", j.dump(2) + "\n");
  dir.commit();
  if (!r.partial) {
    journal->finish();
  } else if (o.log) {
    *o.log << "sweep: interrupted after " << r.items_done << " of " << r.items
           << " runs of the grid; continue with --resume " << out_dir << "\n";
  }
  if (o.log)
    for (const auto& note : notes) *o.log << "figures: " << note << "\n";
  return rep;
}

}  // namespace contrail
