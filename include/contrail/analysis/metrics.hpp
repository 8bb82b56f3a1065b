#pragma once
/// @file
/// Run metrics of docs/method.md §12, accumulated while the run streams its
/// uniform output grid (memory does not grow with the run length).

#include <limits>
#include <memory>

#include "contrail/simulation/closed_loop.hpp"
#include "contrail/simulation/simulate.hpp"

namespace contrail {

struct MetricsOptions {
  /// Start of the steady-state window [t_a, T]; NaN: t0 + horizon / 2.
  double t_a = std::numeric_limits<double>::quiet_NaN();
  /// Settling: first time after which ||e||_inf stays below this [m or rad].
  double settling_tolerance = 1e-2;
  /// Contraction rate of the closed loop every `contraction_stride` output
  /// samples (0: not computed). Identity metric unless `metric` is set.
  int contraction_stride = 10;
  Mat metric;  ///< 2n x 2n SPD, or empty for identity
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
  double min_contraction_rate = std::numeric_limits<double>::quiet_NaN();
  double min_contraction_rate_time = std::numeric_limits<double>::quiet_NaN();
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

 private:
  int n_;
  MetricsOptions o_;
  ClosedLoop* loop_;
  Metrics m_;
  Vec sum_sq_, u_prev_, x_;
  Mat A_;
  long window_count_ = 0;
  long index_ = 0;
  bool have_prev_ = false, prev_in_window_ = false;
  double t_prev_ = 0.0, u2_prev_ = 0.0;
  double last_violation_t_ = -std::numeric_limits<double>::infinity();
  bool ever_violated_ = false, last_violates_ = false;
  double t_first_ = 0.0;
  std::vector<double> unused_;
};

}  // namespace contrail
