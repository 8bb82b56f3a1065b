/// @file
/// run_scenario: the run study on all controllers of a scenario, written atomically.

#include "contrail/io/run.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <ostream>
#include <thread>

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
  TextFileWriter out(path);
  out.put("t,true_inertia_norm,nominal_inertia_norm,ratio\n");
  for (const auto& s : samples) {
    for (double v : {s.t, s.true_norm, s.nominal_norm}) {
      out.put_double(v);
      out.put(',');
    }
    out.put_double(s.ratio);
    out.put('\n');
  }
  out.close();
}

OutputEstimate estimate_run_output(const Scenario& scenario, const RunOptions& options) {
  const SimulationOptions& o = scenario.simulation;
  const double n = scenario.model ? scenario.model->dof() : 1;
  const double runs = static_cast<double>(scenario.controllers.size());
  const double rows = output_rows(o);
  const double inertia_rows = std::ceil(rows / 10.0);  // assumptions.csv: every 10th output sample
  // u_applied_* too where the applied input may differ from the commanded one.
  const double groups =
      scenario.true_plant_prototype && scenario.true_plant_prototype->input_may_saturate() ? 8.0 : 7.0;
  double per_run = rows * (1.0 + groups * n) * kBytesPerNumber + 16.0 * (1.0 + groups * n)  // trajectory.csv
                   + inertia_rows * 4.0 * kBytesPerNumber + 64.0                            // assumptions.csv
                   + 8192.0;                                                                // summary.json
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
  if (options.threads < 0)
    throw Error(ErrorKind::kUsage, "run: threads must be >= 0 (got " + std::to_string(options.threads) + ")");
  check_output_size(estimate_run_output(scenario, options), out_dir, scenario.max_output_bytes);
  AtomicDirectory dir(out_dir);
  RunReport report;
  report.out_dir = dir.target();
  const StudyControl control =
      run_progress(options.log, options.progress, scenario.simulation.t0, scenario.simulation.horizon, options.cancel);
  const std::size_t count = scenario.controllers.size();
  std::size_t threads = options.threads > 0 ? static_cast<std::size_t>(options.threads)
                                            : std::max(1U, std::thread::hardware_concurrency());
  threads = std::max<std::size_t>(1, std::min(threads, count));

  // Every slot is filled by one worker; the per-run lines go to the log in the
  // controllers' order, each as soon as it and those before it are done.
  std::vector<std::optional<ControllerRun>> runs(count);
  std::vector<std::string> lines(count);
  std::vector<char> done(count, 0);
  std::vector<std::exception_ptr> errors(count);
  std::size_t released = 0;
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  auto finish = [&](std::size_t i) {
    std::lock_guard<std::mutex> lock(mutex);
    done[i] = 1;
    for (; released < count && done[released]; ++released)
      if (!lines[released].empty() && control.progress) {
        StudyProgress p;
        p.study = "run";
        p.item = scenario.controllers[released].name;
        p.fraction = 1.0;
        p.message = lines[released];
        control.progress(p);
      }
  };
  auto work = [&] {
    while (!failed) {
      const std::size_t i = next++;
      if (i >= count) break;
      try {
        const ControllerSpec& spec = scenario.controllers[i];
        RunStudyOptions study;
        study.control.cancel = control.cancel;
        if (control.progress)
          study.control.progress = [&, i](const StudyProgress& p) {
            std::lock_guard<std::mutex> lock(mutex);
            if (p.message.empty())
              control.progress(p);
            else
              lines[i] = p.message;  // released in order by finish()
          };
        ControllerRun run = run_controller(scenario, spec, study);
        const std::string staged = dir.path() + "/" + spec.name;
        std::error_code ec;
        std::filesystem::create_directory(staged, ec);
        if (ec) throw Error(ErrorKind::kIo, "cannot create " + staged + ": " + ec.message());
        write_trajectory_csv(staged + "/trajectory.csv", *run.trajectory);
        write_summary_json(staged + "/summary.json", run.summary);
        write_assumptions_csv(staged + "/assumptions.csv", run.inertia);
        runs[i] = std::move(run);
      } catch (...) {
        errors[i] = std::current_exception();
        failed = true;
      }
      finish(i);
    }
  };
  if (threads == 1) {
    work();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (std::size_t t = 0; t < threads; ++t) pool.emplace_back(work);
    for (auto& t : pool) t.join();
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);  // the first controller's error, in order
  for (std::size_t i = 0; i < count; ++i) {
    report.dirs.push_back(dir.target() + "/" + scenario.controllers[i].name);
    report.runs.push_back(std::move(*runs[i]));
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
