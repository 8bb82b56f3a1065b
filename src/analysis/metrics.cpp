#include "contrail/analysis/metrics.hpp"

#include <cmath>

namespace contrail {

MetricsAccumulator::MetricsAccumulator(int n, double t0, double horizon, MetricsOptions options, ClosedLoop* loop)
    : n_(n), o_(std::move(options)), loop_(loop), sum_sq_(Vec::Zero(n)), u_prev_(n), x_(2 * n), A_(2 * n, 2 * n) {
  m_.t_a = std::isnan(o_.t_a) ? t0 + 0.5 * horizon : o_.t_a;
  m_.rms_error = Vec::Zero(n);
  m_.max_abs_error = Vec::Zero(n);
  m_.peak_abs_input = Vec::Zero(n);
  m_.total_variation_input = Vec::Zero(n);
  t_first_ = t0;
}

void MetricsAccumulator::on_sample(const Sample& s) {
  const double u2 = s.u.squaredNorm();
  double einf = 0.0;
  const bool in_window = s.t >= m_.t_a - 1e-12;
  for (int i = 0; i < n_; ++i) {
    const double e = s.q[i] - s.qr[i];
    einf = std::max(einf, std::abs(e));
    m_.peak_abs_input[i] = std::max(m_.peak_abs_input[i], std::abs(s.u[i]));
    if (in_window) {
      sum_sq_[i] += e * e;
      m_.max_abs_error[i] = std::max(m_.max_abs_error[i], std::abs(e));
      if (have_prev_ && prev_in_window_) m_.total_variation_input[i] += std::abs(s.u[i] - u_prev_[i]);
    }
  }
  if (in_window) ++window_count_;
  if (have_prev_) m_.control_energy += 0.5 * (u2 + u2_prev_) * (s.t - t_prev_);
  last_violates_ = !(einf < o_.settling_tolerance);
  if (last_violates_) {
    ever_violated_ = true;
    last_violation_t_ = s.t;
  } else if (ever_violated_ && last_violation_t_ == t_prev_) {
    m_.settling_time = s.t;
  } else if (!ever_violated_ && !have_prev_) {
    m_.settling_time = s.t;
  }
  if (loop_ && o_.contraction_stride > 0 && index_ % o_.contraction_stride == 0) {
    x_.head(n_) = s.q - s.qr;
    x_.tail(n_) = s.qd - s.qrd;
    if (loop_->jacobian(s.t, x_, A_)) {
      const double beta = contraction_rate(A_, o_.metric);
      if (std::isnan(m_.min_contraction_rate) || beta < m_.min_contraction_rate) {
        m_.min_contraction_rate = beta;
        m_.min_contraction_rate_time = s.t;
      }
    }
  }
  u_prev_ = s.u;
  u2_prev_ = u2;
  t_prev_ = s.t;
  have_prev_ = true;
  prev_in_window_ = in_window;
  ++index_;
  ++m_.samples;
}

Metrics MetricsAccumulator::result() const {
  Metrics r = m_;
  if (window_count_ > 0) {
    r.rms_error = (sum_sq_ / static_cast<double>(window_count_)).cwiseSqrt();
  } else {
    r.rms_error.setConstant(std::numeric_limits<double>::quiet_NaN());
    r.max_abs_error.setConstant(std::numeric_limits<double>::quiet_NaN());
    r.total_variation_input.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  if (last_violates_) r.settling_time = std::numeric_limits<double>::quiet_NaN();
  return r;
}

}  // namespace contrail
