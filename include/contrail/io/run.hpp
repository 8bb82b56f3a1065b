#pragma once
/// @file
/// `contrail run`'s files: the run study (studies/run.hpp) on every
/// controller of a scenario, written atomically to
/// DIR/<controller>/{trajectory.csv, summary.json, assumptions.csv}, with
/// DIR/scenario.yaml, DIR/comparison.csv and the figures.

#include <atomic>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "contrail/io/output.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/studies/run.hpp"

namespace contrail {

/// The outcome of run_scenario: the run study's results and where they went.
struct RunReport {
  std::string out_dir;  ///< the final output folder
  std::vector<ControllerRun> runs;
  /// Final folder of each run's files, DIR/<controller name> (in the order of runs).
  std::vector<std::string> dirs;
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
  /// Worker threads. The controllers' simulations run at the same time, one
  /// per worker; each run's metric synthesis and, with keep_trajectories, its
  /// trajectory.csv (formatted in chunks of rows, written in order) then go to
  /// whichever workers are free. 0: the machine's hardware threads. The results do not depend on
  /// it; the per-run lines in the log keep the controllers' order.
  int threads = 0;
  /// Keep each run's trajectory in the report (RunReport::runs, for a caller
  /// that reads it: Python, MuJoCo frames). False: each trajectory.csv is
  /// written by its simulation as the rows come, in blocks, and the report's
  /// trajectories are null. The rows then take no memory in proportion to the
  /// horizon (what still grows with it: the contraction points' matrices and
  /// the inertia samples, one per 10 rows each by default), and no fresh
  /// memory is touched for them. The files are the same either way.
  bool keep_trajectories = true;
  /// Called after all runs with the *staging* folder (which becomes out_dir
  /// on success) and the report: the hook for extra files, which are then
  /// part of the atomic output.
  std::function<void(const std::string& staging_dir, const RunReport& report)> after_runs;
};

/// Writes ||N^||, ||N|| and their ratio along a run (the paper's Fig. 6 data):
/// header t,true_inertia_norm,nominal_inertia_norm,ratio.
void write_assumptions_csv(const std::string& path, const std::vector<InertiaRatioSample>& samples);

/// What run_scenario(scenario, DIR, options) would write: per controller
/// output_rows() trajectory rows of 1 + 7n numbers, the assumptions.csv rows
/// (every 10th sample), summary.json, and with options.figures the decimated
/// plot data and the figures; numbers at kBytesPerNumber bytes each.
OutputEstimate estimate_run_output(const Scenario& scenario, const RunOptions& options);

/// Runs every controller (options.threads at a time) and writes the output folder atomically
/// (see AtomicDirectory): per run DIR/<name>/{trajectory.csv, summary.json,
/// assumptions.csv}, then DIR/scenario.yaml, DIR/comparison.csv and the
/// figures in DIR/figures/ (options.figures). A run that does not reach the horizon is recorded
/// (status in summary.json) and does not stop the others. Throws Error(kIo)
/// if the output cannot be written (nothing is left behind then), and a usage
/// Error before anything is written when estimate_run_output() exceeds
/// scenario.max_output_bytes or the free space (check_output_size).
RunReport run_scenario(const Scenario& scenario, const std::string& out_dir, const RunOptions& options);

}  // namespace contrail
