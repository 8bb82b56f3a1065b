#pragma once
/// @file
/// Run metrics of docs/method.md §12, accumulated while the run streams its
/// uniform output grid (memory does not grow with the run length).

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/simulate.hpp"

namespace contrail {

struct MetricsOptions {
  /// Start of the steady-state window [t_a, T]; NaN: t0 + horizon / 2.
  double t_a = std::numeric_limits<double>::quiet_NaN();
  /// Settling: first time after which ||e||_inf stays below this [m or rad].
  double settling_tolerance = 1e-2;
  /// The closed loop's matrix (the Jacobian Acl, or for a sampled-data loop
  /// the one-period transition Phi) every `contraction_stride` output samples
  /// (0: no contraction figures).
  int contraction_stride = 10;
  /// The named metric of the contraction rate (2n x 2n SPD). Empty: the run
  /// study synthesises a constant metric along the run itself
  /// (`synthesize_metric`), or reports no metric rate.
  Mat metric;
  bool synthesize_metric = true;
  /// The synthesis along the run is skipped above this many degrees of
  /// freedom (its SDP has n (2n + 1) unknowns; the rate is then reported only
  /// metric-free). >= 1.
  int synthesis_max_dof = 8;
  /// Sampled-data period h [s] (1 / control_rate; set by the run study from
  /// the simulation options): the figures are then those of the one-period
  /// map of the zero-order-hold loop. 0: the continuous loop.
  double sampled_period = 0.0;
  /// Most closed-loop matrices kept for the synthesis; beyond it every other
  /// one is dropped and the keeping stride doubles (memory stays bounded).
  int max_kept = 4096;
};

/// Contraction figures of a run (docs/method.md §12). Rates are those of the
/// squared distance dx' M dx (distances shrink at rate / 2), in 1/s.
struct ContractionMetrics {
  bool sampled = false;  ///< the figures describe the one-period map of the sampled loop
  double period = std::numeric_limits<double>::quiet_NaN();  ///< h [s] for a sampled loop
  long evaluations = 0;                                      ///< points where the closed-loop matrix was evaluated
  long failed = 0;  ///< points where it could not be (inertia not SPD, non-finite u)
  /// Continuous loop: max over the run of max Re lambda(Acl(t)). Sampled
  /// loop: max ln(rho(Phi_k)) / h, the same quantity for the one-period map.
  double max_spectral_abscissa = std::numeric_limits<double>::quiet_NaN();
  double max_spectral_abscissa_time = std::numeric_limits<double>::quiet_NaN();
  double max_spectral_radius = std::numeric_limits<double>::quiet_NaN();  ///< sampled loop: max rho(Phi_k)
  /// -2 max_spectral_abscissa: no constant metric gives a larger rate along the run.
  double spectral_bound() const { return -2.0 * max_spectral_abscissa; }
  /// "user" (MetricsOptions::metric), "synthesised" (along this run),
  /// "given" (passed by a study, e.g. Monte Carlo's nominal-run metric) or
  /// "none".
  std::string metric_source = "none";
  Mat metric;  ///< the metric of `rate` (empty with "none")
  /// min over the evaluations of the rate in `metric`: contraction_rate()
  /// (continuous) or discrete_contraction_rate() (sampled).
  double rate = std::numeric_limits<double>::quiet_NaN();
  double rate_time = std::numeric_limits<double>::quiet_NaN();
  std::string synthesis_status;   ///< to_string(SynthesisStatus), "skipped" (synthesis_max_dof), or empty
  std::string synthesis_message;  ///< the synthesis's one-line message
  double condition_number = std::numeric_limits<double>::quiet_NaN();  ///< of `metric`
};

/// The run metrics (docs/method.md §12). Vector entries are per coordinate i = 1..n. A value that
/// could not be computed (no sample in the window, never settled, rate not
/// requested) is NaN here and null in JSON.
struct Metrics {
  Vec rms_error;                                                    ///< RMS of e_i over [t_a, T]
  Vec max_abs_error;                                                ///< max |e_i| over [t_a, T]
  double settling_time = std::numeric_limits<double>::quiet_NaN();  ///< [s]
  Vec peak_abs_input;                                               ///< max |u_i| over the run
  Vec total_variation_input;                                        ///< sum_k |u_i(t_k+1) - u_i(t_k)| over [t_a, T]
  double control_energy = 0;                                        ///< integral of ||u||^2 dt over the run (trapezoid)
  /// Time during which the applied input u_i differed from the commanded one
  /// (input limits or actuator ranges) [s], on the output grid: a sample's
  /// state counts until the next sample. Zeros without limits.
  Vec saturated_time;
  ContractionMetrics contraction;
  double t_a = 0.0;  ///< the window start actually used
  long samples = 0;
};

/// Observer that accumulates Metrics. Give it a ClosedLoop to compute the
/// contraction rate (from the exact closed-loop Jacobian, ClosedLoop::jacobian).
class MetricsAccumulator final : public Observer {
 public:
  MetricsAccumulator(int n, double t0, double horizon, MetricsOptions options, ClosedLoop* loop = nullptr);
  void on_sample(const Sample& s) override;
  /// Metrics so far (the window and settling logic use the samples seen).
  Metrics result() const;
  /// The kept closed-loop matrices (Acl or Phi; see MetricsOptions::max_kept)
  /// and their times, for a metric synthesis after the run, and their
  /// spectral abscissas (max Re lambda, or ln(rho) / period for the maps).
  const std::vector<Mat>& kept_matrices() const { return kept_; }
  const std::vector<double>& kept_times() const { return kept_t_; }
  const std::vector<double>& kept_abscissas() const { return kept_a_; }
  /// Moves the kept matrices, times and abscissas out (the accessors above
  /// are empty afterwards): a run that synthesises later takes them without a
  /// copy.
  void take_kept(std::vector<Mat>& matrices, std::vector<double>& times, std::vector<double>& abscissas);
  /// Room for the points of `samples` output samples (at most max_kept), so
  /// that the kept lists do not grow by copies during a run.
  void reserve(std::size_t samples);

 private:
  void contraction_point(const Sample& s);
  int n_;
  MetricsOptions o_;
  ClosedLoop* loop_;
  Metrics m_;
  Vec sum_sq_, u_prev_, x_;
  std::vector<char> saturated_prev_;  ///< per coordinate: the previous sample's u_applied != u
  Mat A_;
  long window_count_ = 0;
  long index_ = 0;
  bool have_prev_ = false, prev_in_window_ = false;
  double t_prev_ = 0.0, u2_prev_ = 0.0;
  double last_violation_t_ = -std::numeric_limits<double>::infinity();
  bool ever_violated_ = false, last_violates_ = false;
  double t_first_ = 0.0;
  std::unique_ptr<MetricRate> in_metric_;  ///< with a metric: M^-1/2 computed once
  std::vector<Mat> kept_;
  std::vector<double> kept_t_, kept_a_;
  long keep_stride_ = 1;
};

}  // namespace contrail
