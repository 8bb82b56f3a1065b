#pragma once
/// @file
/// `contrail sweep`: every combination of a grid of scenario settings (`--set`
/// key paths), each point a run of every controller or, with `--samples K`, a
/// Monte Carlo of K plants with common random numbers across the points
/// (studies/sweep.hpp). Writes, atomically, into the output folder:
///
///   sweep.csv    one row per point and controller: the grid values, the status, the metrics
///                (with samples: mean, median, p95 and max of each over the finished samples)
///   sweep.json   the grid, the settings, the counts; `timing`: wall times, ranks, threads,
///                the time in the runs and the share outside them
///   figures/     for a grid of two numeric keys: a heat map per controller
///
/// While it runs, every finished (point, sample) item is journaled in
/// `OUT.partial/` (study.json: what the sweep is; journal.csv: one line per
/// item, exact to the bit). A sweep stopped by a signal, a kill or a lost
/// machine continues with `resume`: only the missing items run, and the files
/// equal those of an uninterrupted sweep. `OUT.partial/` is removed once the
/// sweep is complete.

#include <atomic>
#include <iosfwd>
#include <string>
#include <vector>

#include "contrail/io/scenario.hpp"
#include "contrail/studies/sweep.hpp"

namespace contrail {

/// One key of the grid and its values, as YAML text (what --set would take).
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};

/// Parses one `--grid` argument: "KEY=v1,v2,..." (each value YAML, e.g. 5 or
/// rk4), "KEY=[v1, v2, ...]" (a YAML list: values that contain commas, e.g.
/// [[400, 400], [300, 300]]), "KEY=lo:hi:count" (count values evenly spaced,
/// ends included) or "KEY=lo:hi:count:log" (logarithmically spaced, lo > 0).
/// Throws a usage Error naming the argument.
SweepAxis parse_sweep_axis(const std::string& spec);

struct SweepOptions {
  std::vector<std::string> grid;  ///< --grid arguments, one axis each (the first varies slowest)
  long samples = 0;               ///< 0: one run per point; K: K plants per point
  std::uint64_t seed = 1;
  int threads = 0;  ///< 0: the machine's cores
  bool figures = true;
  /// Continue the unfinished sweep journaled in OUT.partial/ (it must be the
  /// same scenario, grid, samples and seed).
  bool resume = false;
  std::ostream* log = nullptr;
  bool live = false;  ///< a live progress line (a terminal)
  const std::atomic<bool>* cancel = nullptr;
  /// The ranks sharing the sweep (studies/distributed.hpp): every rank calls
  /// sweep_scenario with the same arguments; rank 0 keeps the journal and
  /// writes the files. nullptr: this process alone.
  StudyComm* comm = nullptr;
};

struct SweepReport {
  std::vector<SweepAxis> axes;
  SweepResult result;
  std::string out_dir;
  long resumed = 0;  ///< items taken from the journal (with resume)
  /// 0, or ErrorKind::kNumerical when the sweep was interrupted (partial).
  int exit_code() const;
};

/// The --set overrides of every point, the first axis varying slowest.
std::vector<std::vector<std::string>> sweep_points(const std::vector<SweepAxis>& axes);

/// Runs the sweep on the scenario and writes the folder (replacing an
/// existing one). Every point is loaded (and so validated) before any runs.
SweepReport sweep_scenario(const Scenario& scenario, const SweepOptions& options, const std::string& out_dir);

}  // namespace contrail
