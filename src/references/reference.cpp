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
  for (Eigen::Index i = 0; i < offset_.size(); ++i) {
    const double w = w_[i], s = std::sin(w * t), c = std::cos(w * t);
    qr[i] = offset_[i] + a_[i] * s + b_[i] * c;
    qrd[i] = w * (a_[i] * c - b_[i] * s);
    qrdd[i] = -w * w * (a_[i] * s + b_[i] * c);
  }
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
