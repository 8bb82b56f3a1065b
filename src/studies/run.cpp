/// @file
/// The run study: one or all controllers of a problem, typed results.

#include "contrail/studies/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "contrail/studies/metric_fit.hpp"

namespace contrail {

namespace {

using Clock = std::chrono::steady_clock;

/// Forwards every sample to several observers.
class Tee final : public Observer {
 public:
  explicit Tee(std::vector<Observer*> obs) : obs_(std::move(obs)) {}
  void on_sample(const Sample& s) override {
    for (Observer* o : obs_)
      if (o) o->on_sample(s);
  }

 private:
  std::vector<Observer*> obs_;
};

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", s);
  return buf;
}

}  // namespace

void synthesize_run_metric(const std::vector<Mat>& kept, const std::vector<double>& times,
                           const MetricSynthesisOptions& opts, ContractionMetrics& c, int max_samples,
                           const std::vector<double>* abscissas) {
  MetricFitOptions fo;
  fo.abscissas = abscissas;  // fit_metric ignores it unless there is one per matrix
  fo.synthesis = opts;
  fo.max_samples = max_samples;
  fo.relative_tolerance = true;
  fo.period = c.sampled ? c.period : 0.0;
  const MetricFit fit = fit_metric(kept, fo);
  c.synthesis_status = to_string(fit.synthesis.status);
  c.synthesis_message = fit.synthesis.message;
  if (!fit.has_metric()) return;
  c.metric_source = "synthesised";
  c.metric = fit.synthesis.M;
  c.condition_number = fit.synthesis.condition_number;
  c.rate = fit.min_rate;  // recomputed in the metric on every kept matrix
  c.rate_time = times[fit.argmin];
}

TrajectoryRecorder::TrajectoryRecorder(int n, bool applied) : n_(n), applied_(applied) {}

void TrajectoryRecorder::on_sample(const Sample& s) {
  // One resize per row (into the reserved room), then plain stores: a
  // push_back per value checked the capacity fifteen times.
  const std::size_t at = data_.size();
  data_.resize(at + static_cast<std::size_t>(columns()));
  double* p = data_.data() + at;
  *p++ = s.t;
  for (int i = 0; i < n_; ++i) *p++ = s.q[i];
  for (int i = 0; i < n_; ++i) *p++ = s.qd[i];
  for (int i = 0; i < n_; ++i) *p++ = s.qr[i];
  for (int i = 0; i < n_; ++i) *p++ = s.qrd[i];
  for (int i = 0; i < n_; ++i) *p++ = s.q[i] - s.qr[i];
  for (int i = 0; i < n_; ++i) *p++ = s.qd[i] - s.qrd[i];
  for (int i = 0; i < n_; ++i) *p++ = s.u[i];
  if (applied_)
    for (int i = 0; i < n_; ++i) *p++ = s.u_applied ? s.u_applied[i] : s.u[i];
  if (data_.size() == block_values_) flush();
}

void TrajectoryRecorder::stream_to(BlockSink sink, std::size_t block_rows) {
  sink_ = std::move(sink);
  block_values_ = std::max<std::size_t>(1, block_rows) * static_cast<std::size_t>(columns());
  data_.reserve(block_values_);
}

void TrajectoryRecorder::flush() {
  if (!sink_) return;
  sink_(*this);
  first_row_ += rows();
  data_.clear();  // the capacity stays: the next block reuses the same memory
}

std::string TrajectoryRecorder::csv_header(int n, bool applied) {
  std::string h = "t";
  for (const char* g : {"q", "dq", "qr", "dqr", "e", "de", "u"})
    for (int i = 1; i <= n; ++i) h += std::string(",") + g + "_" + std::to_string(i);
  if (applied)
    for (int i = 1; i <= n; ++i) h += ",u_applied_" + std::to_string(i);
  return h;
}

void finish_run_metric(ControllerRun& run, const RunStudyOptions& options) {
  if (run.deferred_kept.empty()) return;
  synthesize_run_metric(run.deferred_kept, run.deferred_times, options.synthesis, run.summary.metrics.contraction,
                        options.synthesis_samples, &run.deferred_abscissas);
  run.deferred_kept = {};
  run.deferred_times = {};
  run.deferred_abscissas = {};
}

ControllerRun run_controller(const Problem& problem, const ControllerSpec& spec, const RunStudyOptions& options,
                             Observer* extra) {
  const auto start = Clock::now();
  const TruePlant plant = problem.make_true_plant();
  const std::unique_ptr<Reference> ref = problem.make_reference();
  const int n = plant.dof();
  ClosedLoop loop(plant, *ref, *spec.controller);
  MetricsOptions mo = problem.metrics;
  mo.sampled_period = problem.simulation.control_rate > 0.0 ? 1.0 / problem.simulation.control_rate : 0.0;
  const bool given = mo.metric.size() == 0 && options.contraction_metric.size() != 0;
  if (given) mo.metric = options.contraction_metric;
  MetricsAccumulator metrics(n, problem.simulation.t0, problem.simulation.horizon, mo,
                             mo.contraction_stride > 0 ? &loop : nullptr);
  const double grid_rows = output_rows(problem.simulation);  // the output samples the run will see
  // What the per-sample lists reserve for (none for an absurd grid, which grows as it goes).
  const std::size_t reserved_rows = grid_rows > 0 && grid_rows < 1e9 ? static_cast<std::size_t>(grid_rows) : 0;
  if (reserved_rows > 0) metrics.reserve(reserved_rows);
  auto trajectory = std::make_shared<TrajectoryRecorder>(options.record ? n : 0, plant.input_may_saturate());
  const bool streamed = options.record && options.trajectory_sink;
  double sink_s = 0.0;  // the sink's time: not the simulation's (wall_time_s)
  if (streamed) {
    trajectory->stream_to(
        [&sink_s, &sink = options.trajectory_sink](const TrajectoryRecorder& block) {
          const auto t0 = Clock::now();
          sink(block);
          sink_s += std::chrono::duration<double>(Clock::now() - t0).count();
        },
        options.trajectory_block_rows);
  } else if (options.record) {
    // Up to 64 MiB up front; a longer grid grows as before.
    const double row_bytes = 8.0 * trajectory->columns();
    const double rows = std::min(grid_rows, 64.0 * 1024 * 1024 / row_bytes);
    if (rows > 0) trajectory->reserve(static_cast<std::size_t>(rows) + 1);
  }
  InertiaRatioRecorder inertia(plant, *problem.nominal, 10);
  if (reserved_rows > 0) inertia.reserve(reserved_rows);
  Tee tee(options.record ? std::vector<Observer*>{&metrics, trajectory.get(), &inertia, extra}
                         : std::vector<Observer*>{&metrics, extra});

  SimulationOptions sim = problem.simulation;
  const StudyControl& control = options.control;
  if (control.cancel) sim.cancel = control.cancel;
  if (control.progress) {
    sim.progress = [&](double fraction) {
      StudyProgress p;
      p.study = "run";
      p.item = spec.name;
      p.fraction = fraction;
      p.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
      control.progress(p);
    };
  }

  ControllerRun run;
  run.summary.result = simulate(plant, *ref, *spec.controller, problem.q0, problem.dq0, sim, tee);
  run.summary.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count() - sink_s;
  run.summary.scenario = problem.name;
  run.summary.controller = spec.name;
  run.summary.type = spec.type;
  run.summary.metrics = metrics.result();
  run.summary.metrics_options = problem.metrics;
  ContractionMetrics& c = run.summary.metrics.contraction;
  if (given) c.metric_source = "given";
  if (c.metric_source == "none" && mo.synthesize_metric && !metrics.kept_matrices().empty() &&
      n > mo.synthesis_max_dof) {
    c.synthesis_status = "skipped";
    c.synthesis_message = "skipped: " + std::to_string(n) +
                          " degrees of freedom > metrics.synthesis_max_dof = " + std::to_string(mo.synthesis_max_dof) +
                          " (raise it to synthesise a " + std::to_string(2 * n) + " x " + std::to_string(2 * n) +
                          " metric)";
  } else if (c.metric_source == "none" && mo.synthesize_metric && !metrics.kept_matrices().empty()) {
    if (options.defer_synthesis) {  // finish_run_metric later
      metrics.take_kept(run.deferred_kept, run.deferred_times, run.deferred_abscissas);
    } else {
      synthesize_run_metric(metrics.kept_matrices(), metrics.kept_times(), options.synthesis, c,
                            options.synthesis_samples, &metrics.kept_abscissas());
    }
  }
  run.summary.simulation = problem.simulation;
  run.summary.simulation.progress = nullptr;
  run.summary.simulation.cancel = nullptr;
  if (streamed) {
    trajectory->flush();  // the last block (not in the timed part: the sink writes it)
  } else {
    run.trajectory = std::move(trajectory);
  }
  run.inertia = inertia.samples();
  run.summary.coordinate_names = problem.model->coordinate_names();
  run.summary.coordinate_units = problem.model->coordinate_units();
  if (!run.inertia.empty()) {
    run.summary.max_true_inertia_norm = inertia.max_true_norm();
    run.summary.min_inertia_ratio = inertia.min_ratio();
    run.summary.max_inertia_ratio = inertia.max_ratio();
  }
  run.summary.eps = spec.controller->traits().eps;  // NaN (null) for controllers without one

  if (control.progress) {
    const std::string line = run_status_line(run);
    StudyProgress p;
    p.study = "run";
    p.item = spec.name;
    p.fraction = 1.0;
    p.elapsed_s = run.summary.wall_time_s;
    p.message = line;
    control.progress(p);
  }
  return run;
}

std::vector<ControllerRun> run_problem(const Problem& problem, const RunStudyOptions& options) {
  std::vector<ControllerRun> runs;
  for (const auto& spec : problem.controllers) runs.push_back(run_controller(problem, spec, options));
  return runs;
}

std::string run_status_line(const ControllerRun& run) {
  std::ostringstream line;
  const auto& r = run.summary.result;
  line << run.summary.controller << ": " << to_string(r.status);
  if (r.ok()) {
    line << ", " << seconds(r.t_end - run.summary.simulation.t0) << " s simulated in "
         << seconds(run.summary.wall_time_s) << " s (" << r.stats.steps << " steps)";
  } else {
    line << " at t = " << seconds(r.t_end) << " s";
    if (!r.message.empty()) line << ": " << r.message;
  }
  return line.str();
}

}  // namespace contrail
