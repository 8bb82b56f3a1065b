/// @file
/// run_scenario: the run study on all controllers of a scenario, written atomically.

#include "contrail/io/run.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>

#include "contrail/core/error.hpp"
#include "contrail/io/progress.hpp"
#include "contrail/plot/figures.hpp"

namespace contrail {

bool RunReport::all_ok() const {
  for (const auto& r : runs)
    if (!r.ok()) return false;
  return true;
}

int RunReport::exit_code() const { return all_ok() ? 0 : static_cast<int>(ErrorKind::kNumerical); }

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
  RunStudyOptions study;
  study.control =
      run_progress(options.log, options.progress, scenario.simulation.t0, scenario.simulation.horizon, options.cancel);
  for (const auto& spec : scenario.controllers) {
    ControllerRun run = run_controller(scenario, spec, study);
    const std::string staged = dir.path() + "/" + spec.name;
    std::error_code ec;
    std::filesystem::create_directory(staged, ec);
    if (ec) throw Error(ErrorKind::kIo, "cannot create " + staged + ": " + ec.message());
    write_trajectory_csv(staged + "/trajectory.csv", *run.trajectory);
    write_summary_json(staged + "/summary.json", run.summary);
    write_assumptions_csv(staged + "/assumptions.csv", run.inertia);
    report.dirs.push_back(dir.target() + "/" + spec.name);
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
