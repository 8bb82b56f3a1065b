#pragma once
/// @file
/// Running a scenario: every controller in order, each with a fresh true
/// plant and reference, metrics (with the closed-loop contraction rate) and a
/// recorded trajectory, written atomically to DIR/<controller>/{trajectory.csv,
/// summary.json}.

#include <atomic>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "contrail/analysis/assumptions.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/scenario.hpp"

namespace contrail {

/// The outcome of one controller's run.
struct ControllerRun {
  RunSummary summary;
  /// The recorded trajectory (kept for post-processing: comparison, figures).
  std::shared_ptr<const TrajectoryRecorder> trajectory;
  /// ||N^(q(t))|| and ||N(q(t))|| along the run (every 10 output samples).
  std::vector<InertiaRatioSample> inertia;
  /// Final folder of this run's files, DIR/<controller name>.
  std::string dir;
  bool ok() const { return summary.result.ok(); }
};

/// The outcome of run_scenario.
struct RunReport {
  std::string out_dir;  ///< the final output folder
  std::vector<ControllerRun> runs;
  /// True when every run reached the horizon.
  bool all_ok() const;
  /// 0 when all_ok(), else 3 (ErrorKind::kNumerical): the CLI's exit code.
  int exit_code() const;
};

struct RunOptions {
  /// Progress and the final per-run line go here (nullptr: silent).
  std::ostream* log = nullptr;
  /// Rewrite a "name: 45% (t = 4.5 s)" line with \r (only after a run has
  /// taken a second, at most every 0.2 s). Off when the log is not a terminal.
  bool progress = false;
  /// When set and true, runs stop with status interrupted.
  const std::atomic<bool>* cancel = nullptr;
  /// Write DIR/comparison.csv and DIR/figures/ (gnuplot) after the runs.
  bool figures = true;
  /// Keep the trajectory and the inertia samples in the ControllerRun (off
  /// for Monte Carlo samples: only the metrics are needed, memory stays flat).
  bool record = true;
  /// Called after all runs with the *staging* folder (which becomes out_dir
  /// on success) and the report: the hook for extra files such as
  /// comparison.csv and figures, which are then part of the atomic output.
  std::function<void(const std::string& staging_dir, const RunReport& report)> after_runs;
};

/// Runs one controller of the scenario without writing files. `extra` (may
/// be null) observes the samples too.
ControllerRun run_controller(const Scenario& scenario, const ControllerSpec& spec, const RunOptions& options,
                             Observer* extra = nullptr);

/// Writes ||N^||, ||N|| and their ratio along a run (the paper's Fig. 6 data):
/// header t,true_inertia_norm,nominal_inertia_norm,ratio.
void write_assumptions_csv(const std::string& path, const std::vector<InertiaRatioSample>& samples);

/// What run_scenario(scenario, DIR, options) would write: per controller
/// output_rows() trajectory rows of 1 + 7n numbers, the assumptions.csv rows
/// (every 10th sample), summary.json, and with options.figures the decimated
/// plot data and the figures; numbers at kBytesPerNumber bytes each.
OutputEstimate estimate_run_output(const Scenario& scenario, const RunOptions& options);

/// Runs every controller in order and writes the output folder atomically
/// (see AtomicDirectory): per run DIR/<name>/{trajectory.csv, summary.json,
/// assumptions.csv}, then DIR/scenario.yaml, DIR/comparison.csv and the
/// figures in DIR/figures/ (options.figures). A run that does not reach the horizon is recorded
/// (status in summary.json) and does not stop the others. Throws Error(kIo)
/// if the output cannot be written (nothing is left behind then), and a usage
/// Error before anything is written when estimate_run_output() exceeds
/// scenario.max_output_bytes or the free space (check_output_size).
RunReport run_scenario(const Scenario& scenario, const std::string& out_dir, const RunOptions& options);

}  // namespace contrail
