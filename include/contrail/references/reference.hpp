#pragma once
/// @file
/// Reference trajectories qr(t), qrd(t), qrdd(t) (the paper's q*, qdot*, and
/// the desired acceleration; docs/method.md §4).

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "contrail/core/interval.hpp"
#include "contrail/core/types.hpp"

namespace contrail {

class Reference {
 public:
  virtual ~Reference() = default;
  virtual int dof() const = 0;
  /// qr, qrd, qrdd at time t (n-vectors, preallocated by the caller).
  virtual void eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const = 0;
  /// Ranges of qr, qrd and qrdd over the time interval t (n-vectors of
  /// intervals, preallocated by the caller, size dof()): true when the
  /// reference has an interval extension, the intervals then hold, rigorously,
  /// every value of the trajectory at the times in [t.lo, t.hi] (in exact
  /// arithmetic, and as eval() computes it); false when it has none (the
  /// default; the vectors are then unspecified).
  virtual bool enclose(Interval /*t*/, IVec& /*qr*/, IVec& /*qrd*/, IVec& /*qrdd*/) const { return false; }
  /// Deep copy, one per thread (an implementation need not be thread-safe:
  /// ExpressionReference, contrail/expr/expression_reference.hpp, re-compiles).
  virtual std::unique_ptr<Reference> clone() const = 0;
  virtual std::string kind() const = 0;
  /// The reference's period [s], the time window over which a study samples
  /// it (e.g. the region of a certificate, `certify.period`). NaN (the default)
  /// when the reference is not periodic or its period is not known; a
  /// consumer falls back to, e.g., the horizon: `std::isnan(p) ? horizon :
  /// std::min(p, horizon)`.
  virtual double period() const;
};

/// Per-coordinate sinusoid qr_i = offset_i + a_i sin(w_i t) + b_i cos(w_i t).
/// The paper's reference is offset = [0, 1.5], a = [1, 0], b = [0, -1], w = [1, 1].
class SinusoidReference final : public Reference {
 public:
  SinusoidReference(Vec offset, Vec sin_amplitude, Vec cos_amplitude, Vec omega);
  int dof() const override { return static_cast<int>(offset_.size()); }
  void eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const override;
  /// Interval evaluation of the sinusoids (sin and cos of the interval w_i t, core/interval.hpp).
  bool enclose(Interval t, IVec& qr, IVec& qrd, IVec& qrdd) const override;
  std::unique_ptr<Reference> clone() const override { return std::make_unique<SinusoidReference>(*this); }
  std::string kind() const override { return "sinusoid"; }
  /// 2 pi / the smallest nonzero |omega_i|: the period of the slowest moving
  /// coordinate (coordinates with omega_i = 0 are constant and do not count;
  /// the whole reference repeats with it when every omega_i is an integer
  /// multiple of that one). NaN when no |omega_i| is a finite nonzero number
  /// (every omega_i zero, NaN or infinite); +inf for an omega so small that
  /// 2 pi / omega overflows.
  double period() const override;
  const Vec& omega() const { return w_; }

 private:
  Vec offset_, a_, b_, w_;
};

/// Smooth point-to-point motion from q0 (held until t0) to q1 (reached at t1,
/// held after), with the quintic (minimum-jerk) profile
/// s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: zero velocity and acceleration at both ends.
class PointToPointReference final : public Reference {
 public:
  PointToPointReference(Vec q0, Vec q1, double t0, double t1);
  int dof() const override { return static_cast<int>(q0_.size()); }
  void eval(double t, VecRef qr, VecRef qrd, VecRef qrdd) const override;
  /// The hull of the pieces that t meets: held at q0 (t <= t0), moving, held
  /// at q1 (t >= t1). While moving, s is increasing in tau, 30 tau^2 (1 - tau)^2
  /// is 30 (1/4 - (tau - 1/2)^2)^2 (tau once: a tight range), and
  /// 60 tau (1 - tau) (1 - 2 tau) is bounded by its endpoint values and, where
  /// they may lie inside, its extrema +-10/sqrt(3).
  bool enclose(Interval t, IVec& qr, IVec& qrd, IVec& qrdd) const override;
  std::unique_ptr<Reference> clone() const override { return std::make_unique<PointToPointReference>(*this); }
  std::string kind() const override { return "point_to_point"; }

 private:
  Vec q0_, q1_;
  double t0_, t1_;
};

/// Checks on [t0, t1] that qrd is the time derivative of qr and qrdd that of
/// qrd, by central differences at `samples` points: an error is flagged when
/// |qrd - dqr/dt| > tol * (1 + |qrd|) (likewise for qrdd), and when any value
/// is not finite. Throws a usage Error naming `where`, the component and the
/// time. Needed for expression references, harmless for the others.
void check_reference_consistency(const Reference& ref, double t0, double t1, int samples, double tol,
                                 const std::string& where);

}  // namespace contrail
