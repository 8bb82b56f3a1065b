#pragma once
/// @file
/// The rate study: the slowest sampled-data control rate (zero-order hold)
/// at which each controller still keeps the run bounded and within a
/// tracking tolerance, found by bisection on log(rate).

#include <limits>
#include <string>
#include <vector>

#include "contrail/studies/control.hpp"
#include "contrail/studies/problem.hpp"

namespace contrail {

struct RateOptions {
  /// Tracking tolerance on the steady-state error: max |e_i| over [t_a, T]
  /// must stay <= tolerance. NaN: 2 x the continuous-time run's value (the
  /// sampled loop may at most double the steady-state error).
  double tolerance = std::numeric_limits<double>::quiet_NaN();
  double min_rate = 1.0;       ///< [Hz] lower end of the search
  double max_rate = 1.0e5;     ///< [Hz] upper end (must pass)
  double relative_tol = 0.01;  ///< bisection stops when hi / lo - 1 < this
};

struct RateResult {
  std::string controller;
  bool found = false;                                              ///< max_rate passes (else no rate in range works)
  double rate = std::numeric_limits<double>::quiet_NaN();          ///< slowest passing rate found [Hz]
  double failing_rate = std::numeric_limits<double>::quiet_NaN();  ///< fastest failing rate found [Hz]
  double tolerance = 0.0;                                          ///< the tolerance used
  double continuous_error = 0.0;
  int evaluations = 0;
  std::string failure;  ///< why the failing rate failed (status, or error over tolerance)
};

/// One result per controller of the problem (bisection on log(rate); assumes
/// that a faster rate never does worse, which holds near the continuous
/// limit). Throws a usage Error for a bad search range or tolerance.
/// Progress: a message per bisection step ("NAME: rate in [lo, hi] Hz").
std::vector<RateResult> find_min_rates(const Problem& problem, const RateOptions& options,
                                       const StudyControl& control = {});

}  // namespace contrail
