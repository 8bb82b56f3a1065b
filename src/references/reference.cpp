#include "contrail/references/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "contrail/core/error.hpp"

namespace contrail {

double Reference::period() const { return std::numeric_limits<double>::quiet_NaN(); }

double SinusoidReference::period() const {
  // The smallest nonzero |omega_i|; NaN entries fail the test and are skipped.
  double wmin = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < w_.size(); ++i)
    if (std::abs(w_[i]) > 0) wmin = std::min(wmin, std::abs(w_[i]));
  return std::isfinite(wmin) ? 2.0 * M_PI / wmin : std::numeric_limits<double>::quiet_NaN();
}

SinusoidReference::SinusoidReference(Vec offset, Vec sin_amplitude, Vec cos_amplitude, Vec omega)
    : offset_(std::move(offset)), a_(std::move(sin_amplitude)), b_(std::move(cos_amplitude)), w_(std::move(omega)) {
  const auto n = offset_.size();
  if (a_.size() != n || b_.size() != n || w_.size() != n)
    throw_usage("reference: offset, sin, cos and omega must have the same length");
}

void SinusoidReference::eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const {
  double w_prev = std::numeric_limits<double>::quiet_NaN(), s = 0.0, c = 1.0;
  for (Eigen::Index i = 0; i < offset_.size(); ++i) {
    const double w = w_[i];
    if (!(w == w_prev)) {  // coordinates of one frequency (the paper's reference) share one sincos
      s = std::sin(w * t);
      c = std::cos(w * t);
      w_prev = w;
    }
    qr[i] = offset_[i] + a_[i] * s + b_[i] * c;
    qrd[i] = w * (a_[i] * c - b_[i] * s);
    qrdd[i] = -w * w * (a_[i] * s + b_[i] * c);
  }
}

bool SinusoidReference::enclose(Interval t, IVec& qr, IVec& qrd, IVec& qrdd) const {
  // The operations of eval() in its order, on intervals.
  for (Eigen::Index i = 0; i < offset_.size(); ++i) {
    const Interval w(w_[i]), a(a_[i]), b(b_[i]), wt = w * t, s = sin(wt), c = cos(wt);
    qr[i] = Interval(offset_[i]) + a * s + b * c;
    qrd[i] = w * (a * c - b * s);
    qrdd[i] = Interval(-w_[i]) * w * (a * s + b * c);
  }
  return true;
}

PointToPointReference::PointToPointReference(Vec q0, Vec q1, double t0, double t1)
    : q0_(std::move(q0)), q1_(std::move(q1)), t0_(t0), t1_(t1) {
  if (q0_.size() != q1_.size()) throw_usage("reference: from and to must have the same length");
  if (!(t1_ > t0_)) throw_usage("reference.t1: must be greater than t0");
}

void PointToPointReference::eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const {
  const double T = t1_ - t0_;
  const double tau = std::clamp((t - t0_) / T, 0.0, 1.0);
  const bool inside = t > t0_ && t < t1_;
  const double t2 = tau * tau, t3 = t2 * tau;
  const double s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
  const double ds = inside ? 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / T : 0.0;
  const double dds = inside ? 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (T * T) : 0.0;
  const Vec d = q1_ - q0_;
  qr = q0_ + s * d;
  qrd = ds * d;
  qrdd = dds * d;
}

namespace {

/// One step further out each way: room for eval()'s rounding where an
/// enclosure comes from a different form than eval()'s operations.
Interval widened(const Interval& a) { return {interval_detail::down(a.lo), interval_detail::up(a.hi)}; }

/// The quintic's s(tau) = tau^3 (10 - 15 tau + 6 tau^2) at the point tau (as eval() computes it).
Interval quintic_at(double tau) {
  const Interval x(tau), x2 = x * x, x3 = x2 * x;
  return x3 * (10.0 - 15.0 * x + 6.0 * x2);
}
/// 60 tau (1 - tau) (1 - 2 tau) at the point tau (as eval() computes it, less the 1 / T^2).
Interval quintic_dds_at(double tau) {
  const Interval x(tau);
  return 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x);
}

}  // namespace

bool PointToPointReference::enclose(Interval t, IVec& qr, IVec& qrd, IVec& qrdd) const {
  const Eigen::Index n = q0_.size();
  if (t.is_nan()) {
    for (Eigen::Index i = 0; i < n; ++i) qr[i] = qrd[i] = qrdd[i] = Interval::nan();
    return true;
  }
  // The ranges of s, ds and dds (the factors of d = q1 - q0) over the pieces t meets.
  Interval s, ds, dds;
  bool any = false;
  const auto merge = [&](const Interval& s_, const Interval& ds_, const Interval& dds_) {
    s = any ? Interval::hull(s, s_) : s_;
    ds = any ? Interval::hull(ds, ds_) : ds_;
    dds = any ? Interval::hull(dds, dds_) : dds_;
    any = true;
  };
  if (t.lo <= t0_) merge(Interval(0.0), Interval(0.0), Interval(0.0));  // held at q0 (tau = 0)
  if (t.hi >= t1_) merge(Interval(1.0), Interval(0.0), Interval(0.0));  // held at q1 (tau = 1, s(1) = 1)
  if (t.hi > t0_ && t.lo < t1_) {                                       // moving: t0 < t < t1
    const Interval T = Interval(t1_) - Interval(t0_);
    const Interval moving(std::max(t.lo, t0_), std::min(t.hi, t1_));
    Interval tau = (moving - Interval(t0_)) / T;
    tau = {std::max(0.0, tau.lo), std::min(1.0, tau.hi)};  // as eval() clamps; the exact tau is inside [0, 1]
    // s is increasing on [0, 1] (s' = 30 tau^2 (1 - tau)^2 >= 0).
    const Interval s_moving = widened({quintic_at(tau.lo).lo, quintic_at(tau.hi).hi});
    // 30 tau^2 (1 - tau)^2 = 30 (1/4 - (tau - 1/2)^2)^2.
    const Interval ds_moving = widened(30.0 * sqr(0.25 - sqr(tau - 0.5)) / T);
    // 60 tau (1 - tau) (1 - 2 tau) is monotone between its extrema +-10/sqrt(3) at
    // tau = 1/2 -+ 1/sqrt(12) (0.2113..., a maximum; 0.7886..., a minimum).
    Interval h = Interval::hull(quintic_dds_at(tau.lo), quintic_dds_at(tau.hi));
    constexpr double c1 = 0.21132486540518713, c2 = 0.78867513459481287, margin = 1e-12;
    constexpr double extremum = 5.7735026918963;  // > 10/sqrt(3) = 5.77350269189625765
    if (tau.lo <= c1 + margin && c1 - margin <= tau.hi) h.hi = std::max(h.hi, extremum);
    if (tau.lo <= c2 + margin && c2 - margin <= tau.hi) h.lo = std::min(h.lo, -extremum);
    const Interval dds_moving = widened(h / (T * T));
    merge(s_moving, ds_moving, dds_moving);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const Interval d = Interval(q1_[i]) - Interval(q0_[i]);  // eval()'s d = q1 - q0, and the exact one
    qr[i] = Interval(q0_[i]) + s * d;
    qrd[i] = ds * d;
    qrdd[i] = dds * d;
  }
  return true;
}

void check_reference_consistency(const Reference& ref, double t0, double t1, int samples, double tol,
                                 const std::string& where) {
  const int n = ref.dof();
  Vec qr(n), qrd(n), qrdd(n), qp(n), qdp(n), qddp(n), qm(n), qdm(n), qddm(n);
  const double h = 1e-5 * std::max(1.0, t1 - t0);
  for (int k = 0; k < samples; ++k) {
    const double t = samples > 1 ? t0 + (t1 - t0) * k / (samples - 1) : t0;
    ref.eval(t, qr, qrd, qrdd);
    ref.eval(t + h, qp, qdp, qddp);
    ref.eval(t - h, qm, qdm, qddm);
    for (int i = 0; i < n; ++i) {
      std::ostringstream os;
      if (!std::isfinite(qr[i]) || !std::isfinite(qrd[i]) || !std::isfinite(qrdd[i])) {
        os << where << ": component " << i + 1 << " is not finite at t = " << t << " (expected finite q, dq, ddq)";
        throw_usage(os.str());
      }
      const double dq_num = (qp[i] - qm[i]) / (2.0 * h);
      const double ddq_num = (qdp[i] - qdm[i]) / (2.0 * h);
      if (std::abs(qrd[i] - dq_num) > tol * (1.0 + std::abs(qrd[i]))) {
        os << where << ".dq[" << i << "]: is not the time derivative of q[" << i << "] at t = " << t
           << " (dq = " << qrd[i] << ", numerical d/dt q = " << dq_num << ")";
        throw_usage(os.str());
      }
      if (std::abs(qrdd[i] - ddq_num) > tol * (1.0 + std::abs(qrdd[i]))) {
        os << where << ".ddq[" << i << "]: is not the time derivative of dq[" << i << "] at t = " << t
           << " (ddq = " << qrdd[i] << ", numerical d/dt dq = " << ddq_num << ")";
        throw_usage(os.str());
      }
    }
  }
}

}  // namespace contrail
