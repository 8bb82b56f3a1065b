#include "contrail/io/rate.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "contrail/io/output.hpp"
#include "io/json_values.hpp"

namespace contrail {

void write_rate_report(const std::vector<RateResult>& results, const std::string& out_dir) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const auto& r : results) {
    const auto num = json_values::number;
    j.push_back({{"controller", r.controller},
                 {"found", r.found},
                 {"min_rate_hz", num(r.rate)},
                 {"fastest_failing_rate_hz", num(r.failing_rate)},
                 {"max_sample_period_s", r.found ? num(1.0 / r.rate) : num(NAN)},
                 {"tolerance", num(r.tolerance)},
                 {"criterion", "status ok and max |e_i| over [t_a, T] <= tolerance"},
                 {"continuous_steady_state_error", num(r.continuous_error)},
                 {"evaluations", r.evaluations},
                 {"failure_at_failing_rate", r.failure}});
  }
  AtomicDirectory dir(out_dir);
  write_text_file(dir.path() + "/rate.json", nlohmann::ordered_json({{"rates", j}}).dump(2) + "\n");
  dir.commit();
}

}  // namespace contrail
