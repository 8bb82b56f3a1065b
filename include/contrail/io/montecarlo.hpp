#pragma once
/// @file
/// Monte Carlo over the declared uncertainty set: N plants drawn from the
/// scenario's `uncertainty` ranges (uniform, or truncated normal), optionally
/// with a dispersed initial state, every controller run on the same draws
/// (common random numbers). Sample k's draw depends only on (seed, k)
/// (SplitMix64 of both), so any sample can be replayed alone, a study can be
/// split into index ranges and merged, and results are bit-identical whatever
/// the thread count. Per-sample results stream to samples.csv in index order;
/// no trajectory is kept, so memory does not grow with N.

#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "contrail/io/output.hpp"
#include "contrail/io/scenario.hpp"

namespace contrail {

enum class Distribution { kUniform, kTruncatedNormal };
Distribution parse_distribution(const std::string& name);  ///< "uniform" | "truncated_normal"
std::string to_string(Distribution d);

struct MonteCarloOptions {
  long samples = 100;  ///< N >= 1 (the study's size: indices 0..N-1)
  std::uint64_t seed = 1;
  int threads = 1;  ///< >= 1
  Distribution distribution = Distribution::kUniform;
  /// Truncated normal: mean at the middle of each range, standard deviation
  /// this fraction of its width, truncated to the range.
  double sigma_fraction = 0.25;
  /// Uniform dispersion of the initial state: q0 +- q0_spread, dq0 +- dq0_spread
  /// (empty: none).
  Vec q0_spread, dq0_spread;
  /// Index range run by this process: [first, first + count) (count < 0: to N).
  long first = 0, count = -1;
  const std::atomic<bool>* cancel = nullptr;
  std::ostream* log = nullptr;  ///< progress bar with rate and ETA (nullptr: silent)
  bool figures = true;
};

/// One sample's draw.
struct SampleDraw {
  long index = 0;
  std::uint64_t state = 0;  ///< the generator seed of this sample: SplitMix64(seed, index)
  Vec theta;                ///< the true plant's parameters (constant ones; expressions stay expressions)
  Vec q0, dq0;
};

/// The draw of sample `index` (deterministic in (options, index)).
SampleDraw draw_sample(const Scenario& scenario, const MonteCarloOptions& options, long index);
/// A copy of the scenario whose true plant and initial state are sample k's.
Scenario sample_scenario(const Scenario& scenario, const SampleDraw& draw);

struct MonteCarloReport {
  long completed = 0;  ///< samples finished (x controllers)
  long requested = 0;
  bool partial = false;  ///< interrupted before the end
  std::string out_dir;
};

/// What run_montecarlo(scenario, ..., options, DIR) would write: samples.csv
/// (one row per sample and controller), its binary scratch columns, summary.json
/// and, with options.figures, the histograms and the error envelope (a row
/// every 10 ms of the horizon per controller and coordinate); numbers at
/// kBytesPerNumber bytes each. No trajectory is written per sample.
OutputEstimate estimate_montecarlo_output(const Scenario& scenario, const MonteCarloOptions& options);

/// Runs the study and writes DIR/samples.csv, DIR/summary.json (per
/// controller: mean, median, p95, max of each metric, success rate, worst
/// sample and its replay command) and DIR/figures (histograms, error
/// envelope), atomically. Throws a usage Error for N < 1, threads < 1, an
/// empty uncertainty set, a bad index range, or (before anything is written)
/// an estimate_montecarlo_output() over scenario.max_output_bytes or the free space.
MonteCarloReport run_montecarlo(const Scenario& scenario, const std::string& scenario_arg,
                                const MonteCarloOptions& options, const std::string& out_dir);

/// Reruns sample `index` alone like `contrail run` (full trajectories) into out_dir.
void replay_sample(const Scenario& scenario, const MonteCarloOptions& options, long index, const std::string& out_dir);

/// Merges the samples.csv of several (index-range) studies of the same
/// scenario into one study folder with its summary (and figures).
void merge_montecarlo(const std::vector<std::string>& dirs, const std::string& out_dir);

}  // namespace contrail
