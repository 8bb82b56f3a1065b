#pragma once
/// @file
/// `contrail tune`: robust gain tuning of one controller of a scenario over
/// its uncertainty set under an input limit (studies/tune.hpp; docs/tuning.md).
/// The gains searched are those the controller's registry entry declares
/// tunable (ControllerType::tunable, io/registry.hpp), starting from the
/// scenario's values. Writes, atomically, into the output folder:
///
///   tuned.yaml    the scenario with the tuned gains (rerun it to reproduce the objective)
///   tune.json     the gains, the objective, the constraint margins, the per-plant runs, the history
///   history.csv   one row per evaluation
///   figures/tune_convergence.{png,svg} (+ its gnuplot script and data)

#include <atomic>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include "contrail/io/scenario.hpp"
#include "contrail/studies/tune.hpp"

namespace contrail {

struct TuneOptions {
  std::string controller;  ///< the scenario's controller to tune (its name); empty: the only one
  long samples = 16;       ///< K plants drawn from the declared set
  std::uint64_t seed = 1;
  int threads = 0;  ///< 0: the machine's cores (at most K)
  /// Per input |u_i| <= U_i (one value: every input); empty: plant.input_limits, else none.
  std::vector<double> input_limit;
  std::vector<double> weights;  ///< of the error norm (empty: all 1)
  long evaluations = 200;       ///< the evaluation budget (1: evaluate the scenario's gains only)
  double budget_s = std::numeric_limits<double>::infinity();  ///< wall-clock budget [s]
  int starts = 3;                                             ///< local starts
  double global_fraction = 0.4;
  /// Keys to tune (e.g. {"J", "eps"}); empty: every tunable gain of the type.
  std::vector<std::string> gains;
  /// Search ranges replacing the registry's: "KEY=LO:HI" (every entry of a
  /// diagonal gain) or "KEY[i]=LO:HI" (entry i, 1-based).
  std::vector<std::string> bounds;
  bool figures = true;
  std::ostream* log = nullptr;  ///< progress and the final lines
  bool live = false;            ///< a live progress line (a terminal)
  const std::atomic<bool>* cancel = nullptr;
  /// Progress and cancellation from a caller (a notebook, a service): when
  /// set, used instead of log/live/cancel for the search's progress.
  const StudyControl* control = nullptr;
};

struct TuneReport {
  TuneResult result;
  std::string out_dir;
  /// The --set overrides that give the tuned gains ("controllers.NAME.KEY=VALUE").
  std::vector<std::string> overrides;
  std::string tuned_yaml;  ///< the text of tuned.yaml
  Vec input_limit;         ///< the limit used (empty: none)
  /// 0, or ErrorKind::kNumerical when no feasible gains were found or the search was interrupted.
  int exit_code() const;
};

/// The search parameters of controller `name` of the scenario (the registry's
/// tunable gains, selected and bounded per the options), starting at the
/// scenario's values; throws a located usage Error for an unknown gain or bound.
std::vector<TuneParameter> tune_parameters(const Scenario& scenario, const TuneOptions& options);
/// The --set overrides that give controller `name` the gains `values`.
std::vector<std::string> tune_overrides(const Scenario& scenario, const TuneOptions& options,
                                        const std::vector<TuneParameter>& parameters,
                                        const std::vector<double>& values);

/// tune.json's text for a finished tuning (see docs/tuning.md for its fields).
std::string tune_json(const Scenario& scenario, const TuneOptions& options, const TuneReport& report);

/// Tunes and writes the output folder (replacing an existing one; nothing is
/// left half-written).
TuneReport tune_scenario(const Scenario& scenario, const TuneOptions& options, const std::string& out_dir);

/// Tunes without writing anything (what tune_scenario and `contrail reproduce
/// --input-limit` share): the result, the overrides and tuned.yaml's text.
TuneReport tune_scenario_in_memory(const Scenario& scenario, const TuneOptions& options);

}  // namespace contrail
