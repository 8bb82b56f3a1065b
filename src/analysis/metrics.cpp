#include "contrail/analysis/metrics.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace contrail {

MetricsAccumulator::MetricsAccumulator(int n, double t0, double horizon, MetricsOptions options, ClosedLoop* loop)
    : n_(n), o_(std::move(options)), loop_(loop), sum_sq_(Vec::Zero(n)), u_prev_(n), x_(2 * n), A_(2 * n, 2 * n) {
  m_.t_a = std::isnan(o_.t_a) ? t0 + 0.5 * horizon : o_.t_a;
  m_.rms_error = Vec::Zero(n);
  m_.max_abs_error = Vec::Zero(n);
  m_.peak_abs_input = Vec::Zero(n);
  m_.total_variation_input = Vec::Zero(n);
  m_.saturated_time = Vec::Zero(n);
  saturated_prev_.assign(static_cast<std::size_t>(n), 0);
  t_first_ = t0;
  ContractionMetrics& c = m_.contraction;
  c.sampled = o_.sampled_period > 0.0;
  if (c.sampled) c.period = o_.sampled_period;
  if (o_.metric.size() != 0) {
    c.metric_source = "user";
    c.metric = o_.metric;
    in_metric_ = std::make_unique<MetricRate>(o_.metric);
  }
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
  for (int i = 0; i < n_; ++i) {
    auto& sat = saturated_prev_[static_cast<std::size_t>(i)];
    if (have_prev_ && sat) m_.saturated_time[i] += s.t - t_prev_;
    sat = s.u_applied && s.u_applied[i] != s.u[i];
  }
  last_violates_ = !(einf < o_.settling_tolerance);
  if (last_violates_) {
    ever_violated_ = true;
    last_violation_t_ = s.t;
  } else if (ever_violated_ && last_violation_t_ == t_prev_) {
    m_.settling_time = s.t;
  } else if (!ever_violated_ && !have_prev_) {
    m_.settling_time = s.t;
  }
  if (loop_ && o_.contraction_stride > 0 && index_ % o_.contraction_stride == 0) contraction_point(s);
  u_prev_ = s.u;
  u2_prev_ = u2;
  t_prev_ = s.t;
  have_prev_ = true;
  prev_in_window_ = in_window;
  ++index_;
  ++m_.samples;
}

void MetricsAccumulator::contraction_point(const Sample& s) {
  ContractionMetrics& c = m_.contraction;
  x_.head(n_) = s.q - s.qr;
  x_.tail(n_) = s.qd - s.qrd;
  const double h = o_.sampled_period;
  const bool ok = h > 0.0 ? loop_->sampled_transition(s.t, x_, h, A_) : loop_->jacobian(s.t, x_, A_);
  if (!ok) {
    ++c.failed;
    return;
  }
  const double abscissa = h > 0.0 ? std::log(spectral_radius(A_)) / h : spectral_abscissa(A_);
  if (std::isnan(c.max_spectral_abscissa) || abscissa > c.max_spectral_abscissa) {
    c.max_spectral_abscissa = abscissa;
    c.max_spectral_abscissa_time = s.t;
  }
  if (in_metric_) {
    const double beta = in_metric_->of(A_, h);
    if (std::isnan(c.rate) || beta < c.rate) c.rate = beta, c.rate_time = s.t;
  }
  if (c.evaluations % keep_stride_ == 0) {
    if (static_cast<long>(kept_.size()) >= std::max(2, o_.max_kept)) {
      std::size_t w = 0;
      for (std::size_t r = 0; r < kept_.size(); r += 2, ++w) {
        kept_[w] = std::move(kept_[r]);
        kept_t_[w] = kept_t_[r];
        kept_a_[w] = kept_a_[r];
      }
      kept_.resize(w);
      kept_t_.resize(w);
      kept_a_.resize(w);
      keep_stride_ *= 2;
    }
    if (c.evaluations % keep_stride_ == 0) {
      kept_.push_back(A_);
      kept_t_.push_back(s.t);
      kept_a_.push_back(abscissa);
    }
  }
  ++c.evaluations;
}

void MetricsAccumulator::take_kept(std::vector<Mat>& matrices, std::vector<double>& times,
                                   std::vector<double>& abscissas) {
  matrices = std::move(kept_);
  times = std::move(kept_t_);
  abscissas = std::move(kept_a_);
  kept_.clear();
  kept_t_.clear();
  kept_a_.clear();
}

void MetricsAccumulator::reserve(std::size_t samples) {
  if (!loop_ || o_.contraction_stride <= 0) return;
  const std::size_t points = samples / static_cast<std::size_t>(o_.contraction_stride) + 1;
  const std::size_t room = std::min(points, static_cast<std::size_t>(std::max(2, o_.max_kept)));
  kept_.reserve(room);
  kept_t_.reserve(room);
  kept_a_.reserve(room);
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
  ContractionMetrics& c = r.contraction;
  if (c.sampled && !std::isnan(c.max_spectral_abscissa))
    c.max_spectral_radius = std::exp(c.max_spectral_abscissa * c.period);
  if (c.metric.size() != 0) {
    Eigen::SelfAdjointEigenSolver<Mat> es(c.metric, Eigen::EigenvaluesOnly);
    c.condition_number = es.eigenvalues().maxCoeff() / es.eigenvalues().minCoeff();
  }
  return r;
}

}  // namespace contrail
