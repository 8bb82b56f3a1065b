#pragma once
/// @file
/// `contrail rate`'s file: the rate study's results (studies/rate.hpp) as rate.json.

#include <string>
#include <vector>

#include "contrail/studies/rate.hpp"

namespace contrail {

/// Writes DIR/rate.json (atomically).
void write_rate_report(const std::vector<RateResult>& results, const std::string& out_dir);

}  // namespace contrail
