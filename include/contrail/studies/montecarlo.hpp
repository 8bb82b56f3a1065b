#pragma once
/// @file
/// The Monte Carlo study over the declared uncertainty set: N plants drawn
/// from the problem's ranges (uniform, or truncated normal), optionally with a
/// dispersed initial state, every controller run on the same draws (common
/// random numbers). Sample k's draw depends only on (seed, k): its stream is
/// stream_state(seed, k) (studies/random.hpp), so any sample can be replayed
/// alone, a study can be split into index ranges and merged, and results are
/// bit-identical whatever the thread count. Results stream to a SampleSink in
/// index order; no trajectory is kept, so memory does not grow with N.

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "contrail/studies/control.hpp"
#include "contrail/studies/distributed.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

enum class Distribution { kUniform, kTruncatedNormal };
std::string to_string(Distribution d);  ///< "uniform" | "truncated_normal"

struct MonteCarloStudyOptions;

/// One sample's draw.
struct SampleDraw {
  long index = 0;
  std::uint64_t state = 0;  ///< the stream's initial state: stream_state(seed, index)
  Vec theta;                ///< the true plant's parameters (constant ones; functions of t stay functions)
  Vec q0, dq0;
};

/// The draw of sample `index` (deterministic in (options, index)): the ranged
/// parameters in declaration order, then the q0 and dq0 spreads.
SampleDraw draw_sample(const Problem& problem, const MonteCarloStudyOptions& options, long index);
/// A copy of the problem whose true plant and initial state are the draw's:
/// the declared set says what the plants are, so ranged parameters take the
/// draw, declared constants and functions of t their declared values, and
/// undeclared parameters stay the true plant's.
Problem sample_problem(const Problem& problem, const SampleDraw& draw);

/// Names of the metric values of one run: per coordinate i = 1..n
/// rms_error_i, max_abs_error_i, peak_abs_input_i, total_variation_input_i,
/// then settling_time, control_energy, max_spectral_abscissa (metric-free) and
/// contraction_rate (in the metric of MonteCarloResult::metrics, the same for
/// every sample of a controller), then per coordinate saturated_time_i (the
/// time the applied input differed from the commanded one: input limits).
std::vector<std::string> sample_metric_columns(int n);
/// The values of sample_metric_columns(n) (NaN where a metric is missing).
std::vector<double> sample_metric_values(const Metrics& metrics, int n);

/// One controller's run on one sample.
struct SampleRun {
  RunStatus status = RunStatus::kOk;
  double t_end = 0.0;
  std::vector<double> metrics;  ///< sample_metric_values(); partial (not results) when !ok()
  bool ok() const { return status == RunStatus::kOk; }
};

/// One finished sample: its draw and a run per controller (problem order).
struct SampleResult {
  SampleDraw draw;
  std::vector<SampleRun> runs;
};

/// Receives the finished samples one at a time, in index order, from one
/// thread at a time (the study serialises the calls).
class SampleSink {
 public:
  virtual ~SampleSink() = default;
  virtual void on_sample(const SampleResult& sample) = 0;
};

/// The error envelope of one controller: e_i(t) at t = t0 + 0.01 k.
struct ErrorEnvelope {
  std::vector<double> t;
  std::vector<Vec> lo, hi;  ///< per grid time: min and max over the finished samples (+-inf where none)
  void init(double t0, double horizon, int n);
  void merge(const ErrorEnvelope& other);
};

struct MonteCarloStudyOptions {
  long samples = 100;  ///< N >= 1 (the study's size: indices 0..N-1)
  std::uint64_t seed = 1;
  int threads = 1;  ///< worker threads, >= 1 (results do not depend on it)
  Distribution distribution = Distribution::kUniform;
  /// Truncated normal: mean at the middle of each range, standard deviation
  /// this fraction of its width, truncated to the range.
  double sigma_fraction = 0.25;
  /// Uniform dispersion of the initial state: q0 +- q0_spread, dq0 +- dq0_spread
  /// (empty: none).
  Vec q0_spread, dq0_spread;
  /// Index range run: [first, first + count) (count < 0: to N).
  long first = 0, count = -1;
  /// Collect the error envelope (min and max of e_i(t) every 10 ms over the
  /// samples that finished).
  bool envelope = true;
  /// Samples finished by an earlier run of the same study (a resume): taken
  /// as they are, not rerun (their envelope is `completed_envelopes`).
  std::vector<SampleResult> completed;
  /// With `envelope` and `completed`: per controller, the envelope over the
  /// completed samples (empty: none yet).
  std::vector<ErrorEnvelope> completed_envelopes;
  /// Called on the coordinator after every sample that finished, here or on
  /// another rank (one call at a time, in completion order), with the
  /// envelopes over every finished sample so far: e.g. to journal it.
  std::function<void(const SampleResult&, const std::vector<ErrorEnvelope>&)> on_result;
  /// The ranks sharing the study (studies/distributed.hpp; started with
  /// start_shared_study). nullptr: this process alone.
  StudyComm* comm = nullptr;
};

/// Throws a usage Error (naming the option) for N < 1, threads < 1, a bad
/// index range, spreads of the wrong size, or a problem without any declared
/// range lo < hi.
void validate(const MonteCarloStudyOptions& options, const Problem& problem);

struct MonteCarloResult {
  long completed = 0;                    ///< samples finished (each with every controller)
  long requested = 0;                    ///< samples in the index range
  bool partial = false;                  ///< cancelled before the end (an interrupted sample is dropped)
  long first = 0, last = 0;              ///< the index range run, [first, last)
  std::vector<ErrorEnvelope> envelopes;  ///< per controller (with options.envelope)
  /// Per controller, the metric of every sample's contraction_rate when the
  /// problem names none: the one synthesised along the problem's own run
  /// (empty entries: none could be synthesised; empty vector: the problem's
  /// metrics.metric, or no rates).
  std::vector<Mat> metrics;
  double wall_time_s = 0.0;
  StudyEffort effort;  ///< ranks, threads and the time spent in the runs
  /// False on a rank other than 0 of a shared study: it ran samples, rank 0
  /// has the results (this one is empty).
  bool coordinator = true;
};

/// Runs the study (validate() first). Progress: after every sample delivered
/// (done, total, elapsed); cancel: polled per sample and inside the runs (from
/// the worker threads: it must be thread-safe). With options.comm, every rank
/// calls it; the sink receives the samples on rank 0 only.
MonteCarloResult run_montecarlo_study(const Problem& problem, const MonteCarloStudyOptions& options, SampleSink& sink,
                                      const StudyControl& control = {});

}  // namespace contrail
