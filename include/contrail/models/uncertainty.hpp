#pragma once
/// @file
/// The declared uncertainty set of a scenario: a range per uncertain
/// parameter (the paper's: M in [10, 12], l in [0.8, 1.0], m = 1.1,
/// g = 9.8 + sin t). Parameters not declared are taken as exactly known
/// (their nominal value). Used by LBR's `auto` bound (docs/method.md §8.2), by the
/// certificates (docs/method.md §10.4) and by Monte Carlo studies.

#include <string>
#include <utility>
#include <vector>

#include "contrail/core/interval.hpp"
#include "contrail/core/time_function.hpp"
#include "contrail/models/model.hpp"

namespace contrail {

/// One declared parameter: [lo, hi] (lo == hi: a known value), or a function
/// of t (a known, time-varying value; a scenario file gives one as an
/// expression in t). The one description of a declared parameter: scenarios,
/// LBR's bound, the certificates and Monte Carlo all take these.
struct ParameterRange {
  ParameterRange() = default;
  ParameterRange(std::string name_, double lo_, double hi_, TimeFunction fn_ = {}, std::string expression_ = {})
      : name(std::move(name_)), lo(lo_), hi(hi_), fn(std::move(fn_)), expression(std::move(expression_)) {}

  std::string name;
  /// The range; for a function of t, its min and max over the horizon (as
  /// sampled by the scenario reader), for reports and bounds.
  double lo = 0.0, hi = 0.0;
  TimeFunction fn;         ///< when set, the value is fn(t); the set ignores lo, hi
  std::string expression;  ///< the source text of fn when it came from one (for reports); else empty
  /// A range [lo, hi] with lo < hi and no function: what Monte Carlo draws.
  bool is_range() const { return !fn && lo < hi; }
};

class UncertaintySet {
 public:
  UncertaintySet() = default;
  /// Validates names against the model (unknown name, lo > hi, non-finite,
  /// non-positive where the parameter must be positive: usage Errors naming
  /// `where`.<name>). `nominal` fills the parameters that are not declared.
  UncertaintySet(const Model& model, CVecRef nominal, std::vector<ParameterRange> ranges,
                 const std::string& where = "uncertainty");

  bool empty() const { return ranges_.empty(); }
  int size() const { return static_cast<int>(nominal_.size()); }
  const std::vector<ParameterRange>& ranges() const { return ranges_; }
  /// Parameters with lo < hi (the dimensions of the box).
  int uncertain_count() const { return static_cast<int>(box_.size()); }
  /// 2^uncertain_count() vertices of the box.
  long vertex_count() const { return 1L << box_.size(); }
  /// Parameter vector of vertex k at time t (functions of t evaluated at t).
  void vertex(long k, double t, VecRef theta) const;
  /// Only the box's entries of `theta` set to vertex k: from vertex(j, t,
  /// theta), this gives vertex(k, t, theta) without evaluating the functions of
  /// t again (for a loop over the vertices at one time).
  void set_vertex(long k, VecRef theta) const;
  /// Parameter vector at the unit-box point s in [0, 1]^uncertain_count().
  void point(const double* s, double t, VecRef theta) const;
  /// Ranges of the parameter vector over a sub-box of the unit box and a time
  /// interval, as point() over them: unit[j] (a sub-interval of [0, 1], one
  /// per box dimension j < uncertain_count()) sets ranged parameter j to
  /// lo(j) + unit[j] (hi(j) - lo(j)) (outward rounded), declared constants and
  /// undeclared parameters (nominal) are point intervals, declared functions of
  /// t their enclosures over t (TimeFunction::enclose). Rigorous: each interval
  /// holds every value point() gives (and its exact-arithmetic value) for s in
  /// the sub-box and times in [t.lo, t.hi]. `theta` has size() entries,
  /// preallocated by the caller. False when a function of t has no enclosure
  /// (theta then unspecified).
  bool enclose(const Interval* unit, Interval t, IVec& theta) const;
  /// Lower and upper value of box dimension j, and the model index it sets.
  double lo(int j) const { return lo_[static_cast<std::size_t>(j)]; }
  double hi(int j) const { return hi_[static_cast<std::size_t>(j)]; }
  int box_index(int j) const { return box_[static_cast<std::size_t>(j)]; }

 private:
  void fill_fixed(double t, VecRef theta) const;
  Vec nominal_;
  std::vector<ParameterRange> ranges_;
  std::vector<int> box_;  // model indices of the ranged parameters
  std::vector<double> lo_, hi_;
  std::vector<std::pair<int, double>> fixed_;            // declared constants
  std::vector<std::pair<int, TimeFunction>> functions_;  // declared functions of t (copied per thread)
};

}  // namespace contrail
