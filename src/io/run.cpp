/// @file
/// run_scenario: all controllers of a scenario, written atomically.

#include "contrail/io/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <sstream>

#include "contrail/controllers/cbr.hpp"
#include "contrail/core/error.hpp"
#include "contrail/plot/figures.hpp"

namespace contrail {

bool RunReport::all_ok() const {
  for (const auto& r : runs)
    if (!r.ok()) return false;
  return true;
}

int RunReport::exit_code() const { return all_ok() ? 0 : static_cast<int>(ErrorKind::kNumerical); }

namespace {

using Clock = std::chrono::steady_clock;

/// Forwards every sample to several observers.
class Tee final : public Observer {
 public:
  explicit Tee(std::vector<Observer*> obs) : obs_(std::move(obs)) {}
  void on_sample(const Sample& s) override {
    for (Observer* o : obs_)
      if (o) o->on_sample(s);
  }

 private:
  std::vector<Observer*> obs_;
};

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", s);
  return buf;
}

}  // namespace

ControllerRun run_controller(const Scenario& scenario, const ControllerSpec& spec, const RunOptions& options,
                             Observer* extra) {
  const auto start = Clock::now();
  const TruePlant plant = scenario.make_true_plant();
  const std::unique_ptr<Reference> ref = scenario.make_reference();
  const int n = plant.dof();
  ClosedLoop loop(plant, *ref, *spec.controller);
  MetricsAccumulator metrics(n, scenario.simulation.t0, scenario.simulation.horizon, scenario.metrics,
                             scenario.metrics.contraction_stride > 0 ? &loop : nullptr);
  auto trajectory = std::make_shared<TrajectoryRecorder>(options.record ? n : 0);
  InertiaRatioRecorder inertia(plant, *scenario.nominal, 10);
  Tee tee(options.record ? std::vector<Observer*>{&metrics, trajectory.get(), &inertia, extra}
                         : std::vector<Observer*>{&metrics, extra});

  SimulationOptions sim = scenario.simulation;
  if (options.cancel) sim.cancel = options.cancel;
  bool progress_shown = false;
  auto last_print = start;
  if (options.log && options.progress) {
    sim.progress = [&](double fraction) {
      const auto now = Clock::now();
      if (now - start < std::chrono::seconds(1) || now - last_print < std::chrono::milliseconds(200)) return;
      last_print = now;
      progress_shown = true;
      char buf[128];
      std::snprintf(buf, sizeof buf, "\r%s: %3.0f%% (t = %.3g s)   ", spec.name.c_str(), 100.0 * fraction,
                    sim.t0 + fraction * sim.horizon);
      *options.log << buf << std::flush;
    };
  }

  ControllerRun run;
  run.summary.result = simulate(plant, *ref, *spec.controller, scenario.q0, scenario.dq0, sim, tee);
  run.summary.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  run.summary.scenario = scenario.name;
  run.summary.controller = spec.name;
  run.summary.type = spec.type;
  run.summary.metrics = metrics.result();
  run.summary.metrics_options = scenario.metrics;
  run.summary.simulation = scenario.simulation;
  run.summary.simulation.progress = nullptr;
  run.summary.simulation.cancel = nullptr;
  run.trajectory = std::move(trajectory);
  run.inertia = inertia.samples();
  run.summary.coordinate_names = scenario.model->coordinate_names();
  run.summary.coordinate_units = scenario.model->coordinate_units();
  if (!run.inertia.empty()) {
    run.summary.max_true_inertia_norm = inertia.max_true_norm();
    run.summary.min_inertia_ratio = inertia.min_ratio();
    run.summary.max_inertia_ratio = inertia.max_ratio();
  }
  run.summary.eps = spec.controller->traits().eps;  // NaN (null) for controllers without one

  if (options.log) {
    std::ostringstream line;
    if (progress_shown) line << "\r" << std::string(spec.name.size() + 24, ' ') << "\r";
    const auto& r = run.summary.result;
    line << spec.name << ": " << to_string(r.status);
    if (r.ok()) {
      line << ", " << seconds(r.t_end - sim.t0) << " s simulated in " << seconds(run.summary.wall_time_s) << " s ("
           << r.stats.steps << " steps)";
    } else {
      line << " at t = " << seconds(r.t_end) << " s";
      if (!r.message.empty()) line << ": " << r.message;
    }
    *options.log << line.str() << "\n" << std::flush;
  }
  return run;
}

void write_assumptions_csv(const std::string& path, const std::vector<InertiaRatioSample>& samples) {
  std::string text = "t,true_inertia_norm,nominal_inertia_norm,ratio\n";
  for (const auto& s : samples)
    text += format_double(s.t) + "," + format_double(s.true_norm) + "," + format_double(s.nominal_norm) + "," +
            format_double(s.ratio) + "\n";
  write_text_file(path, text);
}

OutputEstimate estimate_run_output(const Scenario& scenario, const RunOptions& options) {
  const SimulationOptions& o = scenario.simulation;
  const double n = scenario.model ? scenario.model->dof() : 1;
  const double runs = static_cast<double>(scenario.controllers.size());
  const double rows = output_rows(o);
  const double inertia_rows = std::ceil(rows / 10.0);  // assumptions.csv: every 10th output sample
  double per_run = rows * (1.0 + 7.0 * n) * kBytesPerNumber + 16.0 * (1.0 + 7.0 * n)  // trajectory.csv
                   + inertia_rows * 4.0 * kBytesPerNumber + 64.0                      // assumptions.csv
                   + 8192.0;                                                          // summary.json
  double fixed = static_cast<double>(scenario.yaml.size());
  if (options.figures) {
    // Plot data: full resolution over the first 0.2 s, then about 3800 points
    // (plot/figures.cpp); the SVGs draw the same points: counted twice more.
    const double plotted = 0.2 / o.output_dt + 3802.0;
    per_run +=
        3.0 * (std::min(rows, plotted) * (1.0 + 4.0 * n) + std::min(inertia_rows, plotted) * 2.0) * kBytesPerNumber;
    fixed += 4.0 * 1024 * 1024 + runs * 1024.0 * (1.0 + n);  // PNGs, scripts, comparison.csv
  }
  OutputEstimate e;
  e.what = "a run of " + std::to_string(scenario.controllers.size()) + " controller" +
           (scenario.controllers.size() == 1 ? "" : "s");
  e.rows = runs * rows;
  e.bytes = runs * per_run + fixed;
  e.key = output_grid_key(o);
  e.location = scenario.location(e.key);
  e.remedy = e.key == "simulation.output_dt" ? "raise simulation.output_dt, shorten simulation.horizon"
                                             : "shorten simulation.horizon, raise simulation.output_dt";
  return e;
}

RunReport run_scenario(const Scenario& scenario, const std::string& out_dir, const RunOptions& options) {
  // Before anything is written (AtomicDirectory creates folders).
  check_output_size(estimate_run_output(scenario, options), out_dir, scenario.max_output_bytes);
  AtomicDirectory dir(out_dir);
  RunReport report;
  report.out_dir = dir.target();
  for (const auto& spec : scenario.controllers) {
    ControllerRun run = run_controller(scenario, spec, options);
    const std::string staged = dir.path() + "/" + spec.name;
    std::error_code ec;
    std::filesystem::create_directory(staged, ec);
    if (ec) throw Error(ErrorKind::kIo, "cannot create " + staged + ": " + ec.message());
    run.trajectory->write_csv(staged + "/trajectory.csv");
    write_summary_json(staged + "/summary.json", run.summary);
    write_assumptions_csv(staged + "/assumptions.csv", run.inertia);
    run.dir = dir.target() + "/" + spec.name;
    report.runs.push_back(std::move(run));
  }
  write_text_file(dir.path() + "/scenario.yaml", scenario.yaml);
  if (options.figures) {
    write_comparison_csv(dir.path());
    const FigureReport fig = render_figures(dir.path());
    if (options.log) {
      for (const auto& note : fig.notes) *options.log << "figures: " << note << "\n";
      if (fig.gnuplot) *options.log << "figures: " << fig.written.size() << " files in figures/\n";
    }
  }
  if (options.after_runs) options.after_runs(dir.path(), report);
  dir.commit();
  return report;
}

}  // namespace contrail
