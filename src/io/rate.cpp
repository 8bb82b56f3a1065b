#include "contrail/io/rate.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>

#include "contrail/core/error.hpp"
#include "contrail/io/output.hpp"
#include "contrail/io/run.hpp"
#include "io/json_values.hpp"

namespace contrail {

namespace {

/// Steady-state max |e_i| of a run, or NaN if it did not finish.
double steady_error(const Scenario& s, const ControllerSpec& spec, double rate, std::string* why) {
  Scenario sk = s;
  sk.simulation.control_rate = rate;
  sk.metrics.contraction_stride = 0;
  RunOptions ro;
  ro.record = false;
  const ControllerRun r = run_controller(sk, spec, ro);
  if (!r.ok()) {
    if (why) *why = to_string(r.summary.result.status) + " at t = " + format_double(r.summary.result.t_end);
    return std::numeric_limits<double>::quiet_NaN();
  }
  return r.summary.metrics.max_abs_error.maxCoeff();
}

}  // namespace

std::vector<RateResult> find_min_rates(const Scenario& s, const RateOptions& o) {
  if (!(o.min_rate > 0.0) || !(o.max_rate > o.min_rate))
    throw_usage("rate: need 0 < --min-rate < --max-rate (got " + format_double(o.min_rate) + ", " +
                format_double(o.max_rate) + ")");
  if (!(o.relative_tol > 0.0)) throw_usage("rate: --rel-tol must be > 0");
  if (!std::isnan(o.tolerance) && !(o.tolerance > 0.0)) throw_usage("rate: --tolerance must be > 0");
  std::vector<RateResult> out;
  for (const auto& spec : s.controllers) {
    RateResult r;
    r.controller = spec.name;
    std::string why;
    r.continuous_error = steady_error(s, spec, 0.0, &why);
    if (std::isnan(r.continuous_error)) {
      r.failure = "the continuous-time run does not finish: " + why;
      out.push_back(r);
      continue;
    }
    r.tolerance = std::isnan(o.tolerance) ? 2.0 * r.continuous_error : o.tolerance;
    auto pass = [&](double f, std::string* reason) {
      ++r.evaluations;
      const double e = steady_error(s, spec, f, reason);
      if (std::isnan(e)) return false;
      if (e > r.tolerance) {
        if (reason) *reason = "steady-state error " + format_double(e) + " > tolerance";
        return false;
      }
      return true;
    };
    std::string reason;
    if (!pass(o.max_rate, &reason)) {
      r.failure = "even " + format_double(o.max_rate) + " Hz fails: " + reason;
      out.push_back(r);
      continue;
    }
    double hi = o.max_rate, lo = o.min_rate;
    if (pass(lo, &reason)) {
      r.found = true;
      r.rate = lo;
      r.failure = "the slowest rate searched passes";
      out.push_back(r);
      continue;
    }
    r.failure = reason;
    while (hi / lo - 1.0 > o.relative_tol) {
      const double mid = std::sqrt(hi * lo);  // bisection on log(rate)
      std::string why_mid;
      if (pass(mid, &why_mid)) {
        hi = mid;
      } else {
        lo = mid;
        r.failure = why_mid;
      }
      if (o.log) *o.log << spec.name << ": rate in [" << format_double(lo) << ", " << format_double(hi) << "] Hz\n";
    }
    r.found = true;
    r.rate = hi;
    r.failing_rate = lo;
    out.push_back(r);
  }
  return out;
}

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
