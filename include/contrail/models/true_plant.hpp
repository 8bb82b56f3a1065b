#pragma once
/// @file
/// The true plant (5): the same structure as the nominal model with other,
/// possibly time-varying, parameter values and an external disturbance
///
///     R u = N^(q) qdd + C^(q, qd) qd + G^(q) + F^(t, q, qd).               (5)
///
/// The simulator integrates this; the controller never sees it. A TruePlant
/// may hold callables that are not thread-safe (time functions, disturbances:
/// e.g. the scenario's expressions), so it is per run: copy it per thread.

#include <Eigen/Cholesky>
#include <memory>
#include <string>
#include <vector>

#include "contrail/core/interval.hpp"
#include "contrail/core/time_function.hpp"
#include "contrail/models/model.hpp"

namespace contrail {

class PlantEngine;  // simulation/engine.hpp

/// One parameter of the true plant: a constant or a function of t.
struct ParameterSource {
  double value = 0.0;
  TimeFunction fn;  ///< when set, the value is fn(t) (see core/time_function.hpp)
  double at(double t) const { return fn ? fn(t) : value; }
  /// Range over the time interval t: the point `value`, or fn's enclosure
  /// (TimeFunction::enclose, rigorous); false when fn has none.
  bool enclose(Interval t, Interval* out) const {
    if (!fn) {
      *out = Interval(value);
      return true;
    }
    return fn.enclose(t, out);
  }
};

/// Parameter values theta(t) of the true plant, one source per model parameter.
class ParameterSchedule {
 public:
  ParameterSchedule() = default;
  explicit ParameterSchedule(std::vector<ParameterSource> sources) : sources_(std::move(sources)) {}
  /// Constant schedule.
  static ParameterSchedule constant(CVecRef theta);
  void eval(double t, VecRef theta) const;
  /// Ranges of theta over the time interval t (size() intervals, preallocated
  /// by the caller): constants as point intervals, functions of t by their
  /// enclosures (rigorous: each holds every value of its parameter at the times
  /// in [t.lo, t.hi]). False when a function has none (theta then unspecified).
  bool enclose(Interval t, IVec& theta) const;
  Vec at(double t) const;
  int size() const { return static_cast<int>(sources_.size()); }
  const std::vector<ParameterSource>& sources() const { return sources_; }
  bool is_constant() const;
  /// Samples theta(t) on [t0, t1] (`samples` points) and throws a usage Error
  /// (naming `where`.<parameter> and the time) if a value is non-finite or, for
  /// a parameter that must be positive, not positive.
  void check_over(const Model& model, double t0, double t1, int samples, const std::string& where) const;

 private:
  std::vector<ParameterSource> sources_;
};

/// External disturbance F^(t, q, qd) of (5) (a generalised force, n-vector). User
/// expressions: ExpressionDisturbance (contrail/expr/expression_disturbance.hpp).
class Disturbance {
 public:
  virtual ~Disturbance() = default;
  /// Adds F(t, q, qd) to `F`.
  virtual void add(double t, CVecRef q, CVecRef qd, VecRef F) const = 0;
  /// The interval extension, for proofs (docs/method.md §10.8): adds to F,
  /// dF/dq and dF/dqd (n, n x n, n x n) enclosures of the term and of its
  /// derivatives over every t in `t`, q in `q`, qd in `qd`. Returns false when
  /// the term has none (the default).
  virtual bool add_enclosure(Interval t, const IVec& q, const IVec& qd, IVec& F, IMat& dF_dq, IMat& dF_dqd) const;
  virtual std::unique_ptr<Disturbance> clone() const = 0;
  virtual std::string kind() const = 0;
};

/// F = c (constant generalised force).
class ConstantDisturbance final : public Disturbance {
 public:
  explicit ConstantDisturbance(Vec c) : c_(std::move(c)) {}
  void add(double, CVecRef, CVecRef, VecRef F) const override { F += c_; }
  bool add_enclosure(Interval t, const IVec& q, const IVec& qd, IVec& F, IMat& dF_dq, IMat& dF_dqd) const override;
  std::unique_ptr<Disturbance> clone() const override { return std::make_unique<ConstantDisturbance>(*this); }
  std::string kind() const override { return "constant"; }

 private:
  Vec c_;
};

/// F_i = a_i sin(w_i t + phi_i).
class SinusoidDisturbance final : public Disturbance {
 public:
  SinusoidDisturbance(Vec amplitude, Vec omega, Vec phase)
      : a_(std::move(amplitude)), w_(std::move(omega)), p_(std::move(phase)) {}
  void add(double t, CVecRef, CVecRef, VecRef F) const override;
  bool add_enclosure(Interval t, const IVec& q, const IVec& qd, IVec& F, IMat& dF_dq, IMat& dF_dqd) const override;
  std::unique_ptr<Disturbance> clone() const override { return std::make_unique<SinusoidDisturbance>(*this); }
  std::string kind() const override { return "sinusoid"; }

 private:
  Vec a_, w_, p_;
};

/// Viscous plus smooth Coulomb friction, resisting motion:
/// F_i = b_i qd_i + fc_i tanh(qd_i / v_s).
class FrictionDisturbance final : public Disturbance {
 public:
  FrictionDisturbance(Vec viscous, Vec coulomb, double smoothing_velocity)
      : b_(std::move(viscous)), fc_(std::move(coulomb)), vs_(smoothing_velocity) {}
  void add(double t, CVecRef q, CVecRef qd, VecRef F) const override;
  bool add_enclosure(Interval t, const IVec& q, const IVec& qd, IVec& F, IMat& dF_dq, IMat& dF_dqd) const override;
  std::unique_ptr<Disturbance> clone() const override { return std::make_unique<FrictionDisturbance>(*this); }
  std::string kind() const override { return "friction"; }

 private:
  Vec b_, fc_;
  double vs_;
};

/// Scratch for TruePlant::acceleration (preallocated, reused every call),
/// including the model's data (Model::make_data()): one per thread.
struct TruePlantWorkspace {
  /// For `model` with p parameters.
  TruePlantWorkspace(const Model& model, int p);
  std::unique_ptr<ModelData> data;
  Vec theta;
  Mat N;
  Vec h, F, rhs, ua;
  Eigen::LLT<Mat> llt;
};

class TruePlant {
 public:
  /// `engine`, when given, integrates this plant in place of contrail's
  /// integrators (simulation/engine.hpp); the rest stays contrail's model of it.
  TruePlant(std::shared_ptr<const Model> model, Mat R, ParameterSchedule schedule,
            std::vector<std::unique_ptr<Disturbance>> disturbances = {},
            std::shared_ptr<const PlantEngine> engine = nullptr);
  TruePlant(const TruePlant& other);
  TruePlant& operator=(const TruePlant& other);
  TruePlant(TruePlant&&) noexcept = default;
  TruePlant& operator=(TruePlant&&) noexcept = default;

  const Model& model() const { return *model_; }
  const std::shared_ptr<const Model>& model_ptr() const { return model_; }
  int dof() const { return model_->dof(); }
  const Mat& R() const { return R_; }
  const ParameterSchedule& schedule() const { return schedule_; }
  const std::vector<std::unique_ptr<Disturbance>>& disturbances() const { return disturbances_; }
  /// The external engine that integrates this plant, or nullptr (contrail's own integrators).
  const std::shared_ptr<const PlantEngine>& engine() const { return engine_; }

  /// Actuator limits: the plant applies the commanded input u clipped to
  /// |u_i| <= input_limits()[i] (saturate()), and, in a sampled-data loop,
  /// moved from the previous sample's applied input by at most
  /// input_rate_limits()[i] x the period (the simulator's and the engines'
  /// part). +inf: no limit. Empty vectors: none at all. Throws a usage Error
  /// (naming plant.input_limits / plant.input_rate_limits) for a size other
  /// than n or a value that is not > 0.
  void set_input_limits(Vec magnitude, Vec rate);
  const Vec& input_limits() const { return limits_; }
  const Vec& input_rate_limits() const { return rate_limits_; }
  bool has_input_limits() const { return limits_.size() != 0; }
  bool has_rate_limits() const { return rate_limits_.size() != 0; }
  /// Whether the applied input may differ from the commanded one: input
  /// or rate limits, or an engine whose actuators saturate (PlantEngine::limits_input).
  bool input_may_saturate() const;
  /// applied = u clipped to the magnitude limits (u itself without them).
  void saturate(CVecRef u, VecRef applied) const;
  /// The rate limit over one sampling period: applied_i = previous_i +
  /// clamp(applied_i - previous_i, -R_i period, R_i period) (no-op without rate limits).
  void limit_rate(CVecRef previous, double period, VecRef applied) const;
  TruePlantWorkspace make_workspace() const { return TruePlantWorkspace(*model_, schedule_.size()); }

  /// qdd = N^(q)^-1 (R sat(u) - h^(q, qd) - F^(t, q, qd)), sat the magnitude
  /// limits (saturate()). Returns false (qdd left unspecified) when N^ is not
  /// positive definite at this state and time.
  bool acceleration(double t, CVecRef q, CVecRef qd, CVecRef u, TruePlantWorkspace& ws, VecRef qdd) const;
  /// The inverse of acceleration(): the input u = R^-1 (N^(q) qdd + h^(q, qd)
  /// + F^(t, q, qd)) under which the plant has acceleration qdd (R is
  /// invertible, checked at construction): the applied input, which with
  /// input limits is not the commanded one where they are active. Does not allocate.
  void input(double t, CVecRef q, CVecRef qd, CVecRef qdd, TruePlantWorkspace& ws, VecRef u) const;
  /// The true plant's inertia N^(q) at time t. Allocates (its result and a
  /// temporary ModelData); for analysis and tests.
  Mat inertia(double t, CVecRef q) const;
  /// The disturbance F^(t, q, qd) (sum of all terms).
  Vec disturbance(double t, CVecRef q, CVecRef qd) const;

 private:
  std::shared_ptr<const Model> model_;
  Mat R_;
  Mat R_inv_;
  ParameterSchedule schedule_;
  std::vector<std::unique_ptr<Disturbance>> disturbances_;
  std::shared_ptr<const PlantEngine> engine_;
  Vec limits_, rate_limits_;
};

}  // namespace contrail
