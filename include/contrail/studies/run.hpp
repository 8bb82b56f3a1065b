#pragma once
/// @file
/// The run study: one controller of a problem, or all of them in order, each
/// with a fresh true plant and reference, simulated over the horizon with the
/// run metrics (docs/method.md §12, with the closed-loop contraction rate),
/// Assumptions 1 and 2 along the run, and optionally the whole trajectory.
/// Returns typed results; writing them is the application's (io/run.hpp).

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "contrail/analysis/assumptions.hpp"
#include "contrail/contraction/synthesis.hpp"
#include "contrail/core/large_buffer.hpp"
#include "contrail/studies/control.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

/// Records every output sample: t, q, dq, qr, dqr, e = q - qr, de = dq - dqr,
/// u (the commanded input) and, with `applied`, u_applied (the input the
/// plant applied: Sample::u_applied, or u where a sample has none).
class TrajectoryRecorder final : public Observer {
 public:
  explicit TrajectoryRecorder(int n, bool applied = false);
  void on_sample(const Sample& s) override;
  /// Room for `rows` samples up front (the output grid's size, output_rows()),
  /// so that recording never reallocates and copies what it holds.
  void reserve(std::size_t rows) { data_.reserve(rows * static_cast<std::size_t>(columns())); }
  int dof() const { return n_; }
  /// Values per row: 1 + 7 n (1 + 8 n with the applied input), in the order of csv_header().
  int columns() const { return 1 + (applied_ ? 8 : 7) * n_; }
  bool has_applied() const { return applied_; }
  std::size_t rows() const { return data_.size() / static_cast<std::size_t>(columns()); }
  /// Row-major samples (in huge pages where the OS offers them: see
  /// core/large_buffer.hpp).
  using Storage = std::vector<double, LargeBufferAllocator<double>>;
  const Storage& data() const { return data_; }
  double at(std::size_t row, int column) const { return data_[row * columns() + column]; }
  /// Streams instead of keeping: every `block_rows` samples (>= 1),
  /// `sink(*this)` with the recorder holding just that block (first_row() is
  /// the index of its first row in the run), which is then dropped; flush()
  /// hands on the rest, possibly no row. The recorder's memory stays flat in
  /// the horizon, and it never touches fresh pages after the first block (they are
  /// slow on virtual machines: bench/RESULTS.md, session 22). The sink runs
  /// on the simulating thread; what it throws ends the simulation.
  using BlockSink = std::function<void(const TrajectoryRecorder&)>;
  void stream_to(BlockSink sink, std::size_t block_rows);
  /// With stream_to: hands on the rows not handed on yet (call it once, after the run).
  void flush();
  /// Index in the run of the first row held (0 unless streaming).
  std::size_t first_row() const { return first_row_; }
  /// The column names, comma-separated:
  /// "t,q_1,..,q_n,dq_1,..,dq_n,qr_1,..,dqr_1,..,e_1,..,de_1,..,u_1,..,u_n"
  /// (then ",u_applied_1,..,u_applied_n" with `applied`).
  static std::string csv_header(int n, bool applied = false);

 private:
  int n_;
  bool applied_ = false;
  Storage data_;
  BlockSink sink_;
  std::size_t block_values_ = 0;  ///< values per streamed block (0: not streaming)
  std::size_t first_row_ = 0;
};

/// What one run reports (the application writes it as summary.json).
struct RunSummary {
  std::string scenario;    ///< problem name
  std::string controller;  ///< controller name
  std::string type;        ///< controller type
  SimulationResult result;
  Metrics metrics;
  MetricsOptions metrics_options;
  SimulationOptions simulation;  ///< the settings used (without callbacks)
  /// The run's wall time (set-up and simulation), without the time a
  /// RunStudyOptions::trajectory_sink took.
  double wall_time_s = 0.0;
  /// The controller's robustness bound eps (Assumption 2), NaN when it has none.
  double eps = std::numeric_limits<double>::quiet_NaN();
  /// Names and units of the generalised coordinates (for plots).
  std::vector<std::string> coordinate_names, coordinate_units;
  /// Assumptions 1 and 2 along the run: max ||N^||, min and max ||N^|| / ||N||.
  double max_true_inertia_norm = std::numeric_limits<double>::quiet_NaN();
  double min_inertia_ratio = std::numeric_limits<double>::quiet_NaN();
  double max_inertia_ratio = std::numeric_limits<double>::quiet_NaN();
};

/// The outcome of one controller's run.
struct ControllerRun {
  RunSummary summary;
  /// The recorded trajectory (with RunStudyOptions::record; else empty; null
  /// when it went to RunStudyOptions::trajectory_sink).
  std::shared_ptr<const TrajectoryRecorder> trajectory;
  /// ||N^(q(t))|| and ||N(q(t))|| along the run (every 10 output samples; with record).
  std::vector<InertiaRatioSample> inertia;
  /// With RunStudyOptions::defer_synthesis: the kept closed-loop matrices,
  /// their times and spectral abscissas, waiting for finish_run_metric (which
  /// empties them); otherwise empty.
  std::vector<Mat> deferred_kept;
  std::vector<double> deferred_times, deferred_abscissas;
  bool ok() const { return summary.result.ok(); }
};

struct RunStudyOptions {
  /// Keep the trajectory and the inertia samples (off for Monte Carlo
  /// samples: only the metrics are needed, memory stays flat).
  bool record = true;
  /// Progress (study "run", item the controller, fraction of the horizon, at
  /// most every 1% of it; then one report with `message` when the run ends)
  /// and cancellation (the run ends with status interrupted).
  StudyControl control;
  /// The metric of the contraction rate when the problem names none
  /// (MetricsOptions::metric); the summary says "given". Empty: synthesised
  /// along the run (MetricsOptions::synthesize_metric).
  Mat contraction_metric;
  /// With `record`: the trajectory handed on to this sink in blocks of
  /// `trajectory_block_rows` rows as the run produces them (on the simulating
  /// thread, TrajectoryRecorder::stream_to) instead of kept;
  /// ControllerRun::trajectory is then null. `contrail run` writes
  /// trajectory.csv so (io/run.hpp, RunOptions::keep_trajectories).
  TrajectoryRecorder::BlockSink trajectory_sink;
  std::size_t trajectory_block_rows = 256;
  /// Settings of the synthesis along the run. Here beta_tolerance is
  /// relative to the spectral bound (|bound| * beta_tolerance, absolute).
  MetricSynthesisOptions synthesis = default_run_synthesis();
  /// Most matrices the synthesis sees at once (an even subset of the kept
  /// ones, refined by the worst violators; the rate is always recomputed on all).
  int synthesis_samples = 64;
  /// Leave the metric synthesis to a later finish_run_metric call, so that a
  /// caller can overlap it with other work (contrail run writes the
  /// trajectory meanwhile). The summary's contraction block is complete only
  /// after that call.
  bool defer_synthesis = false;
  static MetricSynthesisOptions default_run_synthesis() {
    MetricSynthesisOptions o;
    o.beta_tolerance = 1e-2;
    return o;
  }
};

/// The run's constant metric from its kept closed-loop matrices
/// (synthesize_metric, or synthesize_discrete_metric for a sampled loop), and
/// the rate along the run recomputed in it; fills `c`'s metric, rate,
/// synthesis status and message.
/// `abscissas` (optional, one per matrix): their spectral abscissas as the
/// run computed them (MetricsAccumulator::kept_abscissas), not recomputed.
void synthesize_run_metric(const std::vector<Mat>& kept, const std::vector<double>& times,
                           const MetricSynthesisOptions& opts, ContractionMetrics& c, int max_samples = 128,
                           const std::vector<double>* abscissas = nullptr);

/// Completes a run made with RunStudyOptions::defer_synthesis (the same
/// options): synthesises its metric from the kept matrices and fills the
/// summary's contraction block as run_controller would have. Nothing to do
/// for a run without deferred matrices.
void finish_run_metric(ControllerRun& run, const RunStudyOptions& options);

/// Runs one controller of the problem. `extra` (may be null) observes the samples too.
ControllerRun run_controller(const Problem& problem, const ControllerSpec& spec, const RunStudyOptions& options,
                             Observer* extra = nullptr);

/// Every controller of the problem in order (a run that does not reach the
/// horizon is recorded with its status and does not stop the others).
std::vector<ControllerRun> run_problem(const Problem& problem, const RunStudyOptions& options);

/// The text of the line that ends a run: "NAME: ok, 20 s simulated in 0.1 s
/// (1234 steps)" or "NAME: diverged at t = 3.2 s: MESSAGE".
std::string run_status_line(const ControllerRun& run);

}  // namespace contrail
