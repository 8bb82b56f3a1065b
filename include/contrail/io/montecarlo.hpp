#pragma once
/// @file
/// `contrail montecarlo`'s files: the Monte Carlo study
/// (studies/montecarlo.hpp) on a scenario, its samples streamed to
/// samples.csv in index order, summarised (mean, median, p95, max, worst
/// sample and its replay command) in summary.json with memory independent of
/// N, with histograms and the error envelope; replaying one sample; merging
/// index-range parts.

#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "contrail/io/output.hpp"
#include "contrail/io/scenario.hpp"
#include "contrail/studies/montecarlo.hpp"

namespace contrail {

/// "uniform" | "truncated_normal"; anything else: a usage Error naming --distribution.
Distribution parse_distribution(const std::string& name);

/// The study's options (studies/montecarlo.hpp) and what the command adds.
struct MonteCarloOptions : MonteCarloStudyOptions {
  const std::atomic<bool>* cancel = nullptr;
  std::ostream* log = nullptr;  ///< progress bar with rate and ETA (nullptr: silent)
  bool figures = true;          ///< histograms and the error envelope
  /// Continue the unfinished study journaled in OUT.partial/ (the same
  /// scenario and study options): only the missing samples run.
  bool resume = false;
};

struct MonteCarloReport {
  long completed = 0;  ///< samples finished (x controllers)
  long requested = 0;
  bool partial = false;  ///< interrupted before the end
  std::string out_dir;
  long resumed = 0;  ///< samples taken from the journal (with resume)
};

/// What run_montecarlo(scenario, ..., options, DIR) would write: samples.csv
/// (one row per sample and controller), its binary scratch columns, summary.json
/// and, with options.figures, the histograms and the error envelope (a row
/// every 10 ms of the horizon per controller and coordinate); numbers at
/// kBytesPerNumber bytes each. No trajectory is written per sample.
OutputEstimate estimate_montecarlo_output(const Scenario& scenario, const MonteCarloOptions& options);

/// Runs the study and writes DIR/samples.csv, DIR/summary.json (per
/// controller: mean, median, p95, max of each metric, success rate, worst
/// sample and its replay command; `timing`: wall times, ranks, threads and
/// the share of time outside the runs) and DIR/figures (histograms, error
/// envelope), atomically. While it runs, DIR.partial/ journals every finished
/// sample (study.json, journal.csv, envelope.bin: the error envelope, every
/// second); a study stopped by a signal or a kill continues with
/// options.resume, and its files equal those of an uninterrupted study.
/// With options.comm, every rank calls it with the same arguments; rank 0
/// keeps the journal and writes the files (the others return an empty report). Throws a usage Error for N < 1, threads
/// < 1, an empty uncertainty set, a bad index range, or (before anything is written) an estimate_montecarlo_output()
/// over scenario.max_output_bytes or the free space.
MonteCarloReport run_montecarlo(const Scenario& scenario, const std::string& scenario_arg,
                                const MonteCarloOptions& options, const std::string& out_dir);

/// Reruns sample `index` alone like `contrail run` (full trajectories) into out_dir.
void replay_sample(const Scenario& scenario, const MonteCarloOptions& options, long index, const std::string& out_dir);

/// Merges the samples.csv of several (index-range) studies of the same
/// scenario into one study folder with its summary (and figures).
void merge_montecarlo(const std::vector<std::string>& dirs, const std::string& out_dir);

}  // namespace contrail
