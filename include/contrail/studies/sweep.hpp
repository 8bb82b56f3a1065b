#pragma once
/// @file
/// The sweep study: a list of problems (the points of a grid of settings,
/// built by the caller, e.g. io/sweep.hpp from `--set` overrides), each run
/// once with its own true plant, or (with `samples` = K) on K plants drawn
/// from its declared set, with common random numbers across the points: plant
/// k of every point is draw k of the Monte Carlo study with the same seed
/// (studies/montecarlo.hpp), so two points differ only by their settings.
///
/// The work is a queue of (point, sample) items shared by the threads, so a
/// slow point (a diverging run is up to 10x slower) does not hold the others
/// up; results are stored by index and reduced in index order, so they do not
/// depend on the thread count.

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "contrail/studies/control.hpp"
#include "contrail/studies/distributed.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

/// One (point, sample) item of the work: item = point * max(1, samples) + sample.
struct SweepItem {
  long index = 0;
  std::vector<RunStatus> status;             ///< per controller
  std::vector<std::vector<double>> metrics;  ///< per controller: sample_metric_values (studies/montecarlo.hpp)
};

struct SweepStudyOptions {
  long samples = 0;        ///< K: 0 runs each point once on its true plant; K >= 1 a Monte Carlo of K plants
  std::uint64_t seed = 1;  ///< of the draws (with samples)
  int threads = 1;         ///< >= 1 (results do not depend on it)
  /// Items finished by an earlier, interrupted run of the same sweep (a
  /// resume): taken as they are, not rerun.
  std::vector<SweepItem> completed;
  /// Called on the coordinator after every item run here or on another rank
  /// (one call at a time, in completion order), e.g. to journal it for a later
  /// resume.
  std::function<void(const SweepItem&)> on_item;
  /// The ranks sharing the sweep (studies/distributed.hpp; started with
  /// start_shared_study). nullptr: this process alone.
  StudyComm* comm = nullptr;
};

/// Statistics of one metric over a point's finished samples (NaN where none).
struct SweepStats {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double median = std::numeric_limits<double>::quiet_NaN();
  double p95 = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
};

/// One controller at one point.
struct SweepCell {
  long runs = 0;  ///< 1, or K
  long ok = 0;    ///< runs that reached the horizon
  /// Without samples: the run's status ("ok", "diverged", ...); with samples:
  /// "ok" when all finished, else the first failure's status.
  std::string status;
  /// Per metric (sample_metric_columns, studies/montecarlo.hpp): the run's
  /// values, or with samples the statistics over the finished samples.
  std::vector<double> values;
  std::vector<SweepStats> stats;
};

struct SweepPoint {
  long index = 0;
  std::vector<SweepCell> cells;  ///< per controller, in the problem's order
};

struct SweepResult {
  std::vector<SweepPoint> points;  ///< every point, in order (an interrupted one has no cells)
  long items_done = 0, items = 0;  ///< (point, sample) items finished / in all
  bool partial = false;            ///< cancelled before the end
  double wall_time_s = 0.0;
  StudyEffort effort;  ///< ranks, threads and the time spent in the runs
  /// False on a rank other than 0 of a shared sweep: it ran items, rank 0 has
  /// the results (this one is empty).
  bool coordinator = true;
};

/// Statistics of `values` (NaN entries ignored): the mean, the median and the
/// 95th percentile interpolated linearly between order statistics, the max.
SweepStats sweep_stats(std::vector<double> values);

/// Throws a usage Error for no points, threads < 1, samples < 0, points whose
/// controllers differ (names), with samples a point without a declared
/// range, or a completed item out of range or of the wrong shape.
void validate(const SweepStudyOptions& options, const std::vector<Problem>& points);

/// Runs the sweep (validate() first). Progress: after every item (done /
/// items, elapsed); cancel: polled per item and inside the runs (from the
/// worker threads: it must be thread-safe). With options.comm, every rank
/// calls it. A point's items are reduced as soon as the last one is in, so
/// the memory held is that of the points under way.
SweepResult run_sweep_study(const std::vector<Problem>& points, const SweepStudyOptions& options,
                            const StudyControl& control = {});

}  // namespace contrail
