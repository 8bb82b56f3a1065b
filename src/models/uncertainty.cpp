#include "contrail/models/uncertainty.hpp"

#include <cmath>
#include <sstream>

#include "contrail/core/error.hpp"

namespace contrail {

UncertaintySet::UncertaintySet(const Model& model, CVecRef nominal, std::vector<ParameterRange> ranges,
                               const std::string& where)
    : nominal_(nominal), ranges_(std::move(ranges)) {
  const auto& info = model.parameters();
  if (nominal_.size() != static_cast<Eigen::Index>(info.size()))
    throw_usage(where + ": nominal parameter vector has the wrong size");
  std::vector<bool> seen(info.size(), false);
  for (const auto& r : ranges_) {
    const int idx = model.parameter_index(r.name);
    std::ostringstream os;
    if (idx < 0) {
      os << where << "." << r.name << ": model '" << model.name() << "' has no parameter '" << r.name
         << "' (expected one of:";
      for (const auto& p : info) os << " " << p.name;
      os << ")";
      throw_usage(os.str());
    }
    if (seen[static_cast<std::size_t>(idx)]) throw_usage(where + "." + r.name + ": declared twice");
    seen[static_cast<std::size_t>(idx)] = true;
    const bool positive = info[static_cast<std::size_t>(idx)].positive;
    if (r.fn) {
      functions_.emplace_back(idx, r.fn);
      continue;
    }
    if (!std::isfinite(r.lo) || !std::isfinite(r.hi)) {
      os << where << "." << r.name << ": bounds must be finite";
      throw_usage(os.str());
    }
    if (r.lo > r.hi) {
      os << where << "." << r.name << ": lower bound " << r.lo << " > upper bound " << r.hi
         << " (expected [lower, upper] with lower <= upper)";
      throw_usage(os.str());
    }
    if (positive && !(r.lo > 0.0)) {
      os << where << "." << r.name << ": must be > 0 over the whole range (got lower bound " << r.lo << ")";
      throw_usage(os.str());
    }
    if (r.lo < r.hi) {
      box_.push_back(idx);
      lo_.push_back(r.lo);
      hi_.push_back(r.hi);
    } else {
      fixed_.emplace_back(idx, r.lo);
    }
  }
  if (box_.size() > 20) throw_usage(where + ": at most 20 ranged parameters are supported");
}

void UncertaintySet::fill_fixed(double t, VecRef theta) const {
  theta = nominal_;
  for (const auto& [i, v] : fixed_) theta[i] = v;
  for (const auto& [i, f] : functions_) theta[i] = f(t);
}

void UncertaintySet::vertex(long k, double t, VecRef theta) const {
  fill_fixed(t, theta);
  set_vertex(k, theta);
}

void UncertaintySet::set_vertex(long k, VecRef theta) const {
  for (std::size_t j = 0; j < box_.size(); ++j) theta[box_[j]] = ((k >> j) & 1L) ? hi_[j] : lo_[j];
}

void UncertaintySet::point(const double* s, double t, VecRef theta) const {
  fill_fixed(t, theta);
  for (std::size_t j = 0; j < box_.size(); ++j) theta[box_[j]] = lo_[j] + s[j] * (hi_[j] - lo_[j]);
}

bool UncertaintySet::enclose(const Interval* unit, Interval t, IVec& theta) const {
  // As fill_fixed() and point(), on intervals.
  for (Eigen::Index i = 0; i < nominal_.size(); ++i) theta[i] = Interval(nominal_[i]);
  for (const auto& [i, v] : fixed_) theta[i] = Interval(v);
  for (const auto& [i, f] : functions_)
    if (!f.enclose(t, &theta[i])) return false;
  for (std::size_t j = 0; j < box_.size(); ++j)
    theta[box_[j]] = Interval(lo_[j]) + unit[j] * (Interval(hi_[j]) - Interval(lo_[j]));
  return true;
}

}  // namespace contrail
