#pragma once
/// @file
/// Robust gain tuning over the uncertainty set under an input limit
/// (docs/tuning.md). The tuner chooses a controller's gains to minimise the
/// worst case, over K plants drawn from the declared set, of the steady-state
/// RMS tracking error, subject to every run finishing and every commanded
/// input staying within its limit:
///
///     minimise   F(x) = max_k  sqrt( sum_i w_i rms_i(x, k)^2 )        (rms over [t_a, T])
///     subject to max_k max_i  peak |u_i(x, k)| / U_i  <=  1,  every run ok
///
/// The plants are those of the Monte Carlo study (studies/montecarlo.hpp) with
/// the same seed: common random numbers, so F is a deterministic function of
/// the gains and two tunings of one scenario compare on the same plants.
///
/// The search runs in a box, each gain mapped to [0, 1] (logarithmically by
/// default). A global derivative-free stage (NLopt's DIRECT-L on a penalised
/// objective) is followed by a local one (COBYLA, with the input constraint as
/// a constraint, from the best distinct points found so far). The budget is a
/// number of evaluations (deterministic) and optionally a wall-clock limit
/// (which makes the stopping point depend on the machine: the result says so).
/// An evaluation runs the K plants on `threads` threads; the result does not
/// depend on the thread count.

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "contrail/studies/control.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

/// One scalar of the search: a gain, or one diagonal entry of a gain matrix.
struct TuneParameter {
  std::string name;  ///< e.g. "J[1]", "eps", "geodesic.steps"
  double lo = 0.0, hi = 0.0;
  double initial = 0.0;   ///< the problem's value (the search starts there too)
  bool log_scale = true;  ///< searched in log(value) (needs lo > 0)
  bool integer = false;   ///< rounded to the nearest integer before use
};

/// Builds the controller for one point of the search (values in the order of
/// the parameters, integers already rounded). May throw a usage Error for a
/// point the controller refuses; that point is then infeasible.
using TuneControllerFactory = std::function<std::shared_ptr<const Controller>(const std::vector<double>& values)>;

struct TuneStudyOptions {
  std::string controller;  ///< the problem's controller to tune (its name)
  long samples = 16;       ///< K >= 1 plants drawn from the declared set
  std::uint64_t seed = 1;  ///< of the draws (MonteCarloStudyOptions::seed)
  int threads = 1;         ///< worker threads per evaluation (the result does not depend on it)
  /// U_i > 0 per input (+inf: unlimited); empty: no input constraint.
  Vec input_limit;
  /// w_i >= 0 of the error norm; empty: all 1.
  Vec weights;
  long max_evaluations = 200;  ///< the budget in evaluations (>= 1; 1: the problem's gains only)
  /// Wall-clock budget [s]: the search stops at the first evaluation past it.
  double budget_s = std::numeric_limits<double>::infinity();
  double global_fraction = 0.4;  ///< share of max_evaluations for the global stage, in [0, 1)
  int starts = 3;                ///< local starts (distinct best points), >= 1
  double local_step = 0.05;      ///< COBYLA's initial step in the unit box
  double xtol = 1e-4;            ///< local stage: stop when the unit-box step is below this
};

/// Throws a usage Error naming the option for a bad setting or a problem that
/// has no such controller, no declared range, or limits of the wrong size.
void validate(const TuneStudyOptions& options, const Problem& problem, const std::vector<TuneParameter>& parameters);

/// One plant's run at one point.
struct TunePlantRun {
  long index = 0;  ///< the draw's index (studies/montecarlo.hpp, draw_sample)
  RunStatus status = RunStatus::kOk;
  double t_end = 0.0;
  double error = std::numeric_limits<double>::quiet_NaN();  ///< sqrt(sum w_i rms_i^2)
  Vec rms_error, peak_abs_input, saturated_time;
  bool ok() const { return status == RunStatus::kOk; }
};

/// One evaluation of the search.
struct TuneEvaluation {
  long index = 0;                                              ///< 0-based, in the order made
  std::string stage;                                           ///< "initial", "global" or "local K" (K = 1..starts)
  std::vector<double> values;                                  ///< the gains (integers rounded)
  double objective = std::numeric_limits<double>::infinity();  ///< F: worst-case error (+inf if a run failed)
  long worst_plant = -1;                                       ///< the draw index that gives F
  double input_ratio = 0.0;                                    ///< max_k max_i peak |u_i| / U_i (0 without limits)
  long failed = 0;         ///< runs that did not finish ok (or a controller that could not be built)
  std::string failure;     ///< the first failure, in words
  bool feasible = false;   ///< failed == 0 and input_ratio <= 1
  double elapsed_s = 0.0;  ///< since the study started, at the end of this evaluation
  bool cached = false;     ///< the same gains were evaluated before (no new run)
};

struct TuneResult {
  std::vector<TuneParameter> parameters;
  std::vector<TuneEvaluation> history;  ///< every evaluation, in order
  TuneEvaluation initial;               ///< the problem's own gains
  TuneEvaluation best;                  ///< the best feasible one; else the least infeasible (feasible false)
  std::vector<TunePlantRun> best_runs;  ///< per plant, at `best`
  std::vector<TunePlantRun> initial_runs;
  long evaluations = 0;       ///< history.size()
  long closed_loop_runs = 0;  ///< runs actually simulated (a cached point costs none)
  /// "evaluation budget", "converged", "time budget" or "interrupted".
  std::string stopped;
  bool deterministic = true;  ///< false when the wall-clock budget ended the search
  double wall_time_s = 0.0;
};

/// Runs the tuning (validate() first). Progress: after every evaluation
/// (done / max_evaluations, a message with the stage and the best so far);
/// cancel: polled between evaluations and inside the runs.
TuneResult run_tune_study(const Problem& problem, const std::vector<TuneParameter>& parameters,
                          const TuneControllerFactory& factory, const TuneStudyOptions& options,
                          const StudyControl& control = {});

/// The K plants the tuner uses (sample k of the Monte Carlo study with the
/// options' seed), with the contraction figures off (they do not enter F).
std::vector<Problem> tune_plants(const Problem& problem, const TuneStudyOptions& options);

/// Evaluates one point on the given plants (what the search does per point).
TuneEvaluation evaluate_tune_point(const std::vector<Problem>& plants, const std::string& controller,
                                   const std::shared_ptr<const Controller>& built, const TuneStudyOptions& options,
                                   std::vector<TunePlantRun>* runs = nullptr, const StudyControl& control = {});

}  // namespace contrail
