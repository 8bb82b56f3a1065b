#pragma once
/// @file
/// Numbers, vectors and matrices as JSON values for the files contrail writes
/// (summary.json, certificate.json, rates.json): a value that could not be
/// computed (NaN, infinite) is `null`, never a number that looks like a
/// result. Internal to the app layer (includes nlohmann-json; not installed).

#include <cmath>
#include <nlohmann/json.hpp>

#include "contrail/core/types.hpp"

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

}  // namespace contrail::json_values
