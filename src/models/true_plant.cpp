#include "contrail/models/true_plant.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "contrail/core/error.hpp"
#include "contrail/models/plant.hpp"
#include "contrail/simulation/engine.hpp"
#include "core/small_spd.hpp"

namespace contrail {

ParameterSchedule ParameterSchedule::constant(CVecRef theta) {
  std::vector<ParameterSource> s(static_cast<std::size_t>(theta.size()));
  for (Eigen::Index i = 0; i < theta.size(); ++i) s[static_cast<std::size_t>(i)].value = theta[i];
  return ParameterSchedule(std::move(s));
}

void ParameterSchedule::eval(double t, VecRef theta) const {
  for (std::size_t i = 0; i < sources_.size(); ++i) theta[static_cast<Eigen::Index>(i)] = sources_[i].at(t);
}

bool ParameterSchedule::enclose(Interval t, IVec& theta) const {
  for (std::size_t i = 0; i < sources_.size(); ++i)
    if (!sources_[i].enclose(t, &theta[static_cast<Eigen::Index>(i)])) return false;
  return true;
}

Vec ParameterSchedule::at(double t) const {
  Vec th(size());
  eval(t, th);
  return th;
}

bool ParameterSchedule::is_constant() const {
  for (const auto& s : sources_)
    if (s.fn) return false;
  return true;
}

void ParameterSchedule::check_over(const Model& model, double t0, double t1, int samples,
                                   const std::string& where) const {
  const auto& info = model.parameters();
  for (std::size_t i = 0; i < sources_.size(); ++i) {
    const int k = sources_[i].fn ? samples : 1;
    for (int j = 0; j < k; ++j) {
      const double t = k > 1 ? t0 + (t1 - t0) * j / (k - 1) : t0;
      const double v = sources_[i].at(t);
      std::ostringstream os;
      if (!std::isfinite(v)) {
        os << where << "." << info[i].name << ": evaluates to " << v << " at t = " << t << " (expected a finite value)";
        throw_usage(os.str());
      }
      if (info[i].positive && !(v > 0.0)) {
        os << where << "." << info[i].name << ": must be > 0, got " << v;
        if (sources_[i].fn) os << " at t = " << t;
        throw_usage(os.str());
      }
    }
  }
}

void SinusoidDisturbance::add(double t, CVecRef, CVecRef, VecRef F) const {
  for (Eigen::Index i = 0; i < F.size(); ++i) F[i] += a_[i] * std::sin(w_[i] * t + p_[i]);
}

void FrictionDisturbance::add(double, CVecRef, CVecRef qd, VecRef F) const {
  for (Eigen::Index i = 0; i < F.size(); ++i) F[i] += b_[i] * qd[i] + fc_[i] * std::tanh(qd[i] / vs_);
}

bool Disturbance::add_enclosure(Interval, const IVec&, const IVec&, IVec&, IMat&, IMat&) const { return false; }

bool ConstantDisturbance::add_enclosure(Interval, const IVec&, const IVec&, IVec& F, IMat&, IMat&) const {
  for (Eigen::Index i = 0; i < F.size(); ++i) F[i] += c_[i];
  return true;
}

bool SinusoidDisturbance::add_enclosure(Interval t, const IVec&, const IVec&, IVec& F, IMat&, IMat&) const {
  for (Eigen::Index i = 0; i < F.size(); ++i) F[i] += a_[i] * sin(w_[i] * t + p_[i]);
  return true;
}

bool FrictionDisturbance::add_enclosure(Interval, const IVec&, const IVec& qd, IVec& F, IMat&, IMat& dF_dqd) const {
  for (Eigen::Index i = 0; i < F.size(); ++i) {
    const Interval th = tanh(qd[i] / vs_);
    F[i] += b_[i] * qd[i] + fc_[i] * th;
    dF_dqd(i, i) += b_[i] + fc_[i] * (Interval(1.0) - sqr(th)) / vs_;
  }
  return true;
}

namespace {

/// N^, h^ and F^ at (t, q, qd) into ws: what acceleration() and input() share.
void plant_terms(const Model& model, const ParameterSchedule& schedule,
                 const std::vector<std::unique_ptr<Disturbance>>& disturbances, double t, CVecRef q, CVecRef qd,
                 TruePlantWorkspace& ws) {
  schedule.eval(t, ws.theta);
  model.inertia_bias(*ws.data, ws.theta, q, qd, ws.N, ws.h);
  ws.F.setZero();
  for (const auto& d : disturbances) d->add(t, q, qd, ws.F);
}

}  // namespace

TruePlantWorkspace::TruePlantWorkspace(const Model& model, int p)
    : data(model.make_data()),
      theta(p),
      N(model.dof(), model.dof()),
      h(model.dof()),
      F(model.dof()),
      rhs(model.dof()),
      ua(model.dof()),
      llt(model.dof()) {}

TruePlant::TruePlant(std::shared_ptr<const Model> model, Mat R, ParameterSchedule schedule,
                     std::vector<std::unique_ptr<Disturbance>> disturbances, std::shared_ptr<const PlantEngine> engine)
    : model_(std::move(model)),
      R_(std::move(R)),
      schedule_(std::move(schedule)),
      disturbances_(std::move(disturbances)),
      engine_(std::move(engine)) {
  check_input_matrix(R_, model_->dof(), "plant.R");
  R_inv_ = R_.partialPivLu().inverse();
  if (schedule_.size() != static_cast<int>(model_->parameters().size()))
    throw_usage("plant.parameters: expected " + std::to_string(model_->parameters().size()) + " values, got " +
                std::to_string(schedule_.size()));
}

TruePlant::TruePlant(const TruePlant& o)
    : model_(o.model_),
      R_(o.R_),
      R_inv_(o.R_inv_),
      schedule_(o.schedule_),
      engine_(o.engine_),
      limits_(o.limits_),
      rate_limits_(o.rate_limits_) {
  for (const auto& d : o.disturbances_) disturbances_.push_back(d->clone());
}

TruePlant& TruePlant::operator=(const TruePlant& o) {
  if (this != &o) {
    TruePlant tmp(o);
    *this = std::move(tmp);
  }
  return *this;
}

using detail::kSmallDof;

namespace {
/// N = L L' in place (lower triangle), then x = N^-1 x (core/small_spd.hpp).
bool small_spd_solve(Mat& N, VecRef x) {
  if (!detail::small_cholesky(N)) return false;
  detail::small_cholesky_solve(N, x);
  return true;
}
}  // namespace

bool TruePlant::acceleration(double t, CVecRef q, CVecRef qd, CVecRef u, TruePlantWorkspace& ws, VecRef qdd) const {
  plant_terms(*model_, schedule_, disturbances_, t, q, qd, ws);
  const Eigen::Index n = q.size();
  if (n <= kSmallDof) {
    // qdd = N^-1 (R sat(u) - h - F)
    for (Eigen::Index i = 0; i < n; ++i) ws.ua[i] = limits_.size() ? std::clamp(u[i], -limits_[i], limits_[i]) : u[i];
    for (Eigen::Index i = 0; i < n; ++i) {
      double r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) r += R_(i, j) * ws.ua[j];
      qdd[i] = (r - ws.h[i]) - ws.F[i];
    }
    return small_spd_solve(ws.N, qdd);
  }
  ws.llt.compute(ws.N);
  if (ws.llt.info() != Eigen::Success) return false;
  if (limits_.size()) {
    ws.ua = u.cwiseMax(-limits_).cwiseMin(limits_);
    ws.rhs.noalias() = R_ * ws.ua;
  } else {
    ws.rhs.noalias() = R_ * u;
  }
  ws.rhs -= ws.h;
  ws.rhs -= ws.F;
  qdd = ws.rhs;
  ws.llt.solveInPlace(qdd);
  return true;
}

void TruePlant::input(double t, CVecRef q, CVecRef qd, CVecRef qdd, TruePlantWorkspace& ws, VecRef u) const {
  plant_terms(*model_, schedule_, disturbances_, t, q, qd, ws);
  const Eigen::Index n = q.size();
  if (n <= kSmallDof) {
    // u = R^-1 (N qdd + h + F)
    for (Eigen::Index i = 0; i < n; ++i) {
      double r = ws.h[i];
      for (Eigen::Index j = 0; j < n; ++j) r += ws.N(i, j) * qdd[j];
      ws.rhs[i] = r + ws.F[i];
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      double ui = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) ui += R_inv_(i, j) * ws.rhs[j];
      u[i] = ui;
    }
    return;
  }
  ws.rhs = ws.h;
  ws.rhs.noalias() += ws.N * qdd;
  ws.rhs += ws.F;
  u.noalias() = R_inv_ * ws.rhs;
}

void TruePlant::set_input_limits(Vec magnitude, Vec rate) {
  const int n = dof();
  auto check = [n](const Vec& v, const char* key) {
    if (v.size() == 0) return;
    if (v.size() != n)
      throw_usage(std::string(key) + ": expected " + std::to_string(n) + " values, got " + std::to_string(v.size()));
    for (Eigen::Index i = 0; i < n; ++i)
      if (!(v[i] > 0.0))
        throw_usage(std::string(key) + "[" + std::to_string(i) + "]: must be > 0 (got " + message_number(v[i]) +
                    "; .inf for no limit)");
  };
  check(magnitude, "plant.input_limits");
  check(rate, "plant.input_rate_limits");
  limits_ = std::move(magnitude);
  rate_limits_ = std::move(rate);
}

bool TruePlant::input_may_saturate() const {
  return has_input_limits() || has_rate_limits() || (engine_ && engine_->limits_input());
}

void TruePlant::saturate(CVecRef u, VecRef applied) const {
  if (limits_.size())
    applied = u.cwiseMax(-limits_).cwiseMin(limits_);
  else
    applied = u;
}

void TruePlant::limit_rate(CVecRef previous, double period, VecRef applied) const {
  for (Eigen::Index i = 0; i < rate_limits_.size(); ++i) {
    const double step = rate_limits_[i] * period;
    applied[i] = previous[i] + std::clamp(applied[i] - previous[i], -step, step);
  }
}

Mat TruePlant::inertia(double t, CVecRef q) const {
  const int n = dof();
  const auto data = model_->make_data();
  Mat N(n, n);
  Vec h(n);
  model_->inertia_bias(*data, schedule_.at(t), q, Vec::Zero(n), N, h);
  return N;
}

Vec TruePlant::disturbance(double t, CVecRef q, CVecRef qd) const {
  Vec F = Vec::Zero(dof());
  for (const auto& d : disturbances_) d->add(t, q, qd, F);
  return F;
}

}  // namespace contrail
