#pragma once
/// @file
/// Numbers, vectors and matrices as JSON values for the files contrail writes
/// (summary.json, certificate.json, rates.json): a value that could not be
/// computed (NaN, infinite) is `null`, never a number that looks like a
/// result. Internal to the app layer (includes nlohmann-json; not installed).

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "contrail/core/types.hpp"
#include "contrail/studies/distributed.hpp"

namespace contrail::json_values {

using json = nlohmann::ordered_json;

/// v, or null when it is not finite.
inline json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// [v_0, ..., v_n-1], each entry as number().
inline json vector(CVecRef v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(number(v[i]));
  return a;
}

/// [[row 0], ..., [row m-1]], each entry as number().
inline json matrix(CMatRef m) {
  json a = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) a.push_back(vector(m.row(i).transpose()));
  return a;
}

/// The `timing` block of a study's summary (montecarlo's summary.json,
/// sweep.json): the only part that depends on the machine, the ranks and the
/// threads. `outside_runs_fraction` is the share of the workers' time
/// (ranks x threads x total_s, the study's start to its files written) not
/// spent in closed-loop runs: handing out items, gathering results, writing,
/// waiting for the last items.
inline json study_timing(double study_s, double total_s, const StudyEffort& e) {
  const double capacity = total_s * static_cast<double>(e.ranks) * static_cast<double>(e.threads);
  return {{"wall_time_s", study_s},
          {"total_time_s", total_s},
          {"ranks", e.ranks},
          {"threads", e.threads},
          {"busy_s", e.busy_s},
          {"outside_runs_fraction", capacity > 0 ? json(std::max(0.0, 1.0 - e.busy_s / capacity)) : json(nullptr)}};
}

}  // namespace contrail::json_values
